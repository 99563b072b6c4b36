"""pvpython (under Xvfb): the "Voxx Ray Cast" representation.

- It is offered for image data, its properties exist with their documented defaults, and the
  render view really uses vtkVoxxRayCastMapper (its ray statistics move).
- Alpha blending agrees with ParaView's own "Volume" representation (vtkSmartVolumeMapper, on
  Mesa here) on the same scene, colour map and opacity: a different renderer as the reference.
- Maximum agrees with numpy's column maximum: parallel projection down z of a volume whose
  columns are constant across 4x4 pixel blocks, grey colour map; centre pixels of each block
  compared.
- The three blend modes give different images; channel dyes colour a two-channel stack by
  channel; cropping hides the cropped half.
- Color map per channel: each component through its own ParaView colour map and opacity; with
  Maximum down z each pixel equals the sum of the two channels' colours at their column maxima
  (numpy); editing one channel's map changes only that channel's colour; a channel without a
  map falls back to its dye.
- SaveAnimation of a camera orbit writes its frames (PNG series), each different.
"""
import glob
import os
import sys

import numpy as np
from paraview.simple import (CameraKeyFrame, ColorBy, GetAnimationScene, GetCameraTrack,
                             GetColorTransferFunction, GetOpacityTransferFunction,
                             LoadDistributedPlugin, Render, SaveAnimation, SaveScreenshot, Show)

LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pv_testing  # noqa: E402
from pv_testing import producer, read_png  # noqa: E402

OUT = os.path.join(os.environ.get("VOXX_TEST_TMP", "/tmp"), "pv_raycast_rep")
os.makedirs(OUT, exist_ok=True)
W = 256


def view():
    return pv_testing.view(W)


def down_z(v):
    """Parallel camera down -z over a 64 x 64 volume, its voxels filling the view (4 x 4 pixels
    a voxel column)."""
    v.CameraParallelProjection = 1
    v.CameraPosition = [31.5, 31.5, 100]
    v.CameraFocalPoint = [31.5, 31.5, 4]
    v.CameraViewUp = [0, 1, 0]
    v.CameraParallelScale = 32


def show_voxx(src, v, *color):
    """Shows `src` in `v` as Voxx Ray Cast coloured by ("POINTS", array[, component])."""
    r = Show(src, v)
    r.Representation = "Voxx Ray Cast"
    ColorBy(r, ("POINTS",) + color)
    return r


def block_errors(img, want):
    """Worst |pixel - expected| over the 16 x 16 block centres (4 x 4 pixels each) of a down_z
    image, per channel of `img` (rows, columns, channels); want(by, bx) gives the expected
    values of those channels."""
    worst = 0.0
    for by in range(16):
        for bx in range(16):
            py, px = W - 1 - (16 * by + 8), 16 * bx + 8  # image rows run down, y up
            got = img[py - 2:py + 2, px - 2:px + 2].reshape(-1, img.shape[2]).mean(0)
            worst = max(worst, np.abs(got - np.asarray(want(by, bx))).max())
    return worst


def shot(v, name):
    p = os.path.join(OUT, name + ".png")
    Render(v)
    SaveScreenshot(p, v, ImageResolution=[W, W])
    return read_png(p)


def grey_maps(name, lo, hi, opacity=1.0, flat=False):
    """A black-to-white colour map; opacity a ramp to `opacity`, or constant when flat."""
    lut = GetColorTransferFunction(name)
    lut.RGBPoints = [lo, 0, 0, 0, hi, 1, 1, 1]
    lut.ColorSpace = "RGB"
    pwf = GetOpacityTransferFunction(name)
    pwf.Points = [lo, opacity if flat else 0, 0.5, 0, hi, opacity, 0.5, 0]
    return lut, pwf


rng = np.random.default_rng(3)

# ---- 1. Offered, defaults, and our mapper really renders -------------------------------------
blob = np.zeros((24, 32, 32), np.float32)
z, y, x = np.mgrid[0:24, 0:32, 0:32]
blob += 1000 * np.exp(-((x - 16) ** 2 + (y - 16) ** 2 + (z - 12) ** 2) / 60.0)
src = producer(blob)
v = view()
rep = Show(src, v)
types = rep.GetProperty("Representation").Available
assert "Voxx Ray Cast" in types, types
rep.Representation = "Voxx Ray Cast"
v.ResetCamera()
# Before any colour array is chosen: the active scalars, drawn with a dye (not an empty view).
uncoloured = shot(v, "no_color_array")
assert (uncoloured.sum(axis=2) > 30).mean() > 0.02, (uncoloured.sum(axis=2) > 30).mean()
ColorBy(rep, ("POINTS", "values"))
grey_maps("values", 0, 1000, 0.3)
assert rep.VoxxBlendMode == "Alpha" and rep.VoxxSampleDistance == 0
assert rep.VoxxEarlyTermination == 0.99 and rep.VoxxEmptySpaceSkipping == 1
assert rep.VoxxEmptySpaceBlockSize == 'Automatic', rep.VoxxEmptySpaceBlockSize
assert rep.GetProperty('VoxxEmptySpaceBlockSize').GetData() == 'Automatic'
assert rep.VoxxChannelColoring == "Auto" and rep.VoxxThreads == 0
v.ResetCamera()
alpha = shot(v, "alpha")
import voxx  # noqa: E402,F401  (so that the mapper comes back as its own class)
mapper = rep.GetClientSideObject().GetActiveRepresentation().GetActor().GetMapper()
assert mapper.GetClassName() == "vtkVoxxRayCastMapper"
assert mapper.GetLastRayCount() > 0 and mapper.GetLastSampleCount() > 0
assert alpha.max() > 50, alpha.max()
# The backend and the GPU's interpolation: the properties reach the mapper (the interpolation
# decides nothing on the CPU).
assert rep.VoxxBackend == "Auto" and mapper.GetBackendAsString() == "Auto", rep.VoxxBackend
rep.VoxxBackend = "CPU"
assert mapper.GetBackendAsString() == "CPU", mapper.GetBackendAsString()
rep.VoxxBackend = "Auto"
assert rep.VoxxCUDAFiltering == "Float" and mapper.GetCUDAFilteringAsString() == "Float"  # the defaults
rep.VoxxCUDAFiltering = "Exact"
assert mapper.GetCUDAFilteringAsString() == "Exact", mapper.GetCUDAFilteringAsString()
rep.VoxxCUDAFiltering = "Float"

# ---- 2. Alpha against ParaView's own Volume representation ------------------------------------
rep.Representation = "Volume"
ref = shot(v, "alpha_paraview_volume")
rep.Representation = "Voxx Ray Cast"
diff = np.abs(alpha - ref)
inside = (ref.sum(axis=2) > 15) | (alpha.sum(axis=2) > 15)
mean_diff = diff[inside].mean()
print("alpha vs ParaView Volume: mean |diff| %.2f / 255 over %d pixels, max %d" %
      (mean_diff, inside.sum(), diff.max()))
assert inside.sum() > 2000
assert mean_diff < 6, mean_diff

# ---- 3. Maximum against numpy's column maximum -----------------------------------------------
# (VTK's maximum-intensity blending shows colour(max) x opacity(max); opacity is 1 here.)
# 64 x 64 columns, 4 x 4 blocks of equal columns; parallel camera down -z with the 64 voxels
# filling the 256-pixel view, so each block covers 16 x 16 pixels.
cols = rng.uniform(0, 1000, (16, 16))
vol = np.zeros((9, 64, 64), np.float32)
depth = rng.integers(0, 9, (16, 16))
for by in range(16):
    for bx in range(16):
        vol[depth[by, bx], 4 * by:4 * by + 4, 4 * bx:4 * bx + 4] = cols[by, bx]
src2 = producer(vol, name="mip")
v2 = view()
r2 = show_voxx(src2, v2, "mip")
grey_maps("mip", 0, 1000, flat=True)  # opaque: a pixel shows the colour of its maximum
r2.VoxxBlendMode = "Maximum"
down_z(v2)
mip = shot(v2, "maximum_columns")
worst = block_errors(mip[..., :1], lambda by, bx: (255 * cols[by, bx] / 1000,))
print("maximum vs numpy column max: worst block centre %.2f / 255" % worst)
assert worst <= 3, worst

# ---- 4. Blend modes differ; dyes; cropping ----------------------------------------------------
rep.VoxxBlendMode = "Maximum"
mx = shot(v, "maximum")
rep.VoxxBlendMode = "Mean"
mean = shot(v, "mean")
# The mean over a range reaches the mapper and changes the image (values 500-1000 only: brighter).
assert list(rep.VoxxMeanRange) == [-1e38, 1e38], list(rep.VoxxMeanRange)
rep.VoxxMeanRange = [500, 1000]
mean_range = shot(v, "mean_range")
assert list(mapper.GetAverageIPScalarRange()) == [500, 1000], mapper.GetAverageIPScalarRange()
assert np.abs(mean_range - mean).mean() > 0.5
rep.VoxxMeanRange = [-1e38, 1e38]
rep.VoxxBlendMode = "Alpha"
for a, b, what in ((alpha, mx, "alpha/maximum"), (mx, mean, "maximum/mean"),
                   (alpha, mean, "alpha/mean")):
    assert np.abs(a - b).mean() > 0.5, what

two = np.zeros((24, 32, 32, 2), np.float32)
two[..., 0] = blob
two[:, :, 16:, 0] = 0  # channel 0 only on the left half, channel 1 only on the right
two[:, :, 16:, 1] = blob[:, :, 16:]
src3 = producer(two, name="channels")
v3 = view()
r3 = show_voxx(src3, v3, "channels", "Magnitude")
r3.VoxxBlendMode = "Maximum"
v3.ResetCamera()
dyes = shot(v3, "dyes")
left, right = dyes[:, : W // 2].reshape(-1, 3), dyes[:, W // 2:].reshape(-1, 3)
left, right = left[left.sum(1) > 60].mean(0), right[right.sum(1) > 60].mean(0)
print("dye colours: left (channel 0) %s, right (channel 1) %s" % (left.round(), right.round()))
assert np.abs(left / left.sum() - right / right.sum()).sum() > 0.3, (left, right)
r3.VoxxChannelColoring = "Color map"
cmap = shot(v3, "dyes_off")
assert np.abs(cmap - dyes).mean() > 1

# ---- 4b. One colour map per channel -----------------------------------------------------------
# Maximum: colour = sum over channels of opacity_c(m_c) rgb_c(m_c), divided by the summed
# opacity when that exceeds 1 (RayCaster.md). Opacity 1, channel 0 a black-to-red ramp, channel 1
# black-to-blue: pixel (R, G, B) = (m0, 0, m1) / 1000 / 2.
cols2 = rng.uniform(0, 1000, (2, 16, 16))
vol2 = np.zeros((9, 64, 64, 2), np.float32)
for ch in range(2):
    depth2 = rng.integers(0, 9, (16, 16))
    for by in range(16):
        for bx in range(16):
            vol2[depth2[by, bx], 4 * by:4 * by + 4, 4 * bx:4 * bx + 4, ch] = cols2[ch, by, bx]
src4 = producer(vol2, name="chan2")
v4 = view()
r4 = show_voxx(src4, v4, "chan2", "Magnitude")
r4.VoxxBlendMode = "Maximum"
r4.VoxxChannelColoring = "Color map per channel"
channel_luts = []
for ch, rgb in enumerate(([1, 0, 0], [0, 0, 1])):
    lut, _ = grey_maps("chan2 channel %d" % ch, 0, 1000, flat=True)
    lut.RGBPoints = [0, 0, 0, 0, 1000] + rgb
    channel_luts.append(lut)
r4.VoxxChannelLookupTables = channel_luts
down_z(v4)


per_channel = shot(v4, "per_channel_maps")
worst = block_errors(per_channel, lambda by, bx: (127.5 * cols2[0, by, bx] / 1000, 0,
                                                  127.5 * cols2[1, by, bx] / 1000))
print("per-channel maps (red, blue) vs numpy column maxima: worst %.2f / 255" % worst)
assert worst <= 3, worst
channel_luts[1].RGBPoints = [0, 0, 0, 0, 1000, 0, 1, 0]  # edit channel 1's map: now green
edited = shot(v4, "per_channel_maps_edited")
worst = block_errors(edited, lambda by, bx: (127.5 * cols2[0, by, bx] / 1000,
                                             127.5 * cols2[1, by, bx] / 1000, 0))
print("after editing channel 1's map to green: worst %.2f / 255" % worst)
assert worst <= 3, worst
r4.VoxxChannelLookupTables = channel_luts[:1]  # channel 1 without a map: its dye
dyed = shot(v4, "per_channel_maps_dye")
assert np.abs(dyed - edited).mean() > 1
assert dyed[..., 1].mean() < 0.5 * edited[..., 1].mean()  # channel 1 is no longer green

# Cropping planes = CroppingOrigin + data bounds x CroppingScale: x from 0 to 15.5 (the left
# half), y and z whole; the default region is the one between the planes.
rep.UseCropping = 1
rep.CroppingOrigin = [0, 0, 0]
rep.CroppingScale = [0.5, 1, 1]
cropped = shot(v, "cropped")
rep.UseCropping = 0
right_before = alpha[:, W // 2 + 10:].sum()
right_after = cropped[:, W // 2 + 10:].sum()
left_after = cropped[:, : W // 2 - 10].sum()
print("cropping: right half %.0f -> %.0f, left half %.0f of %.0f" % (
    right_before, right_after, left_after, alpha[:, : W // 2 - 10].sum()))
assert right_after < 0.2 * right_before and left_after > 0.3 * alpha[:, : W // 2 - 10].sum()

# ---- 5. A camera orbit saved with SaveAnimation -----------------------------------------------
scene = GetAnimationScene()
scene.NumberOfFrames = 6
cue = GetCameraTrack(view=v)
c = np.array(v.CameraFocalPoint)
radius = np.linalg.norm(np.array(v.CameraPosition) - c)
ring = []
for t in np.linspace(0, 2 * np.pi, 12, endpoint=False):
    ring += list(c + radius * np.array([np.sin(t), 0, np.cos(t)]))
k0 = CameraKeyFrame()
k0.Position = ring[:3]
k0.FocalPoint = list(c)
k0.ViewUp = [0, 1, 0]
k0.PositionPathPoints = ring
k0.FocalPathPoints = list(c)
k0.ClosedPositionPath = 1
k1 = CameraKeyFrame()
k1.KeyTime = 1.0
k1.Position = ring[:3]
k1.FocalPoint = list(c)
k1.ViewUp = [0, 1, 0]
cue.Mode = "Path-based"
cue.KeyFrames = [k0, k1]
for f in glob.glob(os.path.join(OUT, "orbit.*.png")):
    os.remove(f)
SaveAnimation(os.path.join(OUT, "orbit.png"), v, ImageResolution=[W, W], FrameWindow=[0, 5])
frames = sorted(glob.glob(os.path.join(OUT, "orbit.*.png")))
assert len(frames) == 6, frames
imgs = [read_png(f) for f in frames]
for i in range(1, 6):
    assert imgs[i].max() > 50, frames[i]
    assert np.abs(imgs[i] - imgs[i - 1]).mean() > 0.2, (frames[i - 1], frames[i])
print("ok")
