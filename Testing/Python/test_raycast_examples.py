"""The documentation's example scripts run and make what they say: the VTK-Python pipeline
(reader -> convolution -> dyes -> ray caster -> PNG) and the pvpython one (phantom ->
convolution -> "Voxx Ray Cast" -> screenshot and orbit movie). Under Xvfb."""
import glob
import os
import shutil
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import skip, temp_dir  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")
root = os.environ.get("VOXX_SOURCE_DIR") or os.path.join(os.path.dirname(__file__), "..", "..")
ex = os.path.join(root, "Documentation", "examples")
d = temp_dir("examples")


def png(path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    nx, ny, _ = r.GetOutput().GetDimensions()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).reshape(ny, nx, -1)[..., :3]


out = os.path.join(d, "pipeline.png")
subprocess.run([sys.executable, os.path.join(ex, "vtkpython_pipeline.py"), out], check=True,
               timeout=300)
a = png(out).astype(float)
assert a.shape == (300, 400, 3), a.shape
lit = a.sum(axis=2) > 30
assert 0.02 < lit.mean() < 0.9, lit.mean()
# Two dyes: the left blob (channel 0) and the right blob (channel 1) differ in hue.
cols = np.nonzero(lit.any(axis=0))[0]
mid = (cols.min() + cols.max()) // 2
l, r = a[:, :mid][lit[:, :mid]].mean(0), a[:, mid:][lit[:, mid:]].mean(0)
assert np.abs(l / l.sum() - r / r.sum()).sum() > 0.3, (l, r)

pvpython = shutil.which("pvpython")
if not pvpython:
    skip("pvpython not found")
pvout = os.path.join(d, "pv")
subprocess.run([pvpython, "--force-offscreen-rendering", os.path.join(ex, "pvpython_raycast.py"),
                pvout], check=True, timeout=600)
shot = png(os.path.join(pvout, "nuclei_maximum.png")).astype(float)
lum = shot.sum(axis=2)
assert shot.shape == (360, 480, 3) and lum.std() > 5, lum.std()  # not a blank view
frames = sorted(glob.glob(os.path.join(pvout, "orbit.*.png")))
assert len(frames) == 12, frames
imgs = [png(f).astype(float) for f in frames]
assert all(np.abs(imgs[i] - imgs[i - 1]).mean() > 0.1 for i in range(1, 12))
avi = os.path.join(pvout, "orbit.avi")
if os.path.exists(avi):
    with open(avi, "rb") as f:
        head = f.read(12)
    assert head[:4] == b"RIFF" and head[8:12] == b"AVI ", head
    print("AVI:", os.path.getsize(avi), "bytes")
print("ok")
