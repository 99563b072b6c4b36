#include "vtkVoxxCudaSupport.h"

#include "vtkObject.h"
#include "vtkSetGet.h"

#ifdef VOXX_HAVE_CUDA
#include "VoxxCuda.h"
#endif

const char* vtkVoxxCudaSupport::BackendName(int backend)
{
  switch (backend)
  {
    case Auto:
      return "Auto";
    case CPU:
      return "CPU";
    case CUDA:
      return "CUDA";
    default:
      return "Unknown";
  }
}

vtkVoxxCudaSupport::vtkVoxxCudaSupport() = default;
vtkVoxxCudaSupport::~vtkVoxxCudaSupport() = default;

bool vtkVoxxCudaSupport::Available()
{
#ifdef VOXX_HAVE_CUDA
  return voxx::cuda::device_count() > 0;
#else
  return false;
#endif
}

std::string vtkVoxxCudaSupport::DeviceDescription()
{
#ifdef VOXX_HAVE_CUDA
  return voxx::cuda::device_description(0);
#else
  return "built without CUDA (no nvcc when Voxx was configured)";
#endif
}

bool vtkVoxxCudaSupport::Wanted(vtkObject* self, int backend)
{
  if (backend == CPU)
  {
    return false;
  }
#ifdef VOXX_HAVE_CUDA
  std::string reason;
  if (voxx::cuda::device_count(&reason) > 0)
  {
    return true;
  }
  if (backend == CUDA)
  {
    this->Warn(self, "CUDA backend requested, but there is no CUDA device (" + reason + "); running on the CPU.");
  }
#else
  if (backend == CUDA)
  {
    this->Warn(self, "CUDA backend requested, but Voxx was built without CUDA; running on the CPU.");
  }
#endif
  return false;
}

#ifdef VOXX_HAVE_CUDA
voxx::cuda::Context& vtkVoxxCudaSupport::Context()
{
  if (!this->Cuda)
  {
    this->Cuda.reset(new voxx::cuda::Context);
  }
  return *this->Cuda;
}
#endif

void vtkVoxxCudaSupport::Warn(vtkObject* self, const std::string& text)
{
  if (text != this->LastWarning)
  {
    this->LastWarning = text;
    vtkWarningWithObjectMacro(self, << text);
  }
}
