"""Shared by the pvpython tests (not a test itself): a pipeline source holding a numpy volume,
a bare render view, and (from voxx_testing) screenshots read back as numpy."""
import os
import sys

import numpy as np
from paraview.simple import CreateRenderView, TrivialProducer
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonDataModel import vtkImageData

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "Python"))
from voxx_testing import read_png  # noqa: E402,F401  (the pvpython tests' screenshot reader)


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
