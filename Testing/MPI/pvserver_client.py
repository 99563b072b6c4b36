"""Client half of test_pvserver_client.py: pvpython connects to an MPI pvserver, loads the plugin
on its side (the server loaded it at start from PV_PLUGIN_PATH), segments and renders there.

usage: pvpython pvserver_client.py PORT STACK.tif OUT.json OUT.png
"""
import json
import sys

from paraview import servermanager as sm
from paraview.simple import *  # noqa: F401,F403

port, stack, out, png = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
Connect("localhost", port)
LoadDistributedPlugin("VoxxPlugin", remote=False, ns=globals())
reader = VoxxTIFFStackReader(FileNames=[stack])
seg = VoxxTopologicalMapSegmenter(Input=reader)
seg.MergeCriterion = "Intensity difference"
seg.Threshold = 60.0
seg.MinimumRegionSize = 20
seg.UpdatePipeline()
table = sm.Fetch(seg, idx=1)
view = CreateView("RenderView")
view.ViewSize = [240, 240]
rep = Show(reader, view)
rep.Representation = "Voxx Ray Cast"
rep.VoxxBlendMode = "Maximum"
view.ResetCamera()
Render(view)
SaveScreenshot(png, view, ImageResolution=[240, 240])
with open(out, "w") as f:
    json.dump({"partitions": sm.ActiveConnection.GetNumberOfDataPartitions(),
               "rows": table.GetNumberOfRows(), "columns": table.GetNumberOfColumns(),
               "regions_column": [table.GetValueByName(i, "RegionId").ToInt()
                                  for i in range(table.GetNumberOfRows())]}, f)
