"""VTK-Python example (plain /usr/bin/python3): segment the nuclei of a synthetic stack on the
topological map, compare with the phantom's ground truth, print the region table, keep one
nucleus with the region selector, and render the map's faces around the nuclei into a PNG.

    source build/env.sh
    /usr/bin/python3 Documentation/examples/vtkpython_segmentation.py OUT.png

Pipeline: vtkVoxxPhantomSource (2-channel nuclei stack with Poisson noise and ground-truth
labels) -> vtkVoxxConvolution (Gaussian, sigma 1 voxel) -> vtkVoxxCMapSegmenter (intensity
difference) -> vtkVoxxRegionSelector (the largest nucleus, cropped). Needs a display for the
PNG (or xvfb-run). The test suite runs it (Testing/Python/test_segmentation_example.py).
"""
import sys

import numpy as np
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (render window)
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkLookupTable
from vtkmodules.vtkFiltersCore import vtkThreshold
from vtkmodules.vtkFiltersGeometry import vtkGeometryFilter
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkRenderingCore import (vtkActor, vtkPolyDataMapper, vtkRenderer,
                                         vtkRenderWindow, vtkWindowToImageFilter)

from voxx import (vtkVoxxCMapSegmenter, vtkVoxxConvolution, vtkVoxxPhantomSource,
                  vtkVoxxRegionSelector)

out = sys.argv[1] if len(sys.argv) > 1 else "segmentation.png"

phantom = vtkVoxxPhantomSource()
phantom.SetDimensions(160, 160, 48)
phantom.SetNumberOfNuclei(16)
phantom.SetNumberOfChannels(2)
phantom.SetPeakPhotons(100)          # Poisson noise: SNR about 10 at the peak
phantom.Update()
img = phantom.GetOutput()
nx, ny, nz = img.GetDimensions()
truth = vtk_to_numpy(img.GetPointData().GetArray("Labels")).reshape(nz, ny, nx)

smooth = vtkVoxxConvolution()
smooth.SetInputConnection(phantom.GetOutputPort())
smooth.SetInputArrayToProcess(0, 0, 0, 0, "Intensity")
smooth.SetKernelTypeToGaussian()
smooth.SetStandardDeviation(*img.GetSpacing())    # one voxel along each axis
smooth.SetOutputScalarTypeToFloat()

seg = vtkVoxxCMapSegmenter()
seg.SetInputConnection(smooth.GetOutputPort())
seg.SetMergeCriterionToIntensityDifference()
seg.SetThreshold(400)                # about half the nuclei's contrast
seg.SetMinimumRegionSize(100)
seg.Update()
rid = vtk_to_numpy(seg.GetOutput().GetPointData().GetArray("RegionId")).reshape(nz, ny, nx)
table = seg.GetRegionTable()
col = {table.GetColumnName(i): i for i in range(table.GetNumberOfColumns())}


def value(row, name):
    return table.GetValue(row, col[name]).ToDouble()


rows = range(table.GetNumberOfRows())
background = int(rid[0, 0, 0])
nuclei = [int(value(r, "RegionId")) for r in rows if int(value(r, "RegionId")) != background]
fg_true, fg_found = truth > 0, rid != background
dice = 2.0 * np.logical_and(fg_true, fg_found).sum() / (fg_true.sum() + fg_found.sum())
print("%d nuclei in the phantom, %d found; foreground Dice %.3f" % (truth.max(), len(nuclei), dice))
print("%8s %9s %10s %5s %3s %3s %3s %7s" % ("RegionId", "voxels", "mean", "chi", "b0", "b1", "b2",
                                           "parent"))
for r in rows:
    print("%8d %9d %10.1f %5d %3d %3d %3d %7d" % tuple(
        value(r, n) for n in ("RegionId", "VoxelCount", "MeanIntensity", "EulerCharacteristic",
                              "Betti0", "Betti1", "Betti2", "ParentRegionId")))
darts = table.GetFieldData().GetArray("DartsPerLevel")
print("darts per level:", [int(darts.GetValue(i)) for i in range(4)])

# The largest nucleus, cropped with a margin: ready to render or measure on its own.
largest = max(nuclei, key=lambda r: int((rid == r).sum()))
sel = vtkVoxxRegionSelector()
sel.SetInputConnection(seg.GetOutputPort(0))
sel.AddRegionId(largest)
sel.SetOutputModeToCrop()
sel.SetMargin(2)
sel.Update()
print("region %d cropped to extent %s" % (largest, sel.GetOutput().GetExtent()))

# The map's faces inside the image (not against the outside), coloured by the nucleus they bound.
faces = vtkThreshold()
faces.SetInputData(seg.GetMapGeometry())
faces.SetInputArrayToProcess(0, 0, 0, 1, "CellKind")   # cell data; 3 = face surfels
faces.SetLowerThreshold(3)
faces.SetUpperThreshold(3)
surface = vtkGeometryFilter()
surface.SetInputConnection(faces.GetOutputPort())
surface.Update()
quads = surface.GetOutput()
a = vtk_to_numpy(quads.GetCellData().GetArray("RegionIdA"))
b = vtk_to_numpy(quads.GetCellData().GetArray("RegionIdB"))
nucleus = np.where(a == background, b, a).astype(np.int32)
nucleus[(a == 0) | (b == 0)] = 0          # faces against the outside of the image
arr = numpy_to_vtk(nucleus, deep=1)
arr.SetName("Nucleus")
quads.GetCellData().AddArray(arr)
inner = vtkThreshold()
inner.SetInputData(quads)
inner.SetInputArrayToProcess(0, 0, 0, 1, "Nucleus")
inner.SetLowerThreshold(1)
inner.SetUpperThreshold(1e9)
shown = vtkGeometryFilter()
shown.SetInputConnection(inner.GetOutputPort())
lut = vtkLookupTable()
lut.SetNumberOfTableValues(256)
lut.SetHueRange(0.0, 0.9)
lut.Build()
mapper = vtkPolyDataMapper()
mapper.SetInputConnection(shown.GetOutputPort())
mapper.SetScalarModeToUseCellFieldData()
mapper.SelectColorArray("Nucleus")
mapper.SetLookupTable(lut)
mapper.SetScalarRange(1, max(nuclei + [2]))
actor = vtkActor()
actor.SetMapper(mapper)
ren = vtkRenderer()
ren.AddActor(actor)
ren.SetBackground(0.08, 0.08, 0.1)
ren.ResetCamera()
ren.GetActiveCamera().Elevation(35)
ren.GetActiveCamera().Azimuth(20)
ren.ResetCamera()
win = vtkRenderWindow()
win.SetOffScreenRendering(1)
win.SetSize(640, 640)
win.AddRenderer(ren)
win.Render()
grab = vtkWindowToImageFilter()
grab.SetInput(win)
grab.Update()
w = vtkPNGWriter()
w.SetFileName(out)
w.SetInputConnection(grab.GetOutputPort())
w.Write()
print("wrote", out)
