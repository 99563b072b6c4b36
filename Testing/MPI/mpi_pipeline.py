"""The pipeline the MPI tests run, serially (pvbatch) or on N ranks (mpiexec -n N pvbatch).

usage: pvbatch mpi_pipeline.py STACK.tif OUTDIR

Reader -> Voxx Convolution (Gaussian) -> Voxx Topological Map Segmenter, each written with
ParaView's parallel writers (every rank writes its piece), and the reader's stack rendered with
the Voxx Ray Cast representation in each blend mode. The driver (test_mpi_vs_serial.py)
compares what N ranks wrote with what one process wrote.
"""
import json
import os
import sys
import time

from paraview.simple import *  # noqa: F401,F403
from vtkmodules.vtkParallelCore import vtkMultiProcessController

stack, out = sys.argv[1], sys.argv[2]
threads = int(os.environ.get("VOXX_THREADS", "0"))  # per rank; 0 = all cores (the default)
os.makedirs(out, exist_ok=True)
LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
ranks = vtkMultiProcessController.GetGlobalController().GetNumberOfProcesses()
times = {"ranks": ranks, "threads_per_rank": threads}

reader = VoxxTIFFStackReader(FileNames=[stack])
smooth = VoxxConvolution(Input=reader)
smooth.KernelType = "Gaussian"
smooth.StandardDeviation = [1.0, 1.0, 1.0]
seg = VoxxTopologicalMapSegmenter(Input=smooth)
seg.MergeCriterion = "Intensity difference"
seg.Threshold = 60.0
seg.MinimumRegionSize = 20
smooth.NumberOfThreads = threads
seg.NumberOfThreads = threads

t = time.perf_counter()
reader.UpdatePipeline()
times["reader_s"] = time.perf_counter() - t
t = time.perf_counter()
smooth.UpdatePipeline()
times["convolution_s"] = time.perf_counter() - t
t = time.perf_counter()
seg.UpdatePipeline()
times["segmenter_s"] = time.perf_counter() - t

SaveData(os.path.join(out, "reader.pvti"), proxy=reader, DataMode="Binary")
SaveData(os.path.join(out, "smooth.pvti"), proxy=smooth, DataMode="Binary")
SaveData(os.path.join(out, "segmented.pvti"), proxy=OutputPort(seg, 0), DataMode="Binary")
SaveData(os.path.join(out, "regions.csv"), proxy=OutputPort(seg, 1))
pick = VoxxRegionSelector(Input=OutputPort(seg, 0))
pick.RegionIds = [2, 3, 4]
pick.OutputMode = "Crop"
pick.Margin = 2
SaveData(os.path.join(out, "selected.pvti"), proxy=pick, DataMode="Binary")

view = CreateView("RenderView")
view.ViewSize = [320, 320]
view.OrientationAxesVisibility = 0
view.UseColorPaletteForBackground = 0
view.Background = [0, 0, 0]
rep = Show(reader, view)
rep.Representation = "Voxx Ray Cast"
ColorBy(rep, ("POINTS", "Intensity", "0"))
lut = GetColorTransferFunction("Intensity")
lut.VectorMode = "Component"
lut.VectorComponent = 0
lut.RescaleTransferFunction(0.0, 1200.0)
GetOpacityTransferFunction("Intensity").RescaleTransferFunction(0.0, 1200.0)
rep.VoxxChannelColoring = "Color map"
rep.VoxxThreads = threads
view.ResetCamera()
cam = view.GetActiveCamera()
cam.Elevation(30)
cam.Azimuth(25)
for mode in ("Alpha", "Maximum", "Mean"):
    rep.VoxxBlendMode = mode
    Render(view)
    t = time.perf_counter()
    Render(view)
    times["render_%s_s" % mode] = time.perf_counter() - t
    SaveScreenshot(os.path.join(out, "render_%s.png" % mode), view, ImageResolution=[320, 320])
# Channel dyes with automatic contrast (percentiles of the whole image, whatever the pieces).
rep.VoxxChannelColoring = "Channel dyes"
for mode in ("Alpha", "Maximum"):
    rep.VoxxBlendMode = mode
    Render(view)
    SaveScreenshot(os.path.join(out, "render_%sDyes.png" % mode), view, ImageResolution=[320, 320])

with open(os.path.join(out, "times.json"), "w") as f:
    json.dump(times, f, indent=1)
print("mpi_pipeline:", json.dumps(times))
