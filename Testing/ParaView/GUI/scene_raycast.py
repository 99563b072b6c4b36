"""The scene of the GUI test, run both inside the `paraview` GUI (--script) and in pvpython:
a two-channel TIFF stack (written with tifffile) opened with the Voxx reader, shown with the
"Voxx Ray Cast" representation in Maximum mode with channel dyes, saved as a screenshot.

Arguments come through the environment: VOXX_GUI_STACK (the .tif), VOXX_GUI_OUT (the PNG),
VOXX_GUI_EXIT=1 to leave the GUI once done (the GUI has no other way to end a --script run).
"""
import os
import sys

from paraview.simple import (ColorBy, GetActiveViewOrCreate, LoadDistributedPlugin, Render,
                             ResetCamera, SaveScreenshot, Show)

LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
from paraview.simple import VoxxTIFFStackReader  # noqa: E402

status = 1
try:
    reader = VoxxTIFFStackReader(FileNames=[os.environ["VOXX_GUI_STACK"]])
    view = GetActiveViewOrCreate("RenderView")
    view.OrientationAxesVisibility = 0
    rep = Show(reader, view)
    rep.Representation = "Voxx Ray Cast"
    ColorBy(rep, ("POINTS", "Intensity"))
    rep.VoxxBlendMode = "Maximum"
    rep.VoxxChannelColoring = "Channel dyes"
    view.CameraPosition = [0, 0, 1]
    view.CameraFocalPoint = [0, 0, 0]
    view.CameraViewUp = [0, 1, 0]
    ResetCamera(view)
    Render(view)
    SaveScreenshot(os.environ["VOXX_GUI_OUT"], view, ImageResolution=[320, 240])
    status = 0
except Exception as e:  # reported, and the process still ends
    print("scene failed:", repr(e), file=sys.stderr)
finally:
    if os.environ.get("VOXX_GUI_EXIT") == "1":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
