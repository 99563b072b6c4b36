"""The GUI (recorded Qt events under Xvfb): choosing "Voxx Ray Cast" in the representation
toolbar colours by the data's point array by itself, as ParaView does for its own Volume type
(ParaView 5.11 does that only for the types it names; the plugin's panel does it for ours).

A single-channel stack opened with the Voxx reader, Apply, Voxx Ray Cast, screenshot. Without a
colour array the representation would draw the active scalars with a grey dye (R = G = B);
coloured by the array, ParaView's default colour map (Cool to Warm: blue at the low end, red at
the high end) colours it. Checked: the data's pixels are coloured, bluish at the blob's faint
rim and reddish at its bright core.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Python"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gui_setup import (W, ev, events_file, one_channel_stack, open_with_voxx,  # noqa: E402
                       paraview_gui, paraview_home, run_events, save_screenshot)
from voxx_testing import read_png, temp_dir  # noqa: E402

paraview = paraview_gui()

d = temp_dir("gui_auto_color")
tif = one_channel_stack(os.path.join(d, "one_channel.tif"))
png = os.path.join(d, "gui_auto_color.png")
events = open_with_voxx(tif) + [
    ev(W + "/representationToolbar/displayRepresentation/comboBox", "activated", "Voxx Ray Cast")]
events += save_screenshot(png)
run_events(paraview, events_file(os.path.join(d, "events.xml"), events), paraview_home(os.path.join(d, "home")), [png])

a = read_png(png)
bg = np.median(a.reshape(-1, 3), axis=0)
data = np.abs(a - bg).sum(axis=2) > 60
print("pixels that differ from the background: %d of %d" % (data.sum(), data.size))
assert data.sum() > 500, "the stack is not visible in the GUI's screenshot"
px = a[data].astype(float)
chroma = (px.max(axis=1) - px.min(axis=1)).mean()
print("mean chroma (max - min channel) of the data's pixels: %.1f" % chroma)
assert chroma > 20, "the stack is drawn in grey: no colour array was chosen"
# Core (brightest pixels) redder than the rim (the faintest data pixels).
bright = px.sum(axis=1)
core, rim = px[bright >= np.percentile(bright, 90)].mean(0), px[bright <= np.percentile(bright, 10)].mean(0)
print("core", core.round(1), "rim", rim.round(1))
assert core[0] - core[2] > rim[0] - rim[2] + 25, "the colour map does not run from blue to red"
print("ok")
