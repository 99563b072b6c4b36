// VoxxCuda: the CUDA backend of Voxx behind a plain C++17 interface.
//
// No CUDA type appears here, so callers compile with any C++ compiler and link voxx_cuda. Every
// CUDA call inside is checked; failures come back as a Status with a message naming the call and
// the CUDA error, never as an abort or an exception. All device state lives in a Context (its
// device, stream and buffers): there is no file-scope device state, so two mappers on two GPUs
// (or two threads with their own contexts) never share anything.
//
// The ray caster (upload_volume, ray_cast, ray_cast_rgba8; RayCast.cu) mirrors voxx::ray_cast
// (Rendering/Core/RayCaster.h): see the section "Ray casting" below.
//
// block_min_max() mirrors voxx::BlockMinMaxGrid (Rendering/Core/BlockMinMaxGrid.h) without
// depending on it: blocks of B×B×B voxels, block b along an axis spans voxels
// [b·B, min(b·B + B, n − 1)] (one voxel of overlap with the next block, for trilinear samples),
// ceil(n / B) blocks per axis, NaNs ignored (a block of NaNs has min = +inf, max = −inf), results
// indexed (block, component) with block = (bz · by_count + by) · bx_count + bx.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace voxx
{
namespace cuda
{

// Sample types the kernels read. Results are float, exact for all of these.
enum class SampleType
{
  UInt8,
  UInt16,
  Int16,
  Float32
};
std::size_t sample_size(SampleType type);
const char* sample_type_name(SampleType type);

struct Status
{
  bool ok = true;
  std::string message; // empty when ok
  // The failure was a lack of device memory (an allocation failed, or the volume does not fit
  // what the card has free): the caller may retry with a smaller (downsampled) volume.
  bool outOfMemory = false;

  explicit operator bool() const { return this->ok; }
  static Status success() { return Status(); }
  static Status failure(std::string text)
  {
    Status s;
    s.ok = false;
    s.message = std::move(text);
    return s;
  }
  static Status out_of_memory(std::string text)
  {
    Status s = failure(std::move(text));
    s.outOfMemory = true;
    return s;
  }
};

// Number of usable CUDA devices; 0 when there is none or no driver, with the reason in
// `*reason` when given (e.g. "cudaGetDeviceCount: no CUDA-capable device is detected").
int device_count(std::string* reason = nullptr);

struct DeviceInfo
{
  int index = -1;
  std::string name;
  int computeMajor = 0;
  int computeMinor = 0;
  std::size_t totalMemory = 0; // bytes
};
Status device_info(int device, DeviceInfo& info);
// One line for users: "NVIDIA H100 80GB HBM3, compute 9.0, 81559 MiB", or why there is no device.
std::string device_description(int device = 0);

// An interleaved volume in host memory: x fastest, then y, then z; `components` per voxel.
struct VolumeDesc
{
  const void* data = nullptr;
  SampleType type = SampleType::UInt8;
  int dims[3] = { 0, 0, 0 };
  int components = 1;
};

constexpr int DefaultBlockSize = 8;
constexpr int MaxBlockSize = 64;

struct BlockMinMaxResult
{
  int blockSize = 0;
  int blockDims[3] = { 0, 0, 0 };
  int components = 0;
  std::vector<float> min; // blockCount() · components, index block · components + component
  std::vector<float> max;
  std::size_t block_count() const
  {
    return static_cast<std::size_t>(this->blockDims[0]) * this->blockDims[1] * this->blockDims[2];
  }
};

// ---- Ray casting ------------------------------------------------------------------------------
// The GPU twin of voxx::ray_cast (Rendering/Core/RayCaster.h), with the same parameters in the
// same index space: voxel (i, j, k) sits at the point (i, j, k); the ray of pixel (x, y) is
// near + t (far − near), t in [0, 1], near(x, y) = near0 + (x + 0.5) nearDx + (y + 0.5) nearDy
// (far likewise); samples at t0 + k · step, step = sampleDistance / |indexToWorld · d|, k = 0 ..
// while t <= t1 (the entry and exit of the box [0, n−1]³ after the clipping planes and the depth
// limit). The ray set-up (box, planes, step, number of samples) is done in double precision with
// the CPU core's operations in its order; sample k lies at the single-precision point
// base + float(k) · dp, as in the CPU core's fast kernel, so the two sample the same points.
//
// The volume lives in a 3D texture (a CUDA array). Linear interpolation is the texture unit's
// (Filtering::Hardware: its weights have 8 fractional bits, so a sample may differ from the exact
// trilinear value by up to about 1/512 of the difference between neighbouring voxels) or eight
// point fetches interpolated in single precision as the CPU core does (Filtering::Exact).
enum class BlendMode
{
  Composite, // front to back, opacity corrected for the step, early termination
  Maximum,   // per channel, the maximum sample, then its colour and opacity
  Average    // per channel, the mean of the samples
};

enum class Interpolation
{
  Nearest,
  Linear
};

enum class Filtering
{
  Hardware, // the texture unit's trilinear filtering (fast; 8-bit fractional weights)
  Exact,    // eight point fetches, interpolated in float like the CPU core (the same value to the bit)
  Float     // one-component volumes: trilinear in float with full-precision weights and fused
            // multiply-adds, from two gathers a sample (meant to be within a few units in the
            // last place of the CPU's value, not to the bit; on an H100 every test scene was as
            // close to the CPU as Exact, Documentation/CUDA.md); other volumes, and where the
            // gather texture did not fit, as Exact
};

// One channel's table over [rangeMin, rangeMax] (as voxx::ChannelTransfer): N entries, entry
// floor((v − rangeMin) · (N − 1) / (rangeMax − rangeMin) + 0.5) clamped to [0, N − 1].
struct ChannelTransfer
{
  int component = 0;
  double rangeMin = 0, rangeMax = 1;
  std::vector<float> rgb;     // 3 × N, in [0, 1]
  std::vector<float> opacity; // N, per unit distance
  double opacityUnitDistance = 1.0;
  double weight = 1.0; // 0: the channel is never sampled
};

constexpr int MaxClipPlanes = 16;

struct RayCastParams
{
  int width = 0, height = 0;
  double near0[3] = { 0, 0, 0 }, nearDx[3] = { 0, 0, 0 }, nearDy[3] = { 0, 0, 0 };
  double far0[3] = { 0, 0, 0 }, farDx[3] = { 0, 0, 0 }, farDy[3] = { 0, 0, 0 };
  double indexToWorld[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }; // row-major, linear part
  double sampleDistance = 1.0; // world units, > 0
  BlendMode blend = BlendMode::Composite;
  Interpolation interpolation = Interpolation::Linear;
  Filtering filtering = Filtering::Hardware;
  std::vector<ChannelTransfer> channels; // 1–4
  double earlyTerminationOpacity = 0.99;  // composite; 1 = never stop early
  bool emptySpaceSkipping = true;         // from the block grid built at upload
  // Maximum intensity: time the frames with and without the block grid and keep the faster
  // (the same image either way); false: always use the grid when emptySpaceSkipping is on.
  bool maximumSkipTuning = true;
  bool cropping = false;
  double croppingPlanes[6] = { 0, 0, 0, 0, 0, 0 }; // index space, x0 x1 y0 y1 z0 z1
  int croppingRegionFlags = 0x0002000;             // bit r = rx + 3 ry + 9 rz: region r visible
  std::vector<std::array<double, 4>> clipPlanes;   // a i + b j + c k + d >= 0 is kept; at most MaxClipPlanes
  const float* tLimit = nullptr;                   // optional W × H limits of t (host memory)
  // Mean: only samples with averageRange[0] <= value <= averageRange[1] are averaged, per
  // channel (VTK's AverageIPScalarRange); a ray with none is black. With skipping, blocks that
  // hold no value in the range are passed over.
  double averageRange[2] = { -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity() };
};

struct RayCastStats
{
  std::uint64_t rays = 0;
  std::uint64_t samples = 0;
  std::uint64_t samplesSkipped = 0;
  std::uint64_t raysTerminatedEarly = 0;
  double kernelMilliseconds = 0; // the ray-casting kernel alone (CUDA events)
  bool blockGridUsed = false;    // the kernel consulted the block grid (skipping)
  // In: whether the kernel counts rays and samples (one atomic per warp and counter). False:
  // the four counts stay 0 and only the kernel time (and blockGridUsed) is filled in, so that
  // a timed frame does the work of an untimed one.
  bool countSamples = true;
};

struct UploadStats
{
  double seconds = 0;          // host → 3D texture and the block grid, wall clock
  std::size_t bytes = 0;       // bytes of the volume on the device (the array, 3 components padded to
                               // 4; and, when it fits, the linear copy of the same size or the
                               // gather texture, its tiles' area)
  bool linearCopy = false;     // exact filtering reads the linear copy (plain loads; else point fetches)
  bool gather = false;         // exact filtering reads the gather texture (one component: the slices
                               // tiled in a 2D texture, two gathers a sample); it replaces the copy
  std::size_t blocks = 0;      // blocks of the grid
  int downsample = 1;          // the factor the volume was reduced by on every axis (1: not)
};

struct UploadOptions
{
  // When the volume does not fit the card, upload a copy reduced by the smallest integer factor
  // f (the same on every axis) that fits: voxel j of the copy is the mean of the voxels
  // [f j, f j + f − 1] of each axis (NaNs ignored), centred at f j + (f − 1) / 2 of the original
  // index space. ray_cast keeps taking parameters in the original index space and maps them.
  bool downsampleToFit = false;
  // One-component volumes: let exact interpolation read the slices tiled in a 2D texture, two
  // gathers of 2×2 voxels a sample, instead of the linear copy's eight loads, where the card
  // has room and the tiles fit its largest gather texture. The same image either way; off
  // (tests, benchmarks) keeps the linear copy.
  bool exactGather = true;
};

// ---- Convolution (Convolution.cu) -----------------------------------------------------------
// The GPU twin of voxx::convolve (Filters/Core/Convolution/Convolution.h) for its linear kernels:
// the separable path (Gaussian, box, sharpen, custom kernels that factor) and the general path
// (Laplacian, Sobel, custom kernels that do not), with its four boundary policies, on the same
// extents (global voxel indices, the policies acting at the whole extent's faces). The kernel is
// the one voxx::build_kernel makes (the caller builds it and copies it here), and the arithmetic
// is the CPU core's operation for operation in its order (float for 8/16-bit samples, double
// for float32; no fused multiply-add), so integer outputs are identical and float outputs equal
// to the last bit. The median is not done here (the CPU runs it).
enum class ConvolutionBoundary
{
  Zero,   // as voxx::BoundaryMode, in the same order
  Clamp,
  Mirror,
  Wrap
};

enum class ConvolutionPost
{
  None,      // the linear result
  Sharpen,   // (1 + a) in − a·blur, as in + a (in − blur)
  Magnitude  // the Euclidean norm of the general path's kernels (Sobel)
};

// As voxx::BuiltKernel: separable: factors[a] holds 2 radius[a] + 1 weights; general: full holds
// 1–3 kernels of (2 rx + 1)(2 ry + 1)(2 rz + 1) weights, x fastest.
struct ConvolutionKernel
{
  int radius[3] = { 0, 0, 0 };
  bool separable = true;
  std::vector<double> factors[3];
  std::vector<std::vector<double>> full;
  ConvolutionPost post = ConvolutionPost::None;
  double sharpenAmount = 0;
  ConvolutionBoundary boundary = ConvolutionBoundary::Clamp;
  // true: the register-blocked separable kernel where it applies (8/16-bit samples, one radius
  // of 1 to 8 on every axis, symmetric x taps); false: the shared-ring kernel. Both give the
  // CPU's results (VoxxCudaFilterTests); the register-blocked one is 2.4-2.7x faster (H200,
  // Documentation/CUDA.md).
  bool registerBlocked = true;
};

// Extents are inclusive {x0, x1, y0, y1, z0, z1}; `input` holds the voxel at the input extent's
// first corner (x fastest, components interleaved) and must cover the output extent grown by the
// radius as voxx::required_input_extent says; `output` receives the output extent. The output
// type is the input type or Float32.
struct ConvolutionImage
{
  const void* input = nullptr;
  SampleType inputType = SampleType::UInt16;
  std::int64_t inputExtent[6] = { 0, -1, 0, -1, 0, -1 };
  void* output = nullptr;
  SampleType outputType = SampleType::UInt16;
  std::int64_t outputExtent[6] = { 0, -1, 0, -1, 0, -1 };
  std::int64_t wholeExtent[6] = { 0, -1, 0, -1, 0, -1 };
  int components = 1;
};

struct ConvolutionStats
{
  double uploadMilliseconds = 0;   // host → device (CUDA events)
  double kernelMilliseconds = 0;   // the filter's kernels alone
  double downloadMilliseconds = 0; // device → host
  std::size_t deviceBytes = 0;     // input, output and intermediate buffers
  int passes = 0;                  // kernels launched per component
  // Which kernel ran: "separable, register-blocked" (8/16-bit samples, one radius of 1 to 8 on
  // every axis, symmetric x taps), "separable, shared ring" (the other separable kernels) or
  // "general".
  std::string kernel;
};

// ---- Intervoxel matrix (Matrix.cu) ------------------------------------------------------------
// The GPU twin of voxx::compute_intervoxel_matrix (Filters/Core/CMap/MinimalMap.h): one thread
// per pointel of the (nx+1)(ny+1)(nz+1) grid computes its face, edge and vertex bits (the exact
// face test of degree-2 pointels included, shared with the CPU through
// Filters/Core/CMap/IntervoxelGeometry.h), then closed chains of edges without a vertex get one
// at their first pointel in scan order, as the CPU does. The result is bit-identical to the CPU's.
struct MatrixStats
{
  double uploadMilliseconds = 0;
  double kernelMilliseconds = 0; // every kernel of the pass (bits, loops)
  double downloadMilliseconds = 0;
  std::uint64_t degreeTwoTests = 0; // degree-2 pointels off straight runs (counted; they need no test)
  std::uint64_t loopsClosed = 0;    // vertices added to closed chains
  std::size_t deviceBytes = 0;
  double bitsMilliseconds = 0;       // the first kernel alone (face, edge and vertex bits)
  std::uint64_t chainPointels = 0;   // pointels on edges without a vertex (degree 2)
  bool chainsListed = false;         // the loop pass worked on the list of those pointels
};

class Context
{
public:
  // Maximum intensity with RayCastParams::maximumSkipTuning: the first frames of a scene
  // alternate with (even frames) and without (odd) the block grid, timed; the faster way is kept.
  static constexpr int SkipProbeFrames = 4;

  Context();
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  Context(Context&&) noexcept;
  Context& operator=(Context&&) noexcept;

  // Binds the context to `device` and creates its stream. Called by the first operation with
  // device 0 if not called before. Calling it again moves the context to another device.
  Status initialize(int device = 0);
  bool initialized() const;
  int device() const; // -1 before initialize()

  // Per-block min/max of every component (1–4) with blocks of `blockSize` (1–MaxBlockSize).
  // Arguments are checked before any CUDA call. Device buffers are kept for the next call and
  // grown when needed; release() frees them.
  Status block_min_max(const VolumeDesc& volume, int blockSize, BlockMinMaxResult& result);
  Status block_min_max(const VolumeDesc& volume, BlockMinMaxResult& result)
  {
    return this->block_min_max(volume, DefaultBlockSize, result);
  }

  // Bytes of device memory a volume needs (texture, block grid and a margin for the images).
  static std::size_t volume_bytes(const VolumeDesc& volume);

  // Copies `volume` (1–4 components; uint8, uint16, int16, float32) into a 3D texture and builds
  // its block grid (blocks of DefaultBlockSize, the CPU core's layout) on the device. Replaces the
  // previous volume. A volume that does not fit the card's free memory (or the limit below) fails
  // with outOfMemory set and a message giving both sizes; nothing is left allocated then.
  Status upload_volume(const VolumeDesc& volume, UploadStats* stats = nullptr,
    const UploadOptions& options = UploadOptions());
  bool has_volume() const;
  // The downsampling factor of the uploaded volume (1: full resolution).
  int downsample_factor() const;
  // The grid's per-block minima and maxima (block · components + component) of the last upload.
  const BlockMinMaxResult& block_grid() const;
  Status release_volume();

  // Pretends the card has at most `bytes` free (0: no limit). For tests of the out-of-memory path.
  void set_memory_limit(std::size_t bytes);

  // Renders the uploaded volume. `rgba` (host, W × H × 4 floats, premultiplied, row y = 0 first)
  // receives the image. Arguments are checked as voxx::ray_cast checks them.
  Status ray_cast(const RayCastParams& params, float* rgba, RayCastStats* stats = nullptr);
  // The same image as 8-bit premultiplied RGBA (v >= 1: 255, v > 0: v · 255 + 0.5, else 0: the
  // VTK mapper's conversion), converted on the device and copied to pinned host memory owned by
  // the context; `*rgba8` stays valid until the next call or release().
  Status ray_cast_rgba8(const RayCastParams& params, const unsigned char** rgba8, RayCastStats* stats = nullptr);

  // Convolution (see ConvolutionImage). Arguments are checked before any CUDA call; device
  // buffers are kept for the next call and grown when needed.
  Status convolve(const ConvolutionKernel& kernel, const ConvolutionImage& image,
    ConvolutionStats* stats = nullptr);

  // The intervoxel matrix of a region image (int32, nx·ny·nz, as voxx::label_regions makes it)
  // into `matrix` ((nx+1)(ny+1)(nz+1) bytes, host memory).
  Status intervoxel_matrix(const std::int32_t* regions, const int dims[3], std::uint8_t* matrix,
    MatrixStats* stats = nullptr);
  // The same matrix straight from an 8- or 16-bit label image (regions: 6-connected components of
  // equal labels; 0 is a label like any other), the twin of voxx::intervoxel_matrix_of_labels:
  // no region image is made, and a quarter or half the bytes go to the device.
  Status intervoxel_matrix_of_labels(const std::uint16_t* labels, const int dims[3], std::uint8_t* matrix,
    MatrixStats* stats = nullptr);
  Status intervoxel_matrix_of_labels(const std::uint8_t* labels, const int dims[3], std::uint8_t* matrix,
    MatrixStats* stats = nullptr);

  // The loop pass of intervoxel_matrix (closing vertexless loops) works on a list of the chain
  // pointels (on edges, without a vertex) that the first kernel makes, when they all fit on it;
  // when there are more, it walks the whole matrix instead. Both give the same matrix. The list
  // holds AutoChainListCapacity: one entry (8 bytes of device memory) per 16 pointels; 0: always
  // walk the whole matrix. Takes effect at the next call.
  static constexpr std::size_t AutoChainListCapacity = ~std::size_t(0);
  void set_matrix_chain_list_capacity(std::size_t entries);

  // Frees device buffers and the volume (the stream stays). Returns the first error met.
  Status release();

  struct Impl;

private:
  // Binds the context to device 0 if it is not bound yet, then makes its device current: what
  // every operation does after checking its arguments.
  Status make_current();
  template <class T>
  Status matrix_pass(const T* values, std::int32_t outside, const char* what, const int dims[3],
    std::uint8_t* matrix, MatrixStats* stats);

  std::unique_ptr<Impl> P;
};

} // namespace cuda
} // namespace voxx
