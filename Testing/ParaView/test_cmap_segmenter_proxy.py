"""pvpython: the "Voxx Topological Map Segmenter" and "Voxx Region Selector" proxies through
paraview.simple on a nuclei phantom: the region image equals scipy.ndimage.label's components
of the ground-truth labels, the region table's topology is what the scene implies (each nucleus
a ball enclosed by the background, whose cavities they are), the three output ports arrive, the
intensity criterion finds the nuclei, the selector keeps exactly one nucleus, and SplitTouching
finds more of crowded, touching nuclei (never more than were placed)."""
import numpy as np
from paraview import servermanager
from paraview.simple import LoadDistributedPlugin
from scipy import ndimage
from vtkmodules.util.numpy_support import vtk_to_numpy

LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
from paraview.simple import (VoxxTopologicalMapSegmenter, VoxxConvolution,  # noqa: E402
                             VoxxNucleiPhantom, VoxxRegionSelector)

ph = VoxxNucleiPhantom(Dimensions=[48, 40, 16], NumberOfChannels=1, NumberOfNuclei=5,
                       RadiusRange=[1.2, 1.8])
ph.UpdatePipeline()
img = servermanager.Fetch(ph)
nx, ny, nz = img.GetDimensions()
truth = vtk_to_numpy(img.GetPointData().GetArray("Labels")).reshape(nz, ny, nx)
nuclei = int(truth.max())
assert nuclei >= 3, nuclei

seg = VoxxTopologicalMapSegmenter(Input=ph)
assert seg.MergeCriterion == "Label equality", seg.MergeCriterion
assert seg.GenerateMapGeometry == 1
assert seg.Backend == "Auto", seg.Backend  # Auto / CPU / CUDA (advanced)
seg.InputArray = ["POINTS", "Labels"]
seg.UpdatePipeline()
out = servermanager.Fetch(seg, None, None, 0)
rid = vtk_to_numpy(out.GetPointData().GetArray("RegionId")).reshape(nz, ny, nx)
# The same partition as scipy's 6-connected components of each label.
expected_regions = 0
for value in np.unique(truth):
    lab, n = ndimage.label(truth == value)
    expected_regions += n
    for c in range(1, n + 1):
        ids = np.unique(rid[lab == c])
        assert len(ids) == 1, (value, c, ids)
assert len(np.unique(rid)) == expected_regions, (len(np.unique(rid)), expected_regions)

table = servermanager.Fetch(seg, None, None, 1)
assert table.IsA("vtkTable"), table.GetClassName()
assert table.GetNumberOfRows() == expected_regions
col = {table.GetColumnName(i): i for i in range(table.GetNumberOfColumns())}
for name in ("RegionId", "Label", "VoxelCount", "EulerCharacteristic", "Betti0", "Betti1",
             "Betti2", "ParentRegionId", "MeanIntensity", "SurfaceArea"):
    assert name in col, (name, list(col))
rows = {int(table.GetValue(r, col["RegionId"]).ToInt()): r for r in range(table.GetNumberOfRows())}
background = int(rid[0, 0, 0])
assert int(table.GetValue(rows[background], col["Label"]).ToInt()) == 0
for r, row in rows.items():
    if r == background:
        continue
    # A nucleus: a ball (chi 1, no tunnels or cavities), inside the background.
    assert int(table.GetValue(row, col["EulerCharacteristic"]).ToInt()) == 1
    assert int(table.GetValue(row, col["Betti1"]).ToInt()) == 0
    assert int(table.GetValue(row, col["Betti2"]).ToInt()) == 0
    assert int(table.GetValue(row, col["ParentRegionId"]).ToInt()) == background
    assert int(table.GetValue(row, col["VoxelCount"]).ToInt()) == int((rid == r).sum())
# The background's cavities, counted by scipy: 26-connected components of everything else
# that do not reach the image border.
others, n_others = ndimage.label(rid != background, structure=np.ones((3, 3, 3)))
border = set(np.unique(np.concatenate([others[0].ravel(), others[-1].ravel(), others[:, 0].ravel(),
                                       others[:, -1].ravel(), others[:, :, 0].ravel(),
                                       others[:, :, -1].ravel()])))
cavities = len([c for c in range(1, n_others + 1) if c not in border])
assert int(table.GetValue(rows[background], col["Betti2"]).ToInt()) == cavities
interior = [r for r in rows if r != background
            and int(table.GetValue(rows[r], col["TouchesBorder"]).ToInt()) == 0]

geometry = servermanager.Fetch(seg, None, None, 2)
assert geometry.IsA("vtkPolyData") and geometry.GetNumberOfPolys() > 0
assert geometry.GetCellData().GetArray("RegionIdA") is not None

# Intensity criterion on the smoothed intensities: nuclei + background, a few small regions
# merged away.
smooth = VoxxConvolution(Input=ph, StandardDeviation=[0.3, 0.3, 0.3])
smooth.InputArray = ["POINTS", "Intensity"]
seg2 = VoxxTopologicalMapSegmenter(Input=smooth, MergeCriterion="Intensity difference", Threshold=450,
                         MinimumRegionSize=8)
seg2.InputArray = ["POINTS", "Intensity"]
seg2.UpdatePipeline()
out2 = servermanager.Fetch(seg2, None, None, 0)
found = vtk_to_numpy(out2.GetPointData().GetArray("RegionId")).reshape(nz, ny, nx)
n_found = len(np.unique(found))
assert abs(n_found - expected_regions) <= 2, (n_found, expected_regions)

# The selector keeps one nucleus (by id) and crops to it.
target = interior[0] if interior else [r for r in rows if r != background][0]
sel = VoxxRegionSelector(Input=seg, RegionIds=[target], OutputMode="Crop", Margin=1)
sel.UpdatePipeline()
m = servermanager.Fetch(sel)
mask = vtk_to_numpy(m.GetPointData().GetArray("Mask"))
assert int(mask.sum()) == int((rid == target).sum())
assert m.GetNumberOfPoints() < nx * ny * nz

# SplitTouching through the proxy: crowded nuclei allowed to touch; merged pairs (regions that
# are no ellipsoid) are split, so more of the placed nuclei are found, never more than placed.
crowd = VoxxNucleiPhantom(Dimensions=[160, 160, 48], NumberOfChannels=1, NumberOfNuclei=20,
                          AllowTouching=1, Seed=7)
crowd_smooth = VoxxConvolution(Input=crowd)
crowd_smooth.InputArray = ["POINTS", "Intensity"]
counts = []
for split in (0, 1):
    s3 = VoxxTopologicalMapSegmenter(Input=crowd_smooth, MergeCriterion="Intensity difference",
                                     Threshold=400, MinimumRegionSize=100, SplitTouching=split)
    s3.InputArray = ["POINTS", "Intensity"]
    s3.UpdatePipeline()
    t3 = servermanager.Fetch(s3, None, None, 1)
    counts.append(t3.GetNumberOfRows() - 1)
    assert (t3.GetFieldData().GetArray("Splits") is not None) == bool(split)
    assert t3.GetColumnByName("EllipsoidFill") is not None
crowd_labels = vtk_to_numpy(servermanager.Fetch(crowd).GetPointData().GetArray("Labels"))
placed = len(np.unique(crowd_labels[crowd_labels > 0]))
print("SplitTouching: %d -> %d objects for %d nuclei" % (counts[0], counts[1], placed))
assert counts[0] < counts[1] <= placed, (counts, placed)
# PreserveTopology through the proxy: every nucleus is a cavity of the background, so with it
# no nucleus merges into the background; the refusals are counted in field data "Merges".
s4 = VoxxTopologicalMapSegmenter(Input=crowd_smooth, MergeCriterion="Intensity difference",
                                 Threshold=400, MinimumRegionSize=100, PreserveTopology=1)
s4.InputArray = ["POINTS", "Intensity"]
s4.UpdatePipeline()
t4 = servermanager.Fetch(s4, None, None, 1)
merges = t4.GetFieldData().GetArray("Merges")
assert merges is not None and merges.GetNumberOfTuples() == 7, merges
assert merges.GetValue(6) > 0, merges.GetValue(6)
assert t4.GetNumberOfRows() - 1 > counts[0], (t4.GetNumberOfRows(), counts)
print("PreserveTopology: %d regions (%d merges refused)" % (t4.GetNumberOfRows(), merges.GetValue(6)))
print("cmap segmenter proxy: %d regions, %d nuclei, background cavities %d" % (
    expected_regions, nuclei, cavities))
