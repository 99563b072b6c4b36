"""Stability study, segmentation: objects in contact.

Merging regions by mean intensity (vtkVoxxCMapSegmenter, IntensityDifference) cannot separate
two nuclei that touch: nothing dimmer lies between them. This study crowds more and more nuclei
(vtkVoxxPhantomSource with AllowTouching: 10 ... 40 in 160 x 160 x 48 voxels, SNR about 10,
Gaussian of one voxel, threshold 400, regions of at least 100 voxels) and compares every region
with the phantom's own labels (the reference): a region that holds at least a fifth of two or
more nuclei is a merge.

The segmenter cannot undo such merges but can tell them: a merged region is no ellipsoid. Its
table's EllipsoidFill (volume over that of the moment ellipsoid; 1 for an ellipsoid, 0.82 for
two equal touching balls) and a warning when regions inside the image fill less than 90 %.

Pinned: the count error grows with crowding (the failure, measured); every region that holds
one nucleus fills at least 0.9 (no false alarm); at least 3 in 4 merges fill less (detected);
the warning appears exactly when such a region exists. With SplitTouching (split at the necks of
the distance transform) the count error falls at every crowding where merges were flagged, and
no scene gets more objects than nuclei (nothing over-split).
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from voxx_testing import finish_study  # noqa: E402

from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow  # noqa: E402

from voxx import vtkVoxxCMapSegmenter, vtkVoxxConvolution, vtkVoxxPhantomSource  # noqa: E402

log = vtkStringOutputWindow()
vtkOutputWindow.SetInstance(log)
rows, failures = [], []
singles_fill, merged_fill = [], []
print("nuclei | placed | regions found | count error | merged regions | flagged merges | flagged singles | warned"
      " | with SplitTouching: regions, count error")
for nuclei in (10, 20, 30, 40):
    p = vtkVoxxPhantomSource()
    p.SetDimensions(160, 160, 48)
    p.SetNumberOfNuclei(nuclei)
    p.SetNumberOfChannels(1)
    p.SetAllowTouching(True)
    p.SetSeed(7)
    p.Update()
    placed = p.GetNumberOfPlacedNuclei()
    smooth = vtkVoxxConvolution()
    smooth.SetInputConnection(p.GetOutputPort())
    sp = p.GetOutput().GetSpacing()
    smooth.SetStandardDeviation(*sp)  # one voxel
    before = log.GetOutput()
    s = vtkVoxxCMapSegmenter()
    s.SetInputConnection(smooth.GetOutputPort())
    s.SetMergeCriterionToIntensityDifference()
    s.SetThreshold(400)
    s.SetMinimumRegionSize(100)
    s.Update()
    warned = "moment ellipsoid" in log.GetOutput()[len(before):]

    img = p.GetOutput()
    nx, ny, nz = img.GetDimensions()
    truth = vtk_to_numpy(img.GetPointData().GetArray("Labels")).reshape(nz, ny, nx)
    rid = vtk_to_numpy(s.GetOutput().GetPointData().GetArray("RegionId")).reshape(nz, ny, nx)
    table = s.GetRegionTable()
    col = {n: vtk_to_numpy(table.GetColumnByName(n)) for n in
           ("RegionId", "EllipsoidFill", "TouchesBorder", "Betti2", "VoxelCount")}
    label_size = np.bincount(truth.ravel())
    merged = flagged_merges = flagged_singles = considered = 0
    for i, r in enumerate(col["RegionId"]):
        if col["TouchesBorder"][i] or col["Betti2"][i] > 0 or col["VoxelCount"][i] < 64:
            continue  # the background, cut regions, regions with cavities: no shape to expect
        considered += 1
        inside = truth[rid == r]
        counts = np.bincount(inside[inside > 0], minlength=len(label_size))
        held = int((counts > 0.2 * np.maximum(label_size, 1))[1:].sum())
        fill = float(col["EllipsoidFill"][i])
        if held >= 2:
            merged += 1
            merged_fill.append(fill)
            flagged_merges += fill < 0.9
        elif held == 1:
            singles_fill.append(fill)
            flagged_singles += fill < 0.9
    found = s.GetNumberOfRegions() - 1  # less the background
    err = abs(found - placed) / placed
    s.SetSplitTouching(True)
    s.Update()
    found_split = s.GetNumberOfRegions() - 1
    err_split = abs(found_split - placed) / placed
    s.SetSplitTouching(False)
    rows.append({"nuclei": nuclei, "placed": placed, "regions": found, "count_error": err,
                 "regions_split": found_split, "count_error_split": err_split,
                 "considered": considered, "merged": merged, "flagged_merges": int(flagged_merges),
                 "flagged_singles": int(flagged_singles), "warned": warned})
    print("%d | %d | %d | %.2f | %d | %d | %d | %s | %d, %.2f" % (nuclei, placed, found, err, merged,
                                                                flagged_merges, flagged_singles, warned,
                                                                found_split, err_split))
    if found_split > placed:
        failures.append("%d nuclei: SplitTouching made %d objects (over-split)" % (nuclei, found_split))
    if flagged_merges and not err_split < err:
        failures.append("%d nuclei: SplitTouching left the count error at %.2f (was %.2f)" % (nuclei, err_split, err))
    if flagged_singles:
        failures.append("%d nuclei: %d single nuclei flagged" % (nuclei, flagged_singles))
    if warned != bool(flagged_merges + flagged_singles):
        failures.append("%d nuclei: warned %s with %d flagged" % (nuclei, warned, flagged_merges + flagged_singles))
vtkOutputWindow.SetInstance(None)
total_merged = sum(r["merged"] for r in rows)
total_flagged = sum(r["flagged_merges"] for r in rows)
print("single nuclei: fill %.3f ... %.3f (%d); merges: fill %.3f ... %.3f, %d of %d below 0.9"
      % (min(singles_fill), max(singles_fill), len(singles_fill), min(merged_fill), max(merged_fill),
         total_flagged, total_merged))
if total_merged < 5:
    failures.append("only %d merges: the study does not crowd the nuclei enough" % total_merged)
if total_flagged < 0.75 * total_merged:
    failures.append("%d of %d merges detected (want at least 3 in 4)" % (total_flagged, total_merged))
if not rows[-1]["count_error"] > rows[0]["count_error"]:
    failures.append("crowding did not raise the count error: %s" % [r["count_error"] for r in rows])
finish_study("stability_segmentation_touching.json",
             {"study": "segmentation of nuclei in contact", "rows": rows,
              "single_fill": sorted(singles_fill), "merged_fill": sorted(merged_fill)}, failures)
