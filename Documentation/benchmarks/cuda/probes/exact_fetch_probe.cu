// exact_fetch_probe: how fast can a GPU read the eight voxels of exact trilinear interpolation?
// A probe for issue 6 (not part of the library or its tests): the dense benchmark volume's shape
// (512 x 512 x 1000 uint16, hashed values), 1024 x 1024 rays of 1000 samples (parallel, nearly
// along z, fractional positions that change from sample to sample), the mean of each ray.
// Variants, each timed (median of 7 launches) and each exact one compared with the first:
//   floor   one hardware-filtered fetch a sample (what voxx-cuda-bench-raycast's floor does);
//   quadtex two fetches of a ushort4 "quad" texture (voxels (i,j),(i+1,j),(i,j+1),(i+1,j+1) of
//           layer k), seven lerps in the CPU's order: what CUDA/RayCast.cu's exact path does;
//   quadldg the same quads in a linear buffer, two 8-byte __ldg loads a sample;
//   octldg  all eight corners in a linear buffer of 16 bytes a voxel, one 16-byte __ldg load;
//   voxldg  the volume itself, eight 2-byte __ldg loads a sample.
// Build and run on the GPU machine:
//   nvcc -O3 -std=c++17 -arch=sm_90 -o /tmp/probe exact_fetch_probe.cu && /tmp/probe
#include <cuda_runtime.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#define CHECK(x)                                                                                  \
  do                                                                                              \
  {                                                                                               \
    cudaError_t e_ = (x);                                                                         \
    if (e_ != cudaSuccess)                                                                        \
    {                                                                                             \
      std::fprintf(stderr, "%s:%d %s: %s\n", __FILE__, __LINE__, #x, cudaGetErrorString(e_));     \
      std::exit(2);                                                                               \
    }                                                                                             \
  } while (0)

constexpr int NX = 512, NY = 512, NZ = 1000, W = 1024, H = 1024, S = 1000;
constexpr float DX = 0.011f, DY = 0.007f, DZ = 0.999f;

__device__ __forceinline__ float lerp_rn(float a, float b, float t)
{
  return __fadd_rn(a, __fmul_rn(t, __fsub_rn(b, a)));
}

struct Cell
{
  int i, j, k;
  float fx, fy, fz;
};

__device__ __forceinline__ Cell cell_at(float px, float py, float pz)
{
  px = fminf(fmaxf(px, 0.f), NX - 1.f);
  py = fminf(fmaxf(py, 0.f), NY - 1.f);
  pz = fminf(fmaxf(pz, 0.f), NZ - 1.f);
  Cell c;
  c.i = min(int(px), NX - 2);
  c.j = min(int(py), NY - 2);
  c.k = min(int(pz), NZ - 2);
  c.fx = __fsub_rn(px, float(c.i));
  c.fy = __fsub_rn(py, float(c.j));
  c.fz = __fsub_rn(pz, float(c.k));
  return c;
}

__device__ __forceinline__ float trilinear(const float v[8], const Cell& c)
{
  const float c00 = lerp_rn(v[0], v[1], c.fx), c10 = lerp_rn(v[2], v[3], c.fx);
  const float c01 = lerp_rn(v[4], v[5], c.fx), c11 = lerp_rn(v[6], v[7], c.fx);
  return lerp_rn(lerp_rn(c00, c10, c.fy), lerp_rn(c01, c11, c.fy), c.fz);
}

struct Src
{
  cudaTextureObject_t linearTex, quadTex;
  const ushort4* quad;
  const uint4* oct;
  const unsigned short* vox;
};

template <int V>
__global__ void __launch_bounds__(128) march(Src s, float* out)
{
  const int x = blockIdx.x * 16 + threadIdx.x, y = blockIdx.y * 8 + threadIdx.y;
  if (x >= W || y >= H)
    return;
  const float ox = (x + 0.5f) * 0.5f - 3.f, oy = (y + 0.5f) * 0.5f - 2.f;
  float sum = 0.f;
  for (int k = 0; k < S; ++k)
  {
    const float px = __fadd_rn(ox, __fmul_rn(float(k), DX));
    const float py = __fadd_rn(oy, __fmul_rn(float(k), DY));
    const float pz = __fmul_rn(float(k), DZ);
    if (V == 0)
    {
      sum += tex3D<float>(s.linearTex, px + 0.5f, py + 0.5f, pz + 0.5f) * 65535.f;
      continue;
    }
    const Cell c = cell_at(px, py, pz);
    float v[8];
    if (V == 1)
    {
      const ushort4 a = tex3D<ushort4>(s.quadTex, c.i + 0.5f, c.j + 0.5f, c.k + 0.5f);
      const ushort4 b = tex3D<ushort4>(s.quadTex, c.i + 0.5f, c.j + 0.5f, c.k + 1.5f);
      v[0] = a.x, v[1] = a.y, v[2] = a.z, v[3] = a.w, v[4] = b.x, v[5] = b.y, v[6] = b.z, v[7] = b.w;
    }
    else if (V == 2)
    {
      const std::size_t q = (std::size_t(c.k) * NY + c.j) * NX + c.i;
      const ushort4 a = __ldg(s.quad + q), b = __ldg(s.quad + q + std::size_t(NX) * NY);
      v[0] = a.x, v[1] = a.y, v[2] = a.z, v[3] = a.w, v[4] = b.x, v[5] = b.y, v[6] = b.z, v[7] = b.w;
    }
    else if (V == 3)
    {
      const uint4 o = __ldg(s.oct + (std::size_t(c.k) * NY + c.j) * NX + c.i);
      const unsigned w[4] = { o.x, o.y, o.z, o.w };
#pragma unroll
      for (int n = 0; n < 4; ++n)
      {
        v[2 * n] = float(w[n] & 0xffffu);
        v[2 * n + 1] = float(w[n] >> 16);
      }
    }
    else
    {
      const unsigned short* p = s.vox + (std::size_t(c.k) * NY + c.j) * NX + c.i;
      const std::size_t sy = NX, sz = std::size_t(NX) * NY;
      v[0] = __ldg(p), v[1] = __ldg(p + 1), v[2] = __ldg(p + sy), v[3] = __ldg(p + sy + 1);
      v[4] = __ldg(p + sz), v[5] = __ldg(p + sz + 1), v[6] = __ldg(p + sz + sy), v[7] = __ldg(p + sz + sy + 1);
    }
    sum += trilinear(v, c);
  }
  out[std::size_t(y) * W + x] = sum / S;
}

__global__ void build(const unsigned short* vox, ushort4* quad, uint4* oct)
{
  const int i = blockIdx.x * blockDim.x + threadIdx.x, j = blockIdx.y, k = blockIdx.z;
  if (i >= NX)
    return;
  auto at = [&](int a, int b, int c) -> unsigned {
    a = min(a, NX - 1), b = min(b, NY - 1), c = min(c, NZ - 1);
    return vox[(std::size_t(c) * NY + b) * NX + a];
  };
  const std::size_t q = (std::size_t(k) * NY + j) * NX + i;
  quad[q] = make_ushort4(at(i, j, k), at(i + 1, j, k), at(i, j + 1, k), at(i + 1, j + 1, k));
  oct[q] = make_uint4(at(i, j, k) | at(i + 1, j, k) << 16, at(i, j + 1, k) | at(i + 1, j + 1, k) << 16,
    at(i, j, k + 1) | at(i + 1, j, k + 1) << 16, at(i, j + 1, k + 1) | at(i + 1, j + 1, k + 1) << 16);
}

cudaTextureObject_t texture_of(cudaArray_t arr, bool linear, bool normalized)
{
  cudaResourceDesc r = {};
  r.resType = cudaResourceTypeArray;
  r.res.array.array = arr;
  cudaTextureDesc t = {};
  t.addressMode[0] = t.addressMode[1] = t.addressMode[2] = cudaAddressModeClamp;
  t.filterMode = linear ? cudaFilterModeLinear : cudaFilterModePoint;
  t.readMode = normalized ? cudaReadModeNormalizedFloat : cudaReadModeElementType;
  cudaTextureObject_t o;
  CHECK(cudaCreateTextureObject(&o, &r, &t, nullptr));
  return o;
}

int main()
{
  cudaDeviceProp prop;
  CHECK(cudaGetDeviceProperties(&prop, 0));
  const std::size_t n = std::size_t(NX) * NY * NZ;
  std::vector<unsigned short> host(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    std::uint32_t h = std::uint32_t(i) * 2654435761u;
    h ^= h >> 15;
    h *= 0x5bd1e995u;
    h ^= h >> 13;
    host[i] = (unsigned short)(8000 + (h % 48000)); // dense: every voxel visible, noisy
  }
  unsigned short* vox;
  ushort4* quad;
  uint4* oct;
  float* out;
  CHECK(cudaMalloc(&vox, n * 2));
  CHECK(cudaMalloc(&quad, n * 8));
  CHECK(cudaMalloc(&oct, n * 16));
  CHECK(cudaMalloc(&out, std::size_t(W) * H * 4));
  CHECK(cudaMemcpy(vox, host.data(), n * 2, cudaMemcpyHostToDevice));
  build<<<dim3((NX + 127) / 128, NY, NZ), 128>>>(vox, quad, oct);
  CHECK(cudaGetLastError());
  const cudaExtent ext = make_cudaExtent(NX, NY, NZ);
  cudaArray_t volArr, quadArr;
  cudaChannelFormatDesc d1 = cudaCreateChannelDesc<unsigned short>(), d4 = cudaCreateChannelDesc<ushort4>();
  CHECK(cudaMalloc3DArray(&volArr, &d1, ext));
  CHECK(cudaMalloc3DArray(&quadArr, &d4, ext));
  for (int a = 0; a < 2; ++a)
  {
    cudaMemcpy3DParms m = {};
    m.srcPtr = a == 0 ? make_cudaPitchedPtr(vox, NX * 2, NX, NY) : make_cudaPitchedPtr(quad, NX * 8, NX, NY);
    m.dstArray = a == 0 ? volArr : quadArr;
    m.extent = ext;
    m.kind = cudaMemcpyDeviceToDevice;
    CHECK(cudaMemcpy3D(&m));
  }
  Src s{ texture_of(volArr, true, true), texture_of(quadArr, false, false), quad, oct, vox };
  const char* names[5] = { "floor", "quadtex", "quadldg", "octldg", "voxldg" };
  std::vector<float> ref(std::size_t(W) * H), img(ref.size());
  cudaEvent_t e0, e1;
  CHECK(cudaEventCreate(&e0));
  CHECK(cudaEventCreate(&e1));
  std::printf("{\"probe\": \"exact_fetch_probe\", \"device\": \"%s\", \"volume\": [%d, %d, %d], \"image\": [%d, %d], "
              "\"samples\": %d, \"results\": [\n", prop.name, NX, NY, NZ, W, H, S);
  double floorMs = 0;
  for (int v = 0; v < 5; ++v)
  {
    std::vector<float> ms;
    for (int r = 0; r < 8; ++r)
    {
      const dim3 grid(W / 16, H / 8), block(16, 8);
      CHECK(cudaEventRecord(e0));
      switch (v)
      {
        case 0: march<0><<<grid, block>>>(s, out); break;
        case 1: march<1><<<grid, block>>>(s, out); break;
        case 2: march<2><<<grid, block>>>(s, out); break;
        case 3: march<3><<<grid, block>>>(s, out); break;
        default: march<4><<<grid, block>>>(s, out); break;
      }
      CHECK(cudaEventRecord(e1));
      CHECK(cudaEventSynchronize(e1));
      float t = 0;
      CHECK(cudaEventElapsedTime(&t, e0, e1));
      if (r > 0)
        ms.push_back(t);
    }
    std::sort(ms.begin(), ms.end());
    const double med = ms[ms.size() / 2];
    if (v == 0)
      floorMs = med;
    CHECK(cudaMemcpy(img.data(), out, img.size() * 4, cudaMemcpyDeviceToHost));
    if (v == 1)
      ref = img;
    std::size_t differ = 0;
    for (std::size_t i = 0; v >= 1 && i < img.size(); ++i)
      differ += img[i] != ref[i];
    std::printf("  {\"variant\": \"%s\", \"kernel_ms\": %.4f, \"over_floor\": %.3f, \"pixels_differing_from_quadtex\": %s}%s\n",
      names[v], med, med / floorMs, v >= 1 ? std::to_string(differ).c_str() : "null", v < 4 ? "," : "");
  }
  std::printf("]}\n");
  return 0;
}
