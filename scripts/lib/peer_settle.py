#!/usr/bin/env python3
"""Helpers of scripts/peer-settle (the LIGGGHTS side by side benchmark, BENCHMARKS.md).

    peer_settle.py data PACK.h5 OUT.data     sparge-pipe's packed grains as a LAMMPS data
                                             file (atom_style granular)
    peer_settle.py stats FILE [FILE ...]     bed height, porosity in the sampling box and
                                             coordination number of settled grains, one
                                             line per file (a sparge-pipe checkpoint .h5
                                             or a LIGGGHTS dump of peer_settle.in)

Both codes' results are measured here by the same code, with sparge-pipe's definitions
(src/measure.rs, docs/CHECKPOINT.md): bed height = mean over columns 2 R_max wide of
the highest grain top; sampling box = the box interior shrunk by a margin (4 R) from
the side walls and the floor, topped at bed height - margin; porosity with cut grains
integrated on 24^3 points; coordination = touching grain pairs per grain centred in
the sampling box.
"""
import sys

import numpy as np

BOX_LO = np.array([-0.3, -0.06, 0.0])
BOX_HI = np.array([0.3, 0.06, 0.8])
CUT_POINTS = 24


def read_grains(path):
    """Centres (N, 3) and radii (N,) of the soil grains of a checkpoint or dump."""
    if path.endswith(".h5"):
        import h5py

        with h5py.File(path, "r") as f:
            kind = f["particles/kind"][()]
            soil = kind == 0
            return f["particles/position_m"][()][soil], f["particles/radius_m"][()][soil]
    lines = open(path).read().splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    rows = np.array([[float(v) for v in l.split()] for l in lines[start:] if l.strip()])
    return rows[:, 3:6], rows[:, 2]


def write_data(pack, out):
    import h5py

    pos, rad = read_grains(pack)

    with h5py.File(pack, "r") as f:
        mass = f["particles/mass_kg"][()][f["particles/kind"][()] == 0]
    density = mass / (4.0 / 3.0 * np.pi * rad**3)
    top = max(pos[:, 2].max() + rad.max(), BOX_HI[2]) + 0.05
    pad = 1e-3
    with open(out, "w") as f:
        f.write(f"sparge-pipe packed grains ({pack})\n\n{len(rad)} atoms\n2 atom types\n\n")
        f.write(f"{BOX_LO[0] - pad} {BOX_HI[0] + pad} xlo xhi\n")
        f.write(f"{BOX_LO[1] - pad} {BOX_HI[1] + pad} ylo yhi\n")
        f.write(f"{-pad} {top} zlo zhi\n\nAtoms\n\n")
        for i, (p, r, d) in enumerate(zip(pos, rad, density)):
            f.write(f"{i + 1} 1 {2 * float(r)!r} {float(d)!r} {float(p[0])!r} {float(p[1])!r} {float(p[2])!r}\n")


def bed_height(pos, rad):
    cell = 2.0 * rad.max()
    n = np.maximum(np.ceil((BOX_HI[:2] - BOX_LO[:2]) / cell).astype(int), 1)
    ij = np.minimum(np.floor(np.maximum((pos[:, :2] - BOX_LO[:2]) / cell, 0)).astype(int), n - 1)
    top = np.full(n[0] * n[1], -np.inf)
    np.maximum.at(top, ij[:, 1] * n[0] + ij[:, 0], pos[:, 2] + rad)
    return top[np.isfinite(top)].mean()


def porosity(pos, rad, lo, hi):
    solid = 0.0
    h = (np.arange(CUT_POINTS) + 0.5) / CUT_POINTS
    for c, r in zip(pos, rad):
        if np.any(c + r <= lo) or np.any(c - r >= hi):
            continue
        if np.all(c - r >= lo) and np.all(c + r <= hi):
            solid += 4.0 / 3.0 * np.pi * r**3
            continue
        x, y, z = np.meshgrid(*(c[k] - r + 2.0 * r * h for k in range(3)), indexing="ij")
        p = np.stack([x, y, z], axis=-1).reshape(-1, 3)
        keep = (((p - c) ** 2).sum(axis=1) <= r * r) & np.all(p >= lo, axis=1) & np.all(p <= hi, axis=1)
        solid += keep.sum() * (2.0 * r / CUT_POINTS) ** 3
    return 1.0 - solid / np.prod(hi - lo)


def coordination(pos, rad, lo, hi):
    # touching pairs by a cell search (cells of 2 R_max)
    cell = 2.0 * rad.max()
    key = {}
    idx = np.floor(pos / cell).astype(int)
    for i, k in enumerate(map(tuple, idx)):
        key.setdefault(k, []).append(i)
    contacts = np.zeros(len(rad), dtype=int)
    offsets = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]
    for i, k in enumerate(map(tuple, idx)):
        for o in offsets:
            for j in key.get((k[0] + o[0], k[1] + o[1], k[2] + o[2]), ()):
                if j > i and ((pos[i] - pos[j]) ** 2).sum() < (rad[i] + rad[j]) ** 2:
                    contacts[i] += 1
                    contacts[j] += 1
    inside = np.all((pos >= lo) & (pos <= hi), axis=1)
    return contacts[inside].mean(), inside.sum()


def stats(path):
    pos, rad = read_grains(path)
    height = bed_height(pos, rad)
    margin = 4.0 * rad.max()
    lo = BOX_LO + margin
    hi = np.array([BOX_HI[0] - margin, BOX_HI[1] - margin, height - margin])
    z, n = coordination(pos, rad, lo, hi)
    return f"bed height {height:.4f} m, porosity {porosity(pos, rad, lo, hi):.4f}, coordination {z:.3f} ({n} grains in the sampling box)"


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "data":
        write_data(sys.argv[2], sys.argv[3])
    elif len(sys.argv) >= 3 and sys.argv[1] == "stats":
        for p in sys.argv[2:]:
            print(f"{p}: {stats(p)}")
    else:
        sys.exit(__doc__)
