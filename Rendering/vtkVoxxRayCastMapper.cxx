#include "vtkVoxxRayCastMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkMath.h"
#include "vtkMatrix3x3.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLRayCastImageDisplayHelper.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkRayCastImageDisplayHelper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include "RayCaster.h"
#ifdef VOXX_HAVE_CUDA
#include "CpuParams.h"
#include "VoxxCuda.h"
#endif

#include <algorithm>
#include <array>
#include <chrono>
#include <limits>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkVoxxRayCastMapper);

namespace
{
constexpr int TableSize = 1024;

using Mat4 = std::array<double, 16>; // row-major

Mat4 to_array(vtkMatrix4x4* m)
{
  Mat4 a;
  for (int r = 0; r < 4; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      a[4 * r + c] = m->GetElement(r, c);
    }
  }
  return a;
}

Mat4 multiply(const Mat4& a, const Mat4& b)
{
  Mat4 r{};
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      double s = 0;
      for (int k = 0; k < 4; ++k)
      {
        s += a[4 * i + k] * b[4 * k + j];
      }
      r[4 * i + j] = s;
    }
  }
  return r;
}

bool invert(const Mat4& a, Mat4& inv)
{
  double in[16], out[16];
  std::copy(a.begin(), a.end(), in);
  vtkMatrix4x4::Invert(in, out);
  // vtkMatrix4x4::Invert leaves the input on a singular matrix: detect it with the determinant.
  if (vtkMatrix4x4::Determinant(in) == 0.0)
  {
    return false;
  }
  std::copy(out, out + 16, inv.begin());
  return true;
}

// Homogeneous transform with division; false when w is not positive.
bool project(const Mat4& m, const double p[3], double out[3], double* wOut = nullptr)
{
  double v[4];
  for (int r = 0; r < 4; ++r)
  {
    v[r] = m[4 * r] * p[0] + m[4 * r + 1] * p[1] + m[4 * r + 2] * p[2] + m[4 * r + 3];
  }
  if (wOut)
  {
    *wOut = v[3];
  }
  if (!(std::abs(v[3]) > 0.0))
  {
    return false;
  }
  for (int r = 0; r < 3; ++r)
  {
    out[r] = v[r] / v[3];
  }
  return v[3] > 0.0;
}

bool to_scalar_type(int vtkType, voxx::ScalarType& t)
{
  switch (vtkType)
  {
    case VTK_UNSIGNED_CHAR:
      t = voxx::ScalarType::UInt8;
      return true;
    case VTK_CHAR:
    case VTK_SIGNED_CHAR:
      t = voxx::ScalarType::Int8;
      return true;
    case VTK_UNSIGNED_SHORT:
      t = voxx::ScalarType::UInt16;
      return true;
    case VTK_SHORT:
      t = voxx::ScalarType::Int16;
      return true;
    case VTK_UNSIGNED_INT:
      t = voxx::ScalarType::UInt32;
      return true;
    case VTK_INT:
      t = voxx::ScalarType::Int32;
      return true;
    case VTK_FLOAT:
      t = voxx::ScalarType::Float32;
      return true;
    case VTK_DOUBLE:
      t = voxx::ScalarType::Float64;
      return true;
    default:
      return false;
  }
}

#ifdef VOXX_HAVE_CUDA
bool to_cuda_type(voxx::ScalarType t, voxx::cuda::SampleType& out)
{
  switch (t)
  {
    case voxx::ScalarType::UInt8:
      out = voxx::cuda::SampleType::UInt8;
      return true;
    case voxx::ScalarType::UInt16:
      out = voxx::cuda::SampleType::UInt16;
      return true;
    case voxx::ScalarType::Int16:
      out = voxx::cuda::SampleType::Int16;
      return true;
    case voxx::ScalarType::Float32:
      out = voxx::cuda::SampleType::Float32;
      return true;
    default:
      return false;
  }
}

// The CPU core's parameters as the CUDA backend's.
voxx::cuda::RayCastParams to_cuda_params(const voxx::RayCastParams& p, int filtering)
{
  voxx::cuda::Filtering f = voxx::cuda::Filtering::Exact;
  switch (filtering)
  {
    case vtkVoxxRayCastMapper::CUDA_FILTERING_FLOAT:
      f = voxx::cuda::Filtering::Float;
      break;
    case vtkVoxxRayCastMapper::CUDA_FILTERING_HARDWARE:
      f = voxx::cuda::Filtering::Hardware;
      break;
    default:
      break;
  }
  return voxx::cuda::from_cpu_params(p, f);
}
#endif

const char* blend_mode_name(int mode)
{
  switch (mode)
  {
    case vtkVolumeMapper::COMPOSITE_BLEND:
      return "Composite";
    case vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND:
      return "MaximumIntensity";
    case vtkVolumeMapper::MINIMUM_INTENSITY_BLEND:
      return "MinimumIntensity";
    case vtkVolumeMapper::AVERAGE_INTENSITY_BLEND:
      return "AverageIntensity";
    case vtkVolumeMapper::ADDITIVE_BLEND:
      return "Additive";
    case vtkVolumeMapper::ISOSURFACE_BLEND:
      return "IsoSurface";
    case vtkVolumeMapper::SLICE_BLEND:
      return "Slice";
    default:
      return "Unknown";
  }
}
} // namespace

struct vtkVoxxRayCastMapper::Internals
{
  vtkSmartPointer<vtkRayCastImageDisplayHelper> Display;

  // Scalars: a contiguous AOS array the core can read (the input's own, or a converted copy).
  vtkDataArray* SourceScalars = nullptr;
  vtkMTimeType SourceScalarsTime = 0;
  vtkSmartPointer<vtkDataArray> ConvertedScalars;

  // Empty-space-skipping grid of the scalars above.
  voxx::BlockMinMaxGrid Grid;
  const void* GridData = nullptr;
  vtkMTimeType GridTime = 0;
  std::array<int, 3> GridDims{ { 0, 0, 0 } };
  int GridComponents = 0;
  int GridBlockSize = 0;
  // What the core derives from the grid and the transfer functions, kept between frames.
  voxx::RayCastCache Cache;

  // Transfer tables, keyed on the property, its MTime and the scalars' range.
  std::vector<voxx::ChannelTransfer> Channels;
  vtkVolumeProperty* ChannelsProperty = nullptr;
  vtkMTimeType ChannelsPropertyTime = 0;
  vtkMTimeType ChannelsScalarsTime = 0;
  int ChannelsComponents = 0;
  bool WarnedDependent = false;
  double AliasingWarnedFor = 0.0; // the sample distance last warned about (each value once)

  // Frame buffers, reused between renders.
  std::vector<float> Image;
  std::vector<unsigned char> Image8;
  std::vector<float> Depth;
  std::vector<float> TLimit;

  // Automatic image sample distance: the last interactive value and total time.
  double InteractiveImageSampleDistance = 0.0;
  double LastTotalTime = 0.0;

  // The last warning about the CUDA backend (each distinct one is given once).
  std::string LastCudaWarning;
#ifdef VOXX_HAVE_CUDA
  // One CUDA context per mapper, made on first use; the volume in it is keyed on the scalars.
  std::unique_ptr<voxx::cuda::Context> Cuda;
  const void* CudaData = nullptr;
  vtkMTimeType CudaTime = 0;
  std::array<int, 3> CudaDims{ { 0, 0, 0 } };
  int CudaComponents = 0;
  voxx::ScalarType CudaType = voxx::ScalarType::UInt8;
  bool CudaUploadFailed = false; // for the key above: do not retry every frame
  std::string CudaUploadError;
#endif

  void warn_cuda(vtkObject* self, const std::string& text)
  {
    if (text != this->LastCudaWarning)
    {
      this->LastCudaWarning = text;
      vtkWarningWithObjectMacro(self, << text);
    }
  }
};

//------------------------------------------------------------------------------
bool vtkVoxxRayCastMapper::IsCUDAAvailable()
{
#ifdef VOXX_HAVE_CUDA
  return voxx::cuda::device_count() > 0;
#else
  return false;
#endif
}

//------------------------------------------------------------------------------
std::string vtkVoxxRayCastMapper::GetCUDADeviceDescription()
{
#ifdef VOXX_HAVE_CUDA
  return voxx::cuda::device_description(0);
#else
  return "built without CUDA (no nvcc when Voxx was configured)";
#endif
}

//------------------------------------------------------------------------------
int vtkVoxxRayCastMapper::GetCUDADownsampleFactor()
{
#ifdef VOXX_HAVE_CUDA
  if (this->Internal->Cuda && this->Internal->Cuda->has_volume())
  {
    return this->Internal->Cuda->downsample_factor();
  }
#endif
  return 0;
}

//------------------------------------------------------------------------------
const char* vtkVoxxRayCastMapper::GetCUDAFilteringAsString()
{
  switch (this->CUDAFiltering)
  {
    case CUDA_FILTERING_FLOAT:
      return "Float";
    case CUDA_FILTERING_HARDWARE:
      return "Hardware";
    default:
      return "Exact";
  }
}

const char* vtkVoxxRayCastMapper::GetBackendAsString()
{
  switch (this->Backend)
  {
    case BACKEND_CPU:
      return "CPU";
    case BACKEND_CUDA:
      return "CUDA";
    default:
      return "Auto";
  }
}

//------------------------------------------------------------------------------
void vtkVoxxRayCastMapper::SetEmptySpaceBlockSize(int size)
{
  int b = 0;
  if (size > 0)
  {
    b = 2;
    while (b < 64 && 2 * b <= size)
      b *= 2;
  }
  if (b != this->EmptySpaceBlockSize)
  {
    this->EmptySpaceBlockSize = b;
    this->Modified();
  }
}

vtkVoxxRayCastMapper::vtkVoxxRayCastMapper()
  : Internal(new Internals)
{
  this->Internal->Display = vtkSmartPointer<vtkRayCastImageDisplayHelper>::Take(
    vtkRayCastImageDisplayHelper::New());
  if (!this->Internal->Display)
  {
    // No factory override registered (VTK::RenderingVolumeOpenGL2 not auto-initialised in this
    // program): use the OpenGL helper directly.
    this->Internal->Display = vtkSmartPointer<vtkOpenGLRayCastImageDisplayHelper>::New();
  }
  this->Internal->Display->PreMultipliedColorsOn();
  this->Internal->Display->SetPixelScale(1.0);
}

//------------------------------------------------------------------------------
vtkVoxxRayCastMapper::~vtkVoxxRayCastMapper() = default;

//------------------------------------------------------------------------------
void vtkVoxxRayCastMapper::ReleaseGraphicsResources(vtkWindow* win)
{
  if (this->Internal->Display && win)
  {
    this->Internal->Display->ReleaseGraphicsResources(win);
  }
}

//------------------------------------------------------------------------------
void vtkVoxxRayCastMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  Internals& in = *this->Internal;
  this->TimeToDraw = 0.0;
  if (!ren || !vol || !ren->GetRenderWindow() || !ren->GetActiveCamera())
  {
    return;
  }
  vtkImageData* input = vtkImageData::SafeDownCast(this->GetInput());
  if (!input)
  {
    vtkErrorMacro("No input, or the input is not a vtkImageData.");
    return;
  }
  vtkVolumeProperty* property = vol->GetProperty();
  if (!property)
  {
    vtkErrorMacro("The volume has no property.");
    return;
  }

  int extent[6];
  input->GetExtent(extent);
  const std::array<int, 3> dims{ { extent[1] - extent[0] + 1, extent[3] - extent[2] + 1,
    extent[5] - extent[4] + 1 } };
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1)
  {
    return; // empty extent: nothing to draw
  }

  // ---- Scalars --------------------------------------------------------------------------------
  int cellFlag = 0;
  vtkDataArray* scalars = vtkAbstractMapper::GetScalars(input, this->ScalarMode,
    this->ArrayAccessMode, this->ArrayId, this->ArrayName, cellFlag);
  if (!scalars)
  {
    vtkErrorMacro("No scalars to render.");
    return;
  }
  if (cellFlag)
  {
    vtkErrorMacro("Cell scalars are not supported: vtkVoxxRayCastMapper renders point data only.");
    return;
  }
  const int components = scalars->GetNumberOfComponents();
  if (components < 1 || components > 4)
  {
    vtkErrorMacro("Scalars with " << components << " components: 1 to 4 are supported.");
    return;
  }
  const vtkIdType voxels = static_cast<vtkIdType>(dims[0]) * dims[1] * dims[2];
  if (scalars->GetNumberOfTuples() < voxels)
  {
    vtkErrorMacro("The scalars have " << scalars->GetNumberOfTuples() << " tuples, the extent "
                                      << voxels << " points.");
    return;
  }

  // A contiguous array of a type the core reads; others are converted once per change.
  voxx::ScalarType scalarType;
  vtkDataArray* readable = scalars;
  if (in.SourceScalars != scalars || in.SourceScalarsTime != scalars->GetMTime())
  {
    in.ConvertedScalars = nullptr;
    in.SourceScalars = scalars;
    in.SourceScalarsTime = scalars->GetMTime();
    if (!to_scalar_type(scalars->GetDataType(), scalarType) || !scalars->HasStandardMemoryLayout())
    {
      const int type = to_scalar_type(scalars->GetDataType(), scalarType) ? scalars->GetDataType()
                                                                           : VTK_DOUBLE;
      in.ConvertedScalars = vtkSmartPointer<vtkDataArray>::Take(vtkDataArray::CreateDataArray(type));
      in.ConvertedScalars->SetNumberOfComponents(components);
      in.ConvertedScalars->SetNumberOfTuples(voxels);
      for (vtkIdType t = 0; t < voxels; ++t)
      {
        for (int c = 0; c < components; ++c)
        {
          in.ConvertedScalars->SetComponent(t, c, scalars->GetComponent(t, c));
        }
      }
    }
  }
  if (in.ConvertedScalars)
  {
    readable = in.ConvertedScalars;
  }
  to_scalar_type(readable->GetDataType(), scalarType);

  voxx::VolumeView view;
  view.data = readable->GetVoidPointer(0);
  view.type = scalarType;
  view.dims = dims;
  view.components = components;

  // ---- Transfer functions ---------------------------------------------------------------------
  if (!property->GetIndependentComponents() && components > 1)
  {
    if (!in.WarnedDependent)
    {
      vtkWarningMacro("IndependentComponents is off (dependent " << components
                                                                 << "-component mode) on the volume "
                                                                    "property: vtkVoxxRayCastMapper "
                                                                    "renders every component as "
                                                                    "an independent channel.");
      in.WarnedDependent = true;
    }
  }
  else
  {
    in.WarnedDependent = false;
  }
  if (in.ChannelsProperty != property || in.ChannelsPropertyTime != property->GetMTime() ||
    in.ChannelsScalarsTime != scalars->GetMTime() || in.ChannelsComponents != components ||
    in.Channels.empty())
  {
    in.Channels.clear();
    for (int c = 0; c < components; ++c)
    {
      const double weight = property->GetComponentWeight(c);
      if (!(weight > 0.0))
      {
        continue; // weight 0: never sampled
      }
      voxx::ChannelTransfer ch;
      ch.component = c;
      ch.weight = weight;
      ch.opacityUnitDistance = property->GetScalarOpacityUnitDistance(c);
      if (!(ch.opacityUnitDistance > 0.0))
      {
        ch.opacityUnitDistance = 1.0;
      }
      vtkPiecewiseFunction* opacity = property->GetScalarOpacity(c);
      const bool grey = property->GetColorChannels(c) == 1;
      vtkPiecewiseFunction* greyFn = grey ? property->GetGrayTransferFunction(c) : nullptr;
      vtkColorTransferFunction* rgbFn = grey ? nullptr : property->GetRGBTransferFunction(c);
      // The table covers the functions' ranges and the data's, so every value is looked up
      // inside it (functions with clamping off are 0 outside their range, as in VTK).
      double range[2];
      scalars->GetRange(range, c);
      if (!std::isfinite(range[0]) || !std::isfinite(range[1]) || range[0] > range[1])
      {
        range[0] = 0.0;
        range[1] = 1.0;
      }
      const double* fr = opacity->GetRange();
      range[0] = std::min(range[0], fr[0]);
      range[1] = std::max(range[1], fr[1]);
      fr = grey ? greyFn->GetRange() : rgbFn->GetRange();
      range[0] = std::min(range[0], fr[0]);
      range[1] = std::max(range[1], fr[1]);
      if (!(range[1] > range[0]))
      {
        range[1] = range[0] + 1.0;
      }
      ch.rangeMin = range[0];
      ch.rangeMax = range[1];
      ch.opacity.resize(TableSize);
      opacity->GetTable(range[0], range[1], TableSize, ch.opacity.data());
      ch.rgb.resize(3 * TableSize);
      if (grey)
      {
        std::vector<float> g(TableSize);
        greyFn->GetTable(range[0], range[1], TableSize, g.data());
        for (int i = 0; i < TableSize; ++i)
        {
          ch.rgb[3 * i] = ch.rgb[3 * i + 1] = ch.rgb[3 * i + 2] = g[i];
        }
      }
      else
      {
        rgbFn->GetTable(range[0], range[1], TableSize, ch.rgb.data());
      }
      for (float& v : ch.opacity)
      {
        v = std::min(1.0f, std::max(0.0f, v));
      }
      for (float& v : ch.rgb)
      {
        v = std::min(1.0f, std::max(0.0f, v));
      }
      in.Channels.push_back(std::move(ch));
    }
    in.ChannelsProperty = property;
    in.ChannelsPropertyTime = property->GetMTime();
    in.ChannelsScalarsTime = scalars->GetMTime();
    in.ChannelsComponents = components;
  }
  if (in.Channels.empty())
  {
    return; // every component has weight 0
  }

  // ---- Empty-space-skipping grid (CPU backend; the CUDA backend builds its own on the device) ---
  auto cpu_grid = [&]() -> const voxx::BlockMinMaxGrid* {
    const voxx::BlockMinMaxGrid* grid = nullptr;
    this->LastEmptySpaceBlockSize = 0;
    if (this->EmptySpaceSkipping)
    {
      // Automatic: 4-voxel blocks up to 2^25 voxels (measured faster on sparse data), 8 above
      // (8 times fewer blocks; a dense 512^3 maximum was slower with 4).
      const int blockSize = this->EmptySpaceBlockSize > 0 ? this->EmptySpaceBlockSize
        : (double(dims[0]) * dims[1] * dims[2] <= double(1 << 25) ? 4 : 8);
      if (in.GridData != view.data || in.GridTime != readable->GetMTime() || in.GridDims != dims ||
        in.GridComponents != components || in.GridBlockSize != blockSize || in.Grid.empty())
      {
        voxx::BlockMinMaxGrid::Options options;
        options.maxThreads = this->NumberOfThreads;
        options.blockSize = blockSize;
        if (in.Grid.build(view, options) != voxx::BlockMinMaxGrid::Status::Ok)
        {
          vtkWarningMacro("Empty-space skipping disabled: " << in.Grid.error());
        }
        in.GridData = view.data;
        in.GridTime = readable->GetMTime();
        in.GridDims = dims;
        in.GridComponents = components;
        in.GridBlockSize = blockSize;
      }
      if (!in.Grid.empty())
      {
        grid = &in.Grid;
        this->LastEmptySpaceBlockSize = in.Grid.block_size();
      }
    }
    return grid;
  };

  // ---- Index space ------------------------------------------------------------------------------
  // world = volumeMatrix · (origin + direction · diag(spacing) · (index + extentMin))
  const double* origin = input->GetOrigin();
  const double* spacing = input->GetSpacing();
  vtkMatrix3x3* direction = input->GetDirectionMatrix();
  Mat4 dataToIndexless{}; // index (relative to the extent) → data coordinates
  for (int r = 0; r < 3; ++r)
  {
    double t = origin[r];
    for (int c = 0; c < 3; ++c)
    {
      const double e = direction->GetElement(r, c) * spacing[c];
      dataToIndexless[4 * r + c] = e;
      t += e * extent[2 * c];
    }
    dataToIndexless[4 * r + 3] = t;
  }
  dataToIndexless[15] = 1.0;
  const Mat4 indexToWorld = multiply(to_array(vol->GetMatrix()), dataToIndexless);
  Mat4 worldToIndex;
  if (!invert(indexToWorld, worldToIndex))
  {
    vtkErrorMacro("Singular index-to-world matrix (zero spacing or a degenerate volume matrix).");
    return;
  }

  // ---- Image size ---------------------------------------------------------------------------
  int vpWidth = 0, vpHeight = 0, vpX = 0, vpY = 0;
  ren->GetTiledSizeAndOrigin(&vpWidth, &vpHeight, &vpX, &vpY);
  if (vpWidth < 1 || vpHeight < 1)
  {
    return;
  }
  double isd = this->ImageSampleDistance;
  if (this->AutoAdjustSampleDistances)
  {
    const double lo = std::min(this->MinimumImageSampleDistance, this->MaximumImageSampleDistance);
    const double hi = std::max(this->MinimumImageSampleDistance, this->MaximumImageSampleDistance);
    const double allocated = vol->GetAllocatedRenderTime();
    if (allocated > 0.0 && allocated < 1.0)
    {
      // Interactive: time ∝ rays ∝ 1 / isd², so scale isd by √(last time / allowed time).
      double next = in.InteractiveImageSampleDistance > 0 ? in.InteractiveImageSampleDistance : lo;
      if (in.LastTotalTime > 0.0)
      {
        next *= std::sqrt(in.LastTotalTime / allocated);
      }
      isd = std::min(hi, std::max(lo, next));
      in.InteractiveImageSampleDistance = isd;
    }
    else
    {
      isd = lo;
    }
  }
  const int width = std::max(2, static_cast<int>(std::ceil(vpWidth / isd)));
  const int height = std::max(2, static_cast<int>(std::ceil(vpHeight / isd)));
  this->LastImageSampleDistance = isd;

  // ---- Rays ---------------------------------------------------------------------------------
  // The display helper maps ray 0 to the viewport's left edge and ray width−1 to its right edge
  // (texture coordinates from the first to the last texel centre): ray x sits at
  // NDC −1 + 2x / (width − 1).
  vtkCamera* camera = ren->GetActiveCamera();
  const double aspect = ren->GetTiledAspectRatio();
  const Mat4 worldToNdc = to_array(camera->GetCompositeProjectionTransformMatrix(aspect, -1, 1));
  Mat4 ndcToWorld;
  if (!invert(worldToNdc, ndcToWorld))
  {
    vtkErrorMacro("Singular camera projection.");
    return;
  }
  const Mat4 ndcToIndex = multiply(worldToIndex, ndcToWorld);
  const Mat4 indexToNdc = multiply(worldToNdc, indexToWorld);
  auto ndc_x = [width](double x) { return -1.0 + 2.0 * x / (width - 1); };
  auto ndc_y = [height](double y) { return -1.0 + 2.0 * y / (height - 1); };
  auto unproject = [&ndcToIndex](double x, double y, double z, double out[3]) {
    const double p[3] = { x, y, z };
    return project(ndcToIndex, p, out);
  };

  voxx::RayCastParams params;
  params.width = width;
  params.height = height;
  {
    double p00[3], p10[3], p01[3];
    for (int plane = 0; plane < 2; ++plane)
    {
      const double z = plane == 0 ? -1.0 : 1.0;
      unproject(ndc_x(0), ndc_y(0), z, p00);
      unproject(ndc_x(1), ndc_y(0), z, p10);
      unproject(ndc_x(0), ndc_y(1), z, p01);
      std::array<double, 3>& o = plane == 0 ? params.near0 : params.far0;
      std::array<double, 3>& dx = plane == 0 ? params.nearDx : params.farDx;
      std::array<double, 3>& dy = plane == 0 ? params.nearDy : params.farDy;
      for (int a = 0; a < 3; ++a)
      {
        dx[a] = p10[a] - p00[a];
        dy[a] = p01[a] - p00[a];
        o[a] = p00[a] - 0.5 * dx[a] - 0.5 * dy[a];
      }
    }
  }
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      params.indexToWorld[3 * r + c] = indexToWorld[4 * r + c];
    }
  }

  // ---- Sampling, blending, interpolation ---------------------------------------------------------
  double sampleDistance = this->SampleDistance;
  const double smallest = std::min({ std::abs(spacing[0]), std::abs(spacing[1]),
    std::abs(spacing[2]) });
  if (!(sampleDistance > 0.0) || !std::isfinite(sampleDistance))
  {
    vtkWarningMacro("SampleDistance " << sampleDistance << " is not positive: using the smallest "
                                                            "spacing, "
                                      << smallest << ".");
    sampleDistance = smallest > 0.0 ? smallest : 1.0;
  }
  // More than 64 samples per voxel changes nothing visible but the time; a tiny positive value
  // (1e-12) would otherwise hang the render.
  if (smallest > 0.0 && sampleDistance < smallest / 64)
  {
    vtkWarningMacro("SampleDistance " << sampleDistance << " is below 1/64 of the smallest spacing: using "
                                      << smallest / 64 << ".");
    sampleDistance = smallest / 64;
  }
  params.sampleDistance = sampleDistance;
  // Aliasing: along the view direction, samples farther apart than one voxel (in some axis) can
  // step over structures one voxel thin (the stability study in Documentation/SpeedAccuracy.md).
  // Warned once per sample distance, not per frame.
  {
    double a[3], b[3];
    unproject(0.0, 0.0, -1.0, a);
    unproject(0.0, 0.0, 1.0, b);
    const double di[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
    double dw[3];
    for (int r = 0; r < 3; ++r)
    {
      dw[r] = indexToWorld[4 * r] * di[0] + indexToWorld[4 * r + 1] * di[1] + indexToWorld[4 * r + 2] * di[2];
    }
    const double length = std::sqrt(dw[0] * dw[0] + dw[1] * dw[1] + dw[2] * dw[2]);
    double voxelsPerSample = 0.0;
    for (int c = 0; c < 3 && length > 0.0; ++c)
    {
      voxelsPerSample = std::max(voxelsPerSample, std::abs(di[c]) * sampleDistance / length);
    }
    if (voxelsPerSample > 1.0 + 1e-6 && sampleDistance != in.AliasingWarnedFor)
    {
      vtkWarningMacro("SampleDistance " << sampleDistance << " steps " << voxelsPerSample
        << " voxels per sample along the view direction: structures thinner than a step can "
           "fall between samples (aliasing: a maximum can lose up to half its peak per voxel of "
           "step). For full accuracy use at most one voxel per step, e.g. "
        << sampleDistance / voxelsPerSample << ".");
      in.AliasingWarnedFor = sampleDistance;
    }
  }
  switch (this->BlendMode)
  {
    case vtkVolumeMapper::COMPOSITE_BLEND:
      params.blend = voxx::BlendMode::Composite;
      break;
    case vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND:
      params.blend = voxx::BlendMode::Maximum;
      break;
    case vtkVolumeMapper::AVERAGE_INTENSITY_BLEND:
      params.blend = voxx::BlendMode::Average;
      break;
    default:
      vtkWarningMacro("Blend mode " << blend_mode_name(this->BlendMode)
                                    << " is not supported: rendering as Composite.");
      params.blend = voxx::BlendMode::Composite;
      break;
  }
  params.interpolation = property->GetInterpolationType() == VTK_NEAREST_INTERPOLATION
    ? voxx::Interpolation::Nearest
    : voxx::Interpolation::Linear;
  params.channels = in.Channels;
  params.earlyTerminationOpacity = this->EarlyTerminationOpacity;
  // vtkVolumeMapper::AverageIPScalarRange: VTK's default (VTK_FLOAT_MIN, VTK_FLOAT_MAX) means
  // every sample, as does any bound at or beyond the float range.
  params.averageRange = { this->AverageIPScalarRange[0] <= double(VTK_FLOAT_MIN)
      ? -std::numeric_limits<double>::infinity()
      : this->AverageIPScalarRange[0],
    this->AverageIPScalarRange[1] >= double(VTK_FLOAT_MAX) ? std::numeric_limits<double>::infinity()
                                                           : this->AverageIPScalarRange[1] };
  params.emptySpaceSkipping = this->EmptySpaceSkipping != 0;
  params.threads = this->NumberOfThreads;
  params.cache = &in.Cache;

  // ---- Cropping (data coordinates → index space, as vtkVolumeMapper does) ----------------------
  if (this->Cropping)
  {
    params.cropping = true;
    params.croppingRegionFlags = this->CroppingRegionFlags;
    const double* bounds = input->GetBounds();
    for (int i = 0; i < 6; ++i)
    {
      double physical[3] = { bounds[0], bounds[2], bounds[4] };
      physical[i / 2] = this->CroppingRegionPlanes[i];
      double ijk[3];
      input->TransformPhysicalPointToContinuousIndex(physical, ijk);
      params.croppingPlanes[i] = ijk[i / 2] - extent[2 * (i / 2)];
    }
    for (int a = 0; a < 3; ++a)
    {
      if (params.croppingPlanes[2 * a] > params.croppingPlanes[2 * a + 1])
      {
        std::swap(params.croppingPlanes[2 * a], params.croppingPlanes[2 * a + 1]);
      }
    }
  }

  // ---- Clipping planes (world n·(x − o) >= 0 → index a·i + b·j + c·k + d >= 0) ------------------
  if (vtkPlaneCollection* planes = this->GetClippingPlanes())
  {
    planes->InitTraversal();
    while (vtkPlane* plane = planes->GetNextItem())
    {
      const double* n = plane->GetNormal();
      const double* o = plane->GetOrigin();
      std::array<double, 4> h{};
      for (int c = 0; c < 4; ++c)
      {
        h[c] = n[0] * indexToWorld[c] + n[1] * indexToWorld[4 + c] + n[2] * indexToWorld[8 + c];
      }
      h[3] -= n[0] * o[0] + n[1] * o[1] + n[2] * o[2];
      params.clipPlanes.push_back(h);
    }
  }

  // ---- Opaque geometry: depth → ray parameter -----------------------------------------------
  vtkRenderWindow* window = ren->GetRenderWindow();
  params.tLimit = nullptr;
  if (ren->GetNumberOfPropsRendered() > 0)
  {
    in.Depth.resize(static_cast<std::size_t>(vpWidth) * vpHeight);
    if (window->GetZbufferData(vpX, vpY, vpX + vpWidth - 1, vpY + vpHeight - 1, in.Depth.data()))
    {
      in.TLimit.assign(static_cast<std::size_t>(width) * height, 2.0f);
      bool any = false;
      for (int y = 0; y < height; ++y)
      {
        const int py = std::min(vpHeight - 1,
          static_cast<int>(std::floor(static_cast<double>(y) * vpHeight / (height - 1))));
        for (int x = 0; x < width; ++x)
        {
          const int px = std::min(vpWidth - 1,
            static_cast<int>(std::floor(static_cast<double>(x) * vpWidth / (width - 1))));
          const float depth = in.Depth[static_cast<std::size_t>(py) * vpWidth + px];
          if (!(depth < 1.0f))
          {
            continue;
          }
          double hit[3], nearP[3], farP[3];
          unproject(ndc_x(x), ndc_y(y), 2.0 * depth - 1.0, hit);
          double d2 = 0, proj = 0;
          for (int a = 0; a < 3; ++a)
          {
            nearP[a] = params.near0[a] + (x + 0.5) * params.nearDx[a] + (y + 0.5) * params.nearDy[a];
            farP[a] = params.far0[a] + (x + 0.5) * params.farDx[a] + (y + 0.5) * params.farDy[a];
            const double d = farP[a] - nearP[a];
            d2 += d * d;
            proj += (hit[a] - nearP[a]) * d;
          }
          if (d2 > 0.0)
          {
            in.TLimit[static_cast<std::size_t>(y) * width + x] =
              static_cast<float>(std::max(0.0, proj / d2));
            any = true;
          }
        }
      }
      if (any)
      {
        params.tLimit = in.TLimit.data();
      }
    }
  }

  // ---- Cast ---------------------------------------------------------------------------------
  const auto start = std::chrono::steady_clock::now();
  const unsigned char* image8 = nullptr; // the 8-bit image to display
  bool useCuda = false;
  switch (this->Backend)
  {
    case BACKEND_CPU:
      break;
    case BACKEND_CUDA:
      useCuda = true;
      break;
    default:
      useCuda = vtkVoxxRayCastMapper::IsCUDAAvailable();
      break;
  }
  if (useCuda)
  {
#ifdef VOXX_HAVE_CUDA
    std::string why;
    std::string reason;
    voxx::cuda::SampleType cudaType;
    if (voxx::cuda::device_count(&reason) == 0)
    {
      why = "no CUDA device (" + reason + ")";
    }
    else if (!to_cuda_type(view.type, cudaType))
    {
      why = std::string("the CUDA backend reads uint8, uint16, int16 and float32 scalars, not ") +
        readable->GetDataTypeAsString();
    }
    else if (params.clipPlanes.size() > static_cast<std::size_t>(voxx::cuda::MaxClipPlanes))
    {
      why = "the CUDA backend takes at most " + std::to_string(voxx::cuda::MaxClipPlanes) + " clipping planes";
    }
    else
    {
      if (!in.Cuda)
      {
        in.Cuda.reset(new voxx::cuda::Context);
      }
      const bool sameVolume = in.CudaData == view.data && in.CudaTime == readable->GetMTime() &&
        in.CudaDims == dims && in.CudaComponents == components && in.CudaType == view.type;
      if (!sameVolume)
      {
        in.CudaData = view.data;
        in.CudaTime = readable->GetMTime();
        in.CudaDims = dims;
        in.CudaComponents = components;
        in.CudaType = view.type;
        voxx::cuda::VolumeDesc desc;
        desc.data = view.data;
        desc.type = cudaType;
        desc.dims[0] = dims[0];
        desc.dims[1] = dims[1];
        desc.dims[2] = dims[2];
        desc.components = components;
        voxx::cuda::UploadOptions options;
        options.downsampleToFit = this->Backend == BACKEND_CUDA; // Auto: the CPU at full resolution
        voxx::cuda::UploadStats upload;
        const voxx::cuda::Status s = in.Cuda->upload_volume(desc, &upload, options);
        in.CudaUploadFailed = !s.ok;
        in.CudaUploadError = s.message;
        if (s.ok && upload.downsample > 1)
        {
          in.warn_cuda(this, "The " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
              std::to_string(dims[2]) + " volume does not fit the GPU's free memory: rendering a copy reduced " +
              std::to_string(upload.downsample) + "x on every axis on the GPU (use SetBackendToCPU() for full resolution).");
        }
      }
      if (in.CudaUploadFailed)
      {
        why = in.CudaUploadError;
      }
      else
      {
        voxx::cuda::RayCastStats cs;
        const voxx::cuda::Status s = in.Cuda->ray_cast_rgba8(
          to_cuda_params(params, this->CUDAFiltering), &image8, &cs);
        if (!s.ok)
        {
          why = s.message;
          image8 = nullptr;
        }
        else
        {
          this->LastSampleCount = cs.samples;
          this->LastSkippedSampleCount = cs.samplesSkipped;
          this->LastRayCount = cs.rays;
          this->LastBackend = BACKEND_CUDA;
        }
      }
    }
    if (!image8)
    {
      in.warn_cuda(this, "CUDA backend: " + why + "; rendering on the CPU.");
    }
#else
    if (this->Backend == BACKEND_CUDA)
    {
      in.warn_cuda(this, "CUDA backend requested, but Voxx was built without CUDA; rendering on the CPU.");
    }
#endif
  }
  if (!image8)
  {
    const voxx::BlockMinMaxGrid* grid = cpu_grid();
    params.emptySpaceSkipping = params.emptySpaceSkipping && grid != nullptr;
    in.Image.resize(static_cast<std::size_t>(width) * height * 4);
    in.Image8.resize(in.Image.size());
    params.rgba8 = in.Image8.data(); // converted tile by tile by the casting threads
    voxx::RayCastStats stats;
    std::string error;
    const bool ok = voxx::ray_cast(view, params, grid, in.Image.data(), &stats, error);
    this->LastSampleCount = stats.samples;
    this->LastSkippedSampleCount = stats.samplesSkipped;
    this->LastRayCount = stats.rays;
    this->LastBackend = BACKEND_CPU;
    if (!ok)
    {
      this->LastRenderTimeInSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      vtkErrorMacro("Ray casting failed: " << error);
      return;
    }
    image8 = in.Image8.data();
  }
  this->LastRenderTimeInSeconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // ---- Display --------------------------------------------------------------------------------
  // Draw the image at the depth of the volume's nearest corner (clamped like
  // vtkFixedPointVolumeRayCastMapper), so geometry in front of the volume hides it while the
  // volume composites over what lies behind (the rays themselves stop at the z-buffer).
  float requestedDepth = 1.0f;
  bool cornerBehind = false;
  for (int corner = 0; corner < 8; ++corner)
  {
    const double p[3] = { (corner & 1) ? dims[0] - 1.0 : 0.0, (corner & 2) ? dims[1] - 1.0 : 0.0,
      (corner & 4) ? dims[2] - 1.0 : 0.0 };
    double ndc[3];
    if (!project(indexToNdc, p, ndc))
    {
      cornerBehind = true;
      continue;
    }
    requestedDepth = std::min(requestedDepth, static_cast<float>(0.5 * (ndc[2] + 1.0)));
  }
  if (cornerBehind || !(requestedDepth > 0.001f))
  {
    requestedDepth = 0.001f;
  }
  requestedDepth = std::min(requestedDepth, 0.999f);

  int imageSize[2] = { width, height };
  int viewportSize[2] = { width, height };
  int inUseSize[2] = { width, height };
  int imageOrigin[2] = { 0, 0 };
  // (The helper only reads the image; the CUDA image lives in the context's pinned buffer.)
  in.Display->RenderTexture(vol, ren, imageSize, viewportSize, inUseSize, imageOrigin, requestedDepth,
    const_cast<unsigned char*>(image8));

  const double total =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  in.LastTotalTime = total;
  this->TimeToDraw = total;
}

//------------------------------------------------------------------------------
void vtkVoxxRayCastMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "ImageSampleDistance: " << this->ImageSampleDistance << "\n";
  os << indent << "MinimumImageSampleDistance: " << this->MinimumImageSampleDistance << "\n";
  os << indent << "MaximumImageSampleDistance: " << this->MaximumImageSampleDistance << "\n";
  os << indent << "AutoAdjustSampleDistances: " << (this->AutoAdjustSampleDistances ? "On" : "Off")
     << "\n";
  os << indent << "EarlyTerminationOpacity: " << this->EarlyTerminationOpacity << "\n";
  os << indent << "EmptySpaceSkipping: " << (this->EmptySpaceSkipping ? "On" : "Off") << "\n";
  os << indent << "EmptySpaceBlockSize: " << this->EmptySpaceBlockSize << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "Backend: " << this->GetBackendAsString() << "\n";
  os << indent << "LastBackend: "
     << (this->LastBackend == BACKEND_CUDA ? "CUDA" : (this->LastBackend == BACKEND_CPU ? "CPU" : "(none)")) << "\n";
  os << indent << "CUDAFiltering: " << this->GetCUDAFilteringAsString() << "\n";
  os << indent << "LastSampleCount: " << this->LastSampleCount << "\n";
  os << indent << "LastSkippedSampleCount: " << this->LastSkippedSampleCount << "\n";
  os << indent << "LastRayCount: " << this->LastRayCount << "\n";
  os << indent << "LastRenderTimeInSeconds: " << this->LastRenderTimeInSeconds << "\n";
  os << indent << "LastImageSampleDistance: " << this->LastImageSampleDistance << "\n";
  os << indent << "DisplayHelper: "
     << (this->Internal->Display ? this->Internal->Display->GetClassName() : "(none)") << "\n";
}
