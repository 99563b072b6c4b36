"""Backend (Auto / CPU / CUDA) of vtkVoxxConvolution and vtkVoxxCMapSegmenter from /usr/bin/python3.

Whatever the machine has, every backend must give the CPU's output exactly: on a machine with a
CUDA device the GPU runs (LastBackend CUDA) and its output is compared voxel for voxel with the
CPU's; without one (CI) a CUDA request runs on the CPU, says why in one warning (not one per
update), and LastBackend is CPU. Kernels and types the GPU does not run (median, int32) fall back
with a warning even with a device.
"""
import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonDataModel import vtkImageData

from voxx import vtkVoxxCMapSegmenter, vtkVoxxConvolution


def image(values, name="Intensity"):
    img = vtkImageData()
    nz, ny, nx = values.shape
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(0.5, 0.5, 1.5)
    arr = numpy_support.numpy_to_vtk(values.ravel(), deep=True)
    arr.SetName(name)
    img.GetPointData().SetScalars(arr)
    return img


def scalars(f, port=0):
    out = f.GetOutputDataObject(port)
    return numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).copy()


class Warnings:
    """Collects the warnings an object emits (WarningEvent carries the text as call data)."""

    def __init__(self, obj):
        self.texts = []

        def on_warning(caller, event, text):
            self.texts.append(text)

        on_warning.CallDataType = "string0"
        obj.AddObserver("WarningEvent", on_warning)


available = vtkVoxxConvolution.IsCUDAAvailable()
assert available == vtkVoxxCMapSegmenter.IsCUDAAvailable()
description = vtkVoxxConvolution.GetCUDADeviceDescription()
print("CUDA available:", available, "-", description)

rng = np.random.default_rng(7)
vol16 = (rng.normal(1000, 300, size=(19, 23, 37)).clip(0, 65535)).astype(np.uint16)

# ---- convolution --------------------------------------------------------------------------------
f = vtkVoxxConvolution()
assert f.GetBackend() == vtkVoxxConvolution.BACKEND_AUTO and f.GetBackendAsString() == "Auto"  # default
assert f.GetLastBackend() == vtkVoxxConvolution.BACKEND_AUTO
f.SetBackend(9)
assert f.GetBackend() == vtkVoxxConvolution.BACKEND_CUDA  # clamped
f.SetBackendToAuto()
assert f.GetBackendAsString() == "Auto"

cases = [("Gaussian", dict(kernel="Gaussian")), ("Sobel", dict(kernel="Sobel")),
         ("Sharpen", dict(kernel="Sharpen")), ("Laplacian", dict(kernel="Laplacian"))]
for name, _ in cases:
    for boundary in ("Zero", "Clamp", "Mirror", "Wrap"):
        results = {}
        for backend in ("CPU", "CUDA", "Auto"):
            f = vtkVoxxConvolution()
            w = Warnings(f)
            getattr(f, "SetKernelTypeTo" + name)()
            getattr(f, "SetBoundaryModeTo" + boundary)()
            f.SetStandardDeviation(0.9, 1.2, 2.0)
            getattr(f, "SetBackendTo" + backend)()
            f.SetInputData(image(vol16))
            f.Update()
            f.Modified()
            f.Update()  # a second update: the same reason is not warned twice
            results[backend] = scalars(f)
            expected = vtkVoxxConvolution.BACKEND_CUDA if (available and backend != "CPU") else vtkVoxxConvolution.BACKEND_CPU
            assert f.GetLastBackend() == expected, (name, boundary, backend, f.GetLastBackend())
            if backend == "CUDA" and not available:
                assert len(w.texts) == 1 and "CUDA" in w.texts[0], w.texts
            elif backend != "CPU" and available:
                assert not w.texts, w.texts
        for backend in ("CUDA", "Auto"):
            assert results[backend].dtype == results["CPU"].dtype
            assert np.array_equal(results[backend], results["CPU"]), (
                name, boundary, backend, np.abs(results[backend].astype(float) - results["CPU"]).max())
print("convolution: every backend gives the CPU's output (%s)" % ("GPU ran" if available else "no device: CPU"))

# What the GPU does not run falls back with a warning (with or without a device).
for setup, label in ((lambda f: f.SetKernelTypeToMedian(), "median"), (None, "int32")):
    f = vtkVoxxConvolution()
    w = Warnings(f)
    f.SetBackendToCUDA()
    data = vol16.astype(np.int32) if label == "int32" else vol16
    if setup:
        setup(f)
    f.SetInputData(image(data))
    f.Update()
    ref = vtkVoxxConvolution()
    if setup:
        setup(ref)
    ref.SetInputData(image(data))
    ref.Update()
    assert f.GetLastBackend() == vtkVoxxConvolution.BACKEND_CPU, label
    assert len(w.texts) == 1, (label, w.texts)
    assert np.array_equal(scalars(f), scalars(ref)), label
    print("%s: CPU fallback, warning: %s" % (label, w.texts[0].strip().splitlines()[-1][:120]))

# ---- segmenter ----------------------------------------------------------------------------------
labels = np.zeros((24, 30, 28), np.int32)
zz, yy, xx = np.mgrid[0:24, 0:30, 0:28]
for k, (cz, cy, cx, r) in enumerate([(8, 10, 9, 5), (15, 20, 18, 6), (12, 8, 21, 4)], start=1):
    labels[(zz - cz) ** 2 + (yy - cy) ** 2 + (xx - cx) ** 2 <= r * r] = k
labels[labels == 0] = rng.integers(0, 2, size=int((labels == 0).sum())) * 5  # rough background

seg = vtkVoxxCMapSegmenter()
assert seg.GetBackend() == vtkVoxxCMapSegmenter.BACKEND_AUTO and seg.GetBackendAsString() == "Auto"  # default
outputs = {}
for backend in ("CPU", "CUDA", "Auto"):
    seg = vtkVoxxCMapSegmenter()
    w = Warnings(seg)
    getattr(seg, "SetBackendTo" + backend)()
    seg.SetInputData(image(labels, "Labels"))
    seg.Update()
    expected = vtkVoxxCMapSegmenter.BACKEND_CUDA if (available and backend != "CPU") else vtkVoxxCMapSegmenter.BACKEND_CPU
    assert seg.GetLastBackend() == expected, (backend, seg.GetLastBackend())
    if backend == "CUDA" and not available:
        assert len(w.texts) == 1 and "CUDA" in w.texts[0], w.texts
    table = seg.GetRegionTable()
    fd = table.GetFieldData()
    field = [[fd.GetArray(n).GetValue(i) for i in range(fd.GetArray(n).GetNumberOfTuples())]
             for n in ("DartsPerLevel", "MapCells", "FictiveLinels")]
    outputs[backend] = (scalars(seg), table.GetNumberOfRows(), field,
                        [table.GetColumnByName("EulerCharacteristic").GetValue(i) for i in range(table.GetNumberOfRows())])
for backend in ("CUDA", "Auto"):
    assert np.array_equal(outputs[backend][0], outputs["CPU"][0]), backend
    assert outputs[backend][1:] == outputs["CPU"][1:], (backend, outputs[backend][1:], outputs["CPU"][1:])
print("segmenter: every backend gives the CPU's regions, table and map (%d regions, darts per level, "
      "cells, fictive linels %s)"
      % (outputs["CPU"][1], outputs["CPU"][2]))
