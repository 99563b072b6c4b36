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


def random_test_image(seed, w=32, h=32, nz=20, spacing=(0.7, 0.7, 1.3)):
    """A small uint8 volume (numpy array (nz, h, w)) of products of two uniform draws (mostly dim,
    some bright) and its vtkImageData (point scalars "intensity", the given spacing)."""
    import numpy as np
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonDataModel import vtkImageData

    rng = np.random.default_rng(seed)
    vol = (rng.integers(0, 256, (nz, h, w)) * rng.integers(0, 256, (nz, h, w)) // 255).astype(np.uint8)
    img = vtkImageData()
    img.SetDimensions(w, h, nz)
    img.SetSpacing(*spacing)
    arr = numpy_to_vtk(vol.ravel(), deep=True)
    arr.SetName("intensity")
    img.GetPointData().SetScalars(arr)
    return vol, img


def offscreen_volume(image, colors, opacities, size):
    """vtkVoxxRayCastMapper on `image` in an offscreen window of `size` (w, h), trilinear, the
    colour points [(value, r, g, b)] and opacity points [(value, a)] given, automatic sample
    distances off. Needs a display (Xvfb). Returns (mapper, renderer, window)."""
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (render window factory)
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (display helper factory)
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
    from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer, vtkRenderWindow,
                                             vtkVolume, vtkVolumeProperty)
    from voxx import vtkVoxxRayCastMapper

    ctf = vtkColorTransferFunction()
    for v, r, g, b in colors:
        ctf.AddRGBPoint(v, r, g, b)
    otf = vtkPiecewiseFunction()
    for v, a in opacities:
        otf.AddPoint(v, a)
    prop = vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetInterpolationTypeToLinear()
    mapper = vtkVoxxRayCastMapper()
    mapper.SetInputData(image)
    mapper.AutoAdjustSampleDistancesOff()
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtkRenderer()
    ren.AddVolume(volume)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetMultiSamples(0)
    win.SetSize(*size)
    win.AddRenderer(ren)
    # keep the Python wrappers of what the pipeline holds alive with the window
    win._voxx_keep = (ctf, otf, prop, volume)
    return mapper, ren, win


def grab_rgb(win):
    """The window's back buffer (already rendered) as a uint8 numpy array (rows, columns, 3),
    row 0 at the bottom as VTK stores it."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.ShouldRerenderOff()
    grab.Update()
    w, h = win.GetSize()
    return vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars()).reshape(h, w, 3)


def finish_study(filename, doc, failures):
    """Ends a stability study: writes `doc` as JSON to $VOXX_STUDY_OUT/filename when the benchmark
    report asks for it (Documentation/benchmarks/run_all.py), then fails with the failures
    listed, or prints ok."""
    import json

    if os.environ.get("VOXX_STUDY_OUT"):
        with open(os.path.join(os.environ["VOXX_STUDY_OUT"], filename), "w") as f:
            json.dump(doc, f, indent=1)
    if failures:
        print("\n".join(failures))
        raise SystemExit(1)
    print("ok")


def read_png(path):
    """A PNG (a screenshot) as a float64 numpy array (rows, columns, RGB), row 0 at the top."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    nx, ny, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(ny, nx, -1)
    return a[::-1, :, :3].astype(np.float64)
