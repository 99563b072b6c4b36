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
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Python"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gui_setup import (DISPLAY, W, ev, events_file, open_with_voxx,  # noqa: E402
                       paraview_gui, paraview_home, run_events, save_screenshot, stack_halves,
                       two_channel_stack)
from voxx_testing import read_png, temp_dir  # noqa: E402

paraview = paraview_gui()

d = temp_dir("gui_pqevents")
tif = two_channel_stack(os.path.join(d, "two_channels.tif"))
alpha_png, max_png = os.path.join(d, "gui_alpha.png"), os.path.join(d, "gui_maximum.png")
events = open_with_voxx(tif) + [
    ev(W + "/representationToolbar/displayRepresentation/comboBox", "activated", "Voxx Ray Cast")]
events += save_screenshot(alpha_png)
events += [ev(DISPLAY + "/VoxxBlendMode/ComboBox", "activated", "Maximum")]
events += save_screenshot(max_png)
script = events_file(os.path.join(d, "events.xml"), events)
home = paraview_home(os.path.join(d, "home"))  # -dr: no registry either
run_events(paraview, script, home, [alpha_png, max_png])
a, b = read_png(alpha_png), read_png(max_png)
print("screenshots:", a.shape, b.shape)
assert a.shape == b.shape
data, left_mask, right_mask = stack_halves(a)
left, right = a[left_mask], a[right_mask]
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
