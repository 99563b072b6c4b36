"""vtkVoxxRayCastMapper honours vtkVolumeMapper.SetAverageIPScalarRange: in Average mode only the
samples inside the range are averaged (both bounds included); a ray with none is black.

Needs a display: run under xvfb-run (register with voxx_add_python_test(... XVFB)).

As test_raycast_import.py: a parallel camera down -z with one ray per voxel column, samples on
the voxel centres; the expected image is numpy's mean of each column's values inside the range,
mapped through the transfer functions, then blended as the display helper's texture is. The
core's own test (RayCaster.AverageRangeAveragesOnlyTheSamplesInside) covers every kernel.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import grab_rgb, offscreen_volume, random_test_image, skip, texture_filter_matrix  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")

W = H = 32
NZ = 20
vol, img = random_test_image(7, W, H, NZ)

mapper, ren, win = offscreen_volume(img, [(0, 0.0, 0.3, 1.0), (255, 1.0, 1.0, 0.2)], [(0, 0.0), (255, 0.8)], (W, H))
ctf, otf, prop, _ = win._voxx_keep
# Nearest: a sample a hair off a voxel centre then still takes that voxel's value (with trilinear
# interpolation such a sample can cross a bound of the range and change a column's count).
prop.SetInterpolationTypeToNearest()
mapper.SetBlendModeToAverageIntensity()
mapper.SetSampleDistance(1.3)
mapper.SetBackendToCPU()
b = img.GetBounds()
cx, cy = 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3])
cam = ren.GetActiveCamera()
cam.ParallelProjectionOn()
cam.SetFocalPoint(cx, cy, 0.5 * (b[4] + b[5]))
cam.SetPosition(cx, cy, b[5] + 100)
cam.SetViewUp(0, 1, 0)
cam.SetParallelScale(0.5 * (H - 1) * 0.7 * (1 - 1e-6))
ren.ResetCameraClippingRange()

fy, fx = texture_filter_matrix(H), texture_filter_matrix(W)
default = mapper.GetAverageIPScalarRange()
images = {}
for lo, hi in ((default[0], default[1]), (100, 200), (250, 255)):
    mapper.SetAverageIPScalarRange(lo, hi)
    win.Render()
    got = grab_rgb(win).astype(float)
    inside = (vol >= lo) & (vol <= hi)
    count = inside.sum(axis=0)
    mean = np.where(count > 0, (vol * inside).sum(axis=0) / np.maximum(count, 1), 0.0)
    rgb = np.array([[ctf.GetColor(v) for v in row] for row in mean])
    alpha = np.array([[otf.GetValue(v) for v in row] for row in mean]) * (count > 0)
    want = 255.0 * np.einsum("py,yxc,qx->pqc", fy, rgb * alpha[..., None], fx)
    diff = np.abs(got - want)
    print("range %g..%g: %d of %d columns empty; mean diff %.3f max %.3f (8-bit units)"
          % (lo, hi, int((count == 0).sum()), count.size, diff.mean(), diff.max()))
    assert diff.max() <= 2.0 and diff.mean() <= 0.5, (lo, hi, diff.max(), diff.mean())
    images[(lo, hi)] = got
# The ranges matter: each image differs from the full mean's, and the last leaves black columns.
full = images[(default[0], default[1])]
assert np.abs(images[(100, 200)] - full).max() > 20
assert (images[(250, 255)].max(axis=2) == 0).any()
print("ok")
