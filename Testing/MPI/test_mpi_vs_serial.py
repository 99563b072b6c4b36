"""Distributed runs equal the serial one: mpiexec -n 2 and -n 3 pvbatch against one pvbatch.

The pipeline (mpi_pipeline.py): Voxx TIFF Stack Reader -> Voxx Convolution (Gaussian) -> Voxx
Topological Map Segmenter, each written by ParaView's parallel writer (one piece per rank), and
the stack rendered with Voxx Ray Cast in each blend mode. Checked here, for each rank count:
- every rank wrote only its own piece (the pieces of the .pvti are the ranks', each smaller
  than the image, together covering it), so the reader read only its piece;
- the reader's and the convolution's images equal the serial ones exactly (the convolution's
  halo is requested from the reader: no seams);
- the region image equals the serial one exactly, and so does a Voxx Region Selector crop of it (the documented renumbering is none), which
  implies the same partition; and the region table equals the serial table;
- the renders: Alpha (pieces composited in depth order by IceT) and Maximum/Mean (pieces
  gathered on rank 0, which renders them all) within the stated tolerance of the serial image:
  mean |difference| <= 0.25 of 255 and 99 % of the pixels within 3 of 255; also with channel
  dyes and automatic contrast, whose percentiles are those of the whole image on every rank.
"""
import csv
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np

sys.path.insert(0, os.path.join(os.environ["VOXX_SOURCE_DIR"], "Testing", "Python"))
from voxx_testing import skip, temp_dir  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mpi_data import make_stack  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PVBATCH = shutil.which("pvbatch")
MPIEXEC = shutil.which("mpiexec")
if not PVBATCH or not MPIEXEC:
    skip("pvbatch or mpiexec not found")

work = temp_dir("mpi_vs_serial")


def run(ranks, out):
    cmd = [PVBATCH, "--force-offscreen-rendering", os.path.join(HERE, "mpi_pipeline.py"), stack, out]
    if ranks > 1:
        cmd = [MPIEXEC, "--oversubscribe", "-n", str(ranks)] + cmd
        if os.geteuid() == 0:
            cmd.insert(1, "--allow-run-as-root")
    # Containers often forbid the cross-memory attach OpenMPI's shared-memory transport tries.
    env = dict(os.environ, OMPI_MCA_btl_vader_single_copy_mechanism="none")
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=500, env=env)
    if r.returncode != 0 or not os.path.exists(os.path.join(out, "times.json")):
        print(r.stdout[-4000:], r.stderr[-4000:])
        raise SystemExit("pipeline on %d rank(s) failed (exit %d)" % (ranks, r.returncode))


def pieces(pvti):
    root = ET.parse(pvti).getroot()
    whole = [int(v) for v in root.find("PImageData").get("WholeExtent").split()]
    ext = [[int(v) for v in p.get("Extent").split()] for p in root.iter("Piece")]
    return whole, ext


def image(pvti, name):
    """The array `name` over the box the .pvti's pieces cover (each piece file read alone, so a
    selection cropped to a box compares too), with that box."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLImageDataReader

    root = ET.parse(pvti).getroot()
    parts = []
    for p in root.iter("Piece"):
        r = vtkXMLImageDataReader()
        r.SetFileName(os.path.join(os.path.dirname(pvti), p.get("Source")))
        r.Update()
        img = r.GetOutput()
        a = img.GetPointData().GetArray(name)
        assert a is not None, "%s: no array %s" % (pvti, name)
        e = img.GetExtent()
        v = vtk_to_numpy(a)
        parts.append((e, v.reshape((e[5] - e[4] + 1, e[3] - e[2] + 1, e[1] - e[0] + 1) + v.shape[1:])))
    lo = [min(e[2 * k] for e, _ in parts) for k in range(3)]
    hi = [max(e[2 * k + 1] for e, _ in parts) for k in range(3)]
    out = np.full((hi[2] - lo[2] + 1, hi[1] - lo[1] + 1, hi[0] - lo[0] + 1) + parts[0][1].shape[3:],
                  -1, dtype=np.float64)
    for e, v in parts:
        out[e[4] - lo[2]:e[5] - lo[2] + 1, e[2] - lo[1]:e[3] - lo[1] + 1, e[0] - lo[0]:e[1] - lo[0] + 1] = v
    return out, (lo, hi)


def table(path):
    """The CSV as {column: values}: ParaView's parallel CSV writer orders columns by name."""
    with open(path) as f:
        rows = list(csv.reader(f))
    return {name: [r[i] for r in rows[1:]] for i, name in enumerate(rows[0])}


def png(path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOImage import vtkPNGReader

    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    return vtk_to_numpy(r.GetOutput().GetPointData().GetScalars()).astype(int)


stack = os.path.join(work, "stack.tif")
make_stack(stack)
serial = os.path.join(work, "serial")
run(1, serial)
failures = []
for ranks in (2, 3):
    out = os.path.join(work, "ranks%d" % ranks)
    run(ranks, out)
    # Each rank wrote only its piece.
    for stage in ("reader", "smooth", "segmented"):
        whole, ext = pieces(os.path.join(out, stage + ".pvti"))
        n = [(e[1] - e[0] + 1) * (e[3] - e[2] + 1) * (e[5] - e[4] + 1) for e in ext]
        wholeN = (whole[1] - whole[0] + 1) * (whole[3] - whole[2] + 1) * (whole[5] - whole[4] + 1)
        print("%d ranks, %s pieces: %s" % (ranks, stage, ext))
        if len(ext) != ranks or max(n) >= wholeN or sum(n) < wholeN:
            failures.append("%d ranks: %s pieces %s do not split %s" % (ranks, stage, ext, whole))
    # Images equal the serial ones exactly.
    for stage, name in (("reader", "Intensity"), ("smooth", "Intensity"), ("segmented", "RegionId"),
                        ("selected", "Mask"), ("selected", "RegionId")):
        a, boxA = image(os.path.join(serial, stage + ".pvti"), name)
        b, boxB = image(os.path.join(out, stage + ".pvti"), name)
        if boxA != boxB or a.shape != b.shape or not np.array_equal(a, b):
            bad = int(np.count_nonzero(a != b)) if a.shape == b.shape else -1
            failures.append("%d ranks: %s/%s differs from serial (%d values)" % (ranks, stage, name, bad))
    ids, _ = image(os.path.join(out, "segmented.pvti"), "RegionId")
    print("%d ranks: %d regions, partition equal to serial" % (ranks, ids.max()))
    if table(os.path.join(serial, "regions.csv")) != table(os.path.join(out, "regions.csv")):
        failures.append("%d ranks: region table differs from serial" % ranks)
    # Renders.
    for mode in ("Alpha", "Maximum", "Mean", "AlphaDyes", "MaximumDyes"):
        a = png(os.path.join(serial, "render_%s.png" % mode))
        b = png(os.path.join(out, "render_%s.png" % mode))
        d = np.abs(a - b)
        lit = a.max(axis=1) > 0
        mean, p99, worst = d.mean(), np.percentile(d.max(axis=1), 99), d.max()
        print("%d ranks, %s: mean |diff| %.3f, 99th pct %.0f, max %d (of 255); %d lit pixels"
              % (ranks, mode, mean, p99, worst, lit.sum()))
        if lit.sum() < 1000:
            failures.append("%s: the serial render is nearly empty" % mode)
        # Alpha: the ranks' pieces blended by IceT in depth order; Maximum/Mean: rank 0 renders
        # the gathered image. Both leave a residue at semi-transparent edges (measured:
        # mean <= 0.09, 99th percentile <= 2, a few pixels up to 22 of 255).
        ok = mean <= 0.25 and p99 <= 3
        if not ok:
            failures.append("%d ranks: %s render differs from serial (mean %.3f, p99 %.0f, max %d)"
                            % (ranks, mode, mean, p99, worst))

if failures:
    print("\n".join(failures))
    raise SystemExit(1)
print("all distributed results equal the serial ones")
