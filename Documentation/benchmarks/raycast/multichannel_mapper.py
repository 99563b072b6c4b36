# One channel against two through vtkVoxxRayCastMapper: 512^2 frames of a 256^3 uint8 volume
# (per component 60 cubes of 200 over a noise background 0-13; opacity ramps from 30), median
# of 6 frames after one, each blend mode. Run with build/env.sh sourced, under Xvfb:
#   xvfb-run -a /usr/bin/python3 Documentation/benchmarks/raycast/multichannel_mapper.py
import time, numpy as np, vtk
from vtk.util import numpy_support
from voxx import vtkVoxxRayCastMapper
n=256
rng=np.random.default_rng(1)
def vol(nc):
    a=(rng.integers(0,14,size=(n,n,n,nc))).astype(np.uint8)
    for b in range(60):
        c=rng.integers(20,n-20,3); r=8
        a[c[2]-r:c[2]+r,c[1]-r:c[1]+r,c[0]-r:c[0]+r,b%nc]=200
    img=vtk.vtkImageData(); img.SetDimensions(n,n,n)
    arr=numpy_support.numpy_to_vtk(a.reshape(-1,nc),deep=1); arr.SetName("s")
    img.GetPointData().SetScalars(arr); return img
for nc in (1,2):
  for blend in ("composite","maximum","average"):
    img=vol(nc)
    m=vtkVoxxRayCastMapper(); m.SetInputData(img)
    getattr(m,"SetBlendModeTo"+{"composite":"Composite","maximum":"MaximumIntensity","average":"AverageIntensity"}[blend])()
    p=vtk.vtkVolumeProperty(); p.SetIndependentComponents(True); p.SetInterpolationTypeToLinear()
    for c in range(nc):
        o=vtk.vtkPiecewiseFunction(); o.AddPoint(0,0); o.AddPoint(30,0); o.AddPoint(255,0.5)
        col=vtk.vtkColorTransferFunction(); col.AddRGBPoint(0,0,0,0); col.AddRGBPoint(255,1,c,1-c)
        p.SetScalarOpacity(c,o); p.SetColor(c,col)
    v=vtk.vtkVolume(); v.SetMapper(m); v.SetProperty(p)
    ren=vtk.vtkRenderer(); ren.AddVolume(v); rw=vtk.vtkRenderWindow(); rw.SetOffScreenRendering(1); rw.AddRenderer(ren); rw.SetSize(512,512)
    ren.ResetCamera(); rw.Render()
    ts=[]
    for f in range(6):
        ren.GetActiveCamera().Azimuth(15); t=time.perf_counter(); rw.Render(); ts.append(time.perf_counter()-t)
    print(nc, blend, "%.1f ms" % (1000*sorted(ts)[3]))
