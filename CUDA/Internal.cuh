// Internal to voxx_cuda (not installed): the error check, device buffers and the state a Context
// owns. Included by the library's .cu files only.
#pragma once

#include "VoxxCuda.h"

#include <cuda_runtime.h>

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace voxx
{
namespace cuda
{
namespace detail
{

inline Status cuda_failure(const char* call, cudaError_t error, const char* file, int line)
{
  // Clear a non-sticky error so the next call does not report it again.
  cudaGetLastError();
  std::ostringstream os;
  const char* base = file;
  for (const char* p = file; *p; ++p)
  {
    if (*p == '/' || *p == '\\')
    {
      base = p + 1;
    }
  }
  os << "voxx::cuda: " << call << " failed: " << cudaGetErrorString(error) << " ("
     << cudaGetErrorName(error) << ", code " << static_cast<int>(error) << ") at " << base << ":"
     << line;
  Status s = Status::failure(os.str());
  s.outOfMemory = error == cudaErrorMemoryAllocation;
  return s;
}

// A device allocation that only grows.
struct DeviceBuffer
{
  void* ptr = nullptr;
  std::size_t capacity = 0;
};

} // namespace detail

#define VOXX_CUDA_CHECK(call)                                                                      \
  do                                                                                               \
  {                                                                                                \
    const cudaError_t voxxError_ = (call);                                                         \
    if (voxxError_ != cudaSuccess)                                                                 \
    {                                                                                              \
      return ::voxx::cuda::detail::cuda_failure(#call, voxxError_, __FILE__, __LINE__);           \
    }                                                                                              \
  } while (0)

struct Context::Impl
{
  int device = -1;
  cudaStream_t stream = nullptr;
  detail::DeviceBuffer input, mins, maxs; // block_min_max()

  // ---- the uploaded volume -----------------------------------------------------------------
  cudaArray_t array = nullptr;
  cudaTextureObject_t texLinear = 0; // trilinear (normalised float for integer types)
  cudaTextureObject_t texPoint = 0;  // point, element type
  // When the card has room: the volume again in linear memory (x fastest, the array's element
  // type and components), which exact interpolation reads with eight plain loads a sample.
  detail::DeviceBuffer voxels;
  // One-component volumes, when the card has room and the slices fit a 2D texture: the slices
  // tiled side by side in a 2D array made for gathers, which exact interpolation reads with two
  // gathers (2×2 voxels each) a sample; it replaces the linear copy. texGather reads element
  // values; texGatherNorm (uint8 and uint16 only) normalised floats, for Filtering::Float.
  // gatherOrigin holds, per cell layer k, the texture coordinates of slices k and k + 1 (+1: a
  // gather there returns voxels 0 and 1 of each axis).
  cudaArray_t gatherArray = nullptr;
  cudaTextureObject_t texGather = 0, texGatherNorm = 0;
  detail::DeviceBuffer gatherOrigin;
  std::size_t gatherBytes = 0;
  int dims[3] = { 0, 0, 0 };
  int components = 0;    // of the volume
  int texComponents = 0; // of the texture: 1, 2 or 4 (3 are padded to 4)
  SampleType type = SampleType::UInt8;
  float valueScale = 1.f; // normalised texture value → sample value
  BlockMinMaxResult grid; // host copy
  detail::DeviceBuffer gridMax, macroMax; // device: per block (macro block) and component
  std::vector<float> macroMaxHost;
  int macroDims[3] = { 0, 0, 0 };
  std::size_t memoryLimit = 0;
  int factor = 1; // downsampling of the uploaded volume (UploadOptions::downsampleToFit)

  // ---- transfer functions and skipping, cached on their content -------------------------------
  bool tfValid = false;
  std::uint64_t tfKey = 0;
  int skipMode = 0; // 0 none, 1 composite, 2 maximum
  detail::DeviceBuffer lut, dist;

  // Maximum intensity with the block grid: whether its tests pay for themselves depends on the
  // data, the transfer functions and the view (on a dense volume they cost more than the samples
  // they save), and both ways give the same image. So the renderer times both: the first four
  // frames alternate with and without the grid, the faster way is kept, and it is timed again
  // after SkipTuner::Retune frames, when the kept way's time grows by half (and 0.2 ms), or when the tables,
  // the image size or the interpolation change (key). RayCastParams::maximumSkipTuning (on by
  // default) turns it on; off, the grid is always used.
  struct SkipTuner
  {
    static constexpr int Probes = Context::SkipProbeFrames;
    static constexpr int Retune = 64;
    std::uint64_t key = 0;
    int probe = 0;         // frames probed since the last (re)start; Probes: decided
    float best[2] = { 0, 0 }; // fastest probe without [0] and with [1] the grid
    bool useGrid = true;
    bool lastGrid = true;
    int sinceDecision = 0;

    // Whether this frame uses the grid.
    bool choose(std::uint64_t k)
    {
      if (k != this->key)
      {
        *this = SkipTuner();
        this->key = k;
      }
      if (this->probe >= Probes && ++this->sinceDecision > Retune)
      {
        this->probe = 0;
      }
      this->lastGrid = this->probe < Probes ? (this->probe % 2 == 0) : this->useGrid;
      return this->lastGrid;
    }
    // The frame's kernel time.
    void record(float ms)
    {
      if (this->probe < Probes)
      {
        float& b = this->best[this->lastGrid ? 1 : 0];
        b = (this->probe < 2 || ms < b) ? ms : b;
        if (++this->probe == Probes)
        {
          this->useGrid = this->best[1] <= this->best[0];
          this->sinceDecision = 0;
        }
      }
      else if (ms > 1.5f * this->best[this->useGrid ? 1 : 0] + 0.2f)
      {
        this->probe = 0; // the view or the data changed: time both again
      }
    }
  } skipTuner;
  bool tuningFrame = false; // the frame just launched is timed for skipTuner

  // ---- per frame ----------------------------------------------------------------------------
  detail::DeviceBuffer tLimit, outF, out8, counters;
  unsigned char* pinned = nullptr;
  std::size_t pinnedCapacity = 0;
  cudaEvent_t evStart = nullptr, evStop = nullptr, evMid = nullptr; // evMid: after the matrix's kernel 1

  // ---- filters (Convolution.cu, Matrix.cu) ---------------------------------------------------
  detail::DeviceBuffer convIn, convOut, convTmp, convWeights; // convolve()
  detail::DeviceBuffer matRegions, matMatrix, matWork;         // intervoxel_matrix()
  std::size_t matChainCapacity = Context::AutoChainListCapacity; // set_matrix_chain_list_capacity()

  Status reserve(detail::DeviceBuffer& b, std::size_t bytes)
  {
    if (b.capacity >= bytes)
    {
      return Status::success();
    }
    if (b.ptr)
    {
      VOXX_CUDA_CHECK(cudaFree(b.ptr));
      b.ptr = nullptr;
      b.capacity = 0;
    }
    const cudaError_t e = cudaMalloc(&b.ptr, bytes);
    if (e != cudaSuccess)
    {
      b.ptr = nullptr; // a failed allocation leaves an empty buffer
      return detail::cuda_failure("cudaMalloc", e, __FILE__, __LINE__);
    }
    b.capacity = bytes;
    return Status::success();
  }

  static void free_into(detail::DeviceBuffer& b, Status& first)
  {
    if (b.ptr)
    {
      const cudaError_t e = cudaFree(b.ptr);
      if (e != cudaSuccess && first.ok)
      {
        first = detail::cuda_failure("cudaFree", e, __FILE__, __LINE__);
      }
      b.ptr = nullptr;
      b.capacity = 0;
    }
  }

  static void destroy_texture(cudaTextureObject_t& t, Status& first)
  {
    if (t)
    {
      const cudaError_t e = cudaDestroyTextureObject(t);
      if (e != cudaSuccess && first.ok)
      {
        first = detail::cuda_failure("cudaDestroyTextureObject", e, __FILE__, __LINE__);
      }
      t = 0;
    }
  }

  static void free_array(cudaArray_t& a, Status& first)
  {
    if (a)
    {
      const cudaError_t e = cudaFreeArray(a);
      if (e != cudaSuccess && first.ok)
      {
        first = detail::cuda_failure("cudaFreeArray", e, __FILE__, __LINE__);
      }
      a = nullptr;
    }
  }

  // The gather texture alone (its two texture objects, its array, its origin table).
  Status free_gather()
  {
    Status first;
    destroy_texture(this->texGather, first);
    destroy_texture(this->texGatherNorm, first);
    free_array(this->gatherArray, first);
    free_into(this->gatherOrigin, first);
    this->gatherBytes = 0;
    return first;
  }

  Status free_volume()
  {
    Status first = this->free_gather();
    destroy_texture(this->texLinear, first);
    destroy_texture(this->texPoint, first);
    free_array(this->array, first);
    free_into(this->voxels, first);
    free_into(this->gridMax, first);
    free_into(this->macroMax, first);
    this->grid = BlockMinMaxResult();
    this->macroMaxHost.clear();
    this->components = this->texComponents = 0;
    this->dims[0] = this->dims[1] = this->dims[2] = 0;
    this->factor = 1;
    this->tfValid = false;
    return first;
  }

  Status free_buffers()
  {
    Status first = this->free_volume();
    for (detail::DeviceBuffer* b : { &this->input, &this->mins, &this->maxs, &this->lut, &this->dist,
           &this->tLimit, &this->outF, &this->out8, &this->counters, &this->convIn, &this->convOut,
           &this->convTmp, &this->convWeights, &this->matRegions, &this->matMatrix, &this->matWork })
    {
      free_into(*b, first);
    }
    if (this->pinned)
    {
      const cudaError_t e = cudaFreeHost(this->pinned);
      if (e != cudaSuccess && first.ok)
      {
        first = detail::cuda_failure("cudaFreeHost", e, __FILE__, __LINE__);
      }
      this->pinned = nullptr;
      this->pinnedCapacity = 0;
    }
    this->tfValid = false;
    return first;
  }

  Status destroy()
  {
    if (this->device < 0)
    {
      return Status::success();
    }
    // The buffers belong to this->device: free them there.
    Status s;
    const cudaError_t e = cudaSetDevice(this->device);
    if (e != cudaSuccess)
    {
      s = detail::cuda_failure("cudaSetDevice", e, __FILE__, __LINE__);
    }
    const Status f = this->free_buffers();
    if (s.ok && !f.ok)
    {
      s = f;
    }
    for (cudaEvent_t* ev : { &this->evStart, &this->evStop, &this->evMid })
    {
      if (*ev)
      {
        const cudaError_t d = cudaEventDestroy(*ev);
        if (d != cudaSuccess && s.ok)
        {
          s = detail::cuda_failure("cudaEventDestroy", d, __FILE__, __LINE__);
        }
        *ev = nullptr;
      }
    }
    if (this->stream)
    {
      const cudaError_t d = cudaStreamDestroy(this->stream);
      if (d != cudaSuccess && s.ok)
      {
        s = detail::cuda_failure("cudaStreamDestroy", d, __FILE__, __LINE__);
      }
      this->stream = nullptr;
    }
    this->device = -1;
    return s;
  }
};

} // namespace cuda
} // namespace voxx
