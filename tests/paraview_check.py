"""Loads sparge-pipe XDMF sidecars in ParaView (its default reader, Xdmf3ReaderS,
through the pipeline of scripts/paraview-view.py) and compares what it reads with
what tests/paraview.rs read from the HDF5 files; renders one image.

    xvfb-run -a pvpython tests/paraview_check.py EXPECTED OUT.png

EXPECTED holds, per sidecar, a line `file PATH.xdmf outline SEGMENTS` followed by
one line per time step:
`step TIME N_SOIL N_BUBBLES SOIL_ID_SUM BUBBLE_ID_SUM SOIL_RADIUS_SUM
BUBBLE_RADIUS_SUM BUBBLE_Z_SUM`. Exits non-zero with a message on any difference.
The image is of the last sidecar at its last time.
"""

import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))

import importlib.util

from paraview import servermanager
from paraview.simple import Delete, GetActiveViewOrCreate, Render, ResetCamera, SaveScreenshot
from vtkmodules.numpy_interface import dataset_adapter as dsa
from vtkmodules.vtkCommonDataModel import vtkDataObjectTreeIterator

_spec = importlib.util.spec_from_file_location(
    "paraview_view",
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts", "paraview-view.py"),
)
view_script = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(view_script)

POINT_ARRAYS = ["radius_m", "kind", "velocity_m_s", "id"]
failures = []


def leaves(obj):
    """The non-composite datasets of `obj`."""
    if not obj.IsA("vtkCompositeDataSet"):
        return [obj]
    it = vtkDataObjectTreeIterator()
    it.SetDataSet(obj)
    it.VisitOnlyLeavesOn()
    it.InitTraversal()
    out = []
    while not it.IsDoneWithTraversal():
        out.append(it.GetCurrentDataObject())
        it.GoToNextItem()
    return out


def summary(source, time):
    """Points, cells, id sum, radius sum, z sum and the point arrays present in
    every non-empty piece of `source` at `time`."""
    source.UpdatePipeline(time)
    data = servermanager.Fetch(source)
    points = cells = 0
    id_sum = 0
    radius_sum = z_sum = 0.0
    arrays = None
    for leaf in leaves(data):
        if leaf.GetNumberOfPoints() == 0:
            continue
        w = dsa.WrapDataObject(leaf)
        points += leaf.GetNumberOfPoints()
        cells += leaf.GetNumberOfCells()
        names = set(w.PointData.keys())
        arrays = names if arrays is None else arrays & names
        if "id" in names:
            id_sum += int(w.PointData["id"].astype("int64").sum())
        if "radius_m" in names:
            radius_sum += float(w.PointData["radius_m"].sum())
        z_sum += float(w.Points[:, 2].sum())
    return points, cells, id_sum, radius_sum, z_sum, arrays or set()


def close(a, b):
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15)


def check_file(path, outline_segments, steps):
    v = view_script.build_view(path)
    times = v["reader"].TimestepValues
    times = list(times) if hasattr(times, "__len__") else ([times] if times is not None else [])
    if len(steps) > 1 and len(times) != len(steps):
        failures.append(f"{path}: {len(times)} time steps in ParaView, {len(steps)} in the file")
        return v
    for k, step in enumerate(steps):
        t = times[k] if len(steps) > 1 else (times[0] if times else 0.0)
        want_t, n_soil, n_bub, soil_ids, bub_ids, soil_r, bub_r, bub_z = step
        if len(steps) > 1 and not close(t, want_t):
            failures.append(f"{path}: step {k} at t = {t}, the file says {want_t}")
        for what, src, n, ids, rsum in (
            ("soil", v["soil"], n_soil, soil_ids, soil_r),
            ("bubbles", v["bubbles"], n_bub, bub_ids, bub_r),
        ):
            points, cells, id_sum, radius_sum, z_sum, arrays = summary(src, t)
            where = f"{path} t = {t}: {what}"
            if points != n or cells != n:
                failures.append(f"{where}: {points} points, {cells} cells; the file holds {n}")
            if n == 0:
                continue
            missing = [a for a in POINT_ARRAYS if a not in arrays]
            if missing:
                failures.append(f"{where}: arrays {missing} missing (has {sorted(arrays)})")
            if id_sum != ids:
                failures.append(f"{where}: id sum {id_sum}, the file's {ids}")
            if not close(radius_sum, rsum):
                failures.append(f"{where}: radius sum {radius_sum}, the file's {rsum}")
            if what == "bubbles" and not close(z_sum, bub_z):
                failures.append(f"{where}: z sum {z_sum}, the file's {bub_z}")
        glyphs = summary(v["bubble_glyphs"], t)[0]
        if n_bub > 0 and glyphs <= n_bub:
            failures.append(f"{path} t = {t}: {glyphs} glyph points for {n_bub} bubbles")
        outline = summary(v["outline"], t)
        if outline[1] != outline_segments:
            failures.append(f"{path} t = {t}: outline of {outline[1]} segments, expected {outline_segments}")
    return v


def main(expected_path, png):
    files = []
    with open(expected_path) as f:
        for line in f:
            w = line.split()
            if not w:
                continue
            if w[0] == "file":
                files.append((w[1], int(w[3]), []))
            elif w[0] == "step":
                files[-1][2].append(
                    (float(w[1]), int(w[2]), int(w[3]), int(w[4]), int(w[5]), float(w[6]), float(w[7]), float(w[8]))
                )
    view = GetActiveViewOrCreate("RenderView")
    last = None
    for path, segments, steps in files:
        if last is not None:
            for key in ("soil_glyphs", "bubble_glyphs", "outline", "soil", "bubbles", "reader"):
                Delete(last[key])
        last = check_file(path, segments, steps)
        print(f"paraview_check: {path}: {len(steps)} step(s) checked", flush=True)
    times = last["reader"].TimestepValues
    times = list(times) if hasattr(times, "__len__") else ([times] if times is not None else [])
    if times:
        view.ViewTime = times[-1]
    ResetCamera(view)
    Render(view)
    SaveScreenshot(png, view, ImageResolution=[640, 480])
    if failures:
        print("\n".join(failures), file=sys.stderr)
        sys.exit(1)
    print("paraview_check: all good", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
