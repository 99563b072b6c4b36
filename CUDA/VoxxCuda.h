// VoxxCuda: the CUDA backend of Voxx behind a plain C++17 interface.
//
// No CUDA type appears here, so callers compile with any C++ compiler and link voxx_cuda. Every
// CUDA call inside is checked; failures come back as a Status with a message naming the call and
// the CUDA error, never as an abort or an exception. All device state lives in a Context (its
// device, stream and buffers): there is no file-scope device state, so two mappers on two GPUs
// (or two threads with their own contexts) never share anything.
//
// block_min_max() mirrors voxx::BlockMinMaxGrid (Rendering/Core/BlockMinMaxGrid.h) without
// depending on it: blocks of B×B×B voxels, block b along an axis spans voxels
// [b·B, min(b·B + B, n − 1)] (one voxel of overlap with the next block, for trilinear samples),
// ceil(n / B) blocks per axis, NaNs ignored (a block of NaNs has min = +inf, max = −inf), results
// indexed (block, component) with block = (bz · by_count + by) · bx_count + bx.
#pragma once

#include <cstddef>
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

  explicit operator bool() const { return this->ok; }
  static Status success() { return Status(); }
  static Status failure(std::string text)
  {
    Status s;
    s.ok = false;
    s.message = std::move(text);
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

class Context
{
public:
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

  // Frees device buffers (the stream stays). Returns the first error met.
  Status release();

  struct Impl;

private:
  std::unique_ptr<Impl> P;
};

} // namespace cuda
} // namespace voxx
