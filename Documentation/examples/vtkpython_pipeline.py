"""VTK-Python example (plain /usr/bin/python3, no ParaView GUI): read a TIFF stack with
vtkVoxxTIFFStackReader, smooth it with vtkVoxxConvolution, give each channel a dye colour with
vtkVoxxChannelTransferFunctions, and render it offscreen with vtkVoxxRayCastMapper into a PNG.

    source build/env.sh
    /usr/bin/python3 Documentation/examples/vtkpython_pipeline.py [STACK.tif] OUT.png

With no stack, a small two-channel one is written with tifffile first. Needs a display (or
xvfb-run). The test suite runs it (Testing/Python/test_examples.py).
"""
import os
import sys

import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (render window)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (the mapper's display helper)
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkRenderingCore import (vtkRenderer, vtkRenderWindow, vtkVolume,
                                         vtkVolumeProperty, vtkWindowToImageFilter)

from voxx import (vtkVoxxChannelTransferFunctions, vtkVoxxConvolution, vtkVoxxRayCastMapper,
                  vtkVoxxTIFFStackReader)

args = sys.argv[1:]
out = args[-1] if args else "pipeline.png"
if len(args) >= 2:
    stack = args[0]
else:
    import numpy as np
    import tifffile
    z, y, x = np.mgrid[0:24, 0:96, 0:96]
    a = np.zeros((24, 2, 96, 96), np.uint16)
    a[:, 0] = 2000 * np.exp(-((x - 35) ** 2 + (y - 48) ** 2) / 200 - (z - 12) ** 2 / 30)
    a[:, 1] = 2000 * np.exp(-((x - 62) ** 2 + (y - 48) ** 2) / 120 - (z - 12) ** 2 / 30)
    stack = os.path.splitext(out)[0] + "_stack.tif"
    tifffile.imwrite(stack, a, imagej=True, resolution=(5, 5),
                     metadata={"axes": "ZCYX", "spacing": 0.5, "unit": "micron"})

reader = vtkVoxxTIFFStackReader()
reader.SetFileName(stack)
smooth = vtkVoxxConvolution()
smooth.SetInputConnection(reader.GetOutputPort())
smooth.SetKernelTypeToGaussian()
smooth.SetStandardDeviation(0.2, 0.2, 0.5)  # micrometres
smooth.Update()
image = smooth.GetOutput()

prop = vtkVolumeProperty()
dyes = vtkVoxxChannelTransferFunctions()  # blue/green/red/magenta, automatic contrast
dyes.Fill(image, prop)
prop.SetInterpolationTypeToLinear()
mapper = vtkVoxxRayCastMapper()
mapper.SetInputData(image)
mapper.SetBlendModeToMaximumIntensity()
volume = vtkVolume()
volume.SetMapper(mapper)
volume.SetProperty(prop)

ren = vtkRenderer()
ren.AddVolume(volume)
ren.ResetCamera()
win = vtkRenderWindow()
win.SetOffScreenRendering(1)
win.SetSize(400, 300)
win.AddRenderer(ren)
win.Render()
grab = vtkWindowToImageFilter()
grab.SetInput(win)
writer = vtkPNGWriter()
writer.SetInputConnection(grab.GetOutputPort())
writer.SetFileName(out)
writer.Write()
print("wrote", out, "rays:", mapper.GetLastRayCount())
