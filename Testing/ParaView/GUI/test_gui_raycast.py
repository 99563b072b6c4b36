"""The ParaView GUI with VoxxPlugin (run by /usr/bin/python3 under Xvfb): `paraview --script`
opens a two-channel stack with our reader, shows it with our representation and saves a
screenshot from the GUI's own render view. Checked: the GUI started, loaded the plugin and
finished; the screenshot shows both dye colours where the channels are (channel 0 left, channel
1 right); and it equals, within 2/255 on average, the same scene rendered by pvpython.
"""
import os
import shutil
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Python"))
from voxx_testing import skip, temp_dir  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gui_setup import paraview_home, two_channel_stack  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")
paraview = shutil.which("paraview")
pvpython = shutil.which("pvpython")
if not paraview or not pvpython:
    skip("paraview or pvpython not found")

d = temp_dir("gui_raycast")
tif = two_channel_stack(os.path.join(d, "two_channels.tif"))
home = paraview_home(os.path.join(d, "home"))
scene = os.path.join(os.path.dirname(os.path.abspath(__file__)), "scene_raycast.py")


def run(cmd, out, extra):
    env = dict(os.environ, HOME=home, VOXX_GUI_STACK=tif, VOXX_GUI_OUT=out, **extra)
    p = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=300)
    if p.returncode != 0 or not os.path.exists(out):
        print(p.stdout[-3000:])
        sys.exit("%s failed (%d)" % (cmd[0], p.returncode))


gui_png = os.path.join(d, "gui.png")
pv_png = os.path.join(d, "pvpython.png")
run([paraview, "--script=" + scene], gui_png, {"VOXX_GUI_EXIT": "1"})
run([pvpython, "--force-offscreen-rendering", scene], pv_png, {})


def load(p):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader
    r = vtkPNGReader()
    r.SetFileName(p)
    r.Update()
    nx, ny, _ = r.GetOutput().GetDimensions()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).reshape(ny, nx, -1)[
        ::-1, :, :3].astype(float)


gui, pv = load(gui_png), load(pv_png)
assert gui.shape == (240, 320, 3), gui.shape
bg = np.median(gui.reshape(-1, 3), axis=0)
fg = np.abs(gui - bg).sum(axis=2) > 40
assert fg.mean() > 0.05, fg.mean()
cols = np.nonzero(fg.any(axis=0))[0]
mid = (cols.min() + cols.max()) // 2
left = gui[:, : mid - 5][fg[:, : mid - 5]].mean(axis=0)
right = gui[:, mid + 5:][fg[:, mid + 5:]].mean(axis=0)
print("GUI: left (channel 0) colour %s, right (channel 1) colour %s" % (left.round(), right.round()))
assert np.abs(left / left.sum() - right / right.sum()).sum() > 0.3, (left, right)
diff = np.abs(gui - pv).mean()
print("GUI vs pvpython: mean |diff| %.2f / 255" % diff)
assert diff < 2, diff
print("ok")
