"""pvpython example: a synthetic two-channel nuclei stack, smoothed with Voxx Convolution,
rendered with the "Voxx Ray Cast" representation (maximum intensity, one dye per channel), saved
as a screenshot and as a short orbit movie (PNG frames, plus AVI through VTK's FFmpeg writer).

    source build/env.sh
    pvpython --force-offscreen-rendering Documentation/examples/pvpython_raycast.py OUT_DIR

The test suite runs it (Testing/Python/test_examples.py).
"""
import math
import os
import sys

from paraview.simple import (CameraKeyFrame, ColorBy, CreateRenderView, GetAnimationScene,
                             GetCameraTrack, LoadDistributedPlugin, Render, SaveAnimation,
                             SaveScreenshot, Show)

LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
from paraview.simple import VoxxConvolution, VoxxNucleiPhantom  # noqa: E402

out = sys.argv[1] if len(sys.argv) > 1 else "voxx_example"
os.makedirs(out, exist_ok=True)

stack = VoxxNucleiPhantom(Dimensions=[128, 128, 40], NumberOfChannels=2, NumberOfNuclei=10)
smooth = VoxxConvolution(Input=stack, KernelType="Gaussian",
                         StandardDeviation=[0.2, 0.2, 0.5])  # one voxel, in micrometres

view = CreateRenderView()
view.ViewSize = [480, 360]
view.OrientationAxesVisibility = 0
rep = Show(smooth, view)
rep.Representation = "Voxx Ray Cast"
ColorBy(rep, ("POINTS", "Intensity"))  # volume rendering needs a colour array
rep.VoxxBlendMode = "Maximum"           # Alpha, Maximum or Mean
rep.VoxxChannelColoring = "Channel dyes"
view.ResetCamera()
view.CameraPosition = [12.8, -30, 40]
view.CameraViewUp = [0, 0, 1]
view.ResetCamera()
Render(view)
SaveScreenshot(os.path.join(out, "nuclei_maximum.png"), view, ImageResolution=[480, 360])

# An orbit: the camera goes round the stack once over the animation.
focal = view.CameraFocalPoint
pos = view.CameraPosition
r = math.hypot(pos[0] - focal[0], pos[1] - focal[1])
ring = []
for i in range(24):
    t = 2 * math.pi * i / 24
    ring += [focal[0] + r * math.cos(t), focal[1] + r * math.sin(t), pos[2]]
k0, k1 = CameraKeyFrame(), CameraKeyFrame()
for k in (k0, k1):
    k.Position = ring[:3]
    k.FocalPoint = list(focal)
    k.ViewUp = [0, 0, 1]
k0.PositionPathPoints = ring
k0.FocalPathPoints = list(focal)
k0.ClosedPositionPath = 1
k1.KeyTime = 1.0
track = GetCameraTrack(view=view)
track.Mode = "Path-based"
track.KeyFrames = [k0, k1]
scene = GetAnimationScene()
scene.NumberOfFrames = 12
SaveAnimation(os.path.join(out, "orbit.png"), view, ImageResolution=[480, 360])
try:
    SaveAnimation(os.path.join(out, "orbit.avi"), view, ImageResolution=[480, 360], FrameRate=12)
except Exception as e:  # a ParaView without FFmpeg: the PNG frames are there
    print("no AVI:", e)
print("wrote", out)
