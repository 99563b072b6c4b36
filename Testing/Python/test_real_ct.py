"""Real data: the head CT of Debian's invesalius-examples written as TIFF stacks (an ImageJ
stack in millimetres and a folder of one file per slice) reads back equal to the raw voxels."""
import os
import plistlib

import numpy as np
import tifffile

from voxx_testing import read_voxx, skip, temp_dir

src = os.path.join(os.environ.get("VOXX_TEST_DATA", ""), "invesalius", "Cranium")
if not os.path.isfile(os.path.join(src, "main.plist")):
    skip("head CT not unpacked: run scripts/fetch_test_data.sh")
with open(os.path.join(src, "main.plist"), "rb") as f:
    meta = plistlib.load(f)["matrix"], plistlib.load(open(os.path.join(src, "main.plist"), "rb"))
matrix, main = meta
shape = tuple(matrix["shape"])  # (z, y, x)
ct = np.fromfile(os.path.join(src, matrix["filename"]), dtype="<i2").reshape(shape)
assert shape == (108, 256, 256), shape
sx, sy, sz = main["spacing"]
print("CT", shape, ct.dtype, "range", ct.min(), ct.max(), "spacing", sx, sy, sz)

d = temp_dir("realct")
# An ImageJ stack, calibrated in millimetres.
p = os.path.join(d, "cranium.tif")
tifffile.imwrite(p, ct, imagej=True, resolution=(1 / sx, 1 / sy),
                 metadata={"spacing": sz, "unit": "mm", "axes": "ZYX"})
r, a = read_voxx(p)
assert a is not None and np.array_equal(a, ct), "voxels differ"
spacing = r.GetOutput().GetSpacing()
# Our unit is the micrometre: 0.957 mm = 957 um.
assert np.allclose(spacing, (sx * 1000, sy * 1000, sz * 1000), rtol=1e-6), spacing
assert r.GetSpacingUnit() == "um"

# A folder of 2D slices named without zero padding (natural order matters: z2 before z10),
# with the spacing given by the user.
series = os.path.join(d, "slices")
os.makedirs(series)
for z in range(shape[0]):
    tifffile.imwrite(os.path.join(series, f"slice{z + 1}.tif"), ct[z], photometric="minisblack")
r, a = read_voxx(series, DataSpacing=(sx, sy, sz))
assert a is not None and np.array_equal(a, ct), "series voxels differ"
assert np.allclose(r.GetOutput().GetSpacing(), (sx, sy, sz))
print("real CT read back equal, spacing", spacing)
