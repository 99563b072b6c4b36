"""The stack the MPI tests and benchmark use (not a test itself): a two-channel nuclei phantom
(vtkVoxxPhantomSource) written as an ImageJ hyperstack with tifffile."""
import numpy as np


def make_stack(path, dims=(96, 80, 36), nuclei=12):
    import tifffile
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from voxx import vtkVoxxPhantomSource

    p = vtkVoxxPhantomSource()
    p.SetDimensions(*dims)
    p.SetNumberOfNuclei(nuclei)
    p.SetNumberOfChannels(2)
    p.Update()
    img = p.GetOutput()
    nx, ny, nz = img.GetDimensions()
    s = img.GetPointData().GetScalars()
    a = vtk_to_numpy(s).reshape(nz, ny, nx, s.GetNumberOfComponents())
    tifffile.imwrite(path, np.moveaxis(a, -1, 1), imagej=True, metadata={"axes": "ZCYX"})
    labels = img.GetPointData().GetArray("Labels")  # the nuclei's ground truth, (z, y, x)
    return vtk_to_numpy(labels).reshape(nz, ny, nx) if labels is not None else None
