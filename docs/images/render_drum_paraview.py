# Renders docs/images/drum_paraview.png from a run of examples/drum.toml:
#   mercury run examples/drum.toml --out out/drum
#   xvfb-run -a pvpython docs/images/render_drum_paraview.py out/drum docs/images/drum_paraview.png
# Record 300 (t = 3 s): the drum mesh half transparent, the beads coloured by speed.
import sys

from paraview.simple import *

out, png = sys.argv[1], sys.argv[2]
walls = XMLUnstructuredGridReader(FileName=[out + '/drum_walls_300.vtu'])
parts = XMLUnstructuredGridReader(FileName=[out + '/drum_300.vtu'])
view = CreateView('RenderView')
view.ViewSize = [900, 800]
try:
    view.OrientationAxesVisibility = 0
except Exception:
    pass
wd = Show(walls, view)
wd.Opacity = 0.35
wd.Representation = 'Surface With Edges'
wd.DiffuseColor = [0.75, 0.78, 0.85]
wd.EdgeColor = [0.3, 0.3, 0.4]
ColorBy(wd, None)
g = Glyph(Input=parts, GlyphType='Sphere')
g.ScaleArray = ['POINTS', 'Radius']
g.ScaleFactor = 2.0
g.GlyphMode = 'All Points'
g.GlyphType.ThetaResolution = 16
g.GlyphType.PhiResolution = 16
gd = Show(g, view)
ColorBy(gd, ('POINTS', 'Velocity', 'Magnitude'))
gd.LookupTable = GetColorTransferFunction('Velocity')
gd.LookupTable.ApplyPreset('Viridis (matplotlib)', True)
view.CameraPosition = [0, -0.45, 0.0]
view.CameraFocalPoint = [0, 0, 0]
view.CameraViewUp = [0, 0, 1]
view.CameraParallelProjection = 1
view.CameraParallelScale = 0.115
Render(view)
SaveScreenshot(png, view, ImageResolution=[900, 800])
