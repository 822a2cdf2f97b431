"""docs/figures/paraview_last_peak.png: the pvpython view of docs/paraview.md drawn with plain VTK
(for a machine without ParaView; needs ``pip install vtk``, which the project does not).

    python docs/figures/paraview_last_peak.py runs/load-<id>/paraview/load-<id> [out.png]

Sphere glyphs coloured by depth (translucent), the contact lines above the frame's mean normal
force coloured by that force, the sleeper facets by contact pressure, at the last peak (the time
step before the last), seen from below the floor so that the sleeper's bottom face shows.
"""

import sys

import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the render window's backend)
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkLookupTable
from vtkmodules.vtkCommonDataModel import vtkDataObject
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline
from vtkmodules.vtkFiltersCore import vtkThreshold
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkIOXdmf2 import vtkXdmfReader
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkDataSetMapper,
    vtkGlyph3DMapper,
    vtkRenderer,
    vtkRenderWindow,
    vtkWindowToImageFilter,
)

prefix, out = sys.argv[1], (sys.argv[2] if len(sys.argv) > 2 else "paraview_last_peak.png")


def read(name, time=None):
    """The reader of one view at ``time`` (default: the last peak, the time step before the last)."""
    r = vtkXdmfReader()
    r.SetFileName(f"{prefix}_{name}.xdmf")
    r.UpdateInformation()
    if time is None:
        time = r.GetOutputInformation(0).Get(vtkStreamingDemandDrivenPipeline.TIME_STEPS())[-2]
    r.UpdateTimeStep(time)
    return r, time


def actor(mapper, array, on_cells, opacity=1.0, width=1.0):
    """``mapper`` coloured by ``array`` (cell or point data) over its range."""
    data = mapper.GetInput().GetCellData() if on_cells else mapper.GetInput().GetPointData()
    if on_cells:
        mapper.SetScalarModeToUseCellFieldData()
    else:
        mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray(array)
    mapper.SetScalarRange(data.GetArray(array).GetRange())
    lut = vtkLookupTable()
    lut.SetHueRange(0.667, 0.0)  # blue (low) to red (high), as ParaView's default
    lut.Build()
    mapper.SetLookupTable(lut)
    mapper.UseLookupTableScalarRangeOff()
    mapper.ScalarVisibilityOn()
    a = vtkActor()
    a.SetMapper(mapper)
    a.GetProperty().SetOpacity(opacity)
    a.GetProperty().SetLineWidth(width)
    return a


spheres, peak = read("spheres")
grid = spheres.GetOutputDataObject(0)
ball = vtkSphereSource()
ball.SetThetaResolution(12)
ball.SetPhiResolution(8)
ball.SetRadius(1.0)
stones = vtkGlyph3DMapper()
stones.SetInputData(grid)
stones.SetSourceConnection(ball.GetOutputPort())
stones.SetScaleArray("radius")
stones.SetScaleModeToScaleByMagnitude()
stones.ScalingOn()

contacts, _ = read("contacts", peak)
lines = contacts.GetOutputDataObject(0)
fn = vtk_to_numpy(lines.GetCellData().GetArray("normal_force"))
above = vtkThreshold()
above.SetInputData(lines)
above.SetInputArrayToProcess(0, 0, 0, vtkDataObject.FIELD_ASSOCIATION_CELLS, "normal_force")
above.SetThresholdFunction(vtkThreshold.THRESHOLD_UPPER)
above.SetUpperThreshold(float(fn.mean()))
above.Update()
chains = vtkDataSetMapper()
chains.SetInputData(above.GetOutput())

sleeper, _ = read("sleeper", peak)
facets = vtkDataSetMapper()
facets.SetInputData(sleeper.GetOutputDataObject(0))
walls, _ = read("walls", peak)
box = vtkDataSetMapper()
box.SetInputData(walls.GetOutputDataObject(0))
box.ScalarVisibilityOff()

renderer = vtkRenderer()
renderer.SetBackground(1.0, 1.0, 1.0)
renderer.AddActor(actor(stones, "depth", False, opacity=0.25))
renderer.AddActor(actor(chains, "normal_force", True, width=3.0))
renderer.AddActor(actor(facets, "pressure", True))
wall_actor = vtkActor()
wall_actor.SetMapper(box)
wall_actor.GetProperty().SetOpacity(0.08)
renderer.AddActor(wall_actor)
camera = renderer.GetActiveCamera()
# from below the floor, through the translucent stones: the pressure is on the sleeper's bottom face
camera.SetPosition(0.4, -2.6, -1.3)
camera.SetFocalPoint(0.0, 0.0, 0.2)
camera.SetViewUp(0.0, 0.0, 1.0)
camera.SetViewAngle(30)
window = vtkRenderWindow()
window.SetOffScreenRendering(1)
window.AddRenderer(renderer)
window.SetSize(1200, 525)
window.Render()
shot = vtkWindowToImageFilter()
shot.SetInput(window)
writer = vtkPNGWriter()
writer.SetFileName(out)
writer.SetInputConnection(shot.GetOutputPort())
writer.Write()
print(f"{out}: t = {peak:.4f} s, {int(above.GetOutput().GetNumberOfCells())} of {fn.size} contacts above the mean")
