"""The topological-map segmenter against scipy.ndimage, a different library: on random and
structured label volumes, RegionId is the same partition as scipy's 6-connected components of
each label, and every region's Euler characteristic and cavity count agree with numpy/scipy
computations written here (chi by counting cells of the (6,26) complex with numpy; cavities as
26-connected components of the complement, by scipy, that do not reach the border)."""
import numpy as np
from scipy import ndimage
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkImageData

from voxx import vtkVoxxCMapSegmenter

rng = np.random.default_rng(20261214)


def segment(labels):
    nz, ny, nx = labels.shape
    img = vtkImageData()
    img.SetDimensions(nx, ny, nz)
    a = numpy_to_vtk(labels.ravel(), deep=1)
    a.SetName("labels")
    img.GetPointData().SetScalars(a)
    seg = vtkVoxxCMapSegmenter()
    seg.SetInputData(img)
    seg.SetGenerateMapGeometry(False)
    seg.Update()
    rid = vtk_to_numpy(seg.GetOutput().GetPointData().GetArray("RegionId")).reshape(labels.shape)
    t = seg.GetRegionTable()
    cols = {t.GetColumnName(i): i for i in range(t.GetNumberOfColumns())}
    table = {name: np.array([t.GetValue(r, c).ToDouble() for r in range(t.GetNumberOfRows())])
             for name, c in cols.items() if name != "AdjacentRegions"}
    return rid, table


def chi(mask):
    m = mask.astype(np.int64)
    v = m.sum()
    e = sum((m[s1] & m[s2]).sum() for s1, s2 in [
        ((slice(None), slice(None), slice(1, None)), (slice(None), slice(None), slice(None, -1))),
        ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
        ((slice(1, None),), (slice(None, -1),))])
    def sq(ax1, ax2):
        a = m
        s = [slice(None)] * 3
        parts = []
        for d1 in (0, 1):
            for d2 in (0, 1):
                s2 = list(s)
                s2[ax1] = slice(d1, a.shape[ax1] - 1 + d1)
                s2[ax2] = slice(d2, a.shape[ax2] - 1 + d2)
                parts.append(a[tuple(s2)])
        return np.logical_and.reduce(parts).sum()
    f = sq(0, 1) + sq(0, 2) + sq(1, 2)
    parts = [m[dz:m.shape[0] - 1 + dz, dy:m.shape[1] - 1 + dy, dx:m.shape[2] - 1 + dx]
             for dz in (0, 1) for dy in (0, 1) for dx in (0, 1)]
    c = np.logical_and.reduce(parts).sum()
    return int(v - e + f - c)


def cavities(mask):
    comp, n = ndimage.label(np.pad(~mask, 1, constant_values=True), structure=np.ones((3, 3, 3)))
    return n - 1  # the component of the padding is not a cavity


cases = []
for _ in range(60):
    shape = tuple(int(s) for s in rng.integers(3, 9, size=3))
    dense = rng.random() < 0.5
    lab = rng.integers(0, 3, size=shape).astype(np.int32)
    if dense:
        lab = np.where(rng.random(shape) < 0.85, 1, lab).astype(np.int32)
    cases.append(lab)
# A structured case: a hollow box with a core, and a ring.
s = np.zeros((10, 12, 14), np.int32)
s[1:8, 1:8, 1:8] = 5
s[2:7, 2:7, 2:7] = 0
s[4, 4, 4] = 7
s[8, 2:7, 9:13] = 3
s[8, 3:6, 10:12] = 0
cases.append(s)

checked = cav_seen = 0
for lab in cases:
    rid, table = segment(lab)
    # Partition: every scipy component of every label is exactly one of our regions, and the
    # numbers of regions agree.
    total = 0
    for value in np.unique(lab):
        comp, n = ndimage.label(lab == value)
        total += n
        for c in range(1, n + 1):
            ids = np.unique(rid[comp == c])
            assert len(ids) == 1, ids
    assert len(np.unique(rid)) == total == len(table["RegionId"]), (len(np.unique(rid)), total)
    for row, r in enumerate(table["RegionId"].astype(int)):
        mask = rid == r
        assert table["VoxelCount"][row] == mask.sum()
        assert table["EulerCharacteristic"][row] == chi(mask), (r, table["EulerCharacteristic"][row], chi(mask))
        cav = cavities(mask)
        assert table["Betti2"][row] == cav, (r, table["Betti2"][row], cav)
        assert table["Betti1"][row] == 1 + cav - chi(mask)
        cav_seen += cav > 0
        checked += 1
assert cav_seen > 3, cav_seen
print("cmap vs scipy: %d regions in %d volumes agree (%d with cavities)" % (checked, len(cases), cav_seen))
