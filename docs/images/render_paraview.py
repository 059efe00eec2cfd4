"""Renders a mercury run with ParaView as the README describes: the particles' NAME.pvd with
the Point Gaussian representation (Shader preset Sphere, scaled by the Radius array, Gaussian
radius 1), coloured by Velocity magnitude, and the walls' NAME_walls.pvd as a translucent
surface.

    xvfb-run -a pvbatch docs/images/render_paraview.py out/pile/pile.pvd docs/images/pile_paraview.png [TIME]
"""

import os
import sys

from paraview.simple import *  # noqa: F401,F403

pvd, png = sys.argv[1], sys.argv[2]
particles = PVDReader(FileName=pvd)
times = list(particles.TimestepValues)
time = float(sys.argv[3]) if len(sys.argv) > 3 else times[len(times) // 3]

view = CreateView("RenderView")
view.ViewSize = [1000, 700]
view.Background = [1.0, 1.0, 1.0]
view.OrientationAxesVisibility = 0
view.ViewTime = time
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass

walls_pvd = pvd[: -len(".pvd")] + "_walls.pvd"
if os.path.exists(walls_pvd):
    walls = PVDReader(FileName=walls_pvd)
    w = Show(walls, view)
    w.SetRepresentationType("Surface")
    ColorBy(w, None)
    w.DiffuseColor = [0.75, 0.75, 0.8]
    w.Opacity = 0.25

p = Show(particles, view)
p.SetRepresentationType("Point Gaussian")
p.ShaderPreset = "Sphere"
p.ScaleByArray = 1
p.SetScaleArray = ["POINTS", "Radius"]
p.UseScaleFunction = 0
p.GaussianRadius = 1.0
ColorBy(p, ("POINTS", "Velocity", "Magnitude"))
lut = GetColorTransferFunction("Velocity")
lut.ApplyPreset("Viridis (matplotlib)", True)
p.RescaleTransferFunctionToDataRange(False, True)
bar = GetScalarBar(lut, view)
bar.Title = "|Velocity|"
bar.ComponentTitle = ""
bar.TitleColor = [0.1, 0.1, 0.1]
bar.LabelColor = [0.1, 0.1, 0.1]
p.SetScalarBarVisibility(view, True)

text = Text(Text="t = %.3f" % time)
t = Show(text, view)
t.Color = [0.1, 0.1, 0.1]
t.WindowLocation = "Upper Left Corner"

view.CameraPosition = [0.16, -0.14, 0.12]
view.CameraFocalPoint = [0.03, 0.02, 0.05]
view.CameraViewUp = [0.0, 0.0, 1.0]
view.CameraViewAngle = 30
Render(view)
SaveScreenshot(png, view, ImageResolution=[1000, 700])
print("wrote %s at t = %g" % (png, time))
