"""Renders a coarse-grained field written by `mercury cg --vtk` (ParaView image data,
NAME.pvd listing NAME_K.vti) with ParaView: the field `Density` as a coloured surface and
the `Velocity` field as arrows, viewed along the averaged axis of a 2D field (y for a field
in the x-z plane, z for one in the x-y plane).

    xvfb-run -a pvbatch docs/images/render_cg_paraview.py out/hourglass_2d/cg.pvd docs/images/cg_paraview.png
"""

import sys

from paraview.simple import *  # noqa: F401,F403

pvd, png = sys.argv[1], sys.argv[2]
field = PVDReader(FileName=pvd)
times = list(field.TimestepValues) or [0.0]

view = CreateView("RenderView")
view.ViewSize = [800, 1000]
view.Background = [1.0, 1.0, 1.0]
view.OrientationAxesVisibility = 0
view.ViewTime = times[-1]
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass

s = Show(field, view)
s.SetRepresentationType("Surface")
ColorBy(s, ("POINTS", "Density"))
lut = GetColorTransferFunction("Density")
lut.ApplyPreset("Viridis (matplotlib)", True)
s.RescaleTransferFunctionToDataRange(False, True)
bar = GetScalarBar(lut, view)
bar.Title = "density (CG, Gauss)"
bar.ComponentTitle = ""
bar.TitleColor = [0.1, 0.1, 0.1]
bar.LabelColor = [0.1, 0.1, 0.1]
s.SetScalarBarVisibility(view, True)

arrows = Glyph(Input=field, GlyphType="Arrow")
arrows.OrientationArray = ["POINTS", "Velocity"]
arrows.ScaleArray = ["POINTS", "Velocity"]
arrows.GlyphMode = "Every Nth Point"
arrows.Stride = 7
info = field.GetDataInformation().GetBounds()
span = max(info[1] - info[0], info[3] - info[2], info[5] - info[4])
vel = field.PointData["Velocity"].GetRange(-1)
arrows.ScaleFactor = 0.06 * span / max(vel[1], 1e-300)
a = Show(arrows, view)
ColorBy(a, None)
a.DiffuseColor = [1.0, 1.0, 1.0]
a.AmbientColor = [1.0, 1.0, 1.0]

text = Text(Text="t = %.3f" % times[-1])
t = Show(text, view)
t.Color = [0.1, 0.1, 0.1]
t.WindowLocation = "Upper Left Corner"

ext = [info[1] - info[0], info[3] - info[2], info[5] - info[4]]
flat = min(range(3), key=lambda a: ext[a])
centre = [0.5 * (info[0] + info[1]), 0.5 * (info[2] + info[3]), 0.5 * (info[4] + info[5])]
position = list(centre)
position[flat] -= 10 * span
view.CameraFocalPoint = centre
view.CameraPosition = position
view.CameraViewUp = [0, 0, 1] if flat != 2 else [0, 1, 0]
view.ResetCamera()
SaveScreenshot(png, view, ImageResolution=[800, 1000])
