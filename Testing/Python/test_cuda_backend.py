"""vtkVoxxRayCastMapper's Backend from /usr/bin/python3 (no rendering, no display needed).

Auto / CPU / CUDA are settable and read back; the CUDA query answers whatever the machine has
(CI has no GPU: IsCUDAAvailable() is False there and the description says why).
"""
from voxx import vtkVoxxRayCastMapper

m = vtkVoxxRayCastMapper()
assert m.GetBackend() == vtkVoxxRayCastMapper.BACKEND_AUTO, m.GetBackend()  # the default
assert m.GetBackendAsString() == "Auto"
assert m.GetLastBackend() == vtkVoxxRayCastMapper.BACKEND_AUTO
m.SetBackendToCPU()
assert m.GetBackend() == vtkVoxxRayCastMapper.BACKEND_CPU and m.GetBackendAsString() == "CPU"
m.SetBackendToCUDA()
assert m.GetBackend() == vtkVoxxRayCastMapper.BACKEND_CUDA and m.GetBackendAsString() == "CUDA"
m.SetBackend(7)  # clamped
assert m.GetBackend() == vtkVoxxRayCastMapper.BACKEND_CUDA
m.SetBackendToAuto()
assert m.GetBackend() == vtkVoxxRayCastMapper.BACKEND_AUTO
assert m.GetCUDAFiltering() == vtkVoxxRayCastMapper.CUDA_FILTERING_FLOAT  # the default
assert m.GetCUDAFilteringAsString() == "Float" and not m.GetCUDAExactInterpolation()
m.CUDAExactInterpolationOn()
assert m.GetCUDAExactInterpolation()
m.CUDAExactInterpolationOff()
assert not m.GetCUDAExactInterpolation()
assert m.GetCUDAFiltering() == vtkVoxxRayCastMapper.CUDA_FILTERING_HARDWARE
m.CUDAExactInterpolationOn()
assert m.GetCUDAFiltering() == vtkVoxxRayCastMapper.CUDA_FILTERING_EXACT
assert m.GetCUDAFilteringAsString() == "Exact"
m.SetCUDAFilteringToFloat()
assert m.GetCUDAFilteringAsString() == "Float" and not m.GetCUDAExactInterpolation()
m.SetCUDAFilteringToHardware()
assert m.GetCUDAFilteringAsString() == "Hardware"
m.SetCUDAFiltering(9)  # clamped
assert m.GetCUDAFiltering() == vtkVoxxRayCastMapper.CUDA_FILTERING_HARDWARE
m.SetCUDAFilteringToExact()
available = vtkVoxxRayCastMapper.IsCUDAAvailable()
description = vtkVoxxRayCastMapper.GetCUDADeviceDescription()
assert isinstance(available, bool) and isinstance(description, str) and description, (available, description)
assert m.GetCUDADownsampleFactor() == 0  # nothing uploaded yet
print("CUDA available:", available, "-", description)
