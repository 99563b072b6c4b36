"""The documentation's segmentation example runs and does what it says: the nuclei it finds
cover the phantom's ground truth (foreground Dice printed by the script, checked here), every
nucleus is a ball (chi 1, b1 = b2 = 0) inside the background, the region selector crops, and the
PNG shows coloured nuclei surfaces. Under Xvfb."""
import os
import re
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import skip, temp_dir  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")
root = os.environ.get("VOXX_SOURCE_DIR") or os.path.join(os.path.dirname(__file__), "..", "..")
script = os.path.join(root, "Documentation", "examples", "vtkpython_segmentation.py")
d = temp_dir("segexample")
out = os.path.join(d, "segmentation.png")
run = subprocess.run([sys.executable, script, out], capture_output=True, text=True, timeout=300)
print(run.stdout, run.stderr)
assert run.returncode == 0
m = re.search(r"(\d+) nuclei in the phantom, (\d+) found; foreground Dice ([0-9.]+)", run.stdout)
assert m, run.stdout
placed, found, dice = int(m.group(1)), int(m.group(2)), float(m.group(3))
assert dice > 0.9, dice
assert 0.7 * placed <= found <= placed, (placed, found)  # touching nuclei may merge
rows = [ln.split() for ln in run.stdout.splitlines() if re.match(r"^\s+\d+\s+\d+\s+[-0-9.]+\s", ln)]
assert len(rows) == found + 1, (len(rows), found)
background = max(rows, key=lambda r: int(r[1]))
for r in rows:
    if r is background:
        continue
    chi, b0, b1, b2, parent = (int(v) for v in r[3:8])
    assert (chi, b0, b1, b2) == (1, 1, 0, 0), r
    assert parent in (0, int(background[0])), r
assert re.search(r"cropped to extent \(\d+, \d+, \d+, \d+, \d+, \d+\)", run.stdout)

from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402
r = vtkPNGReader()
r.SetFileName(out)
r.Update()
nx, ny, _ = r.GetOutput().GetDimensions()
a = vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).reshape(ny, nx, -1)[..., :3].astype(float)
lit = a.sum(axis=2) > 100
assert 0.01 < lit.mean() < 0.8, lit.mean()
hues = a[lit] / a[lit].sum(axis=1, keepdims=True)
assert hues.std(axis=0).max() > 0.05  # several colours: several nuclei
print("ok")
