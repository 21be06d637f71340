"""What the calibration scripts measure in a sparge result (docs/STUDY.md): the run
as it stood at a time or a count vented, its exits, the width of its plume under the
bed surface and the nozzle-apex angle. Shared by scripts/calibration-table and
scripts/prediction-figure. Needs h5py, numpy and PyYAML."""

import math
import os
import sys

import h5py
import numpy as np


def yaml_box(text):
    """(x_m, y_m) of the box in a resolved configuration."""
    import yaml

    box = yaml.safe_load(text if isinstance(text, str) else text.decode())["box"]
    return float(box["x_m"]), float(box["y_m"])


def parent_file(f, path):
    """The path of a result's parent checkpoint (its settled sample), or None."""
    parent = f["provenance"].attrs.get("parent_path")
    if parent is None:
        return None
    parent = parent if isinstance(parent, str) else parent.decode()
    here = os.path.dirname(path)
    found = os.path.join(here, parent)
    # an extension (DIR/to-Ts/) written by a build before session 10 kept the path
    # relative to the run it extended
    if not os.path.exists(found) and os.path.basename(here).startswith("to-"):
        older = os.path.join(os.path.dirname(here), parent)
        found = older if os.path.exists(older) else found
    return found


def bed_height_m(f, path):
    """The mean of the column tops (src/measure.rs::bed_height_of) over the box
    footprint; the box from the run's configuration. Checked against the height its
    parent recorded, when the parent is there."""
    soil = f["particles/kind"][()] == 0
    pos = f["particles/position_m"][()][soil]
    rad = f["particles/radius_m"][()][soil]
    box = yaml_box(f.attrs["config_yaml"])
    lo, hi = np.array([-box[0] / 2, -box[1] / 2]), np.array([box[0] / 2, box[1] / 2])
    cell = 2.0 * rad.max()
    n = np.maximum(np.ceil((hi - lo) / cell).astype(int), 1)
    ij = np.minimum(np.floor(np.maximum((pos[:, :2] - lo) / cell, 0)).astype(int), n - 1)
    top = np.full(n[0] * n[1], -np.inf)
    np.maximum.at(top, ij[:, 1] * n[0] + ij[:, 0], pos[:, 2] + rad)
    h = float(top[np.isfinite(top)].mean())
    parent = parent_file(f, path)
    if parent is not None and os.path.exists(parent):
        with h5py.File(parent, "r") as p:
            recorded = p["measurements"].attrs.get("bed_height_m")
        # the nozzle cut removes grains only at the floor: the columns' tops stay
        if recorded is not None and abs(recorded - h) > 1e-3:
            print(f"note: {path}: bed height {h:.4f} m here, its parent recorded {recorded:.4f} m", file=sys.stderr)
    return h


def measured_porosity(f, path):
    """The porosity its settled sample measured (the parent's `porosity`), or NaN."""
    parent = parent_file(f, path)
    if parent is None or not os.path.exists(parent):
        return float("nan")
    with h5py.File(parent, "r") as p:
        return float(p["measurements"].attrs.get("porosity", float("nan")))


def w90(x):
    """The half-width holding 90 % of the values (about 0)."""
    return float(np.quantile(np.abs(x), 0.9)) if len(x) else float("nan")


def measure(path, time_s=None, vented=None):
    """The run at `path` as it stood at `time_s`, or when its `vented`-th bubble
    vented (as it stands, with short=True, if it never did), or at its end."""
    with h5py.File(path, "r") as f:
        t_end = float(f.attrs["time_s"])
        injected = int(f["counters/injected"][-1])
        ex = f["exits/x_m"][()]
        at, short = time_s, False
        if vented is not None:
            times = np.sort(f["exits/time_s"][()])
            if len(times) >= vented:
                at = float(times[vented - 1])
            else:
                short = True
        if at is not None:
            # the run as it stood at T: exits up to T, counters at the last row <= T
            ex = ex[f["exits/time_s"][()] <= at + 1e-9]
            rows = f["counters/time_s"][()] <= at + 1e-9
            injected = int(f["counters/injected"][()][rows][-1])
            t_end = min(t_end, at)
        snaps = f["snapshots"]
        named = sorted(((float(snaps[n].attrs["time_s"]), n) for n in snaps.keys()))
        pick = [s for s in named if at is None or s[0] <= at + 1e-9][-1]
        g = snaps[pick[1]]
        bubble = g["kind"][()] == 1
        pos = g["position_m"][()][bubble]
        h = bed_height_m(f, path)
        porosity = measured_porosity(f, path)
    counts, _ = np.histogram(ex, bins=150, range=(-0.3, 0.3))
    centres = -0.3 + 0.004 * (np.arange(150) + 0.5)
    edge = counts[np.abs(centres) >= 0.25]
    peak = np.sort(counts)[-5:].mean()
    under = pos[(pos[:, 2] > h - 0.08) & (pos[:, 2] < h), 0]
    w_top = w90(under)
    return {
        "time_s": t_end,
        "short": short,
        "injected": injected,
        "vented": len(ex),
        "exits_sigma_m": float(ex.std()) if len(ex) else float("nan"),
        "exits_mean_m": float(ex.mean()) if len(ex) else float("nan"),
        "within_008": float(np.mean(np.abs(ex) <= 0.08)) if len(ex) else float("nan"),
        "peak_edge": peak / edge.mean() if edge.mean() > 0 else float("inf"),
        "empty_bins": int((counts == 0).sum()),
        "w90_bottom_m": w90(pos[pos[:, 2] < 0.08, 0]),
        "w90_under_surface_m": w_top,
        "bed_height_m": h,
        "porosity": porosity,
        "apex_angle_deg": math.degrees(math.atan(w_top / h)) if w_top == w_top else float("nan"),
    }


def hinge_alpha(path):
    """(α, its uncertainty) in degrees from `sparge-pipe analyze`'s summary.csv in
    the run's `analysis/` directory, or None when it has not been analysed."""
    summary = os.path.join(os.path.dirname(path), "analysis", "summary.csv")
    if not os.path.exists(summary):
        return None
    for line in open(summary):
        q, value, unc, *_ = line.rstrip("\n").split(",")
        if q == "alpha_deg":
            return float(value), float(unc) if unc else float("nan")
    return None
