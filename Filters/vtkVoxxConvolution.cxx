#include "vtkVoxxConvolution.h"

#include "vtkAlgorithmOutput.h"
#include "vtkDataArray.h"
#include "vtkDataObject.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkVoxxCudaSupport.h"
#include "vtkVoxxFilterUtilities.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include "Convolution/Convolution.h"

#ifdef VOXX_HAVE_CUDA
#include "CpuConvolution.h"
#include "VoxxCuda.h"
#endif

#include <cmath>
#include <cstdint>
#include <exception>
#include <type_traits>

vtkStandardNewMacro(vtkVoxxConvolution);

namespace
{
// VTK's C types onto the core's fixed-width instantiations (char, long, long long ...).
template <std::size_t N, bool Signed>
struct FixedInt;
template <>
struct FixedInt<1, true> { using type = std::int8_t; };
template <>
struct FixedInt<1, false> { using type = std::uint8_t; };
template <>
struct FixedInt<2, true> { using type = std::int16_t; };
template <>
struct FixedInt<2, false> { using type = std::uint16_t; };
template <>
struct FixedInt<4, true> { using type = std::int32_t; };
template <>
struct FixedInt<4, false> { using type = std::uint32_t; };
template <>
struct FixedInt<8, true> { using type = std::int64_t; };
template <>
struct FixedInt<8, false> { using type = std::uint64_t; };

template <class T, bool F = std::is_floating_point<T>::value>
struct FixedOf
{
  using type = T;
};
template <class T>
struct FixedOf<T, false>
{
  using type = typename FixedInt<sizeof(T), std::is_signed<T>::value>::type;
};

voxx::KernelType CoreKernel(int t)
{
  switch (t)
  {
    case vtkVoxxConvolution::BOX:
      return voxx::KernelType::Box;
    case vtkVoxxConvolution::LAPLACIAN:
      return voxx::KernelType::Laplacian;
    case vtkVoxxConvolution::SHARPEN:
      return voxx::KernelType::Sharpen;
    case vtkVoxxConvolution::SOBEL:
      return voxx::KernelType::Sobel;
    case vtkVoxxConvolution::MEDIAN:
      return voxx::KernelType::Median;
    case vtkVoxxConvolution::CUSTOM:
      return voxx::KernelType::Custom;
    default:
      return voxx::KernelType::Gaussian;
  }
}

voxx::BoundaryMode CoreBoundary(int b)
{
  switch (b)
  {
    case vtkVoxxConvolution::BOUNDARY_ZERO:
      return voxx::BoundaryMode::Zero;
    case vtkVoxxConvolution::BOUNDARY_MIRROR:
      return voxx::BoundaryMode::Mirror;
    case vtkVoxxConvolution::BOUNDARY_WRAP:
      return voxx::BoundaryMode::Wrap;
    default:
      return voxx::BoundaryMode::Clamp;
  }
}

voxx::Extent6 ToExtent(const int e[6])
{
  return voxx::Extent6{ e[0], e[1], e[2], e[3], e[4], e[5] };
}

// The core's settings from the filter's properties, for an image of this spacing.
voxx::ConvolutionSettings SettingsOf(vtkVoxxConvolution* self, const double spacing[3])
{
  voxx::ConvolutionSettings s;
  s.kernel = CoreKernel(self->GetKernelType());
  s.dimensionality = self->GetDimensionality();
  for (int a = 0; a < 3; ++a)
  {
    s.standardDeviation[a] = self->GetStandardDeviation()[a];
    s.kernelSize[a] = self->GetKernelSize()[a];
    s.spacing[a] = std::abs(spacing[a]);
  }
  s.radiusFactor = self->GetRadiusFactor();
  s.sharpenAmount = self->GetSharpenAmount();
  s.boundary = CoreBoundary(self->GetBoundaryMode());
  s.coefficients = self->GetKernel();
  return s;
}

template <class In, class Out>
voxx::ConvolutionStatus Run(const voxx::ConvolutionSettings& s, vtkDataArray* in, const int inExt[6],
  const int whole[6], vtkDataArray* out, const int outExt[6], const voxx::ConvolutionRun& run)
{
  using FIn = typename FixedOf<In>::type;
  using FOut = typename FixedOf<Out>::type;
  static_assert(sizeof(FIn) == sizeof(In) && sizeof(FOut) == sizeof(Out), "type mapping");
  const int comps = in->GetNumberOfComponents();
  voxx::ImageSpan<const FIn> is{ reinterpret_cast<const FIn*>(in->GetVoidPointer(0)), ToExtent(inExt), comps };
  voxx::ImageSpan<FOut> os{ reinterpret_cast<FOut*>(out->GetVoidPointer(0)), ToExtent(outExt), comps };
  return voxx::convolve<FIn, FOut>(s, is, ToExtent(whole), os, run);
}

template <class In>
voxx::ConvolutionStatus Dispatch(const voxx::ConvolutionSettings& s, vtkDataArray* in,
  const int inExt[6], const int whole[6], vtkDataArray* out, const int outExt[6],
  const voxx::ConvolutionRun& run)
{
  if (out->GetDataType() == in->GetDataType())
  {
    return Run<In, In>(s, in, inExt, whole, out, outExt, run);
  }
  return Run<In, float>(s, in, inExt, whole, out, outExt, run);
}

#ifdef VOXX_HAVE_CUDA
// The same call on the GPU (CUDA/CpuConvolution.h): fails, with the reason, for what it does not
// run (the median, scalar types other than uint8, uint16, int16 and float32).
template <class In>
voxx::cuda::Status CudaDispatch(voxx::cuda::Context& ctx, const voxx::ConvolutionSettings& s, vtkDataArray* in,
  const int inExt[6], const int whole[6], vtkDataArray* out, const int outExt[6])
{
  using FIn = typename FixedOf<In>::type;
  const int comps = in->GetNumberOfComponents();
  voxx::ImageSpan<const FIn> is{ reinterpret_cast<const FIn*>(in->GetVoidPointer(0)), ToExtent(inExt), comps };
  if (out->GetDataType() == in->GetDataType())
  {
    voxx::ImageSpan<FIn> os{ reinterpret_cast<FIn*>(out->GetVoidPointer(0)), ToExtent(outExt), comps };
    return voxx::cuda::convolve_like_cpu<FIn, FIn>(ctx, s, is, ToExtent(whole), os);
  }
  voxx::ImageSpan<float> os{ reinterpret_cast<float*>(out->GetVoidPointer(0)), ToExtent(outExt), comps };
  return voxx::cuda::convolve_like_cpu<FIn, float>(ctx, s, is, ToExtent(whole), os);
}
#endif
} // namespace

//------------------------------------------------------------------------------
vtkVoxxConvolution::vtkVoxxConvolution()
{
  const voxx::ConvolutionSettings d;
  this->KernelType = GAUSSIAN;
  this->Dimensionality = d.dimensionality;
  for (int a = 0; a < 3; ++a)
  {
    this->StandardDeviation[a] = d.standardDeviation[a];
    this->KernelSize[a] = d.kernelSize[a];
  }
  this->RadiusFactor = d.radiusFactor;
  this->SharpenAmount = d.sharpenAmount;
  this->BoundaryMode = BOUNDARY_CLAMP;
  this->OutputScalarType = OUTPUT_AUTO;
  this->NumberOfThreads = 0;
  this->Backend = BACKEND_AUTO;
  this->LastBackend = BACKEND_AUTO;
  this->Cuda.reset(new vtkVoxxCudaSupport);
  this->SetNumberOfInputPorts(2);
  // Default: the active point scalars.
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
}

vtkVoxxConvolution::~vtkVoxxConvolution() = default;

//------------------------------------------------------------------------------
const char* vtkVoxxConvolution::GetBackendAsString()
{
  return vtkVoxxCudaSupport::BackendName(this->Backend);
}

bool vtkVoxxConvolution::IsCUDAAvailable()
{
  return vtkVoxxCudaSupport::Available();
}

std::string vtkVoxxConvolution::GetCUDADeviceDescription()
{
  return vtkVoxxCudaSupport::DeviceDescription();
}

//------------------------------------------------------------------------------
const char* vtkVoxxConvolution::GetKernelTypeAsString()
{
  return voxx::kernel_type_name(CoreKernel(this->KernelType));
}

const char* vtkVoxxConvolution::GetBoundaryModeAsString()
{
  return voxx::boundary_mode_name(CoreBoundary(this->BoundaryMode));
}

void vtkVoxxConvolution::SetKernel(int nx, int ny, int nz, const std::vector<double>& coefficients)
{
  this->KernelSize[0] = nx;
  this->KernelSize[1] = ny;
  this->KernelSize[2] = nz;
  this->Coefficients = coefficients;
  this->Modified();
}

void vtkVoxxConvolution::RemoveAllKernelCoefficients()
{
  if (!this->Coefficients.empty())
  {
    this->Coefficients.clear();
    this->Modified();
  }
}

void vtkVoxxConvolution::AddKernelCoefficient(double value)
{
  this->Coefficients.push_back(value);
  this->Modified();
}

double vtkVoxxConvolution::GetKernelCoefficient(int i) const
{
  return (i >= 0 && i < static_cast<int>(this->Coefficients.size())) ? this->Coefficients[i] : 0.0;
}

int vtkVoxxConvolution::OutputTypeFor(int inType) const
{
  switch (this->OutputScalarType)
  {
    case OUTPUT_FLOAT:
      return VTK_FLOAT;
    case OUTPUT_INPUT_TYPE:
      return inType;
    default:
      if (this->KernelType == LAPLACIAN || this->KernelType == SOBEL)
      {
        return (inType == VTK_DOUBLE || inType == VTK_FLOAT) ? inType : VTK_FLOAT;
      }
      return inType;
  }
}

//------------------------------------------------------------------------------
int vtkVoxxConvolution::FillInputPortInformation(int port, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  if (port == 1)
  {
    info->Set(vtkAlgorithm::INPUT_IS_OPTIONAL(), 1);
  }
  return 1;
}

//------------------------------------------------------------------------------
int vtkVoxxConvolution::RequestInformation(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkInformation* field = this->GetInputArrayFieldInformation(0, inputVector);
  if (field && field->Has(vtkDataObject::FIELD_ARRAY_TYPE()))
  {
    const int comps = field->Has(vtkDataObject::FIELD_NUMBER_OF_COMPONENTS())
      ? field->Get(vtkDataObject::FIELD_NUMBER_OF_COMPONENTS())
      : 1;
    vtkDataObject::SetPointDataActiveScalarInfo(
      outInfo, this->OutputTypeFor(field->Get(vtkDataObject::FIELD_ARRAY_TYPE())), comps);
  }
  // Any piece can be computed from the input's piece grown by the kernel radius (MPI ranks).
  outInfo->Set(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT(), 1);
  return 1;
}

//------------------------------------------------------------------------------
namespace
{
// Kernel radius for the settings, or zeros when they are invalid (RequestData reports that).
std::array<int, 3> RadiusFor(voxx::ConvolutionSettings s, const int whole[6])
{
  if (s.kernel == voxx::KernelType::Custom)
  {
    s.coefficients.assign(
      static_cast<std::size_t>(std::max(0, s.kernelSize[0]) * std::max(0, s.kernelSize[1]) *
        std::max(0, s.kernelSize[2])),
      1.0);
  }
  voxx::BuiltKernel k;
  const std::array<std::int64_t, 3> dims{ whole[1] - whole[0] + 1, whole[3] - whole[2] + 1,
    whole[5] - whole[4] + 1 };
  if (!voxx::build_kernel(s, dims, k).empty())
  {
    return { 0, 0, 0 };
  }
  return k.radius;
}
} // namespace

int vtkVoxxConvolution::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  int whole[6], outExt[6];
  inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  vtkVoxxPieceExtent(outInfo, outExt); // this rank's piece; the input's is it plus the halo

  double spacing[3] = { 1, 1, 1 };
  if (inInfo->Has(vtkDataObject::SPACING()))
  {
    inInfo->Get(vtkDataObject::SPACING(), spacing);
  }
  voxx::ConvolutionSettings s = SettingsOf(this, spacing);
  if (vtkInformation* kInfo = inputVector[1]->GetInformationObject(0))
  {
    int kWhole[6];
    kInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), kWhole);
    vtkVoxxRequestInputExtent(kInfo, kWhole);
    if (s.kernel == voxx::KernelType::Custom)
    {
      for (int a = 0; a < 3; ++a)
      {
        s.kernelSize[a] = kWhole[2 * a + 1] - kWhole[2 * a] + 1;
      }
    }
  }
  bool empty = false;
  for (int a = 0; a < 3; ++a)
  {
    empty = empty || outExt[2 * a + 1] < outExt[2 * a];
  }
  if (empty)
  {
    vtkVoxxRequestInputExtent(inInfo, outExt);
    return 1;
  }
  const voxx::Extent6 need =
    voxx::required_input_extent(RadiusFor(s, whole), s.boundary, ToExtent(whole), ToExtent(outExt));
  int inExt[6];
  for (int i = 0; i < 6; ++i)
  {
    inExt[i] = static_cast<int>(need[i]);
  }
  vtkVoxxRequestInputExtent(inInfo, inExt);
  return 1;
}

//------------------------------------------------------------------------------
int vtkVoxxConvolution::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  vtkImageData* output = vtkImageData::GetData(outInfo);
  vtkImageData* input = vtkImageData::GetData(inInfo);
  if (!output || !input)
  {
    vtkErrorMacro(<< "needs a vtkImageData input and output");
    return 0;
  }
  output->Initialize();
  if (this->CheckAbort())
  {
    return 1; // aborted, or the input was (VTK marks this output ABORTED too): no error
  }

  vtkDataArray* array = vtkVoxxSelectedPointArray(
    this->GetInputArrayToProcess(0, inputVector), this->GetInputArrayInformation(0), input);
  if (!array)
  {
    vtkErrorMacro(<< "the input has no point-data array to filter (no active scalars, or the "
                     "selected array does not exist)");
    return 0;
  }
  if (array->GetNumberOfTuples() != input->GetNumberOfPoints())
  {
    vtkErrorMacro(<< "array '" << (array->GetName() ? array->GetName() : "") << "' has "
                  << array->GetNumberOfTuples() << " tuples for " << input->GetNumberOfPoints()
                  << " points: only point data can be filtered");
    return 0;
  }

  voxx::ConvolutionSettings s = SettingsOf(this, input->GetSpacing());
  if (s.kernel == voxx::KernelType::Custom && this->GetNumberOfInputConnections(1) > 0)
  {
    vtkImageData* kernel = vtkImageData::GetData(inputVector[1]);
    vtkDataArray* kScalars = kernel ? kernel->GetPointData()->GetScalars() : nullptr;
    if (!kScalars || kScalars->GetNumberOfTuples() == 0)
    {
      vtkErrorMacro(<< "the kernel image on input port 1 has no point scalars");
      return 0;
    }
    int kDims[3];
    kernel->GetDimensions(kDims);
    s.coefficients.resize(kScalars->GetNumberOfTuples());
    for (vtkIdType i = 0; i < kScalars->GetNumberOfTuples(); ++i)
    {
      s.coefficients[i] = kScalars->GetComponent(i, 0);
    }
    for (int a = 0; a < 3; ++a)
    {
      s.kernelSize[a] = kDims[a];
    }
  }

  int whole[6], outExt[6], inExt[6];
  inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), outExt);
  input->GetExtent(inExt);

  const int outType = this->OutputTypeFor(array->GetDataType());
  vtkSmartPointer<vtkDataArray> result =
    vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(outType));
  result->SetName(array->GetName() ? array->GetName() : "ImageScalars");
  result->SetNumberOfComponents(array->GetNumberOfComponents());
  vtkIdType tuples = 1;
  for (int a = 0; a < 3; ++a)
  {
    tuples *= std::max(0, outExt[2 * a + 1] - outExt[2 * a] + 1);
  }
  try
  {
    if (tuples > 0 && !result->Allocate(tuples * array->GetNumberOfComponents()))
    {
      vtkErrorMacro(<< "cannot allocate the output (" << tuples << " voxels)");
      return 0;
    }
    result->SetNumberOfTuples(tuples);
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro(<< "cannot allocate the output (" << tuples << " voxels): " << e.what());
    return 0;
  }

  // Stability: a Gaussian narrower than 0.3 voxel is not resolved by the grid. Its sampled
  // kernel is nearly a delta (the nearest neighbours weigh exp(-1 / (2 sigma^2)) of the centre:
  // 0.4 % at 0.3 voxel), so the filter returns nearly its input (test_convolution_stability).
  if (s.kernel == voxx::KernelType::Gaussian || s.kernel == voxx::KernelType::Sharpen)
  {
    const double* spacing = input->GetSpacing();
    const char* axis = "xyz";
    for (int a = 0; a < (this->Dimensionality == 2 ? 2 : 3); ++a)
    {
      const double voxels = s.standardDeviation[a] / std::abs(spacing[a] != 0 ? spacing[a] : 1.0);
      if (voxels > 0.0 && voxels < 0.3)
      {
        vtkWarningMacro(<< "StandardDeviation along " << axis[a] << " is " << s.standardDeviation[a]
                        << " world units = " << voxels << " voxels: below 0.3 voxel the grid "
                        << "cannot resolve the Gaussian (neighbours weigh "
                        << 100.0 * std::exp(-1.0 / (2.0 * voxels * voxels))
                        << " % of the centre), so the image is left nearly unchanged along "
                        << axis[a] << ".");
      }
    }
  }

  voxx::ConvolutionRun run;
  run.threads = this->NumberOfThreads;
  run.progress = [this](double f) {
    this->UpdateProgress(f);
    return !this->CheckAbort();
  };
  voxx::ConvolutionStatus status;
  bool done = false;
  if (tuples > 0 && this->Cuda->Wanted(this, this->Backend))
  {
#ifdef VOXX_HAVE_CUDA
    // One call: the GPU's time is mostly the copies, so there is no progress to report inside.
    this->UpdateProgress(0.05);
    voxx::cuda::Status gs = voxx::cuda::Status::failure("unsupported scalar type");
    switch (array->GetDataType())
    {
      vtkTemplateMacro(gs = CudaDispatch<VTK_TT>(this->Cuda->Context(), s, array, inExt, whole, result, outExt));
    }
    if (gs.ok)
    {
      done = true;
      status.ok = true;
      this->LastBackend = BACKEND_CUDA;
    }
    else if (gs.message.rfind("voxx::cuda", 0) == 0)
    {
      this->Cuda->Warn(this, "CUDA backend: " + gs.message + "; filtering on the CPU.");
    }
    // Otherwise a settings error from the kernel builder: the CPU path reports it below.
#endif
  }
  if (!done && tuples > 0)
  {
    this->LastBackend = BACKEND_CPU;
    switch (array->GetDataType())
    {
      vtkTemplateMacro(status = Dispatch<VTK_TT>(s, array, inExt, whole, result, outExt, run));
      default:
        vtkErrorMacro(<< "cannot filter arrays of type " << array->GetDataTypeAsString());
        return 0;
    }
  }
  else if (!done)
  {
    status.ok = true;
  }
  if (status.aborted)
  {
    vtkDebugMacro(<< "aborted");
    return 1; // an abort is a request, not a failure: the output stays empty
  }
  if (!status.ok)
  {
    vtkErrorMacro(<< voxx::kernel_type_name(s.kernel) << " filter of '" << result->GetName()
                  << "': " << status.error);
    return 0;
  }
  output->SetExtent(outExt);
  output->SetSpacing(input->GetSpacing());
  output->SetOrigin(input->GetOrigin());
  output->SetDirectionMatrix(input->GetDirectionMatrix());
  output->GetPointData()->SetScalars(result);
  output->GetFieldData()->PassData(input->GetFieldData());
  this->UpdateProgress(1.0);
  return 1;
}

//------------------------------------------------------------------------------
void vtkVoxxConvolution::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "KernelType: " << this->GetKernelTypeAsString() << "\n";
  os << indent << "Dimensionality: " << this->Dimensionality << "\n";
  os << indent << "StandardDeviation: " << this->StandardDeviation[0] << " "
     << this->StandardDeviation[1] << " " << this->StandardDeviation[2] << "\n";
  os << indent << "RadiusFactor: " << this->RadiusFactor << "\n";
  os << indent << "KernelSize: " << this->KernelSize[0] << " " << this->KernelSize[1] << " "
     << this->KernelSize[2] << "\n";
  os << indent << "SharpenAmount: " << this->SharpenAmount << "\n";
  os << indent << "BoundaryMode: " << this->GetBoundaryModeAsString() << "\n";
  os << indent << "OutputScalarType: " << this->OutputScalarType << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "Backend: " << this->GetBackendAsString() << "\n";
  os << indent << "LastBackend: " << (this->LastBackend == BACKEND_AUTO ? "(none)" : this->GetBackendAsString()) << "\n";
  os << indent << "KernelCoefficients: " << this->Coefficients.size() << "\n";
}
