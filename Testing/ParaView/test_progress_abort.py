"""pvpython: progress and abort of the Voxx proxies the way ParaView sees them.

- Progress: ParaView's GUI progress bar is fed by the session's vtkPVProgressHandler
  (pqProgressManager listens to its ProgressEvent). For the reader, the phantom source, the
  convolution, the segmenter and the region selector, updating the proxy makes that handler
  report at least three distinct increasing values under the filter's own name, the last
  past half-way (the handler drops reports closer than its interval, so 100 itself may not
  arrive).
- Abort: a script that aborts a running Voxx filter (SetAbortExecuteAndUpdateTime from a
  progress observer, what an application's abort does) gets an empty output marked ABORTED
  and no error, quickly, and so does a Voxx filter downstream of it; once the request is
  cleared, a property change gives complete outputs again.
(ParaView 5.11's GUI Abort button cannot do this: see Documentation/ParaView.md.)
"""
import os
import time

from paraview import servermanager
from paraview.simple import LoadDistributedPlugin

LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
from paraview.simple import (VoxxConvolution, VoxxNucleiPhantom, VoxxRegionSelector,  # noqa: E402
                             VoxxTIFFStackReader, VoxxTopologicalMapSegmenter)

handler = servermanager.ActiveConnection.Session.GetProgressHandler()
handler.SetProgressInterval(0.01)
seen = []


def on_progress(obj, event):
    seen.append((obj.GetLastProgress(), obj.GetLastProgressText() or ""))


handler.AddObserver("ProgressEvent", on_progress)


def progress_of(proxy, name):
    """Updates `proxy`; returns the progress values the handler reported for it."""
    del seen[:]
    proxy.UpdatePipeline()
    values = [p for p, text in seen if name in text]
    print("%-28s %d progress reports: %s" % (name, len(values), values[:12]))
    assert len(values) >= 3, (name, seen)
    assert values == sorted(values), (name, values)
    assert values[-1] >= 50, (name, values)
    assert len(set(values)) >= 3, (name, values)
    return values


ph = VoxxNucleiPhantom(Dimensions=[128, 128, 48], NumberOfChannels=2, NumberOfNuclei=20)
progress_of(ph, "vtkVoxxPhantomSource")
conv = VoxxConvolution(Input=ph, KernelType="Median", KernelSize=[3, 3, 3])
progress_of(conv, "vtkVoxxConvolution")
seg = VoxxTopologicalMapSegmenter(Input=conv, MergeCriterion="Intensity difference", Threshold=400,
                                  MinimumRegionSize=50)
progress_of(seg, "vtkVoxxCMapSegmenter")
sel = VoxxRegionSelector(Input=seg, RegionIds=[1])
progress_of(sel, "vtkVoxxRegionSelector")

# The reader, on a larger stack (noise, 256 x 256 x 96 x 2, deflate-compressed: reading takes
# long enough for several reports) written by tifffile.
import numpy as np  # noqa: E402
import tifffile  # noqa: E402
tmp = os.path.join(os.environ.get("VOXX_TEST_TMP", "/tmp"), "pv_progress")
os.makedirs(tmp, exist_ok=True)
tif = os.path.join(tmp, "phantom.tif")
noise = np.random.default_rng(1).integers(0, 4096, (96, 2, 256, 256), dtype=np.uint16)
tifffile.imwrite(tif, noise, imagej=True, metadata={"axes": "ZCYX"}, compression="zlib")
reader = VoxxTIFFStackReader(FileNames=[tif])
progress_of(reader, "vtkVoxxTIFFStackReader")

# Abort: a median over 5^3 on the phantom, aborted at its first progress report while a
# Gaussian downstream of it is updated. ParaView 5.11's VTK keeps AbortExecute set until the
# application clears it, marks the aborted output ABORTED, and so do the filters below it.
from vtkmodules.vtkCommonExecutionModel import vtkAlgorithm  # noqa: E402
slow = VoxxConvolution(Input=ph, KernelType="Median", KernelSize=[5, 5, 5])
below = VoxxConvolution(Input=slow, KernelType="Gaussian", StandardDeviation=[1, 1, 1])
algorithm, downstream = slow.GetClientSideObject(), below.GetClientSideObject()
aborts, errors = [], []


def abort(obj, event):
    if obj.GetProgress() > 0 and not aborts:
        aborts.append(obj.GetProgress())
        obj.SetAbortExecuteAndUpdateTime()


tag = algorithm.AddObserver("ProgressEvent", abort)
for alg in (algorithm, downstream):
    alg.AddObserver("ErrorEvent", lambda obj, event: errors.append(obj.GetClassName()))
t0 = time.time()
below.UpdatePipeline()
aborted_s = time.time() - t0
algorithm.RemoveObserver(tag)
out, out2 = algorithm.GetOutputDataObject(0), downstream.GetOutputDataObject(0)
print("aborted at progress %.2f after %.2f s: %d points, downstream %d points, errors %s" % (
    aborts[0], aborted_s, out.GetNumberOfPoints(), out2.GetNumberOfPoints(), errors))
assert aborts, "no progress report to abort at"
assert out.GetNumberOfPoints() == 0 and out2.GetNumberOfPoints() == 0
assert algorithm.GetOutputInformation(0).Get(vtkAlgorithm.ABORTED()) == 1
assert downstream.GetOutputInformation(0).Get(vtkAlgorithm.ABORTED()) == 1
assert not errors, errors
algorithm.SetAbortExecute(0)  # the application clears the request
slow.KernelSize = [5, 5, 3]  # a property change (Apply in the GUI): both run again, whole
t0 = time.time()
below.UpdatePipeline()
full_s = time.time() - t0
full, full2 = algorithm.GetOutputDataObject(0), downstream.GetOutputDataObject(0)
print("after a property change: %d and %d points in %.2f s" % (
    full.GetNumberOfPoints(), full2.GetNumberOfPoints(), full_s))
assert full.GetNumberOfPoints() == 128 * 128 * 48 and full2.GetNumberOfPoints() == 128 * 128 * 48
assert not algorithm.GetOutputInformation(0).Get(vtkAlgorithm.ABORTED())
assert not errors, errors
print("ok")
