"""Stability study, ray caster: structures thinner than the sample distance (aliasing).

A slab 1.5 voxels thick, tilted so that it crosses each voxel column at a different height, is
rendered with maximum blending along z, one ray per voxel column (parallel camera, as in
test_raycast_import.py). The reference is exact and independent of the mapper: on a voxel
column, trilinear interpolation is linear in z between voxel centres, so the maximum along the
continuous ray is the column maximum (numpy). Samples a distance d apart (in voxels) leave the
column's peak node at most d/2 from a sample, and a linear profile between values in [0, peak]
falls by at most the peak per voxel, so no ray can lose more than d/2 of its peak; and once
d > 1, samples can fall on both sides of a one-voxel-wide peak.

Pinned here, for d in 0.3 ... 3.7 voxels: every ray within the d/2 bound (plus 1/255); on the
good side (d <= 1) the image within 0.5 of the peak everywhere and the mean loss small; on the
bad side (d >= 2.5) real losses (some ray loses more than half its peak) and the mapper says so
with a warning naming the sample distance, which it does not give for d <= 1.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import finish_study, grab_rgb, offscreen_volume, skip, texture_filter_matrix  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")

from vtkmodules.util.numpy_support import numpy_to_vtk  # noqa: E402
from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402

W = H = 48
NZ = 40
z, y, x = np.mgrid[0:NZ, 0:H, 0:W].astype(float)
normal = np.array([0.23, 0.17, 1.0])
normal /= np.linalg.norm(normal)
dist = normal[0] * (x - W / 2) + normal[1] * (y - H / 2) + normal[2] * (z - NZ / 2)
vol = np.where(np.abs(dist) <= 0.75, 255, 0).astype(np.uint8)  # 1.5 voxels thick

img = vtkImageData()
img.SetDimensions(W, H, NZ)
arr = numpy_to_vtk(vol.ravel(), deep=True)
arr.SetName("slab")
img.GetPointData().SetScalars(arr)
mapper, ren, win = offscreen_volume(img, [(0, 0, 0, 0), (255, 1, 1, 1)], [(0, 1.0), (255, 1.0)], (W, H))
mapper.SetBlendModeToMaximumIntensity()
cam = ren.GetActiveCamera()
cam.ParallelProjectionOn()
cam.SetFocalPoint((W - 1) / 2, (H - 1) / 2, (NZ - 1) / 2)
cam.SetPosition((W - 1) / 2, (H - 1) / 2, NZ + 100)
cam.SetViewUp(0, 1, 0)
cam.SetParallelScale(0.5 * (H - 1) * (1 - 1e-6))
ren.ResetCameraClippingRange()
log = vtkStringOutputWindow()
vtkOutputWindow.SetInstance(log)

fy, fx = texture_filter_matrix(H), texture_filter_matrix(W)
column_max = vol.max(axis=0).astype(float)
want = np.einsum("py,yx,qx->pq", fy, column_max, fx)
crossing = want > 200  # the columns the slab crosses (all but the clipped corners)
assert crossing.sum() > 0.8 * W * H
failures = []
rows = []
print("sample distance (voxels) | worst loss | mean loss | bound d/2 | warned")
for d in (0.3, 0.7, 1.0, 1.3, 2.5, 3.7):
    before = log.GetOutput()
    mapper.SetSampleDistance(d)
    win.Render()
    warned = "aliasing" in log.GetOutput()[len(before):]
    got = grab_rgb(win)[..., 0].astype(float)
    loss = (want - got)[crossing] / 255.0
    worst, mean = loss.max(), loss.mean()
    print("%5.1f | %.3f | %.3f | %.2f | %s" % (d, worst, mean, d / 2, warned))
    rows.append({"sample_distance_voxels": d, "worst_loss": float(worst), "mean_loss": float(mean),
                 "bound": d / 2, "warned": bool(warned)})
    if worst > d / 2 + 1 / 255:
        failures.append("d=%.1f: a ray lost %.3f of its peak, above the bound %.2f" % (d, worst, d / 2))
    if d <= 1.0:
        if worst > 0.5 or mean > 0.2 or warned:
            failures.append("d=%.1f (good side): worst %.3f, mean %.3f, warned %s" % (d, worst, mean, warned))
    if d >= 2.5:
        if worst <= 0.5:
            failures.append("d=%.1f (bad side): no ray lost half its peak (%.3f): the study shows nothing" % (d, worst))
        if not warned:
            failures.append("d=%.1f (bad side): the mapper gave no aliasing warning" % d)
vtkOutputWindow.SetInstance(None)
finish_study("stability_raycast_aliasing.json",
             {"study": "ray caster aliasing: MIP of a 1.5-voxel slab", "rows": rows}, failures)
