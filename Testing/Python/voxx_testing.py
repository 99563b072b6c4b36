"""Helpers shared by the Python tests (not a test itself)."""
import os
import shutil
import sys
import tempfile

SKIP = 125  # ctest SKIP_RETURN_CODE: reported as skipped, never as passed


def temp_dir(name):
    base = os.environ.get("VOXX_TEST_TMP") or tempfile.gettempdir()
    d = os.path.join(base, "py_" + name)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    return d


def skip(reason):
    print("SKIPPED:", reason)
    sys.exit(SKIP)


def read_voxx(path=None, names=None, **props):
    """Reads with vtkVoxxTIFFStackReader; returns (reader, numpy array z, y, x[, c])."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from voxx import vtkVoxxTIFFStackReader

    r = vtkVoxxTIFFStackReader()
    if path is not None:
        r.SetFileName(path)
    for n in names or []:
        r.AddFileName(n)
    for k, v in props.items():
        getattr(r, "Set" + k)(*v) if isinstance(v, tuple) else getattr(r, "Set" + k)(v)
    r.Update()
    img = r.GetOutput()
    if img.GetNumberOfPoints() == 0:
        return r, None
    nx, ny, nz = img.GetDimensions()
    s = img.GetPointData().GetScalars()
    a = vtk_to_numpy(s)
    nc = s.GetNumberOfComponents()
    a = a.reshape((nz, ny, nx, nc) if nc > 1 else (nz, ny, nx))
    return r, a


def texture_filter_matrix(n):
    """How the ray caster's display helper spreads n rays over n window pixels along one axis:
    the ray image is a texture whose first and last texel centres sit on the viewport edges, so
    pixel p is the linear blend of its two nearest rays. Returns the n x n matrix (numpy)."""
    import numpy as np

    m = np.zeros((n, n))
    for p in range(n):
        u = (p + 0.5) * (n - 1) / n
        i0 = min(int(np.floor(u)), n - 2)
        f = u - i0
        m[p, i0] += 1 - f
        m[p, i0 + 1] += f
    return m
