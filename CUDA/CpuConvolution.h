// Bridge between the CPU convolution (Filters/Core/Convolution/Convolution.h) and the CUDA
// backend's (VoxxCuda.h): not part of voxx_cuda (which knows no other Voxx code), included by
// the code that has both, vtkVoxxConvolution and the CUDA tests and benchmark that compare them.
#ifndef voxx_cuda_CpuConvolution_h
#define voxx_cuda_CpuConvolution_h

#include "Convolution/Convolution.h"
#include "VoxxCuda.h"

#include <array>
#include <cstdint>
#include <string>
#include <type_traits>

namespace voxx
{
namespace cuda
{

// The sample type of T, or false when the GPU path does not read T.
template <class T>
inline bool sample_type_of(SampleType& type)
{
  if (std::is_same<T, std::uint8_t>::value)
    type = SampleType::UInt8;
  else if (std::is_same<T, std::uint16_t>::value)
    type = SampleType::UInt16;
  else if (std::is_same<T, std::int16_t>::value)
    type = SampleType::Int16;
  else if (std::is_same<T, float>::value)
    type = SampleType::Float32;
  else
    return false;
  return true;
}

// Whether the GPU runs this kernel; when not, why (the caller runs the CPU core instead).
inline bool gpu_runs(const voxx::BuiltKernel& k, std::string* why = nullptr)
{
  if (k.type == voxx::KernelType::Median)
  {
    if (why)
      *why = "the median runs on the CPU only";
    return false;
  }
  if (!k.separable && (k.full.empty() || k.full.size() > 3))
  {
    if (why)
      *why = "the kernel has no linear form for the GPU";
    return false;
  }
  return true;
}

// The kernel voxx::build_kernel made, as the CUDA backend takes it.
inline ConvolutionKernel from_cpu_kernel(const voxx::BuiltKernel& k, voxx::BoundaryMode boundary)
{
  ConvolutionKernel g;
  for (int a = 0; a < 3; ++a)
  {
    g.radius[a] = k.radius[a];
    g.factors[a] = k.factors[a];
  }
  g.separable = k.separable;
  g.full = k.full;
  g.post = k.type == voxx::KernelType::Sharpen ? ConvolutionPost::Sharpen
    : (k.type == voxx::KernelType::Sobel ? ConvolutionPost::Magnitude : ConvolutionPost::None);
  g.sharpenAmount = k.sharpenAmount;
  switch (boundary)
  {
    case voxx::BoundaryMode::Zero: g.boundary = ConvolutionBoundary::Zero; break;
    case voxx::BoundaryMode::Clamp: g.boundary = ConvolutionBoundary::Clamp; break;
    case voxx::BoundaryMode::Mirror: g.boundary = ConvolutionBoundary::Mirror; break;
    case voxx::BoundaryMode::Wrap: g.boundary = ConvolutionBoundary::Wrap; break;
  }
  return g;
}

// One call of the GPU twin on the CPU core's spans: the same arguments as voxx::convolve.
// registerBlocked: see ConvolutionKernel::registerBlocked.
template <class In, class Out>
inline Status convolve_like_cpu(Context& context, const voxx::ConvolutionSettings& settings,
  const voxx::ImageSpan<const In>& in, const voxx::Extent6& whole, const voxx::ImageSpan<Out>& out,
  ConvolutionStats* stats = nullptr, bool registerBlocked = true)
{
  ConvolutionImage im;
  if (!sample_type_of<In>(im.inputType) || !sample_type_of<Out>(im.outputType))
  {
    return Status::failure("voxx::cuda::convolve: the GPU reads uint8, uint16, int16 and float32 images only");
  }
  std::array<std::int64_t, 3> wholeDims{};
  for (int a = 0; a < 3; ++a)
  {
    wholeDims[a] = whole[2 * a + 1] - whole[2 * a] + 1;
  }
  voxx::BuiltKernel kernel;
  const std::string error = voxx::build_kernel(settings, wholeDims, kernel);
  if (!error.empty())
  {
    return Status::failure(error);
  }
  std::string why;
  if (!gpu_runs(kernel, &why))
  {
    return Status::failure("voxx::cuda::convolve: " + why);
  }
  im.input = in.data;
  im.output = out.data;
  im.components = in.components;
  for (int i = 0; i < 6; ++i)
  {
    im.inputExtent[i] = in.extent[i];
    im.outputExtent[i] = out.extent[i];
    im.wholeExtent[i] = whole[i];
  }
  if (out.components != in.components)
  {
    return Status::failure("voxx::cuda::convolve: input and output must have the same number of components");
  }
  ConvolutionKernel k = from_cpu_kernel(kernel, settings.boundary);
  k.registerBlocked = registerBlocked;
  return context.convolve(k, im, stats);
}

} // namespace cuda
} // namespace voxx

#endif
