// CUDA implementation of VoxxCuda.h. Device state is owned by Context::Impl only.
#include "Internal.cuh"

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <utility>

namespace voxx
{
namespace cuda
{

namespace
{

using detail::cuda_failure;

constexpr int ThreadsPerBrick = 128;
constexpr int WarpsPerBrick = ThreadsPerBrick / 32;

// One CUDA block per volume block ("brick"); its threads stride over the brick's voxels (overlap
// included) and reduce with warp shuffles, then across warps in shared memory. fminf/fmaxf
// return the other operand for a NaN, so NaNs never win; +inf/-inf start values mark "none".
template <typename T>
__global__ void block_min_max_kernel(const T* __restrict__ data, int nx, int ny, int nz,
  int comps, int bs, int nbx, int nby, float* __restrict__ outMin, float* __restrict__ outMax)
{
  const long long brick = blockIdx.x;
  const int bx = static_cast<int>(brick % nbx);
  const int by = static_cast<int>((brick / nbx) % nby);
  const int bz = static_cast<int>(brick / (static_cast<long long>(nbx) * nby));
  const int x0 = bx * bs, y0 = by * bs, z0 = bz * bs;
  const int wx = min(x0 + bs, nx - 1) - x0 + 1;
  const int wy = min(y0 + bs, ny - 1) - y0 + 1;
  const int wz = min(z0 + bs, nz - 1) - z0 + 1;
  const int voxels = wx * wy * wz;

  float mn[4], mx[4];
#pragma unroll
  for (int c = 0; c < 4; ++c)
  {
    mn[c] = INFINITY;
    mx[c] = -INFINITY;
  }
  for (int i = threadIdx.x; i < voxels; i += blockDim.x)
  {
    const int lx = i % wx;
    const int ly = (i / wx) % wy;
    const int lz = i / (wx * wy);
    const std::size_t index =
      ((static_cast<std::size_t>(z0 + lz) * ny + (y0 + ly)) * nx + (x0 + lx)) * comps;
#pragma unroll
    for (int c = 0; c < 4; ++c)
    {
      if (c < comps)
      {
        const float v = static_cast<float>(data[index + c]);
        mn[c] = fminf(mn[c], v);
        mx[c] = fmaxf(mx[c], v);
      }
    }
  }

  __shared__ float sMin[WarpsPerBrick][4];
  __shared__ float sMax[WarpsPerBrick][4];
  const int lane = threadIdx.x & 31;
  const int warp = threadIdx.x >> 5;
#pragma unroll
  for (int c = 0; c < 4; ++c)
  {
    for (int offset = 16; offset > 0; offset >>= 1)
    {
      mn[c] = fminf(mn[c], __shfl_down_sync(0xffffffffu, mn[c], offset));
      mx[c] = fmaxf(mx[c], __shfl_down_sync(0xffffffffu, mx[c], offset));
    }
    if (lane == 0)
    {
      sMin[warp][c] = mn[c];
      sMax[warp][c] = mx[c];
    }
  }
  __syncthreads();
  if (threadIdx.x < comps)
  {
    const int c = threadIdx.x;
    float a = sMin[0][c], b = sMax[0][c];
    for (int w = 1; w < WarpsPerBrick; ++w)
    {
      a = fminf(a, sMin[w][c]);
      b = fmaxf(b, sMax[w][c]);
    }
    outMin[brick * comps + c] = a;
    outMax[brick * comps + c] = b;
  }
}

template <typename T>
cudaError_t launch_block_min_max(const void* data, const VolumeDesc& v, int bs,
  const int bdims[3], float* outMin, float* outMax, cudaStream_t stream)
{
  const unsigned int bricks = static_cast<unsigned int>(
    static_cast<std::size_t>(bdims[0]) * bdims[1] * bdims[2]);
  block_min_max_kernel<T><<<bricks, ThreadsPerBrick, 0, stream>>>(static_cast<const T*>(data),
    v.dims[0], v.dims[1], v.dims[2], v.components, bs, bdims[0], bdims[1], outMin, outMax);
  return cudaGetLastError();
}

} // namespace

std::size_t sample_size(SampleType type)
{
  switch (type)
  {
    case SampleType::UInt8:
      return 1;
    case SampleType::UInt16:
    case SampleType::Int16:
      return 2;
    case SampleType::Float32:
      return 4;
  }
  return 0;
}

const char* sample_type_name(SampleType type)
{
  switch (type)
  {
    case SampleType::UInt8:
      return "uint8";
    case SampleType::UInt16:
      return "uint16";
    case SampleType::Int16:
      return "int16";
    case SampleType::Float32:
      return "float32";
  }
  return "unknown";
}

int device_count(std::string* reason)
{
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess)
  {
    cudaGetLastError();
    if (reason)
    {
      *reason = std::string("cudaGetDeviceCount: ") + cudaGetErrorString(e) + " (" +
        cudaGetErrorName(e) + ")";
    }
    return 0;
  }
  if (reason)
  {
    *reason = n > 0 ? std::string() : std::string("cudaGetDeviceCount: 0 devices");
  }
  return n;
}

Status device_info(int device, DeviceInfo& info)
{
  std::string reason;
  const int n = device_count(&reason);
  if (device < 0 || device >= n)
  {
    return Status::failure("voxx::cuda: device " + std::to_string(device) + " does not exist (" +
      std::to_string(n) + " devices" + (reason.empty() ? "" : "; " + reason) + ")");
  }
  cudaDeviceProp prop;
  VOXX_CUDA_CHECK(cudaGetDeviceProperties(&prop, device));
  info.index = device;
  info.name = prop.name;
  info.computeMajor = prop.major;
  info.computeMinor = prop.minor;
  info.totalMemory = prop.totalGlobalMem;
  return Status::success();
}

std::string device_description(int device)
{
  std::string reason;
  if (device_count(&reason) == 0)
  {
    return reason;
  }
  DeviceInfo info;
  const Status s = device_info(device, info);
  if (!s.ok)
  {
    return s.message;
  }
  return info.name + ", compute " + std::to_string(info.computeMajor) + "." + std::to_string(info.computeMinor) + ", " +
    std::to_string(info.totalMemory >> 20) + " MiB";
}

Context::Context()
  : P(new Impl)
{
}

Context::~Context()
{
  if (this->P)
  {
    this->P->destroy(); // a destructor cannot report; release() first to see errors
  }
}

Context::Context(Context&&) noexcept = default;
Context& Context::operator=(Context&& other) noexcept
{
  if (this != &other)
  {
    if (this->P)
    {
      this->P->destroy();
    }
    this->P = std::move(other.P);
  }
  return *this;
}

bool Context::initialized() const
{
  return this->P && this->P->device >= 0;
}

int Context::device() const
{
  return this->P ? this->P->device : -1;
}

Status Context::initialize(int device)
{
  if (!this->P)
  {
    this->P.reset(new Impl);
  }
  std::string reason;
  const int n = device_count(&reason);
  if (device < 0 || device >= n)
  {
    return Status::failure("voxx::cuda: cannot use device " + std::to_string(device) + ": " +
      std::to_string(n) + " CUDA devices" + (reason.empty() ? "" : " (" + reason + ")"));
  }
  if (this->P->device == device)
  {
    return Status::success();
  }
  Status s = this->P->destroy();
  if (!s.ok)
  {
    return s;
  }
  VOXX_CUDA_CHECK(cudaSetDevice(device));
  VOXX_CUDA_CHECK(cudaStreamCreateWithFlags(&this->P->stream, cudaStreamNonBlocking));
  VOXX_CUDA_CHECK(cudaEventCreate(&this->P->evStart));
  VOXX_CUDA_CHECK(cudaEventCreate(&this->P->evStop));
  VOXX_CUDA_CHECK(cudaEventCreate(&this->P->evMid));
  this->P->device = device;
  return Status::success();
}

Status Context::make_current()
{
  if (!this->initialized())
  {
    return this->initialize(0); // binds and makes the device current
  }
  VOXX_CUDA_CHECK(cudaSetDevice(this->P->device));
  return Status::success();
}

Status Context::release()
{
  if (!this->initialized())
  {
    return Status::success();
  }
  VOXX_CUDA_CHECK(cudaSetDevice(this->P->device));
  return this->P->free_buffers();
}

Status Context::block_min_max(const VolumeDesc& v, int blockSize, BlockMinMaxResult& result)
{
  // Arguments first: these errors need no device.
  if (!v.data)
  {
    return Status::failure("voxx::cuda::block_min_max: no volume data");
  }
  if (v.dims[0] < 1 || v.dims[1] < 1 || v.dims[2] < 1)
  {
    return Status::failure("voxx::cuda::block_min_max: dimensions must be at least 1, got " +
      std::to_string(v.dims[0]) + "x" + std::to_string(v.dims[1]) + "x" +
      std::to_string(v.dims[2]));
  }
  if (v.components < 1 || v.components > 4)
  {
    return Status::failure("voxx::cuda::block_min_max: 1 to 4 components supported, got " +
      std::to_string(v.components));
  }
  if (blockSize < 1 || blockSize > MaxBlockSize)
  {
    return Status::failure("voxx::cuda::block_min_max: block size must be 1.." +
      std::to_string(MaxBlockSize) + ", got " + std::to_string(blockSize));
  }
  const std::size_t elementSize = sample_size(v.type);
  if (elementSize == 0)
  {
    return Status::failure("voxx::cuda::block_min_max: unknown sample type");
  }
  int bdims[3];
  for (int a = 0; a < 3; ++a)
  {
    bdims[a] = (v.dims[a] + blockSize - 1) / blockSize;
  }
  const std::size_t bricks = static_cast<std::size_t>(bdims[0]) * bdims[1] * bdims[2];
  if (bricks > static_cast<std::size_t>(std::numeric_limits<int>::max()))
  {
    return Status::failure("voxx::cuda::block_min_max: too many blocks (" +
      std::to_string(bricks) + "); use a larger block size");
  }
  const std::size_t bytes = static_cast<std::size_t>(v.dims[0]) * v.dims[1] * v.dims[2] *
    v.components * elementSize;
  const std::size_t resultBytes = bricks * v.components * sizeof(float);

  Status s = this->make_current();
  if (!s.ok)
  {
    return s;
  }
  Impl& p = *this->P;
  s = p.reserve(p.input, bytes);
  if (s.ok)
  {
    s = p.reserve(p.mins, resultBytes);
  }
  if (s.ok)
  {
    s = p.reserve(p.maxs, resultBytes);
  }
  if (!s.ok)
  {
    return s;
  }
  VOXX_CUDA_CHECK(cudaMemcpyAsync(p.input.ptr, v.data, bytes, cudaMemcpyHostToDevice, p.stream));

  float* dMin = static_cast<float*>(p.mins.ptr);
  float* dMax = static_cast<float*>(p.maxs.ptr);
  switch (v.type)
  {
    case SampleType::UInt8:
      VOXX_CUDA_CHECK((launch_block_min_max<std::uint8_t>(
        p.input.ptr, v, blockSize, bdims, dMin, dMax, p.stream)));
      break;
    case SampleType::UInt16:
      VOXX_CUDA_CHECK((launch_block_min_max<std::uint16_t>(
        p.input.ptr, v, blockSize, bdims, dMin, dMax, p.stream)));
      break;
    case SampleType::Int16:
      VOXX_CUDA_CHECK((launch_block_min_max<std::int16_t>(
        p.input.ptr, v, blockSize, bdims, dMin, dMax, p.stream)));
      break;
    case SampleType::Float32:
      VOXX_CUDA_CHECK((
        launch_block_min_max<float>(p.input.ptr, v, blockSize, bdims, dMin, dMax, p.stream)));
      break;
  }

  std::vector<float> mins(bricks * v.components);
  std::vector<float> maxs(bricks * v.components);
  VOXX_CUDA_CHECK(
    cudaMemcpyAsync(mins.data(), dMin, resultBytes, cudaMemcpyDeviceToHost, p.stream));
  VOXX_CUDA_CHECK(
    cudaMemcpyAsync(maxs.data(), dMax, resultBytes, cudaMemcpyDeviceToHost, p.stream));
  // Kernel faults surface here.
  VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream));

  result.blockSize = blockSize;
  for (int a = 0; a < 3; ++a)
  {
    result.blockDims[a] = bdims[a];
  }
  result.components = v.components;
  result.min = std::move(mins);
  result.max = std::move(maxs);
  return Status::success();
}

} // namespace cuda
} // namespace voxx
