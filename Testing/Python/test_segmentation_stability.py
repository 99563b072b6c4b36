"""Stability study, segmentation: the merge threshold against the noise.

A nuclei phantom at SNR about 5 (vtkVoxxPhantomSource: 10 nuclei, 128x128x32, ground truth
known), smoothed with a Gaussian of one voxel, segmented by intensity difference with a minimum
region size of 100 voxels, for thresholds 100 ... 500. The reference is the phantom's own
placement (the number of nuclei it placed), not the segmenter. Below the noise the bins fragment
the image: many specks are merged away by size and the count explodes; the segmenter detects
that side (more size merges than regions found) and warns.

Pinned: thresholds >= 400: no warning and the nuclei counted within 30 %; thresholds <= 200: the
count more than doubles and the filter warns, naming the threshold.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import finish_study  # noqa: E402

from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow  # noqa: E402

from voxx import vtkVoxxCMapSegmenter, vtkVoxxConvolution, vtkVoxxPhantomSource  # noqa: E402

p = vtkVoxxPhantomSource()
p.SetDimensions(128, 128, 32)
p.SetSpacing(0.2, 0.2, 0.5)
p.SetNumberOfNuclei(10)
p.SetNumberOfChannels(1)
p.SetPeakIntensity(1000)
p.SetBackground(10)
p.SetReadNoise(2)
p.SetPeakPhotons(4.04)  # SNR about 5 at the nuclei's peak (the map benchmark's setting)
p.Update()
placed = p.GetNumberOfPlacedNuclei()
assert placed == 10, placed
smooth = vtkVoxxConvolution()
smooth.SetInputConnection(p.GetOutputPort())
smooth.SetStandardDeviation(0.2, 0.2, 0.5)  # one voxel
log = vtkStringOutputWindow()
vtkOutputWindow.SetInstance(log)
failures, rows = [], []
print("threshold | regions (nuclei + background) | count error | size merges | warned")
for t in (100, 200, 300, 400, 500):
    before = log.GetOutput()
    s = vtkVoxxCMapSegmenter()
    s.SetInputConnection(smooth.GetOutputPort())
    s.SetMergeCriterionToIntensityDifference()
    s.SetThreshold(t)
    s.SetMinimumRegionSize(100)
    s.Update()
    text = log.GetOutput()[len(before):]
    warned = "looks inside the noise" in text and ("Threshold %d" % t) in text
    m = s.GetRegionTable().GetFieldData().GetArray("Merges")
    size_merges = int(m.GetValue(2))
    found = s.GetNumberOfRegions() - 1  # less the background
    err = abs(found - placed) / placed
    rows.append({"threshold": t, "regions": s.GetNumberOfRegions(), "count_error": err,
                 "size_merges": size_merges, "warned": warned})
    print("%4d | %d | %.2f | %d | %s" % (t, s.GetNumberOfRegions(), err, size_merges, warned))
    if t >= 400 and (warned or err > 0.3):
        failures.append("threshold %d (good side): warned %s, count error %.2f" % (t, warned, err))
    if t <= 200 and (not warned or found < 2 * placed):
        failures.append("threshold %d (bad side): warned %s, %d objects for %d nuclei" % (t, warned, found, placed))
vtkOutputWindow.SetInstance(None)
finish_study("stability_segmentation_threshold.json",
             {"study": "segmentation threshold against the noise", "nuclei": placed, "rows": rows}, failures)
