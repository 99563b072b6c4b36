"""Stability study, convolution: Gaussians from far below a voxel to wider than the image.

Swept: sigma = 0.1 ... 4 voxels on a random 40^3 float volume (clamp boundaries), and a sigma
whose kernel outgrows the image. Against scipy.ndimage.gaussian_filter (a different library;
mode "nearest" = Clamp; truncate chosen so that scipy's radius int(truncate sigma + 0.5) equals
ours, ceil(3 sigma)) the result is accurate across the sweep: the method does not break, it
stops doing anything. How much it changes the image (mean |out - in| over the input's standard
deviation) collapses below 0.3 voxel, where the grid cannot resolve the Gaussian (the nearest
neighbours weigh under 0.4 % of the centre).

Pinned: every sigma within 1e-5 of scipy; sigma >= 0.3 voxel changes the image and gives no
warning; sigma < 0.3 voxel leaves it within 2.5 % and the filter warns, naming the axis; a
kernel larger than the image is an error naming the axis, not a silent result.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import finish_study, skip  # noqa: E402

try:
    from scipy import ndimage
except ImportError:
    skip("scipy is not installed (Debian: python3-scipy)")

from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy  # noqa: E402
from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402

from voxx import vtkVoxxConvolution  # noqa: E402

N = 40
a = np.random.default_rng(3).random((N, N, N)).astype(np.float32)
img = vtkImageData()
img.SetDimensions(N, N, N)
img.SetSpacing(0.5, 0.5, 0.5)  # sigma below is in voxels; the filter takes world units
arr = numpy_to_vtk(a.ravel(), deep=True)
arr.SetName("v")
img.GetPointData().SetScalars(arr)
log = vtkStringOutputWindow()
vtkOutputWindow.SetInstance(log)


def run(sigma_voxels):
    before = log.GetOutput()
    c = vtkVoxxConvolution()
    c.SetInputData(img)
    c.SetBoundaryModeToClamp()
    c.SetStandardDeviation(*(3 * [0.5 * sigma_voxels]))
    c.Update()
    out = c.GetOutput().GetPointData().GetScalars()
    text = log.GetOutput()[len(before):]
    return (None if out is None else vtk_to_numpy(out).reshape(N, N, N)), text


failures = []
rows = []
print("sigma (voxels) | max |ours - scipy| | change / std | warned")
for s in (0.1, 0.2, 0.25, 0.3, 0.45, 0.5, 0.7, 1.0, 2.0, 4.0):
    out, text = run(s)
    radius = int(np.ceil(3 * s))
    ref = ndimage.gaussian_filter(a.astype(np.float64), s, mode="nearest", truncate=(radius - 0.25) / s)
    err = float(np.abs(out - ref).max())
    change = float(np.abs(out - a).mean() / a.std())
    warned = "cannot resolve the Gaussian" in text
    print("%5.2f | %.2e | %.4f | %s" % (s, err, change, warned))
    rows.append({"sigma_voxels": s, "max_error_vs_scipy": err, "change_over_std": change, "warned": warned})
    if err > 1e-5:
        failures.append("sigma %.2f: differs from scipy by %.2e" % (s, err))
    if s < 0.3 and (not warned or change > 0.025 or "along x" not in text):
        failures.append("sigma %.2f (below 0.3 voxel): warned %s, change %.4f" % (s, warned, change))
    if s >= 0.3 and (warned or change < 0.02):
        failures.append("sigma %.2f: warned %s, change %.4f" % (s, warned, change))
out, text = run(2 * N)  # radius 3 sigma = 240 voxels > 40
print("sigma %d voxels: output %s; %s" % (2 * N, "none" if out is None else "present", text.strip()[:160]))
if out is not None or "along x" not in text or "only 40" not in text:
    failures.append("a kernel larger than the image must be an error naming the axis and the size")
vtkOutputWindow.SetInstance(None)
finish_study("stability_gaussian_width.json", {"study": "Gaussian width against the grid", "rows": rows},
             failures)
