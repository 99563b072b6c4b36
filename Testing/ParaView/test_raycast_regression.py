"""pvpython regression images of the "Voxx Ray Cast" representation (vtkmodules.test.Testing's
image comparison against Testing/Data/Baseline/pv_*.png): Alpha, Maximum and Mean on one
channel, channel dyes and one colour map per channel on two, and cropping.

These baselines guard against unintended change; they were made by this code once its
accuracy was established against independent references (test_raycast_representation.py:
ParaView's own Volume representation, numpy column maxima, per-channel colours). To remake
them after an intended change: VOXX_WRITE_BASELINES=1 (writes Testing/Data/Baseline/pv_*.png),
then look at them.

The scenes are analytic (Gaussian blobs, no random numbers), the camera fixed.
"""
import os
import shutil

import sys

import numpy as np
from paraview.simple import (ColorBy, GetColorTransferFunction, GetOpacityTransferFunction,
                             LoadDistributedPlugin, Render, SaveScreenshot, Show)
from vtkmodules.test import Testing
from vtkmodules.vtkIOImage import vtkPNGReader

LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pv_testing  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
BASELINES = os.path.normpath(os.path.join(HERE, "..", "Data", "Baseline"))
OUT = os.path.join(os.environ.get("VOXX_TEST_TMP", "/tmp"), "pv_raycast_regression")
os.makedirs(OUT, exist_ok=True)
Testing.VTK_TEMP_DIR = OUT
W = 200


def blobs(shape, centres, widths):
    z, y, x = np.mgrid[0:shape[0], 0:shape[1], 0:shape[2]].astype(np.float64)
    v = np.zeros(shape)
    for (cz, cy, cx), s in zip(centres, widths):
        v += np.exp(-((x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2) / (2 * s * s))
    return (1000 * v).astype(np.float32)


def producer(a, name):
    return pv_testing.producer(a, spacing=(1, 1, 1.5), name=name)  # anisotropic, as stacks are


def view():
    return pv_testing.view(W)


def place_camera(v):
    """A fixed perspective camera (after Show, which resets the camera)."""
    v.CameraPosition = [72, -22, 50]
    v.CameraFocalPoint = [23.5, 19.5, 17.25]
    v.CameraViewUp = [0, 0, 1]
    v.CameraViewAngle = 30


def maps(name, rgb_high, opacity, high=1000.0):
    lut = GetColorTransferFunction(name)
    lut.RGBPoints = [0, 0, 0, 0, high / 2, 0.5 * rgb_high[0], 0.5 * rgb_high[1], 0.5 * rgb_high[2],
                     high] + list(rgb_high)
    lut.ColorSpace = "RGB"
    pwf = GetOpacityTransferFunction(name)
    pwf.Points = [0, 0, 0.5, 0, high / 10, 0, 0.5, 0, high, opacity, 0.5, 0]
    return lut


failures = []


def check(v, name):
    png = os.path.join(OUT, name + ".png")
    Render(v)
    SaveScreenshot(png, v, ImageResolution=[W, W])
    baseline = os.path.join(BASELINES, name + ".png")
    if os.environ.get("VOXX_WRITE_BASELINES"):
        shutil.copyfile(png, baseline)
        print("wrote", baseline)
        return
    reader = vtkPNGReader()
    reader.SetFileName(png)
    try:
        Testing.compareImageWithSavedImage(reader, baseline, threshold=5)
        print("%s: matches its baseline" % name)
    except RuntimeError as e:
        failures.append("%s: %s" % (name, e))


one = blobs((24, 40, 48), [(8, 14, 14), (14, 26, 30), (16, 12, 36)], [3, 5, 2.5])
v1 = view()
r1 = Show(producer(one, "one"), v1)
r1.Representation = "Voxx Ray Cast"
place_camera(v1)
ColorBy(r1, ("POINTS", "one"))
maps("one", [1, 0.9, 0.6], 0.6)
for mode, name in (("Alpha", "pv_alpha"), ("Maximum", "pv_maximum")):
    r1.VoxxBlendMode = mode
    check(v1, name)
r1.VoxxBlendMode = "Mean"  # the mean along a ray is low: a map over 0-150
maps("one", [1, 0.9, 0.6], 1.0, high=150.0)
check(v1, "pv_mean")
maps("one", [1, 0.9, 0.6], 0.6)
r1.VoxxBlendMode = "Alpha"
r1.UseCropping = 1
r1.CroppingOrigin = [0, 0, 0]
r1.CroppingScale = [0.6, 1, 1]
check(v1, "pv_cropping")
r1.UseCropping = 0

two = np.stack([one, blobs((24, 40, 48), [(12, 24, 12), (10, 10, 28)], [4, 3])], axis=-1)
v2 = view()
r2 = Show(producer(two, "two"), v2)
r2.Representation = "Voxx Ray Cast"
place_camera(v2)
ColorBy(r2, ("POINTS", "two", "Magnitude"))
r2.VoxxBlendMode = "Maximum"
check(v2, "pv_two_channel_dyes")
r2.VoxxBlendMode = "Alpha"
r2.VoxxChannelColoring = "Color map per channel"
r2.VoxxChannelLookupTables = [maps("two channel 0", [1, 0.2, 0.1], 0.5),
                              maps("two channel 1", [0.1, 0.5, 1], 0.5)]
check(v2, "pv_channel_maps")

assert not failures, "\n".join(failures)
print("ok")
