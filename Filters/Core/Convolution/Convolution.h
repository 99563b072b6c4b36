// Convolution: VTK-free 2D/3D image convolution with the kernels of the Voxx 3 filter module
// (Gaussian, box, Laplacian, unsharp-mask sharpen, Sobel gradient magnitude, median, custom),
// four boundary policies, any scalar type, several components, pieces and threads.
//
// Conventions
// - Images are given in global voxel indices: an ImageSpan holds a pointer to the voxel at
//   (extent[0], extent[2], extent[4]), x fastest, components interleaved. The "whole" extent is
//   the extent of the full image: boundary policies act at its faces, so a piece computed from
//   an input that covers `required_input_extent(...)` equals the same voxels of the whole result.
// - Linear kernels are true convolutions: out(x) = sum_k K(k) in(x - k), k relative to the
//   kernel centre (so custom kernels behave as scipy.ndimage.convolve, not as a correlation).
//   The centre of an odd size n is index (n - 1) / 2; even sizes are rejected.
// - World units: Gaussian and sharpen sigmas are world lengths (divided by the spacing per axis);
//   the Laplacian and the Sobel gradient are derivatives in world units (1 / spacing^2, 1 /
//   spacing), so a linear ramp of slope a has gradient magnitude |a| and Laplacian 0.
// - Boundary policies (out-of-image index i on an axis of n voxels):
//     Zero   : the voxel is 0
//     Clamp  : the nearest edge voxel (ImageJ's and vtkImageGaussianSmooth's behaviour)
//     Mirror : reflection about the edge voxel, edge not repeated (d c b | a b c d | c b a),
//              scipy's "mirror", OpenCV's BORDER_REFLECT_101
//     Wrap   : periodic (i mod n)
// - Dimensionality 2 filters each z slice on its own (the kernel has no z extent).
// - Arithmetic: float for 8/16-bit integers (its rounding error stays far below the final
//   rounding to an integer), double for everything else (float32 included, so that a float
//   result carries only its own final rounding). Integer outputs are rounded to nearest and
//   clamped to the type's range (NaN -> 0).
// - Median: the median of the window's values (NaN values ignored; NaN if all are NaN); with
//   the Zero policy, outside voxels count as 0.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace voxx
{

enum class KernelType
{
  Gaussian,  // separable, sigma per axis in world units, radius = ceil(radiusFactor sigma)
  Box,       // separable mean over kernelSize voxels
  Laplacian, // sum over axes of the 3-point second difference / spacing^2
  Sharpen,   // unsharp mask: in + amount (in - Gaussian(in))
  Sobel,     // |grad|: per axis [-1 0 1] / (2 spacing) smoothed by [1 2 1] / 4 across
  Median,    // median over kernelSize voxels
  Custom     // coefficients given by the caller (run separably when they factor)
};

enum class BoundaryMode
{
  Zero,
  Clamp,
  Mirror,
  Wrap
};

const char* kernel_type_name(KernelType t);
const char* boundary_mode_name(BoundaryMode b);

struct ConvolutionSettings
{
  KernelType kernel = KernelType::Gaussian;
  int dimensionality = 3; // 2: each z slice alone; 3: full 3D
  std::array<double, 3> standardDeviation{ 1, 1, 1 }; // world units (Gaussian, Sharpen)
  double radiusFactor = 3.0;           // Gaussian radius in sigmas (truncation)
  std::array<int, 3> kernelSize{ 3, 3, 3 }; // Box, Median, Custom: odd, >= 1
  std::vector<double> coefficients;    // Custom: kernelSize product values, x fastest
  double sharpenAmount = 1.0;          // Sharpen
  BoundaryMode boundary = BoundaryMode::Clamp;
  std::array<double, 3> spacing{ 1, 1, 1 }; // of the image, world units per voxel
};

// Extents are inclusive: {x0, x1, y0, y1, z0, z1}.
using Extent6 = std::array<std::int64_t, 6>;

template <class T>
struct ImageSpan
{
  T* data = nullptr; // voxel (extent[0], extent[2], extent[4]), component 0
  Extent6 extent{ 0, -1, 0, -1, 0, -1 };
  int components = 1;
};

struct ConvolutionRun
{
  int threads = 0; // 0: std::thread::hardware_concurrency()
  // Called on the calling thread with the fraction done; return false to abort.
  std::function<bool(double)> progress;
};

struct ConvolutionStatus
{
  bool ok = false;
  bool aborted = false;
  std::string error; // set when !ok && !aborted
};

// A kernel made concrete for one image: radii per axis and how it will run.
struct BuiltKernel
{
  KernelType type = KernelType::Gaussian;
  std::array<int, 3> radius{ 0, 0, 0 };
  bool separable = false;
  std::array<std::vector<double>, 3> factors; // separable: 2 r + 1 weights per axis
  // Non-separable linear kernels: one or more full kernels (Sobel: one per axis), each
  // (2 rx + 1)(2 ry + 1)(2 rz + 1) values, x fastest.
  std::vector<std::vector<double>> full;
  double sharpenAmount = 0; // Sharpen: out = (1 + a) in - a blur
};

// Checks the settings against an image of `wholeDims` voxels and builds the kernel. Returns
// an empty string on success, else a message naming the problem.
std::string build_kernel(
  const ConvolutionSettings& s, const std::array<std::int64_t, 3>& wholeDims, BuiltKernel& out);

// The input extent needed to compute `outExtent`: grown by the kernel radius and clamped to
// `whole`; with the Wrap policy, an axis whose grown range leaves the image takes the whole
// axis (its far side is needed). `radius` comes from build_kernel.
Extent6 required_input_extent(
  const std::array<int, 3>& radius, BoundaryMode b, const Extent6& whole, const Extent6& outExtent);

// Maps index i (relative to the start of an axis of n voxels) by the policy; -1 means "zero".
std::int64_t boundary_index(std::int64_t i, std::int64_t n, BoundaryMode b);

// Convolves `in` into `out` (every voxel of out->extent, all components). `in` must cover
// required_input_extent(...) of out's extent and both must lie inside `whole`; out must have
// as many components as in. In and Out: (u)int8/16/32/64, float, double; Out is the input type
// or float/double.
template <class In, class Out>
ConvolutionStatus convolve(const ConvolutionSettings& settings, const ImageSpan<const In>& in,
  const Extent6& whole, const ImageSpan<Out>& out, const ConvolutionRun& run = {});

} // namespace voxx
