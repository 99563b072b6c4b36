"""The route Documentation/Distributed.md gives for the GUI, scripted: `mpiexec -n 2 pvserver`
with build/env.sh's environment, a pvpython client that connects and loads VoxxPlugin on its own
side. The server's region table (fetched to the client) equals the one pvbatch computes in one
process for the same stack, and the server renders our representation.
"""
import json
import os
import shutil
import socket
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.environ["VOXX_SOURCE_DIR"], "Testing", "Python"))
from voxx_testing import skip, temp_dir  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PVSERVER, PVPYTHON, MPIEXEC = shutil.which("pvserver"), shutil.which("pvpython"), shutil.which("mpiexec")
if not (PVSERVER and PVPYTHON and MPIEXEC):
    skip("pvserver, pvpython or mpiexec not found")

work = temp_dir("pvserver_client")
sys.path.insert(0, HERE)
stack = os.path.join(work, "stack.tif")
from mpi_data import make_stack  # noqa: E402

make_stack(stack)
with socket.socket() as s:
    s.bind(("localhost", 0))
    port = s.getsockname()[1]
env = dict(os.environ, OMPI_MCA_btl_vader_single_copy_mechanism="none")
server_cmd = [MPIEXEC, "--oversubscribe", "-n", "2", PVSERVER, "--force-offscreen-rendering",
              "--server-port=%d" % port]
if os.geteuid() == 0:
    server_cmd.insert(1, "--allow-run-as-root")
log = open(os.path.join(work, "server.log"), "w")
server = subprocess.Popen(server_cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                          start_new_session=True)
try:
    deadline = time.time() + 60
    while time.time() < deadline:  # wait until the server listens
        with socket.socket() as s:
            if s.connect_ex(("localhost", port)) == 0:
                break
        if server.poll() is not None:
            raise SystemExit("pvserver exited early (see %s)" % log.name)
        time.sleep(0.5)
    else:
        raise SystemExit("pvserver did not listen on port %d within 60 s" % port)
    # (the probe connection above is refused by pvserver as a client; it accepts the next one)
    out, png = os.path.join(work, "client.json"), os.path.join(work, "client.png")
    r = subprocess.run([PVPYTHON, "--force-offscreen-rendering", os.path.join(HERE, "pvserver_client.py"),
                        str(port), stack, out, png], capture_output=True, text=True, timeout=300, env=env)
    if r.returncode != 0 or not os.path.exists(out):
        print(r.stdout[-3000:], r.stderr[-3000:])
        raise SystemExit("the client failed (exit %d)" % r.returncode)
finally:
    os.killpg(server.pid, 15)
    server.wait(timeout=30)
    log.close()

with open(out) as f:
    got = json.load(f)
print("client:", {k: v for k, v in got.items() if k != "regions_column"})
assert got["partitions"] == 2, got["partitions"]
# The same segmentation in one process (pvbatch), as the reference.
ref = os.path.join(work, "reference.json")
r = subprocess.run([shutil.which("pvbatch"), "--force-offscreen-rendering", "-c",
                    "import json; from paraview.simple import *;"
                    "LoadDistributedPlugin('VoxxPlugin', remote=False, ns=globals());"
                    "s = VoxxTopologicalMapSegmenter(Input=VoxxTIFFStackReader(FileNames=[%r]));"
                    "s.MergeCriterion = 'Intensity difference'; s.Threshold = 60.0; s.MinimumRegionSize = 20;"
                    "s.UpdatePipeline(); t = servermanager.Fetch(s, idx=1);"
                    "json.dump({'rows': t.GetNumberOfRows()}, open(%r, 'w'))" % (stack, ref)],
                   capture_output=True, text=True, timeout=300)
if r.returncode != 0 or not os.path.exists(ref):
    print(r.stdout[-2000:], r.stderr[-2000:])
    raise SystemExit("the one-process reference failed")
with open(ref) as f:
    want = json.load(f)
print("one process: %d regions; server on 2 ranks: %d" % (want["rows"], got["rows"]))
assert got["rows"] == want["rows"] > 10, (got["rows"], want["rows"])
assert got["regions_column"] == list(range(1, got["rows"] + 1))
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.vtkIOImage import vtkPNGReader  # noqa: E402

pr = vtkPNGReader()
pr.SetFileName(png)
pr.Update()
img = vtk_to_numpy(pr.GetOutput().GetPointData().GetScalars()).astype(int)
bright = (img.max(axis=1) - img.min(axis=1)) > 60  # coloured dye pixels, not the grey background
print("coloured pixels in the server's render: %d of %d" % (bright.sum(), len(img)))
assert bright.sum() > 2000
print("pvserver on 2 ranks: same table as one process; it renders")
