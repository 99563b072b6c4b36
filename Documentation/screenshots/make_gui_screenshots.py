#!/usr/bin/python3
"""GUI screenshots for Documentation/ParaView.md (not a test): the ParaView GUI with VoxxPlugin,
driven by recorded Qt events (as Testing/ParaView/GUI/test_gui_pqevents.py), on an Xvfb screen
whose framebuffer is a file (Xvfb -fbdir). Each step pauses; the framebuffer is copied while the
GUI rests, and the distinct resting states become Documentation/figures/gui_*.png.

Steps: a two-channel nuclei phantom stack opened with the Voxx TIFF Stack Reader, shown with
Voxx Ray Cast (Alpha), then Maximum; one colour map per channel with channel 1's open in the
Color Map Editor; Voxx Convolution (Gaussian) shown with Voxx Ray Cast; the Voxx Topological Map
Segmenter applied with intensity merging (threshold 400, regions of at least 100 voxels):
ParaView shows its region table; Voxx Region Selector with its seed handle on a nucleus; File >
Save Animation's options dialog (AVI).

Usage (after `source build/env.sh`): /usr/bin/python3 Documentation/screenshots/make_gui_screenshots.py
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "Testing", "MPI"))
sys.path.insert(0, os.path.join(ROOT, "Testing", "ParaView", "GUI"))
from gui_setup import (DISPLAY, PANEL, PROPERTIES, W, ev, events_file, open_with_voxx,  # noqa: E402
                       paraview_home, save_screenshot)
from mpi_data import make_stack  # noqa: E402

SIZE = (1280, 800)
PAUSE = 3000  # ms: long enough for several framebuffer copies


def rest():
    return ev(W, "pause", str(PAUSE))


def read_xwd(path):
    """The Xvfb framebuffer file (XWD, 32 bits per pixel) as an RGB array."""
    raw = open(path, "rb").read()
    h = np.frombuffer(raw[:100], ">u4")
    header_size, width, height, byte_order, bpl, ncolors = h[0], h[4], h[5], h[7], h[12], h[19]
    start = int(header_size + 12 * ncolors)
    px = np.frombuffer(raw[start:start + int(bpl) * int(height)], np.uint8).reshape(height, bpl)
    px = px[:, : 4 * width].reshape(height, width, 4)
    # LSBFirst (0): B, G, R, x in memory
    return px[..., [2, 1, 0]] if byte_order == 0 else px[..., [1, 2, 3]]


def same(a, b):
    """Two framebuffer copies of one resting GUI: at most 400 pixels differ (a blinking text
    cursor)."""
    return a.shape == b.shape and np.count_nonzero(np.any(a != b, axis=2)) <= 400


def shoot(work, steps, png, longest=False):
    """One GUI session: the events `steps`, then a rest. The GUI's rests (runs of at least three
    copies that are the same) are found; the last one (or the longest) becomes `png`."""
    # File > Save Screenshot first: it renders the view for certain (to a scratch file).
    script = events_file(os.path.join(work, "events.xml"),
                         steps + save_screenshot(os.path.join(work, "scratch.png")) + [rest()])
    home = paraview_home(os.path.join(work, "home"))
    fb = tempfile.mkdtemp(dir=work)
    display = ":%d" % (90 + os.getpid() % 50)
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "%dx%dx24" % SIZE, "-fbdir", fb, "-nolisten", "tcp"])
    time.sleep(2)
    env = dict(os.environ, HOME=home, DISPLAY=display)
    gui = subprocess.Popen([shutil.which("paraview"), "-dr", "--test-script=" + script, "--exit"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    frames = []
    while gui.poll() is None:
        time.sleep(0.4)
        try:
            frames.append(read_xwd(os.path.join(fb, "Xvfb_screen0")).copy())
        except (OSError, ValueError):
            pass
    xvfb.terminate()
    xvfb.wait()
    rests, run = [], 1
    for i in range(1, len(frames) + 1):
        if i < len(frames) and same(frames[i], frames[i - 1]):
            run += 1
            continue
        if run >= 3:
            rests.append((run, frames[i - 1]))
        run = 1
    if not rests:
        sys.exit("%s: the GUI never rested" % png)
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOImage import vtkPNGWriter

    img = max(rests, key=lambda r: r[0])[1] if longest else rests[-1][1]
    h, w, _ = img.shape
    vi = vtkImageData()
    vi.SetDimensions(w, h, 1)
    vi.GetPointData().SetScalars(numpy_to_vtk(np.ascontiguousarray(img[::-1]).reshape(-1, 3), deep=True))
    wr = vtkPNGWriter()
    wr.SetInputData(vi)
    wr.SetFileName(png)
    wr.Write()
    print("wrote", png, "(%d frames)" % len(frames))


def main():
    work = tempfile.mkdtemp(prefix="voxx_gui_")
    stack = os.path.join(work, "nuclei.tif")
    labels = make_stack(stack, (160, 128, 40), nuclei=14)
    open_stack = open_with_voxx(stack) + [
        ev(W + "/representationToolbar/displayRepresentation/comboBox", "activated", "Voxx Ray Cast")]
    maximum = [ev(DISPLAY + "/VoxxBlendMode/ComboBox", "activated", "Maximum")]
    segment = [ev(W + "/menubar/menuFilters/Alphabetical", "activate", "VoxxCMapSegmenter"),
               ev(PROPERTIES + "/MergeCriterion/ComboBox", "activated", "Intensity difference"),
               ev(PROPERTIES + "/Threshold/DoubleLineEdit0", "set_string", "400"),
               ev(PROPERTIES + "/MinimumRegionSize/LineEdit0", "set_string", "100"),
               ev(PANEL + "/Accept", "activate")]
    channel_maps = [ev(DISPLAY + "/VoxxChannelColoring/ComboBox", "activated", "Color map per channel"),
                    ev(DISPLAY + "/VoxxChannelLookupTables/EditChannel1", "activate")]
    convolve = [ev(W + "/menubar/menuFilters/Alphabetical", "activate", "VoxxConvolution"),
                ev(PANEL + "/Accept", "activate"),
                ev(W + "/representationToolbar/displayRepresentation/comboBox", "activated", "Voxx Ray Cast")]
    # The seed: the centre of the largest nucleus (index = world: spacing 1, origin 0).
    ids, counts = np.unique(labels[labels > 0], return_counts=True)
    zc, yc, xc = (c.mean() for c in np.nonzero(labels == ids[np.argmax(counts)]))
    handle = PROPERTIES + "/InteractiveHandle/worldPosition"
    # The segmenter's table took the right half of the layout and became the active view: a
    # click in the render view (now the layout's Frame.1) makes it active again.
    render_view = (W + "/centralwidget/MultiViewWidget/CoreWidget/qt_tabwidget_stackedwidget/"
                   "MultiViewWidget1/Container/Frame.1/CentralWidgetFrame/Viewport")
    select = [ev(render_view, "mousePress", "(0.5,0.5,1,1,0)"),
              ev(render_view, "mouseRelease", "(0.5,0.5,1,0,0)"),
              ev(W + "/menubar/menuFilters/Alphabetical", "activate", "VoxxRegionSelector"),
              ev(PROPERTIES + "/SelectionMode/ComboBox", "activated", "Seed point")]
    for axis, value in (("X", xc), ("Y", yc), ("Z", zc)):
        select += [ev(handle + axis, "set_string", "%.1f" % value), ev(handle + axis, "key", "16777220")]
    select += [ev(PANEL + "/Accept", "activate"),
              ev(W + "/representationToolbar/displayRepresentation/comboBox", "activated", "Voxx Ray Cast")]
    movie = [ev(W + "/menubar/menu_File", "activate", "actionFileSaveAnimation"),
             ev(W + "/SaveAnimationFileDialog", "filesSelected", os.path.join(work, "orbit.avi")),
             rest(), rest(),  # the longest rest of that session: the options dialog
             ev(W + "/SaveAnimationDialog/widget/OKButton", "activate")]
    out = os.environ.get("VOXX_GUI_SHOTS_DIR") or os.path.join(ROOT, "Documentation", "figures")
    shoot(work, open_stack, os.path.join(out, "gui_raycast_alpha.png"))
    shoot(work, open_stack + maximum, os.path.join(out, "gui_raycast_maximum.png"))
    shoot(work, open_stack + channel_maps, os.path.join(out, "gui_channel_maps.png"))
    shoot(work, open_stack + convolve + maximum, os.path.join(out, "gui_convolution.png"))
    shoot(work, open_stack + maximum + segment, os.path.join(out, "gui_segmenter.png"))
    shoot(work, open_stack + maximum + segment + select, os.path.join(out, "gui_region_selector.png"))
    shoot(work, open_stack + maximum + movie, os.path.join(out, "gui_save_animation.png"), longest=True)
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
