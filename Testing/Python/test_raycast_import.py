"""vtkVoxxRayCastMapper from /usr/bin/python3: a MIP of a small volume equals numpy's max.

Needs a display: run under xvfb-run (register with voxx_add_python_test(... XVFB)).

A parallel camera looks down -z with one ray per voxel column. The display helper draws the ray
image as a texture whose first and last texel centres sit on the viewport edges, so each window
pixel is the bilinear blend of its two nearest rays along each axis: the expected image is the
column maximum, mapped through the transfer functions, blended the same way.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import grab_rgb, random_test_image, skip, texture_filter_matrix  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")

import vtkmodules.vtkRenderingOpenGL2  # noqa: E402,F401  (render window factory)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: E402,F401  (display helper factory)
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction  # noqa: E402
from vtkmodules.vtkRenderingCore import (  # noqa: E402
    vtkColorTransferFunction,
    vtkRenderer,
    vtkRenderWindow,
    vtkVolume,
    vtkVolumeProperty,
)

from voxx import vtkVoxxRayCastMapper  # noqa: E402

W = H = 32
NZ = 20
vol, img = random_test_image(5, W, H, NZ)

ctf = vtkColorTransferFunction()
ctf.AddRGBPoint(0, 0.0, 0.3, 1.0)
ctf.AddRGBPoint(255, 1.0, 1.0, 0.2)
otf = vtkPiecewiseFunction()
otf.AddPoint(0, 0.0)
otf.AddPoint(255, 0.8)
prop = vtkVolumeProperty()
prop.SetColor(ctf)
prop.SetScalarOpacity(otf)
prop.SetInterpolationTypeToLinear()

mapper = vtkVoxxRayCastMapper()
assert mapper.GetClassName() == "vtkVoxxRayCastMapper"
mapper.SetInputData(img)
mapper.SetBlendModeToMaximumIntensity()
mapper.SetSampleDistance(1.3)
mapper.AutoAdjustSampleDistancesOff()
volume = vtkVolume()
volume.SetMapper(mapper)
volume.SetProperty(prop)

ren = vtkRenderer()
ren.AddVolume(volume)
win = vtkRenderWindow()
win.SetOffScreenRendering(1)
win.SetMultiSamples(0)
win.SetSize(W, H)
win.AddRenderer(ren)
b = img.GetBounds()
cx, cy = 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3])
cam = ren.GetActiveCamera()
cam.ParallelProjectionOn()
cam.SetFocalPoint(cx, cy, 0.5 * (b[4] + b[5]))
cam.SetPosition(cx, cy, b[5] + 100)
cam.SetViewUp(0, 1, 0)
cam.SetParallelScale(0.5 * (H - 1) * 0.7 * (1 - 1e-6))
ren.ResetCameraClippingRange()
win.Render()

got = grab_rgb(win).astype(float)

# Expected: numpy max through the transfer functions (premultiplied), then the texture filter.
mx = vol.max(axis=0).astype(float)
rgb = np.array([[ctf.GetColor(v) for v in row] for row in mx])
alpha = np.array([[otf.GetValue(v) for v in row] for row in mx])
rays = rgb * alpha[..., None]


fy, fx = texture_filter_matrix(H), texture_filter_matrix(W)
want = 255.0 * np.einsum("py,yxc,qx->pqc", fy, rays, fx)
diff = np.abs(got - want)
print("MIP vs numpy max: mean %.3f max %.3f (8-bit units), %d samples, %.4f s"
      % (diff.mean(), diff.max(), mapper.GetLastSampleCount(), mapper.GetLastRenderTimeInSeconds()))
assert mapper.GetLastSampleCount() > 0
assert want.max() > 100, "the expected image must not be dark"
assert diff.max() <= 2.0 and diff.mean() <= 0.5, (diff.max(), diff.mean(), np.unravel_index(diff.argmax(), diff.shape))
print("ok")
