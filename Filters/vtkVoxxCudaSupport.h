// Private to Voxx::Filters: the CUDA backend of the filters that have a GPU twin
// (vtkVoxxConvolution, vtkVoxxCMapSegmenter): whether the GPU is to be tried for a Backend
// setting, one voxx::cuda::Context per filter (made on first use), warnings once per reason.
// Built without CUDA (no nvcc when Voxx was configured), every request runs on the CPU.
#ifndef vtkVoxxCudaSupport_h
#define vtkVoxxCudaSupport_h

#include <memory>
#include <string>

class vtkObject;

#ifdef VOXX_HAVE_CUDA
namespace voxx
{
namespace cuda
{
class Context;
}
}
#endif

class vtkVoxxCudaSupport
{
public:
  // The filters' Backend values (as vtkVoxxRayCastMapper's).
  enum Backend
  {
    Auto = 0, // CUDA when a device is present, else the CPU
    CPU = 1,
    CUDA = 2 // CUDA, falling back to the CPU with a warning when the GPU cannot run it
  };
  static const char* BackendName(int backend);

  vtkVoxxCudaSupport();
  ~vtkVoxxCudaSupport();

  // A CUDA device is present (and this build has the backend).
  static bool Available();
  // "NVIDIA H100 80GB HBM3, compute 9.0, 81559 MiB", or why there is none.
  static std::string DeviceDescription();

  // Whether to try the GPU for `backend`. A CUDA request in a build without CUDA, or with no
  // device, warns (once) and returns false.
  bool Wanted(vtkObject* self, int backend);

#ifdef VOXX_HAVE_CUDA
  voxx::cuda::Context& Context();
#endif

  // A warning through `self`, once per distinct text (the same reason every update would flood
  // ParaView's output window).
  void Warn(vtkObject* self, const std::string& text);

private:
#ifdef VOXX_HAVE_CUDA
  std::unique_ptr<voxx::cuda::Context> Cuda;
#endif
  std::string LastWarning;
};

#endif
