"""A ParaView view of a sparge-pipe checkpoint: soil grains and bubbles drawn as
spheres of their radius (glyph scale = radius_m), the box, nozzle and water surface
as lines, over the time steps of the sidecar.

    paraview --script=scripts/paraview-view.py         (asks nothing: edit FILE below,
                                                        or set SPARGE_XDMF)
    pvpython scripts/paraview-view.py out/demo/sparge.xdmf [--png out.png] [--time T]
    xvfb-run -a pvpython scripts/paraview-view.py ...   (headless)

Works with ParaView's default XDMF reader (Xdmf3ReaderS) on the sidecars written by
src/xdmf.rs: soil and bubbles are told apart by the point array `kind` (0 soil,
1 bubble), the outline by its cell array `part` (0 box, 1 nozzle, 2 water surface),
so the view does not depend on how the reader arranges the blocks.

Importable: `build_view(path)` returns the pipeline objects (used by
tests/paraview_check.py).
"""

import os
import sys

from paraview.simple import (
    GetActiveViewOrCreate,
    Glyph,
    Render,
    ResetCamera,
    SaveScreenshot,
    Show,
    Threshold,
    Xdmf3ReaderS,
)

SOIL_RGB = [0.72, 0.58, 0.40]
BUBBLE_RGB = [0.20, 0.45, 0.95]
OUTLINE_RGB = [0.1, 0.1, 0.1]


def _threshold(source, array, association, lo, hi):
    t = Threshold(Input=source)
    t.Scalars = [association, array]
    # ParaView 5.10+ spells the range as two properties.
    if hasattr(t, "LowerThreshold"):
        t.LowerThreshold, t.UpperThreshold = lo, hi
    else:
        t.ThresholdRange = [lo, hi]
    return t


def _spheres(source):
    g = Glyph(Input=source, GlyphType="Sphere")
    g.ScaleArray = ["POINTS", "radius_m"]
    # The sphere source has radius 0.5: a scale factor of 2 makes the glyph's radius
    # the particle's.
    g.ScaleFactor = 2.0
    g.GlyphMode = "All Points"
    g.GlyphType.ThetaResolution = 16
    g.GlyphType.PhiResolution = 12
    return g


def build_view(path, view=None):
    """Reads the sidecar `path` and shows it in `view` (the active one by default).
    Returns a dict of the pipeline objects: reader, soil, bubbles, outline (the
    thresholds) and soil_glyphs, bubble_glyphs."""
    reader = Xdmf3ReaderS(FileName=[os.path.abspath(path)])
    reader.UpdatePipelineInformation()
    soil = _threshold(reader, "kind", "POINTS", 0, 0)
    bubbles = _threshold(reader, "kind", "POINTS", 1, 1)
    outline = _threshold(reader, "part", "CELLS", 0, 2)
    soil_glyphs, bubble_glyphs = _spheres(soil), _spheres(bubbles)
    view = view or GetActiveViewOrCreate("RenderView")
    for source, rgb in ((soil_glyphs, SOIL_RGB), (bubble_glyphs, BUBBLE_RGB)):
        d = Show(source, view)
        d.ColorArrayName = ["POINTS", ""]
        d.AmbientColor = d.DiffuseColor = rgb
    d = Show(outline, view)
    d.ColorArrayName = ["CELLS", ""]
    d.AmbientColor = d.DiffuseColor = OUTLINE_RGB
    d.LineWidth = 2.0
    view.Background = [1.0, 1.0, 1.0]
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.OrientationAxesVisibility = 1
    # Looking along +y at the x-z plane (z up), as the figures of `analyze`.
    view.CameraPosition = [0.0, -1.0, 0.0]
    view.CameraFocalPoint = [0.0, 0.0, 0.0]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraParallelProjection = 1
    ResetCamera(view)
    return dict(
        reader=reader,
        soil=soil,
        bubbles=bubbles,
        outline=outline,
        soil_glyphs=soil_glyphs,
        bubble_glyphs=bubble_glyphs,
        view=view,
    )


def main(argv):
    args = list(argv)
    png, time = None, None
    if "--png" in args:
        i = args.index("--png")
        png = args[i + 1]
        del args[i : i + 2]
    if "--time" in args:
        i = args.index("--time")
        time = float(args[i + 1])
        del args[i : i + 2]
    path = args[0] if args else os.environ.get("SPARGE_XDMF", "out/demo/sparge.xdmf")
    v = build_view(path)
    view = v["view"]
    times = v["reader"].TimestepValues
    times = list(times) if hasattr(times, "__len__") else [times]
    if time is None and times:
        time = times[-1]
    if time is not None:
        view.ViewTime = time
    ResetCamera(view)
    Render(view)
    if png:
        SaveScreenshot(png, view, ImageResolution=[1200, 900])
        print(f"wrote {png}")


if __name__ == "__main__":
    main(sys.argv[1:])
