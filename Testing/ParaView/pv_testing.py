"""Shared by the pvpython tests (not a test itself): a pipeline source holding a numpy volume,
a bare render view, and screenshots read back as numpy."""
import numpy as np
from paraview.simple import CreateRenderView, TrivialProducer
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOImage import vtkPNGReader


def producer(a, spacing=(1, 1, 1), name="values"):
    """numpy (z, y, x[, c]) -> a pipeline source holding it."""
    img = vtkImageData()
    img.SetDimensions(a.shape[2], a.shape[1], a.shape[0])
    img.SetSpacing(*spacing)
    comps = a.shape[3] if a.ndim == 4 else 1
    arr = numpy_to_vtk(np.ascontiguousarray(a).reshape(-1, comps), deep=True)
    arr.SetName(name)
    img.GetPointData().SetScalars(arr)
    src = TrivialProducer()
    src.GetClientSideObject().SetOutput(img)
    src.UpdatePipeline()
    return src


def view(size):
    """A render view of size x size pixels, black background, no orientation axes."""
    v = CreateRenderView()
    v.ViewSize = [size, size]
    v.OrientationAxesVisibility = 0
    v.Background = [0, 0, 0]
    try:
        v.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    return v


def read_png(path):
    """A PNG as float (rows, columns, RGB), row 0 at the top."""
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    nx, ny, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(ny, nx, -1)
    return a[::-1, :, :3].astype(np.float64)
