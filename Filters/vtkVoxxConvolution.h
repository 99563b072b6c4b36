/**
 * @class   vtkVoxxConvolution
 * @brief   2D/3D image convolution: Gaussian, box, Laplacian, sharpen, Sobel, median, custom
 *
 * vtkVoxxConvolution filters one point-data array of a vtkImageData (the active scalars unless
 * SetInputArrayToProcess picks another), every component on its own, with:
 *
 * - Gaussian: sigma per axis in world units (StandardDeviation, divided by the spacing), cut at
 *   RadiusFactor sigmas and normalised; runs separably.
 * - Box: the mean over KernelSize voxels; separable.
 * - Laplacian: sum over the axes of the second difference divided by spacing^2.
 * - Sharpen: unsharp mask, in + SharpenAmount (in - Gaussian(in)), the Gaussian as above.
 * - Sobel: gradient magnitude; per axis the central difference / (2 spacing), smoothed by
 *   [1 2 1]/4 across; a ramp of slope a gives |a|.
 * - Median: over KernelSize voxels (NaN ignored).
 * - Custom: KernelSize coefficients (SetKernel, or AddKernelCoefficient one by one, x fastest),
 *   or a kernel image on input port 1 (its first component; its dimensions are the size).
 *   A true convolution (the kernel is mirrored, as in scipy.ndimage.convolve); kernels that
 *   factor into three 1D kernels are detected and run separably.
 *
 * Dimensionality 2 filters each z slice alone; 3 (default) filters in 3D. BoundaryMode says what
 * lies outside the image: Zero, Clamp (default: the edge voxel), Mirror (reflection about the
 * edge voxel, which is not repeated) or Wrap (periodic).
 *
 * Output: the filtered array under the input array's name, as the active scalars, with the
 * input's extent, spacing, origin and field data. OutputScalarType: Auto (default) keeps the
 * input type, except Laplacian and Sobel which give float (float64 input stays float64 there);
 * InputType always keeps it (integers are rounded and clamped to the type's range); Float gives
 * float32. Pieces: the filter asks for its output extent grown by the kernel radius (clamped to
 * the whole extent; with Wrap, the whole axis where the piece meets the border), so any piece
 * equals the same voxels of the whole result. Threads: NumberOfThreads (0 = all cores; not
 * vtkSMPTools, whose default backend in ParaView is sequential). Progress and abort are honoured.
 *
 * Bad settings (an even kernel size, an empty or wrong-sized custom kernel, NaN coefficients,
 * sigma <= 0, a kernel larger than the image) give an error naming the problem and an empty
 * output. The algorithm is the VTK-free voxx::convolve (Filters/Core/Convolution).
 */
#ifndef vtkVoxxConvolution_h
#define vtkVoxxConvolution_h

#include "VoxxFiltersModule.h" // for export macro
#include "vtkImageAlgorithm.h"

#include <memory> // for the CUDA state
#include <string> // for GetCUDADeviceDescription
#include <vector> // for the coefficients

class vtkImageData;
class vtkVoxxCudaSupport;

class VOXXFILTERS_EXPORT vtkVoxxConvolution : public vtkImageAlgorithm
{
public:
  static vtkVoxxConvolution* New();
  vtkTypeMacro(vtkVoxxConvolution, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum KernelTypes
  {
    GAUSSIAN = 0,
    BOX = 1,
    LAPLACIAN = 2,
    SHARPEN = 3,
    SOBEL = 4,
    MEDIAN = 5,
    CUSTOM = 6
  };

  ///@{
  /**
   * The kernel. Default GAUSSIAN.
   */
  vtkSetClampMacro(KernelType, int, GAUSSIAN, CUSTOM);
  vtkGetMacro(KernelType, int);
  void SetKernelTypeToGaussian() { this->SetKernelType(GAUSSIAN); }
  void SetKernelTypeToBox() { this->SetKernelType(BOX); }
  void SetKernelTypeToLaplacian() { this->SetKernelType(LAPLACIAN); }
  void SetKernelTypeToSharpen() { this->SetKernelType(SHARPEN); }
  void SetKernelTypeToSobel() { this->SetKernelType(SOBEL); }
  void SetKernelTypeToMedian() { this->SetKernelType(MEDIAN); }
  void SetKernelTypeToCustom() { this->SetKernelType(CUSTOM); }
  const char* GetKernelTypeAsString();
  ///@}

  ///@{
  /**
   * 2: each z slice is filtered alone (the kernel has no depth); 3: full 3D. Default 3.
   */
  vtkSetClampMacro(Dimensionality, int, 2, 3);
  vtkGetMacro(Dimensionality, int);
  ///@}

  ///@{
  /**
   * Gaussian and Sharpen: the standard deviation along x, y, z in world units (the image's
   * spacing units, e.g. micrometres); each > 0. Default (1, 1, 1).
   */
  vtkSetVector3Macro(StandardDeviation, double);
  vtkGetVector3Macro(StandardDeviation, double);
  ///@}

  ///@{
  /**
   * Gaussian and Sharpen: the kernel reaches RadiusFactor standard deviations (rounded up to
   * whole voxels). Default 3 (vtkImageGaussianSmooth's default is 1.5).
   */
  vtkSetMacro(RadiusFactor, double);
  vtkGetMacro(RadiusFactor, double);
  ///@}

  ///@{
  /**
   * Box, Median and Custom: kernel size in voxels along x, y, z; odd, >= 1 (the z size is
   * ignored by Box and Median in 2D). Default (3, 3, 3).
   */
  vtkSetVector3Macro(KernelSize, int);
  vtkGetVector3Macro(KernelSize, int);
  ///@}

  ///@{
  /**
   * Sharpen: out = in + SharpenAmount (in - blurred). Default 1.
   */
  vtkSetMacro(SharpenAmount, double);
  vtkGetMacro(SharpenAmount, double);
  ///@}

  enum BoundaryModes
  {
    BOUNDARY_ZERO = 0,
    BOUNDARY_CLAMP = 1,
    BOUNDARY_MIRROR = 2,
    BOUNDARY_WRAP = 3
  };

  ///@{
  /**
   * What lies outside the image. Default BOUNDARY_CLAMP.
   */
  vtkSetClampMacro(BoundaryMode, int, BOUNDARY_ZERO, BOUNDARY_WRAP);
  vtkGetMacro(BoundaryMode, int);
  void SetBoundaryModeToZero() { this->SetBoundaryMode(BOUNDARY_ZERO); }
  void SetBoundaryModeToClamp() { this->SetBoundaryMode(BOUNDARY_CLAMP); }
  void SetBoundaryModeToMirror() { this->SetBoundaryMode(BOUNDARY_MIRROR); }
  void SetBoundaryModeToWrap() { this->SetBoundaryMode(BOUNDARY_WRAP); }
  const char* GetBoundaryModeAsString();
  ///@}

  enum OutputScalarTypes
  {
    OUTPUT_AUTO = 0,
    OUTPUT_INPUT_TYPE = 1,
    OUTPUT_FLOAT = 2
  };

  ///@{
  /**
   * Scalar type of the output. Default OUTPUT_AUTO (see the class description).
   */
  vtkSetClampMacro(OutputScalarType, int, OUTPUT_AUTO, OUTPUT_FLOAT);
  vtkGetMacro(OutputScalarType, int);
  void SetOutputScalarTypeToAuto() { this->SetOutputScalarType(OUTPUT_AUTO); }
  void SetOutputScalarTypeToInputType() { this->SetOutputScalarType(OUTPUT_INPUT_TYPE); }
  void SetOutputScalarTypeToFloat() { this->SetOutputScalarType(OUTPUT_FLOAT); }
  ///@}

  ///@{
  /**
   * Custom kernel: KernelSize is set to (nx, ny, nz) and the coefficients (nx ny nz of them,
   * x fastest) replace any earlier ones.
   */
  void SetKernel(int nx, int ny, int nz, const std::vector<double>& coefficients);
  std::vector<double> GetKernel() const { return this->Coefficients; }
  ///@}

  ///@{
  /**
   * Custom kernel, one coefficient at a time (what ParaView's property panel uses): clear,
   * then add the KernelSize product of them, x fastest.
   */
  void RemoveAllKernelCoefficients();
  void AddKernelCoefficient(double value);
  int GetNumberOfKernelCoefficients() const { return static_cast<int>(this->Coefficients.size()); }
  double GetKernelCoefficient(int i) const;
  ///@}

  ///@{
  /**
   * Custom kernel as an image on input port 1 (optional): its first component, its dimensions
   * the kernel size. When connected it takes precedence over the coefficients.
   */
  void SetKernelConnection(vtkAlgorithmOutput* output) { this->SetInputConnection(1, output); }
  void SetKernelData(vtkDataObject* kernel) { this->SetInputData(1, kernel); }
  ///@}

  ///@{
  /**
   * Threads (0 = every core). Default 0.
   */
  vtkSetClampMacro(NumberOfThreads, int, 0, 1024);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  enum BackendType
  {
    BACKEND_AUTO = 0, // CUDA when a CUDA device is present, else the CPU
    BACKEND_CPU = 1,
    BACKEND_CUDA = 2 // CUDA, falling back to the CPU (with a warning) when it cannot run
  };

  ///@{
  /**
   * Where the filter runs. The GPU (CUDA/Convolution.cu) runs the linear kernels (all but
   * Median) on uint8, uint16, int16 and float32 arrays with the CPU core's arithmetic operation
   * for operation, so that its output is the CPU's to the bit (VoxxCudaFilterTests compare the
   * two on random images of every kernel and boundary: identical on an NVIDIA H100, 2026-12-15);
   * the median, other scalar types, a build without CUDA or a machine without a device run on
   * the CPU (a CUDA request says why, once; Auto says nothing). Default BACKEND_AUTO.
   */
  vtkSetClampMacro(Backend, int, BACKEND_AUTO, BACKEND_CUDA);
  vtkGetMacro(Backend, int);
  void SetBackendToAuto() { this->SetBackend(BACKEND_AUTO); }
  void SetBackendToCPU() { this->SetBackend(BACKEND_CPU); }
  void SetBackendToCUDA() { this->SetBackend(BACKEND_CUDA); }
  const char* GetBackendAsString();
  ///@}

  /**
   * Where the last update ran: BACKEND_CPU or BACKEND_CUDA (BACKEND_AUTO before any).
   */
  vtkGetMacro(LastBackend, int);

  ///@{
  /**
   * Whether this build has the CUDA backend and a device is present; the device Auto would use
   * (or why there is none).
   */
  static bool IsCUDAAvailable();
  static std::string GetCUDADeviceDescription();
  ///@}

protected:
  vtkVoxxConvolution();
  ~vtkVoxxConvolution() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int KernelType;
  int Dimensionality;
  double StandardDeviation[3];
  double RadiusFactor;
  int KernelSize[3];
  double SharpenAmount;
  int BoundaryMode;
  int OutputScalarType;
  int NumberOfThreads;
  std::vector<double> Coefficients;
  int Backend;
  int LastBackend;

private:
  vtkVoxxConvolution(const vtkVoxxConvolution&) = delete;
  void operator=(const vtkVoxxConvolution&) = delete;

  // The output scalar type for an input of type inType.
  int OutputTypeFor(int inType) const;

  std::unique_ptr<vtkVoxxCudaSupport> Cuda;
};

#endif
