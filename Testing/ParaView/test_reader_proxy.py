"""pvpython: VoxxPlugin loads, the reader proxy opens a stack, its properties reach the reader,
and the reader factory offers it for .tif files."""
import os
import sys

import numpy as np
import tifffile
from paraview import servermanager
from paraview.simple import LoadDistributedPlugin

LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
from paraview.simple import VoxxNucleiPhantom, VoxxTIFFStackReader  # noqa: E402

d = os.path.join(os.environ.get("VOXX_TEST_TMP", "/tmp"), "pv_reader")
os.makedirs(d, exist_ok=True)
rng = np.random.default_rng(3)
a = rng.integers(0, 4000, (6, 20, 30, 2), dtype=np.uint16)  # z, y, x, c
p = os.path.join(d, "two_channels.tif")
tifffile.imwrite(p, np.moveaxis(a, -1, 1), imagej=True, resolution=(5, 5),
                 metadata={"axes": "ZCYX", "spacing": 0.5, "unit": "micron"})

r = VoxxTIFFStackReader(FileNames=[p])
r.UpdatePipeline()
info = r.GetDataInformation()
assert info.GetNumberOfPoints() == 6 * 20 * 30, info.GetNumberOfPoints()
arr = r.PointData["Intensity"]
assert arr.GetNumberOfComponents() == 2
lo, hi = arr.GetRange(0)
assert (lo, hi) == (a[..., 0].min(), a[..., 0].max()), (lo, hi)
b = info.GetBounds()
assert np.allclose(b, (0, 29 * 0.2, 0, 19 * 0.2, 0, 5 * 0.5)), b
assert r.GetPropertyValue("NumberOfChannels") == 2

r.ChannelSelection = [0, 0]
r.ResampleFactors = [2, 2, 1]
r.UpdatePipeline()
info = r.GetDataInformation()
assert info.GetNumberOfPoints() == 6 * 10 * 15, info.GetNumberOfPoints()
arr = r.PointData["Intensity"]
assert arr.GetNumberOfComponents() == 1

pxm = servermanager.ProxyManager()
factory = servermanager.vtkSMProxyManager.GetProxyManager().GetReaderFactory()
possible = factory.GetPossibleReaders(p, servermanager.ActiveConnection.Session)
names = [possible.GetString(i) for i in range(possible.GetLength())]
assert "VoxxTIFFStackReader" in names, names

ph = VoxxNucleiPhantom(Dimensions=[40, 30, 10], NumberOfChannels=3)
ph.UpdatePipeline()
assert ph.GetDataInformation().GetNumberOfPoints() == 40 * 30 * 10
assert ph.PointData["Intensity"].GetNumberOfComponents() == 3
assert "Labels" in ph.PointData.keys()
print("pvpython reader proxy OK")
