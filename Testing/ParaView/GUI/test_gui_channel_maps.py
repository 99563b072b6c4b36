"""The GUI (recorded Qt events, `paraview -dr --test-script=EVENTS.xml --exit`, under Xvfb):
one colour map per channel, edited in ParaView's Color Map Editor.

A two-channel stack (channel 0 in the left half, channel 1 in the right) opened with the Voxx
reader and shown with Voxx Ray Cast; in the Properties panel Voxx Channel Coloring set to
"Color map per channel" (the panel's channel widget then makes one ParaView colour map per
channel: a ramp from black to the channel's dye); the widget's Edit button of channel 0 (the
Color Map Editor opens on channel 0's map: both screenshots then share one layout);
screenshot. Then Edit of channel 1 (the editor switches to channel 1's map) and the editor's
"Invert the transfer functions" button; screenshot.

Checked: in the first image channel 0 is green and channel 1 magenta (the dyes of two
channels); the edit changes the right half (channel 1) and leaves the left half (channel 0)
as it was: the editor edited channel 1's map alone, and the edit reached the renderer.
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

EDITOR = (W + "/colorMapEditorDock/colorMapEditorPanel/scrollArea/qt_scrollarea_viewport/"
          "scrollAreaWidgetContents/PropertiesFrame/Properties/ColorOpacityEditor")
d = temp_dir("gui_channel_maps")
tif = two_channel_stack(os.path.join(d, "two_channels.tif"))
maps_png, edited_png = os.path.join(d, "gui_channel_maps.png"), os.path.join(d, "gui_channel_1_inverted.png")
events = open_with_voxx(tif) + [
    ev(W + "/representationToolbar/displayRepresentation/comboBox", "activated", "Voxx Ray Cast"),
    ev(DISPLAY + "/VoxxChannelColoring/ComboBox", "activated", "Color map per channel"),
    ev(DISPLAY + "/VoxxChannelLookupTables/EditChannel0", "activate")]
events += save_screenshot(maps_png)
events += [ev(DISPLAY + "/VoxxChannelLookupTables/EditChannel1", "activate"),
           ev(EDITOR + "/InvertTransferFunctions", "activate")]
events += save_screenshot(edited_png)
script = events_file(os.path.join(d, "events.xml"), events)
home = paraview_home(os.path.join(d, "home"))
run_events(paraview, script, home, [maps_png, edited_png])

a, b = read_png(maps_png), read_png(edited_png)
assert a.shape == b.shape, (a.shape, b.shape)
data, left_mask, right_mask = stack_halves(a, gap=4)
ml, mr = a[left_mask].mean(axis=0), a[right_mask].mean(axis=0)
print("per-channel maps: mean colour left (channel 0)", ml.round(1), "right (channel 1)", mr.round(1))
assert ml[1] > 0.6 * (ml[0] + ml[2]), "channel 0 (left) is not in its dye (green)"
assert mr[0] + mr[2] > 2 * mr[1], "channel 1 (right) is not in its dye (magenta)"
left_change = np.abs(a - b).sum(axis=2)[left_mask].mean()
right_change = np.abs(a - b).sum(axis=2)[right_mask].mean()
print("after Edit (channel 1) + Invert in the Color Map Editor: mean change left %.1f, right %.1f"
      % (left_change, right_change))
assert right_change > 20, "editing channel 1's map did not change channel 1"
assert left_change < 0.2 * right_change, "editing channel 1's map changed channel 0"
print("ok")
