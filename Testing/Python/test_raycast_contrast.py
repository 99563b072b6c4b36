"""Stability study, ray caster: faint objects in noise (contrast and SNR), Maximum against Mean.

A ball (radius 10 voxels) of contrast c above a background of Gaussian noise (sigma 1; numpy,
seeded) in a 64^3 float volume, rendered with maximum and with mean blending along z, one ray
per voxel column on the voxel centres (parallel camera, sample distance 1 voxel), a grey map
over each image's range. References, independent of the mapper: the column maximum and mean of
the numpy volume, spread over the pixels as the display helper's texture does
(texture_filter_matrix); and, for the mean, the analytic contrast-to-noise ratio
CNR = c L / (sigma sqrt(N)) (a chord of L object voxels among N = 64 samples).

Measured for c = 0.25 ... 8 sigma: the rendering equals its reference (within 2.5/255 of the
image range everywhere: the rays' colours and the window are 8-bit, the texture between them
linear) and the CNR of the ball's rays (axis within 5 voxels of the centre) against the
background rays (beyond 14 voxels), (mean_object - mean_background) / std_background, of the
rays' values (the column statistics the rendering was checked against) and of the rendered
pixels (higher: the display's texture blends neighbouring rays, averaging their noise).

What breaks: a maximum along a ray of N noisy samples is already about 2.4 sigma above the
background level, so an object fainter than about one sigma does not raise the maximum of its
rays above the noise's: MIP loses it (CNR < 1) where the mean, which averages the noise down by
sqrt(N), still shows it. Pinned: the renderings equal their references; the mean's CNR within
25 % of the analytic value at every contrast; at c <= 0.5 sigma MIP's CNR below 0.5 and the
mean's at least twice it; at c >= 4 sigma both above 5.
Nothing in the data tells the mapper the noise level, so there is no warning: the guide says
which mode to use (RayCaster.md).
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import finish_study, grab_rgb, offscreen_volume, skip, texture_filter_matrix  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")

from vtkmodules.util.numpy_support import numpy_to_vtk  # noqa: E402
from vtkmodules.vtkCommonDataModel import vtkImageData  # noqa: E402

N = 64
R = 10.0
z, y, x = np.mgrid[0:N, 0:N, 0:N].astype(float)
c0 = (N - 1) / 2
inside = (x - c0) ** 2 + (y - c0) ** 2 + (z - c0) ** 2 <= R * R
noise = np.random.default_rng(11).standard_normal((N, N, N))
rho = np.hypot(*np.mgrid[0:N, 0:N].astype(float) - c0)  # (y, x) distance of a ray from the axis
obj, bg = rho < 5, rho > 14
chord = 2 * np.sqrt(np.maximum(R * R - rho ** 2, 0))  # object voxels along each ray (about)
f = texture_filter_matrix(N)


def cnr(image):
    return (image[obj].mean() - image[bg].mean()) / image[bg].std()


img = vtkImageData()
img.SetDimensions(N, N, N)
mapper = ren = win = None
rows, failures = [], []
print("contrast (sigma) | MIP CNR render / columns | Mean CNR render / columns / analytic | worst |render - reference| (of range)")
for contrast in (0.25, 0.5, 1.0, 2.0, 4.0, 8.0):
    vol = (noise + contrast * inside).astype(np.float32)
    arr = numpy_to_vtk(vol.ravel(), deep=True)
    arr.SetName("v")
    img.GetPointData().SetScalars(arr)
    img.Modified()
    row = {"contrast_sigma": contrast}
    for mode, stat in (("maximum", vol.max(axis=0)), ("mean", vol.mean(axis=0))):
        want = f @ stat.astype(float) @ f.T
        lo, hi = float(stat.min()), float(stat.max())  # the rays' range: no value clamped
        mapper, ren, win = offscreen_volume(img, [(lo, 0, 0, 0), (hi, 1, 1, 1)], [(lo, 1.0), (hi, 1.0)], (N, N))
        if mode == "maximum":
            mapper.SetBlendModeToMaximumIntensity()
        else:
            mapper.SetBlendModeToAverageIntensity()
        mapper.SetSampleDistance(1.0)
        cam = ren.GetActiveCamera()
        cam.ParallelProjectionOn()
        cam.SetFocalPoint(c0, c0, c0)
        cam.SetPosition(c0, c0, N + 100)
        cam.SetViewUp(0, 1, 0)
        cam.SetParallelScale(0.5 * (N - 1) * (1 - 1e-6))
        ren.ResetCameraClippingRange()
        win.Render()
        got8 = grab_rgb(win)[..., 0]
        got = lo + (hi - lo) * got8.astype(float) / 255.0
        err = float(np.abs(got - want).max() / (hi - lo))
        row[mode] = {"cnr_render": float(cnr(got)), "cnr_columns": float(cnr(stat)), "worst_error": err}
        if err > 2.5 / 255:
            failures.append("c=%.2f %s: the rendering is %.4f of the range off its reference" % (contrast, mode, err))
    analytic = contrast * chord[obj].mean() / np.sqrt(N)  # noise sigma 1
    row["mean"]["cnr_analytic"] = float(analytic)
    rows.append(row)
    m, a = row["maximum"], row["mean"]
    print("%5.2f | %6.2f / %6.2f | %6.2f / %6.2f / %6.2f | %.4f, %.4f" % (
        contrast, m["cnr_render"], m["cnr_columns"], a["cnr_render"], a["cnr_columns"], analytic,
        m["worst_error"], a["worst_error"]))
    if abs(a["cnr_columns"] - analytic) > 0.25 * analytic:
        failures.append("c=%.2f: Mean CNR %.2f, analytic %.2f" % (contrast, a["cnr_columns"], analytic))
    if contrast <= 0.5 and not (m["cnr_columns"] < 0.5 and a["cnr_columns"] >= 2 * m["cnr_columns"]):
        failures.append("c=%.2f: MIP CNR %.2f (want < 0.5), Mean CNR %.2f (want at least twice)"
                        % (contrast, m["cnr_columns"], a["cnr_columns"]))
    if contrast >= 4 and not (m["cnr_columns"] > 5 and a["cnr_columns"] > 5):
        failures.append("c=%.2f: CNR MIP %.2f, Mean %.2f (want both > 5)" % (contrast, m["cnr_columns"], a["cnr_columns"]))
noise_max = float(noise.max(axis=0).mean())
print("background: mean of the column maxima %.2f sigma" % noise_max)
finish_study("stability_raycast_contrast.json",
             {"study": "ray caster: a faint ball in noise, Maximum against Mean", "samples_per_ray": N,
              "ball_radius_voxels": R, "noise_column_max_sigma": noise_max, "rows": rows}, failures)
