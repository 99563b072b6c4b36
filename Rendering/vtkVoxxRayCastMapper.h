/**
 * @class   vtkVoxxRayCastMapper
 * @brief   CPU ray-cast volume mapper for 1–4 channel microscopy volumes (Voxx core)
 *
 * A thin VTK wrapper around voxx::ray_cast (Rendering/Core/RayCaster.h): it turns the camera,
 * the volume matrix, the input's origin/spacing/direction/extent, the vtkVolumeProperty, the
 * cropping settings, the clipping planes and the z-buffer of opaque geometry into the core's
 * index-space parameters, casts the rays on std::threads (both cores work inside ParaView too,
 * whatever VTK's SMP backend) and draws the premultiplied RGBA image with a
 * vtkRayCastImageDisplayHelper, as vtkFixedPointVolumeRayCastMapper does.
 *
 * Input: vtkImageData with point scalars of 1 to 4 components (chosen with ScalarMode /
 * ArrayAccessMode / ArrayId / ArrayName as in every vtkAbstractMapper); cell data is refused
 * with an error. Components are always rendered as independent channels: each has its own
 * colour (RGB or grey) and scalar opacity function, unit distance and component weight (weight 0:
 * the channel is never sampled). With IndependentComponents off (VTK's dependent mode, 2 or 4
 * components) the mapper warns and still renders the channels independently.
 *
 * Blend modes: COMPOSITE_BLEND, MAXIMUM_INTENSITY_BLEND and AVERAGE_INTENSITY_BLEND; any other
 * mode warns and renders as composite.
 *
 * Image placement: the ray image of W × H rays is drawn by the display helper as a texture over
 * the whole viewport, which puts ray 0 on the viewport's left edge and ray W−1 on its right edge
 * (the helper's texture coordinates run from the first to the last texel centre). The rays are
 * cast at exactly those positions, so the displayed image is a geometrically exact bilinear
 * interpolation of the rays.
 *
 * Opaque geometry: the z-buffer is read (when the renderer has drawn props) and each ray stops at
 * the geometry's depth; the image is drawn at the depth of the volume's nearest corner, so
 * geometry in front of the volume hides it and the volume composites over geometry behind it.
 *
 * Backends (Backend): the CPU core, or its CUDA twin (CUDA/, voxx::cuda::Context: the same rays,
 * samples, tables and skipping, the volume in a 3D texture), when Voxx was built with nvcc and a
 * device is present. Auto (the default) takes CUDA when a device is present, else the CPU. The
 * GPU image is converted to 8 bits on the device, read back and drawn by the same display helper.
 * Whenever the GPU cannot render a frame (no device, a sample type it does not read, more than
 * 16 clipping planes, a CUDA error) the mapper warns once and renders that frame on the CPU. Under
 * BACKEND_CUDA a volume larger than the card's free memory is uploaded as a copy reduced by the
 * smallest integer factor that fits, with a warning (under Auto it is rendered on the CPU). One
 * CUDA context per mapper.
 */
#ifndef vtkVoxxRayCastMapper_h
#define vtkVoxxRayCastMapper_h

#include "VoxxRenderingModule.h" // for export macro
#include "vtkVolumeMapper.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class VOXXRENDERING_EXPORT vtkVoxxRayCastMapper : public vtkVolumeMapper
{
public:
  static vtkVoxxRayCastMapper* New();
  vtkTypeMacro(vtkVoxxRayCastMapper, vtkVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * Distance between samples along a ray, in world units. Values <= 0 warn and use the smallest
   * spacing of the input. Default 1.0.
   */
  vtkSetMacro(SampleDistance, double);
  vtkGetMacro(SampleDistance, double);
  ///@}

  ///@{
  /**
   * Pixels of the viewport per ray, along each axis (1 = one ray per pixel). Used as given when
   * AutoAdjustSampleDistances is off. Clamped to [0.1, 100]. Default 1.0.
   */
  vtkSetClampMacro(ImageSampleDistance, double, 0.1, 100.0);
  vtkGetMacro(ImageSampleDistance, double);
  ///@}

  ///@{
  /**
   * Range of the image sample distance when AutoAdjustSampleDistances is on. Defaults 1 and 4.
   */
  vtkSetClampMacro(MinimumImageSampleDistance, double, 0.1, 100.0);
  vtkGetMacro(MinimumImageSampleDistance, double);
  vtkSetClampMacro(MaximumImageSampleDistance, double, 0.1, 100.0);
  vtkGetMacro(MaximumImageSampleDistance, double);
  ///@}

  ///@{
  /**
   * While the render window asks for interactive frame rates (the volume's allocated render time
   * below one second), grow or shrink the image sample distance between the minimum and the
   * maximum so that rendering meets the allocated time; still renders use the minimum. Default on.
   */
  vtkSetClampMacro(AutoAdjustSampleDistances, vtkTypeBool, 0, 1);
  vtkGetMacro(AutoAdjustSampleDistances, vtkTypeBool);
  vtkBooleanMacro(AutoAdjustSampleDistances, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Composite blending stops a ray once its opacity reaches this (1 = never). Default 0.99.
   */
  vtkSetClampMacro(EarlyTerminationOpacity, double, 0.0, 1.0);
  vtkGetMacro(EarlyTerminationOpacity, double);
  ///@}

  ///@{
  /**
   * Skip blocks that the transfer functions make invisible (per-block min/max grid, rebuilt only
   * when the input scalars change). Default on.
   */
  vtkSetClampMacro(EmptySpaceSkipping, vtkTypeBool, 0, 1);
  vtkGetMacro(EmptySpaceSkipping, vtkTypeBool);
  vtkBooleanMacro(EmptySpaceSkipping, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Edge of the skipping grid's blocks in voxels: 0 = automatic (the default), else 2, 4, 8,
   * 16, 32 or 64 (other values are rounded down to one of these). Automatic takes 4 for volumes
   * of up to 2^25 voxels and 8 above. Smaller blocks follow sparse data more closely (fewer
   * samples in front of and around the objects) but cost 16 bytes a block and component for the
   * grid and more blocks to test; on a dense 512^3 volume the maximum blend was 15 % slower with
   * 4 than with 8 (Documentation/RayCaster.md). GetLastEmptySpaceBlockSize() tells the size the
   * last render used (0: no grid).
   */
  void SetEmptySpaceBlockSize(int size);
  vtkGetMacro(EmptySpaceBlockSize, int);
  vtkGetMacro(LastEmptySpaceBlockSize, int);
  ///@}

  ///@{
  /**
   * Threads that cast rays, the calling thread included; 0 = all cores. Default 0.
   */
  vtkSetClampMacro(NumberOfThreads, int, 0, 1024);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /**
   * Statistics of the last render (for benchmarks): samples taken, sample positions skipped by
   * empty-space skipping, rays that met the volume, wall time of the ray casting and the image
   * sample distance used. All 0 before the first render.
   */
  vtkGetMacro(LastSampleCount, vtkTypeUInt64);
  vtkGetMacro(LastSkippedSampleCount, vtkTypeUInt64);
  vtkGetMacro(LastRayCount, vtkTypeUInt64);
  vtkGetMacro(LastRenderTimeInSeconds, double);
  vtkGetMacro(LastImageSampleDistance, double);
  ///@}

  enum BackendType
  {
    BACKEND_AUTO = 0, // CUDA when a CUDA device is present, else CPU
    BACKEND_CPU = 1,
    BACKEND_CUDA = 2 // CUDA, falling back to the CPU (with a warning) when it cannot render
  };

  ///@{
  /**
   * Where the rays are cast. Default BACKEND_AUTO: the GPU when one is present (its images match
   * the CPU core's within 1/255 with the default Float interpolation, as with Exact; tested on
   * an NVIDIA H100 and an H200, Documentation/CUDA.md), else the CPU, silently. Under Auto a
   * volume that does not fit the card is rendered on the CPU at full resolution (with a
   * warning); under CUDA a reduced copy is rendered on the GPU.
   */
  vtkSetClampMacro(Backend, int, BACKEND_AUTO, BACKEND_CUDA);
  vtkGetMacro(Backend, int);
  void SetBackendToAuto() { this->SetBackend(BACKEND_AUTO); }
  void SetBackendToCPU() { this->SetBackend(BACKEND_CPU); }
  void SetBackendToCUDA() { this->SetBackend(BACKEND_CUDA); }
  const char* GetBackendAsString();
  ///@}

  /**
   * The backend that rendered the last frame (BACKEND_CPU or BACKEND_CUDA; BACKEND_AUTO before the
   * first frame).
   */
  vtkGetMacro(LastBackend, int);

  enum CUDAFilteringType
  {
    CUDA_FILTERING_EXACT = 0,   // interpolated as the CPU core does, to the bit
    CUDA_FILTERING_FLOAT = 1,   // full-precision weights with fused multiply-adds (not to the bit)
    CUDA_FILTERING_HARDWARE = 2 // the texture unit's trilinear filtering (8-bit weights)
  };

  ///@{
  /**
   * CUDA backend: how samples are interpolated between voxels.
   * - Float (default): the CPU core's trilinear interpolation with full-precision weights and
   *   fused multiply-adds, from two gathers of a 2D texture of the slices (one-component
   *   volumes; others are rendered as Exact): the values within a few units in the last place
   *   of the CPU's; in every test scene as close to the CPU image as Exact (0.46/255 at worst),
   *   and 1.3-1.4x faster than Exact on dense data.
   * - Exact: as the CPU core does, operation for operation in single precision, from the voxel
   *   values (the same gathers for one component, or eight loads of a linear copy, when the
   *   card has room; else eight point fetches), so the sample values are the CPU's to the bit
   *   and the image is within 1/255 of it.
   * - Hardware: the texture unit's trilinear filtering (one fetch a sample, the fastest), whose
   *   weights have 8 fractional bits: measured up to 17.7/255 from the CPU image in single
   *   pixels (mean 0.01/255) on noisy data.
   * Documentation/CUDA.md has the measured speed and accuracy of each.
   */
  vtkSetClampMacro(CUDAFiltering, int, CUDA_FILTERING_EXACT, CUDA_FILTERING_HARDWARE);
  vtkGetMacro(CUDAFiltering, int);
  void SetCUDAFilteringToExact() { this->SetCUDAFiltering(CUDA_FILTERING_EXACT); }
  void SetCUDAFilteringToFloat() { this->SetCUDAFiltering(CUDA_FILTERING_FLOAT); }
  void SetCUDAFilteringToHardware() { this->SetCUDAFiltering(CUDA_FILTERING_HARDWARE); }
  const char* GetCUDAFilteringAsString();
  ///@}

  ///@{
  /**
   * The older switch between CUDAFiltering Exact (on) and Hardware (off); Get is true when
   * CUDAFiltering is Exact (so false by default, Float).
   */
  void SetCUDAExactInterpolation(vtkTypeBool exact)
  {
    this->SetCUDAFiltering(exact ? CUDA_FILTERING_EXACT : CUDA_FILTERING_HARDWARE);
  }
  vtkTypeBool GetCUDAExactInterpolation() { return this->CUDAFiltering == CUDA_FILTERING_EXACT; }
  void CUDAExactInterpolationOn() { this->SetCUDAExactInterpolation(1); }
  void CUDAExactInterpolationOff() { this->SetCUDAExactInterpolation(0); }
  ///@}

  /**
   * Whether this build has the CUDA backend and a CUDA device is present.
   */
  static bool IsCUDAAvailable();
  /**
   * The CUDA device Auto would use ("NVIDIA H100 80GB HBM3, compute 9.0, 81559 MiB"), or why
   * there is none ("built without CUDA", "cudaGetDeviceCount: no CUDA-capable device ...").
   */
  static std::string GetCUDADeviceDescription();

  /**
   * CUDA backend: the factor by which the uploaded volume was reduced to fit the card (1: full
   * resolution, 0: nothing uploaded).
   */
  int GetCUDADownsampleFactor();

  /**
   * Renders the volume (called by vtkVolume during the volumetric pass).
   */
  void Render(vtkRenderer* ren, vtkVolume* vol) override;

  /**
   * Releases the display helper's texture and shader.
   */
  void ReleaseGraphicsResources(vtkWindow* win) override;

protected:
  vtkVoxxRayCastMapper();
  ~vtkVoxxRayCastMapper() override;

  double SampleDistance = 1.0;
  double ImageSampleDistance = 1.0;
  double MinimumImageSampleDistance = 1.0;
  double MaximumImageSampleDistance = 4.0;
  vtkTypeBool AutoAdjustSampleDistances = 1;
  double EarlyTerminationOpacity = 0.99;
  int EmptySpaceBlockSize = 0;
  int LastEmptySpaceBlockSize = 0;
  vtkTypeBool EmptySpaceSkipping = 1;
  int NumberOfThreads = 0;
  int Backend = BACKEND_AUTO;
  int LastBackend = BACKEND_AUTO;
  int CUDAFiltering = CUDA_FILTERING_FLOAT;

  vtkTypeUInt64 LastSampleCount = 0;
  vtkTypeUInt64 LastSkippedSampleCount = 0;
  vtkTypeUInt64 LastRayCount = 0;
  double LastRenderTimeInSeconds = 0.0;
  double LastImageSampleDistance = 0.0;

private:
  vtkVoxxRayCastMapper(const vtkVoxxRayCastMapper&) = delete;
  void operator=(const vtkVoxxRayCastMapper&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Internal;
};

#endif
