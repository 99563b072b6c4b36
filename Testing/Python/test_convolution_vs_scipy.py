"""vtkVoxxConvolution from /usr/bin/python3 against a different library, scipy.ndimage, for every
kernel and boundary policy, 2D and 3D, with anisotropic spacing (sigma and derivatives in world
units), and `from voxx import vtkVoxxConvolution` in a plain VTK pipeline.

Boundary names: Zero = scipy "constant" (cval 0), Clamp = "nearest", Mirror = "mirror"
(d c b | a b c d | c b a), Wrap = "wrap". Custom kernels are true convolutions, as
scipy.ndimage.convolve.
"""
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import skip  # noqa: E402

try:
    from scipy import ndimage
except ImportError:
    skip("scipy is not installed (Debian: python3-scipy)")

from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402

from voxx import vtkVoxxConvolution  # noqa: E402

MODES = {"Zero": "constant", "Clamp": "nearest", "Mirror": "mirror", "Wrap": "wrap"}
rng = np.random.default_rng(11)
SPACING = (0.5, 0.25, 1.0)  # x, y, z


def to_vtk(a, spacing=SPACING):
    """a: numpy (z, y, x) -> vtkImageData."""
    img = vtkImageData()
    img.SetDimensions(a.shape[2], a.shape[1], a.shape[0])
    img.SetSpacing(*spacing)
    arr = numpy_to_vtk(np.ascontiguousarray(a).ravel(), deep=True)
    arr.SetName("values")
    img.GetPointData().SetScalars(arr)
    return img


def from_vtk(img):
    nx, ny, nz = img.GetDimensions()
    return vtk_to_numpy(img.GetPointData().GetScalars()).reshape(nz, ny, nx)


def run(a, kernel, mode, dim, **props):
    f = vtkVoxxConvolution()
    f.SetInputData(to_vtk(a))
    getattr(f, "SetKernelTypeTo" + kernel)()
    getattr(f, "SetBoundaryModeTo" + mode)()
    f.SetDimensionality(dim)
    f.SetOutputScalarTypeToFloat()
    for k, v in props.items():
        getattr(f, "Set" + k)(*v) if isinstance(v, tuple) else getattr(f, "Set" + k)(v)
    f.Update()
    out = f.GetOutput()
    assert out.GetNumberOfPoints() == a.size, (kernel, mode, dim)
    return from_vtk(out).astype(np.float64)


def per_slice(fn, a, dim):
    """Applies a 2D scipy filter to each z slice when dim == 2."""
    if dim == 3:
        return fn(a)
    return np.stack([fn(s) for s in a])


def check(name, got, want, tol):
    err = np.max(np.abs(got - want))
    scale = max(1.0, np.max(np.abs(want)))
    assert err <= tol * scale, f"{name}: max |voxx - scipy| = {err} (scale {scale})"
    return err / scale


a = rng.uniform(0, 1000, size=(9, 14, 12)).astype(np.float32)  # z, y, x
worst = {}
for mode, smode in MODES.items():
    for dim in (2, 3):
        sp = SPACING[::-1][3 - dim:] if dim == 3 else SPACING[::-1][1:]  # numpy axis order
        tag = f"{mode}/{dim}D"
        # Gaussian: sigma in world units; radius factor chosen so that ceil (ours) and
        # scipy's int(truncate * sigma + 0.5) agree (integer radii).
        sig_world = (1.0, 0.5, 1.5)  # x, y, z; in voxels 2, 2, 1.5
        sig_vox = [sig_world[i] / SPACING[i] for i in range(3)][::-1]  # z, y, x
        g = per_slice(lambda s: ndimage.gaussian_filter(
            s.astype(np.float64), sig_vox[3 - dim:] if dim == 3 else sig_vox[1:], mode=smode,
            truncate=2.0), a, dim)
        got = run(a, "Gaussian", mode, dim, StandardDeviation=sig_world, RadiusFactor=2.0)
        worst["Gaussian " + tag] = check("Gaussian " + tag, got, g, 1e-5)

        box = per_slice(lambda s: ndimage.uniform_filter(s.astype(np.float64),
                        size=(3, 5, 3)[3 - dim:] if dim == 3 else (5, 3), mode=smode), a, dim)
        got = run(a, "Box", mode, dim, KernelSize=(3, 5, 3))
        worst["Box " + tag] = check("Box " + tag, got, box, 1e-5)

        med = per_slice(lambda s: ndimage.median_filter(
            s, size=(3, 3, 5) if dim == 3 else (3, 5), mode=smode), a, dim)
        got = run(a, "Median", mode, dim, KernelSize=(5, 3, 3))
        worst["Median " + tag] = check("Median " + tag, got, med.astype(np.float64), 0)

        # Laplacian in world units: scipy's [1 -2 1] per axis divided by h^2 per axis.
        def lap(s, h):
            return sum(ndimage.correlate1d(s.astype(np.float64), [1, -2, 1], axis=i, mode=smode)
                       / (h[i] ** 2) for i in range(s.ndim))
        got = run(a, "Laplacian", mode, dim)
        want = per_slice(lambda s: lap(s, sp), a, dim)
        worst["Laplacian " + tag] = check("Laplacian " + tag, got, want, 1e-5)

        # Sobel: scipy's sobel is [-1 0 1] x [1 2 1] unnormalised; ours divides by 2h and by 4
        # per smoothing axis.
        def sob(s, h):
            n = s.ndim
            comps = [ndimage.sobel(s.astype(np.float64), axis=i, mode=smode)
                     / (2 * h[i] * 4 ** (n - 1)) for i in range(n)]
            return np.sqrt(sum(c * c for c in comps))
        got = run(a, "Sobel", mode, dim)
        want = per_slice(lambda s: sob(s, sp), a, dim)
        worst["Sobel " + tag] = check("Sobel " + tag, got, want, 1e-5)

        # Sharpen (unsharp mask) on the Gaussian above.
        got = run(a, "Sharpen", mode, dim, StandardDeviation=sig_world, RadiusFactor=2.0,
                  SharpenAmount=1.5)
        want = a + 1.5 * (a - g)
        worst["Sharpen " + tag] = check("Sharpen " + tag, got, want, 1e-5)

        # Custom: random, non-separable, asymmetric; scipy.ndimage.convolve flips it as we do.
        shape = (3, 3, 5) if dim == 3 else (1, 3, 5)  # z, y, x
        k = rng.uniform(-1, 1, size=shape)
        f = vtkVoxxConvolution()
        f.SetInputData(to_vtk(a))
        f.SetKernelTypeToCustom()
        getattr(f, "SetBoundaryModeTo" + mode)()
        f.SetDimensionality(dim)
        f.SetOutputScalarTypeToFloat()
        f.SetKernel(shape[2], shape[1], shape[0], [float(v) for v in k.ravel()])
        f.Update()
        got = from_vtk(f.GetOutput()).astype(np.float64)
        want = per_slice(lambda s: ndimage.convolve(s.astype(np.float64),
                         k if dim == 3 else k[0], mode=smode), a, dim)
        worst["Custom " + tag] = check("Custom " + tag, got, want, 1e-5)

# Integer output: rounded and clamped, compared with scipy's double result.
u = rng.integers(0, 65535, size=(8, 10, 11), dtype=np.uint16)
f = vtkVoxxConvolution()
f.SetInputData(to_vtk(u, (1, 1, 1)))
f.SetKernelTypeToSharpen()
f.SetStandardDeviation(1, 1, 1)
f.SetSharpenAmount(2)
f.Update()
got = from_vtk(f.GetOutput())
assert got.dtype == np.uint16
want = u + 2.0 * (u - ndimage.gaussian_filter(u.astype(np.float64), 1.0, mode="nearest",
                                               truncate=3.0))
want = np.clip(np.floor(want + 0.5), 0, 65535)
assert np.max(np.abs(got - want)) <= 1, np.max(np.abs(got - want))
assert (got == 0).any() and (got == 65535).any()  # the clamp was exercised

for k, v in sorted(worst.items()):
    print(f"{k:22s} max relative difference {v:.2e}")
print("ok:", len(worst), "kernel/boundary/dimension cases agree with scipy.ndimage",
      math.isfinite(max(worst.values())))
