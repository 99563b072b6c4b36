"""Stacks written by tifffile (an independent writer) read back voxel for voxel, with metadata;
and the same voxels as VTK's own vtkTIFFReader where both read the layout."""
import os

import numpy as np
import tifffile

from voxx_testing import read_voxx, temp_dir

d = temp_dir("tifffile")
rng = np.random.default_rng(7)
failures = []
checked = 0


def check(name, ok, detail=""):
    global checked
    checked += 1
    if not ok:
        failures.append(name + ": " + detail)
        print("FAIL", name, detail)


def rand(shape, dtype):
    dt = np.dtype(dtype)
    if dt.kind == "f":
        return rng.normal(0, 100, shape).astype(dt)
    info = np.iinfo(dt)
    return rng.integers(info.min, info.max, shape, dtype=dt, endpoint=True)


# 1. Sample types × compressions × strips/tiles, single channel, shape (z, y, x).
codecs = [None, "zlib", "lzma", "packbits"]
for dtype in ["u1", "i1", "u2", "i2", "u4", "i4", "f4", "f8"]:
    for comp in codecs:
        for tile in [None, (16, 32)]:
            a = rand((5, 37, 45), dtype)
            p = os.path.join(d, f"s_{dtype}_{comp}_{bool(tile)}.tif")
            try:
                tifffile.imwrite(p, a, photometric="minisblack", compression=comp, tile=tile)
            except Exception as e:  # tifffile without imagecodecs cannot encode everything
                print("tifffile cannot write", p, "-", e)
                continue
            r, b = read_voxx(p)
            check(p, b is not None and b.dtype == a.dtype and np.array_equal(a, b),
                  f"dtype {None if b is None else b.dtype}")

# 2. Multi-sample pages, contiguous and planar, BigTIFF.
for planar in ["contig", "separate"]:
    for big in [False, True]:
        a = rand((4, 21, 19, 3), "u2")
        p = os.path.join(d, f"rgb_{planar}_{big}.tif")
        if planar == "separate":
            tifffile.imwrite(p, np.moveaxis(a, -1, 1), photometric="rgb", planarconfig="separate", bigtiff=big)
        else:
            tifffile.imwrite(p, a, photometric="rgb", planarconfig="contig", bigtiff=big)
        r, b = read_voxx(p)
        check(p, b is not None and np.array_equal(a, b))

# 3. ImageJ hyperstack TZCYX with calibration.
T, Z, C, Y, X = 2, 5, 3, 24, 20
a = rand((T, Z, C, Y, X), "u2")
p = os.path.join(d, "imagej.tif")
tifffile.imwrite(p, a, imagej=True, resolution=(1 / 0.104, 1 / 0.104),
                 metadata={"axes": "TZCYX", "spacing": 0.3, "unit": "um", "finterval": 1.5})
from voxx import vtkVoxxTIFFStackReader  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402

r = vtkVoxxTIFFStackReader()
r.SetFileName(p)
r.UpdateInformation()
check("imagej channels", r.GetNumberOfChannels() == C, str(r.GetNumberOfChannels()))
check("imagej time steps", r.GetNumberOfTimeSteps() == T)
check("imagej unit", r.GetSpacingUnit() == "um", r.GetSpacingUnit())
for t in range(T):
    r.UpdateTimeStep(t * 1.5)
    img = r.GetOutput()
    sp = img.GetSpacing()
    check("imagej spacing", np.allclose(sp, (0.104, 0.104, 0.3), rtol=1e-6), str(sp))
    b = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(Z, Y, X, C)
    check(f"imagej t={t}", np.array_equal(np.moveaxis(a[t], 1, -1), b))

# 4. OME-TIFF (tifffile writes OME-XML with DimensionOrder and PhysicalSize).
Z, C, Y, X = 4, 2, 16, 18
a = rand((Z, C, Y, X), "f4")
p = os.path.join(d, "stack.ome.tif")
tifffile.imwrite(p, a, metadata={"axes": "ZCYX", "PhysicalSizeX": 0.2, "PhysicalSizeY": 0.25,
                                 "PhysicalSizeZ": 1.0}, photometric="minisblack")
r, b = read_voxx(p)
check("ome layout", r.GetLayoutDescription() == "OME-TIFF", r.GetLayoutDescription())
check("ome voxels", b is not None and np.array_equal(np.moveaxis(a, 1, -1), b))
sp = r.GetOutput().GetSpacing()
check("ome spacing", np.allclose(sp, (0.2, 0.25, 1.0)), str(sp))

# 5. Channel skip and resampling against numpy.
a = rand((6, 30, 40, 3), "u1")
p = os.path.join(d, "skip.tif")
tifffile.imwrite(p, a, photometric="rgb")
r, b = read_voxx(p, ChannelEnabled=(1, False))
check("skip", b is not None and np.array_equal(a[..., [0, 2]], b))
r, b = read_voxx(p, ResampleFactors=(2, 3, 2), ResampleMode=1)
check("nearest", b is not None and np.array_equal(a[::2, ::3, ::2], b))
a16 = rand((6, 30, 40), "u2")
p = os.path.join(d, "mean.tif")
tifffile.imwrite(p, a16, photometric="minisblack")
r, b = read_voxx(p, ResampleFactors=(2, 3, 2))
ref = np.rint(a16.reshape(3, 2, 10, 3, 20, 2).astype(np.float64).mean(axis=(1, 3, 5))).astype(np.uint16)
check("mean", b is not None and np.array_equal(ref, b))

# 6. The same voxels as vtkTIFFReader on layouts both read (one channel, 8 and 16 bit).
from vtkmodules.vtkIOImage import vtkTIFFReader  # noqa: E402

for dtype in ["u1", "u2"]:
    a = rand((7, 33, 29), dtype)
    p = os.path.join(d, f"vtk_{dtype}.tif")
    tifffile.imwrite(p, a, photometric="minisblack")
    v = vtkTIFFReader()
    v.SetFileName(p)
    v.Update()
    nx, ny, nz = v.GetOutput().GetDimensions()
    bv = vtk_to_numpy(v.GetOutput().GetPointData().GetScalars()).reshape(nz, ny, nx)
    r, b = read_voxx(p)
    check(f"vtkTIFFReader {dtype}", b is not None and np.array_equal(bv, b) and np.array_equal(a, b))

# 7. ImageJ's layout for stacks over 4 GB: one directory, all images contiguous after it. Made
# from a tifffile ImageJ stack (contiguous data) by cutting the directory chain after the first.
import struct  # noqa: E402

Z, C, Y, X = 4, 2, 12, 10
a = rand((Z, C, Y, X), "u2")
p = os.path.join(d, "imagej_big_layout.tif")
tifffile.imwrite(p, a, imagej=True, metadata={"axes": "ZCYX"})
with tifffile.TiffFile(p) as t:
    offs = [pg.dataoffsets[0] for pg in t.pages]
    ifd0 = t.pages[0].offset
check("tifffile wrote contiguous data", offs == [offs[0] + k * Y * X * 2 for k in range(Z * C)], str(offs))
with open(p, "r+b") as f:
    f.seek(ifd0)
    (count,) = struct.unpack("<H", f.read(2))
    f.seek(ifd0 + 2 + 12 * count)
    f.write(struct.pack("<I", 0))
with tifffile.TiffFile(p) as t:
    check("one directory left", len(t.pages) == 1 or len(t.pages.pages) == 1)
r, b = read_voxx(p)
check("imagej contiguous", b is not None and np.array_equal(np.moveaxis(a, 1, -1), b))
# Truncated: the data ends before the last image.
with open(p, "rb") as f:
    blob = f.read()
pt = os.path.join(d, "imagej_big_layout_cut.tif")
with open(pt, "wb") as f:
    f.write(blob[: offs[-1] + 10])
r, b = read_voxx(pt)
check("imagej contiguous truncated is an error", b is None and r.GetErrorCode() != 0)

print(f"{checked} checks, {len(failures)} failed")
assert checked >= 60, "too few layouts were checked"
assert not failures, "\n".join(failures)
