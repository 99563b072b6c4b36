"""The README's main job, reading and segmenting part: voxx-stack without input generates the
sample stack (20 nuclei), summarises it, writes a .vti equal to what the reader reads, and
segments channel 0 on the topological map into regions.csv and regions.vti. --no-render: no
display needed (the rendering part, PNGs and the orbit movie, is test_raycast_main_job.py, run
under Xvfb)."""
import csv
import json
import os
import subprocess

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLImageDataReader

from voxx_testing import read_voxx, temp_dir

d = temp_dir("mainjob")
exe = os.path.join(os.environ["VOXX_BIN_DIR"], "voxx-stack")
out = subprocess.run([exe, "--out", d, "--no-render"], capture_output=True, text=True)
print(out.stdout, out.stderr)
assert out.returncode == 0
summary = json.load(open(os.path.join(d, "summary.json")))
assert summary["dimensions"] == [256, 256, 64], summary
assert summary["layout"] == "ImageJ hyperstack"
assert summary["unit"] == "um" and np.allclose(summary["spacing"], [0.2, 0.2, 0.5])
assert len(summary["components"]) == 2
assert all(c["max"] > c["mean"] > c["min"] for c in summary["components"])
x = vtkXMLImageDataReader()
x.SetFileName(os.path.join(d, "stack.vti"))
x.Update()
vti = vtk_to_numpy(x.GetOutput().GetPointData().GetScalars())
r, a = read_voxx(os.path.join(d, "sample_stack.tif"))
assert np.array_equal(vti.reshape(a.shape), a)
assert not [f for f in os.listdir(d) if f.endswith(".part") or ".part." in f], os.listdir(d)
# The segmentation: a table with the topology columns, one row per region of regions.vti, and
# about the 20 nuclei of the sample (touching ones may merge) brighter than the background.
rows = list(csv.DictReader(open(os.path.join(d, "regions.csv"))))
for col in ("RegionId", "VoxelCount", "MeanIntensity", "EulerCharacteristic", "Betti0", "Betti1",
            "Betti2", "ParentRegionId"):
    assert col in rows[0], (col, list(rows[0]))
x.SetFileName(os.path.join(d, "regions.vti"))
x.Update()
ids = vtk_to_numpy(x.GetOutput().GetPointData().GetArray("RegionId"))
assert ids.min() == 1 and ids.max() == len(rows), (ids.min(), ids.max(), len(rows))
assert sum(int(r["VoxelCount"]) for r in rows) == ids.size
# Every cell a number (a uint8 column would be written as a raw character).
assert all(r["TouchesBorder"] in ("0", "1") for r in rows), [r["TouchesBorder"] for r in rows[:3]]
assert all(float(r[k]) == float(r[k]) for r in rows for k in ("Volume", "SurfaceArea", "CentroidX"))
line = [ln for ln in out.stdout.splitlines() if ln.startswith("Segmented")][0]
objects = int(line.split(" regions, ")[1].split()[0])
assert 15 <= objects <= 22, line
# Nuclei are balls: Euler characteristic 1, no tunnels; the background holds them as cavities.
bright = [r for r in rows if int(r["ParentRegionId"]) != 0]
assert bright and all(int(r["Betti1"]) == 0 for r in bright), bright[:3]
# --no-render: nothing rendered.
assert sorted(os.listdir(d)) == ["regions.csv", "regions.vti", "sample_stack.tif", "stack.vti",
                                 "summary.json"], os.listdir(d)

# Bad input: a clear error naming the file, non-zero exit, nothing written.
bad = os.path.join(d, "bad")
os.makedirs(bad)
with open(os.path.join(bad, "junk.tif"), "w") as f:
    f.write("not a tiff")
out = subprocess.run([exe, os.path.join(bad, "junk.tif"), "--out", bad, "--no-render"],
                     capture_output=True, text=True)
print(out.stderr)
assert out.returncode != 0
assert "junk.tif" in out.stderr and "not a TIFF" in out.stderr, out.stderr
assert sorted(os.listdir(bad)) == ["junk.tif"]
