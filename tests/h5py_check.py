#!/usr/bin/env python3
"""Checks a sparge-pipe checkpoint against the layout documented in docs/CHECKPOINT.md,
as an h5py user sees it: every documented group, dataset and attribute, its shape,
dtype and units, plus the invariants the documentation promises.

Usage: python3 tests/h5py_check.py FILE [N M K W]
  N, M, K, W: expected numbers of particles, particle-particle contacts,
  particle-wall contacts and walls (optional).
Exit status 0 when the file conforms; otherwise every problem is printed.
Run by tests/h5py_check.rs.
"""
import hashlib
import struct
import sys

import h5py
import numpy as np

SCHEMA_VERSION = 1
FORMAT = "sparge-pipe checkpoint"
COMPRESS_MIN_ROWS = 4096

# (kind, itemsize) of numpy dtypes; "str" = variable-length UTF-8 string.
U8, U16, U64, F64, STR = ("u", 1), ("u", 2), ("u", 8), ("f", 8), "str"

ROOT_ATTRS = {
    "format": STR,
    "schema_version": ("u", 4),
    "stage": STR,
    "status": STR,
    "program_version": STR,
    "step": U64,
    "time_s": F64,
    "dt_s": F64,
    "seed": U64,
    "config_yaml": STR,
}
# name: (dtype, shape with symbols, units or None)
PARTICLES = {
    "id": (U64, ("N",), None),
    "kind": (U8, ("N",), None),
    "radius_m": (F64, ("N",), "m"),
    "mass_kg": (F64, ("N",), "kg"),
    "position_m": (F64, ("N", 3), "m"),
    "velocity_m_s": (F64, ("N", 3), "m/s"),
    "angular_velocity_rad_s": (F64, ("N", 3), "rad/s"),
    "fixed": (U8, ("N",), None),
}
CONTACTS = {
    "pair_ids": (U64, ("M", 2), None),
    "pair_shear_force_n": (F64, ("M", 3), "N"),
    "pair_rolling_moment_n_m": (F64, ("M", 3), "N m"),
    "wall_particle_ids": (U64, ("K",), None),
    "wall_index": (U16, ("K",), None),
    "wall_shear_force_n": (F64, ("K", 3), "N"),
    "wall_rolling_moment_n_m": (F64, ("K", 3), "N m"),
}
WALLS = {
    "name": (STR, ("W",), None),
    "point_m": (F64, ("W", 3), "m"),
    "normal": (F64, ("W", 3), "1"),
    "shape": (U8, ("W",), None),
    "box_max_m": (F64, ("W", 3), "m"),
}
RNG_ATTRS = {"algorithm": STR, "seed": U64, "stream": U64, "word_pos_hi": U64, "word_pos_lo": U64}
PROVENANCE_ATTRS = {"program_version": STR, "seed": U64, "command_line": STR}
PROVENANCE_OPTIONAL = {
    "parent_path": STR,
    "parent_sha256": STR,
    "parent_stage": STR,
    "resumed_by": STR,
    # Recorded since issue 14; absent in older files.
    "run_started_utc": STR,
    "host": STR,
    "threads": U64,
    "wall_time_s": F64,
}

problems = []


def problem(msg):
    problems.append(msg)


def dtype_matches(dtype, want):
    if want == STR:
        info = h5py.check_string_dtype(dtype)
        return info is not None and info.encoding == "utf-8" and info.length is None
    return (dtype.kind, dtype.itemsize) == want


def describe(want):
    return "vlen utf-8 string" if want == STR else f"{want[0]}{want[1]}"


def check_attrs(obj, label, spec, optional=()):
    for name, want in list(spec.items()) + list(dict(optional).items()):
        if name not in obj.attrs:
            if name not in dict(optional):
                problem(f"{label}: missing attribute {name}")
            continue
        aid = obj.attrs.get_id(name)
        if aid.shape != ():
            problem(f"{label}.attrs[{name}]: shape {aid.shape}, expected scalar")
        if not dtype_matches(aid.dtype, want):
            problem(f"{label}.attrs[{name}]: dtype {aid.dtype}, expected {describe(want)}")


def check_datasets(group, label, spec, sizes):
    for name, (want, shape, units) in spec.items():
        if name not in group:
            problem(f"{label}/{name}: missing dataset")
            continue
        ds = group[name]
        if not isinstance(ds, h5py.Dataset):
            problem(f"{label}/{name}: not a dataset")
            continue
        expected = tuple(sizes.setdefault(s, ds.shape[0]) if isinstance(s, str) else s for s in shape)
        if ds.shape != expected:
            problem(f"{label}/{name}: shape {ds.shape}, expected {expected} ({shape})")
        if not dtype_matches(ds.dtype, want):
            problem(f"{label}/{name}: dtype {ds.dtype}, expected {describe(want)}")
        if units is not None:
            got = ds.attrs.get("units")
            if got != units:
                problem(f"{label}/{name}: units attribute {got!r}, expected {units!r}")
        if want == F64 and ds.size and not np.all(np.isfinite(ds[()])):
            problem(f"{label}/{name}: non-finite values")
        if ds.ndim and ds.shape[0] >= COMPRESS_MIN_ROWS and ds.compression != "gzip":
            problem(f"{label}/{name}: {ds.shape[0]} rows but compression {ds.compression!r}, expected gzip")


def content_sha256(f):
    """The checksum of docs/CHECKPOINT.md ("Checksum"), computed independently."""
    paths = []
    f.visititems(lambda name, obj: paths.append("/" + name) if isinstance(obj, h5py.Dataset) else None)
    h = hashlib.sha256()
    for path in sorted(paths):
        ds = f[path]
        if h5py.check_string_dtype(ds.dtype) is not None:
            tag = "str"
            values = ds.asstr()[()] if ds.ndim else [ds.asstr()[()]]
            data = b"".join(struct.pack("<Q", len(v.encode())) + v.encode() for v in np.ravel(values))
        else:
            tag = f"{ds.dtype.kind}{ds.dtype.itemsize}"
            data = np.ascontiguousarray(ds[()]).astype(ds.dtype.newbyteorder("<")).tobytes()
        h.update(path.encode() + b"\0" + tag.encode() + b"\0")
        h.update(struct.pack("<Q", ds.ndim) + b"".join(struct.pack("<Q", d) for d in ds.shape))
        h.update(hashlib.sha256(data).digest())
    return h.hexdigest()


def main(path, expected):
    with h5py.File(path, "r") as f:
        check_attrs(f, "/", ROOT_ATTRS)
        if "content_sha256" in f.attrs and f.attrs["content_sha256"] != content_sha256(f):
            problem(f"/: content_sha256 {f.attrs['content_sha256']} differs from the datasets' {content_sha256(f)}")
        if f.attrs.get("format") != FORMAT:
            problem(f"/: format {f.attrs.get('format')!r}, expected {FORMAT!r}")
        if f.attrs.get("schema_version") != SCHEMA_VERSION:
            problem(f"/: schema_version {f.attrs.get('schema_version')!r}, expected {SCHEMA_VERSION}")
        if f.attrs.get("status") not in ("final", "periodic"):
            problem(f"/: status {f.attrs.get('status')!r}")
        for name in ("time_s", "dt_s"):
            if name in f.attrs and not np.isfinite(f.attrs[name]):
                problem(f"/: {name} not finite")

        sizes = {}
        groups = {}
        for gname in ("particles", "contacts", "walls", "rng", "provenance", "measurements"):
            if gname in f and isinstance(f[gname], h5py.Group):
                groups[gname] = f[gname]
            elif gname != "rng":  # /rng is absent when the stage draws no random numbers
                problem(f"/{gname}: missing group")

        if "particles" in groups:
            g = groups["particles"]
            check_datasets(g, "/particles", PARTICLES, sizes)
            if not problems:
                ids = g["id"][()]
                if ids.size > 1 and not np.all(np.diff(ids.astype(np.int64)) > 0):
                    problem("/particles/id: not strictly increasing")
                if not set(np.unique(g["kind"][()])) <= {0, 1}:
                    problem("/particles/kind: codes other than 0 (soil) and 1 (bubble)")
                if not set(np.unique(g["fixed"][()])) <= {0, 1}:
                    problem("/particles/fixed: values other than 0 and 1")
        if "walls" in groups:
            g = groups["walls"]
            check_datasets(g, "/walls", WALLS, sizes)
            if "name" in g:
                names = list(g["name"].asstr()[()])
                if any(not isinstance(n, str) for n in names):
                    problem("/walls/name: not strings")
        if "contacts" in groups:
            g = groups["contacts"]
            check_datasets(g, "/contacts", CONTACTS, sizes)
            if not problems:
                pairs = g["pair_ids"][()]
                if pairs.size and not np.all(pairs[:, 0] < pairs[:, 1]):
                    problem("/contacts/pair_ids: first id not always the smaller")
                index = g["wall_index"][()]
                if index.size and index.max() >= sizes.get("W", 0):
                    problem("/contacts/wall_index: index beyond the walls")
        if "rng" in groups:
            g = groups["rng"]
            check_attrs(g, "/rng", RNG_ATTRS)
            if g.attrs.get("algorithm") != "ChaCha8Rng":
                problem(f"/rng: algorithm {g.attrs.get('algorithm')!r}")
        if "provenance" in groups:
            check_attrs(groups["provenance"], "/provenance", PROVENANCE_ATTRS, PROVENANCE_OPTIONAL)
        if "measurements" in groups:
            g = groups["measurements"]
            for name in g.attrs:
                aid = g.attrs.get_id(name)
                if aid.shape != () or not dtype_matches(aid.dtype, F64):
                    problem(f"/measurements.attrs[{name}]: {aid.dtype} {aid.shape}, expected scalar f8")
            # Each measurement's unit (files since issue 14).
            if "measurement_units" in f:
                units = f["measurement_units"].attrs
                if set(units) != set(g.attrs):
                    problem(f"/measurement_units: names {sorted(units)} != /measurements {sorted(g.attrs)}")
                for name in units:
                    if not isinstance(units[name], str):
                        problem(f"/measurement_units.attrs[{name}]: not a string")

        if expected is not None:
            for symbol, want in zip("NMKW", expected):
                if sizes.get(symbol) != want:
                    problem(f"{symbol}: {sizes.get(symbol)}, expected {want}")

        # The documented example (docs/CHECKPOINT.md) must run as written.
        p = f["particles"]
        soil = p["kind"][()] == 0
        _ = p["position_m"][()][soil]
        _ = dict(f["measurements"].attrs)
        _ = f.attrs["config_yaml"]
        if "rng" in f:
            rng = f["rng"].attrs
            _ = (int(rng["word_pos_hi"]) << 64) | int(rng["word_pos_lo"])

    if problems:
        print(f"{path}: {len(problems)} problem(s) with the documented layout:")
        for msg in problems:
            print("  -", msg)
        return 1
    print(f"{path}: conforms to the documented checkpoint layout (sizes {sizes})")
    return 0


if __name__ == "__main__":
    if len(sys.argv) not in (2, 6):
        print(__doc__)
        sys.exit(2)
    expected = tuple(int(a) for a in sys.argv[2:]) if len(sys.argv) == 6 else None
    sys.exit(main(sys.argv[1], expected))
