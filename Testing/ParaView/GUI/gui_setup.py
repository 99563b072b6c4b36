"""Shared by the GUI tests and Documentation/screenshots (not a test itself): the two-channel
stack they open, a quiet ParaView home, and recorded-event (pqevents) building blocks."""
import json
import os
import subprocess

W = "pqClientMainWindow"
PANEL = W + "/propertiesDock/propertiesPanel"
DISPLAY = PANEL + "/scrollArea/qt_scrollarea_viewport/scrollAreaWidgetContents/DisplayFrame/ProxyPanel"
PROPERTIES = PANEL + "/scrollArea/qt_scrollarea_viewport/scrollAreaWidgetContents/PropertiesFrame/ProxyPanel"


def two_channel_stack(path):
    """A 64 x 48 x 16 ImageJ stack: one blob, channel 0 in its left half, channel 1 in its right."""
    import numpy as np
    import tifffile

    z, y, x = np.mgrid[0:16, 0:48, 0:64]
    blob = np.exp(-((x - 32) ** 2 / 300 + (y - 24) ** 2 / 150 + (z - 8) ** 2 / 20))
    stack = np.zeros((16, 2, 48, 64), np.uint16)  # z, c, y, x
    stack[:, 0] = np.where(x < 32, 3000 * blob, 0)
    stack[:, 1] = np.where(x >= 32, 3000 * blob, 0)
    tifffile.imwrite(path, stack, imagej=True, metadata={"axes": "ZCYX"})
    return path


def one_channel_stack(path):
    """A 64 x 48 x 16 single-channel stack holding the same blob (a plain ZYX TIFF)."""
    import numpy as np
    import tifffile

    z, y, x = np.mgrid[0:16, 0:48, 0:64]
    blob = np.exp(-((x - 32) ** 2 / 300 + (y - 24) ** 2 / 150 + (z - 8) ** 2 / 20))
    tifffile.imwrite(path, (3000 * blob).astype(np.uint16), imagej=True, metadata={"axes": "ZYX"})
    return path


def paraview_home(path):
    """A home of its own: no welcome dialog (it is modal and would block the GUI), no user
    settings. Returns the folder, for HOME."""
    os.makedirs(os.path.join(path, ".config", "ParaView"), exist_ok=True)
    with open(os.path.join(path, ".config", "ParaView", "ParaView-UserSettings.json"), "w") as f:
        json.dump({"settings": {"GeneralSettings": {"ShowWelcomeDialog": 0}}}, f)
    return path


def ev(obj, command, arguments=""):
    """One recorded Qt event."""
    return '  <pqevent object="%s" command="%s" arguments="%s" />' % (obj, command, arguments)


def open_with_voxx(path):
    """File > Open of `path`, the Voxx TIFF Stack Reader picked in ParaView's dialog, Apply."""
    return [ev(W + "/menubar/menu_File", "activate", "actionFileOpen"),
            ev(W + "/FileOpenDialog", "filesSelected", path),
            ev(W + "/pqSelectReaderDialog/listWidget", "currentChangedbyItemName", "Voxx TIFF Stack Reader"),
            ev(W + "/pqSelectReaderDialog/okButton", "activate"),
            ev(PANEL + "/Accept", "activate")]


def save_screenshot(path):
    """File > Save Screenshot to `path` with the dialog's defaults."""
    return [ev(W + "/menubar/menu_File", "activate", "actionFileSaveScreenshot"),
            ev(W + "/SaveScreenshotFileDialog", "filesSelected", path),
            ev(W + "/SaveScreenshotDialog/widget/OKButton", "activate")]


def events_file(path, events):
    """Writes the events as a pqevents script; returns its path."""
    with open(path, "w") as f:
        f.write("\n".join(['<?xml version="1.0" ?>', "<pqevents>"] + events + ["</pqevents>"]) + "\n")
    return path


def paraview_gui():
    """The paraview program, or the test is skipped (voxx_testing.skip: ctest reports it as
    skipped) when there is no X display or no paraview."""
    import shutil
    import sys

    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "Python"))
    from voxx_testing import skip

    if not os.environ.get("DISPLAY"):
        skip("no X display (run under xvfb-run)")
    paraview = shutil.which("paraview")
    if not paraview:
        skip("paraview not found")
    return paraview


def run_events(paraview, script, home, outputs):
    """Plays a pqevents script in the GUI (`paraview -dr --test-script=... --exit`, HOME=home);
    exits the test with the GUI's output when it fails or an expected output file is missing."""
    import sys

    p = subprocess.run([paraview, "-dr", "--test-script=" + script, "--exit"], env=dict(os.environ, HOME=home),
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    if p.returncode != 0 or not all(os.path.exists(o) for o in outputs):
        print(p.stdout[-4000:])
        sys.exit("the GUI event script failed (exit %d)" % p.returncode)
    return p.stdout


def stack_halves(a, gap=0):
    """Where a two-channel stack (two_channel_stack) shows in screenshot `a`: the pixels that
    differ from the background (median colour) by more than 60, split at the middle of their
    columns into the left (channel 0) and right (channel 1) halves, `gap` columns left out on
    each side of the middle. Fails the test when fewer than 500 pixels show. Returns the
    (data, left, right) masks."""
    import numpy as np

    bg = np.median(a.reshape(-1, 3), axis=0)
    data = np.abs(a - bg).sum(axis=2) > 60
    print("pixels that differ from the background: %d of %d" % (data.sum(), data.size))
    assert data.sum() > 500, "the stack is not visible in the GUI's screenshot"
    xs = np.nonzero(data)[1]
    mid = 0.5 * (xs.min() + xs.max())
    columns = np.arange(a.shape[1])[None, :]
    return data, data & (columns < mid - gap), data & (columns >= mid + gap)
