"""pvpython: the "Voxx Convolution" proxy through paraview.simple: defaults documented in the XML
reach the filter, each kernel runs on a phantom, the result matches numpy/scipy computed from
the same input fetched to the client, custom coefficients go through the repeated property,
the array selection works, and bad settings leave an empty output instead of a crash."""
import numpy as np
from paraview import servermanager
from paraview.simple import LoadDistributedPlugin
from vtkmodules.util.numpy_support import vtk_to_numpy

LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
from paraview.simple import VoxxConvolution, VoxxNucleiPhantom  # noqa: E402


def fetch_array(proxy, name):
    img = servermanager.Fetch(proxy)
    nx, ny, nz = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetArray(name))
    nc = img.GetPointData().GetArray(name).GetNumberOfComponents()
    return a.reshape((nz, ny, nx, nc) if nc > 1 else (nz, ny, nx)), img


ph = VoxxNucleiPhantom(Dimensions=[40, 32, 12], NumberOfChannels=2, NumberOfNuclei=4,
                       RadiusRange=[1.0, 1.5])
src, _ = fetch_array(ph, "Intensity")

conv = VoxxConvolution(Input=ph)
# Defaults as documented.
assert conv.KernelType == "Gaussian", conv.KernelType
assert list(conv.StandardDeviation) == [1, 1, 1]
assert conv.RadiusFactor == 3
assert list(conv.KernelSize) == [3, 3, 3]
assert conv.BoundaryMode == "Clamp"
assert conv.Dimensionality == "3D"
assert conv.OutputScalarType == "Auto"
assert conv.Backend == "Auto", conv.Backend  # Auto / CPU / CUDA (advanced)
assert conv.GetProperty("Backend").Available == ["Auto", "CPU", "CUDA"], conv.GetProperty("Backend").Available

# Gaussian of 0.2 um = 1 voxel in x, y (spacing 0.2) and 0.4 voxel in z (spacing 0.5).
conv.StandardDeviation = [0.2, 0.2, 0.2]
conv.UpdatePipeline()
out, img = fetch_array(conv, "Intensity")
assert out.shape == src.shape and out.dtype == np.uint16, (out.shape, out.dtype)
from scipy import ndimage  # noqa: E402

want = ndimage.gaussian_filter(src[..., 0].astype(np.float64), (0.4, 1.0, 1.0), mode="nearest",
                               truncate=3.0)
# scipy's radius int(3 * 0.4 + 0.5) = 1 and ours ceil(1.2) = 2 differ in z: compare with our
# radius by building the same separable kernel here.
def g1(sig, r):
    k = np.exp(-np.arange(-r, r + 1) ** 2 / (2 * sig * sig))
    return k / k.sum()


ref = src[..., 0].astype(np.float64)
for axis, (sig, r) in enumerate(((0.4, 2), (1.0, 3), (1.0, 3))):
    ref = ndimage.correlate1d(ref, g1(sig, r), axis=axis, mode="nearest")
diff = np.abs(out[..., 0].astype(np.float64) - np.floor(ref + 0.5))
assert diff.max() <= 1, diff.max()
assert img.GetSpacing() == (0.2, 0.2, 0.5)

# Each kernel runs and gives an image of the right shape and type.
for kernel, dtype in (("Box", np.uint16), ("Laplacian", np.float32), ("Sharpen", np.uint16),
                      ("Sobel", np.float32), ("Median", np.uint16)):
    conv.KernelType = kernel
    conv.UpdatePipeline()
    out, _ = fetch_array(conv, "Intensity")
    assert out.shape == src.shape and out.dtype == dtype, (kernel, out.shape, out.dtype)

# Median 3x3x3 against scipy.
conv.KernelType = "Median"
conv.KernelSize = [3, 3, 3]
conv.BoundaryMode = "Mirror"
conv.UpdatePipeline()
out, _ = fetch_array(conv, "Intensity")
want = ndimage.median_filter(src[..., 1], size=3, mode="mirror")
assert np.array_equal(out[..., 1], want)

# Custom coefficients through the repeated property, 2D, on the Labels array.
conv.KernelType = "Custom"
conv.Dimensionality = "2D (each slice)"
conv.KernelSize = [3, 1, 1]
conv.KernelCoefficients = [0.25, 0.5, 0.25]
conv.OutputScalarType = "Float"
conv.InputArray = ["POINTS", "Labels"]
conv.UpdatePipeline()
out, img = fetch_array(conv, "Labels")
lab, _ = fetch_array(ph, "Labels")
want = ndimage.convolve1d(lab.astype(np.float64), [0.25, 0.5, 0.25], axis=2, mode="mirror")
assert np.allclose(out, want, atol=1e-5), np.abs(out - want).max()

# Bad settings: an even kernel size gives an error and an empty output, not a crash.
conv.KernelSize = [4, 1, 1]
conv.KernelCoefficients = [1, 1, 1, 1]
conv.UpdatePipeline()
assert conv.GetDataInformation().GetNumberOfPoints() == 0
conv.KernelSize = [3, 1, 1]
conv.KernelCoefficients = [0, 1, 0]
conv.UpdatePipeline()
assert conv.GetDataInformation().GetNumberOfPoints() == 40 * 32 * 12
print("ok")
