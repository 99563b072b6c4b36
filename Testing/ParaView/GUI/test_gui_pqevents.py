"""The ParaView GUI driven the way a user drives it, through recorded Qt events (a pqevents
test: `paraview -dr --test-script=EVENTS.xml --exit`, under Xvfb): File > Open of a two-channel
TIFF stack, "Voxx TIFF Stack Reader" picked in ParaView's reader dialog, Apply in the
Properties panel, "Voxx Ray Cast" chosen in the representation toolbar, File > Save Screenshot;
then "Maximum" chosen in the panel's Voxx Blend Mode box and a second screenshot.

Checked on the screenshots: both dye colours appear where the channels are (channel 0, green,
in the left half; channel 1, magenta, in the right); and the panel's blend-mode change reached the renderer (the
second image differs from the first where the data are). Nothing is compared with the code's
own earlier output.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import tifffile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Python"))
from voxx_testing import skip, temp_dir  # noqa: E402

if not os.environ.get("DISPLAY"):
    skip("no X display (run under xvfb-run)")
paraview = shutil.which("paraview")
if not paraview:
    skip("paraview not found")

d = temp_dir("gui_pqevents")
z, y, x = np.mgrid[0:16, 0:48, 0:64]
blob = np.exp(-((x - 32) ** 2 / 300 + (y - 24) ** 2 / 150 + (z - 8) ** 2 / 20))
stack = np.zeros((16, 2, 48, 64), np.uint16)  # z, c, y, x
stack[:, 0] = np.where(x < 32, 3000 * blob, 0)
stack[:, 1] = np.where(x >= 32, 3000 * blob, 0)
tif = os.path.join(d, "two_channels.tif")
tifffile.imwrite(tif, stack, imagej=True, metadata={"axes": "ZCYX"})
alpha_png, max_png = os.path.join(d, "gui_alpha.png"), os.path.join(d, "gui_maximum.png")

W = "pqClientMainWindow"
PANEL = W + "/propertiesDock/propertiesPanel"
DISPLAY = PANEL + "/scrollArea/qt_scrollarea_viewport/scrollAreaWidgetContents/DisplayFrame/ProxyPanel"


def ev(obj, command, arguments=""):
    return '  <pqevent object="%s" command="%s" arguments="%s" />' % (obj, command, arguments)


def screenshot(path):
    return [ev(W + "/menubar/menu_File", "activate", "actionFileSaveScreenshot"),
            ev(W + "/SaveScreenshotFileDialog", "filesSelected", path),
            ev(W + "/SaveScreenshotDialog/widget/OKButton", "activate")]


events = ['<?xml version="1.0" ?>', "<pqevents>",
          ev(W + "/menubar/menu_File", "activate", "actionFileOpen"),
          ev(W + "/FileOpenDialog", "filesSelected", tif),
          ev(W + "/pqSelectReaderDialog/listWidget", "currentChangedbyItemName", "Voxx TIFF Stack Reader"),
          ev(W + "/pqSelectReaderDialog/okButton", "activate"),
          ev(PANEL + "/Accept", "activate"),
          ev(W + "/representationToolbar/displayRepresentation/comboBox", "activated", "Voxx Ray Cast")]
events += screenshot(alpha_png)
events += [ev(DISPLAY + "/VoxxBlendMode/ComboBox", "activated", "Maximum")]
events += screenshot(max_png)
events += ["</pqevents>"]
script = os.path.join(d, "events.xml")
with open(script, "w") as f:
    f.write("\n".join(events) + "\n")

home = os.path.join(d, "home")  # no user settings, no welcome dialog (-dr: no registry either)
os.makedirs(os.path.join(home, ".config", "ParaView"))
with open(os.path.join(home, ".config", "ParaView", "ParaView-UserSettings.json"), "w") as f:
    json.dump({"settings": {"GeneralSettings": {"ShowWelcomeDialog": 0}}}, f)
p = subprocess.run([paraview, "-dr", "--test-script=" + script, "--exit"], env=dict(os.environ, HOME=home),
                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
if p.returncode != 0 or not (os.path.exists(alpha_png) and os.path.exists(max_png)):
    print(p.stdout[-4000:])
    sys.exit("the GUI event script failed (exit %d)" % p.returncode)


def load(path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[..., :3].astype(int)
    return a[::-1]  # row 0 at the top


a, b = load(alpha_png), load(max_png)
print("screenshots:", a.shape, b.shape)
assert a.shape == b.shape
bg = np.median(a.reshape(-1, 3), axis=0)
data = np.abs(a - bg).sum(axis=2) > 60
print("pixels that differ from the background: %d of %d" % (data.sum(), data.size))
assert data.sum() > 500, "the stack is not visible in the GUI's screenshot"
ys, xs = np.nonzero(data)
mid = 0.5 * (xs.min() + xs.max())
left, right = a[data & (np.arange(a.shape[1])[None, :] < mid)], a[data & (np.arange(a.shape[1])[None, :] >= mid)]
# Channel dyes for two channels, as documented (Rendering/Core/ChannelLut.h, RayCaster.md): green
# for channel 0, magenta (red + blue) for channel 1.
ml, mr = left.mean(axis=0), right.mean(axis=0)
print("mean colour left (channel 0)", ml.round(1), "right (channel 1)", mr.round(1))
assert ml[1] > 0.6 * (ml[0] + ml[2]), "channel 0 (left) is not in its dye (green)"
assert mr[0] + mr[2] > 2 * mr[1], "channel 1 (right) is not in its dye (magenta)"
change = np.abs(a - b).sum(axis=2)[data].mean()
print("mean change where the data are, Alpha -> Maximum: %.1f" % change)
assert change > 5, "choosing Maximum in the panel did not change the rendering"
print("ok")
