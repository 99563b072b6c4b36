// voxx-cuda-bench-raycast: the GPU ray caster (voxx::cuda::Context) against a "floor", the
// simplest texture ray marcher this card runs (below): a fixed number of samples per ray, no box
// test, no skipping, no early termination, no cropping, one trilinear texture fetch and the
// blend per sample. Scenes: a 512 × 512 × 1000 uint16 volume, dense (every voxel visible) and
// sparse (nuclei over a transparent background), rendered to 1024 × 1024 with 1000 samples per
// ray looking down z, for each blend mode. It prints a table and writes JSON (--json FILE).
// Nothing here asserts anything about time.
//
//   voxx-cuda-bench-raycast [--nx 512 --ny 512 --nz 1000] [--size 1024] [--frames 30]
//                           [--json results.json]
#include "BenchCheck.h"
#include "VoxxCuda.h"

#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace vc = voxx::cuda;

namespace
{

// ---- the floor ----------------------------------------------------------------------------------
// Ray of pixel (x, y): p = o + k · dp, k = 0 .. samples − 1 (float), o and dp affine in the pixel
// coordinates. Composite: LUT (opacity, premultiplied colour) by the nearest entry, front to back.
template <int Mode>
__global__ void floor_kernel(cudaTextureObject_t tex, float scale, const float4* __restrict__ lut, float lo,
  float lutScale, float last, int W, int H, float3 o0, float3 ox, float3 oy, float3 dp, int samples,
  uchar4* __restrict__ out)
{
  const int x = blockIdx.x * 16 + threadIdx.x, y = blockIdx.y * 8 + threadIdx.y;
  if (x >= W || y >= H)
    return;
  const float fx = x + 0.5f, fy = y + 0.5f;
  const float px = o0.x + fx * ox.x + fy * oy.x + 0.5f;
  const float py = o0.y + fx * ox.y + fy * oy.y + 0.5f;
  const float pz = o0.z + fx * ox.z + fy * oy.z + 0.5f;
  float r = 0.f, g = 0.f, b = 0.f, T = 1.f, m = -INFINITY, s = 0.f;
  for (int k = 0; k < samples; ++k)
  {
    const float v = tex3D<float>(tex, px + k * dp.x, py + k * dp.y, pz + k * dp.z) * scale;
    if (Mode == 0)
    {
      const float e = fminf(fmaxf((v - lo) * lutScale + 0.5f, 0.f), last);
      const float4 L = __ldg(&lut[int(e)]);
      r += T * L.y;
      g += T * L.z;
      b += T * L.w;
      T *= 1.f - L.x;
    }
    else if (Mode == 1)
      m = fmaxf(m, v);
    else
      s += v;
  }
  float a;
  if (Mode != 0)
  {
    const float v = Mode == 1 ? m : s / samples;
    const float e = fminf(fmaxf((v - lo) * lutScale + 0.5f, 0.f), last);
    const float4 L = __ldg(&lut[int(e)]);
    r = L.y;
    g = L.z;
    b = L.w;
    a = L.x;
  }
  else
    a = 1.f - T;
  auto byte = [](float v) { return (unsigned char)(v >= 1.f ? 255 : (v > 0.f ? int(v * 255.f + 0.5f) : 0)); };
  out[std::size_t(y) * W + x] = make_uchar4(byte(r), byte(g), byte(b), byte(a));
}

// ---- scenes -----------------------------------------------------------------------------------------

std::uint32_t hash3(std::uint32_t x, std::uint32_t y, std::uint32_t z)
{
  std::uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ z * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return h;
}

template <typename F>
void parallel_z(int nz, F f)
{
  const int threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (int z = t; z < nz; z += threads)
        f(z);
    });
  for (auto& th : pool)
    th.join();
}

// Dense: smooth structure over the whole volume, every value visible.
std::vector<std::uint16_t> dense_volume(int nx, int ny, int nz)
{
  std::vector<std::uint16_t> v(std::size_t(nx) * ny * nz);
  std::vector<float> sx(nx), sy(ny), sz(nz);
  for (int i = 0; i < nx; ++i)
    sx[i] = std::sin(0.043f * i) + 0.5f * std::sin(0.17f * i + 1.f);
  for (int i = 0; i < ny; ++i)
    sy[i] = std::cos(0.051f * i) + 0.5f * std::sin(0.13f * i + 2.f);
  for (int i = 0; i < nz; ++i)
    sz[i] = std::sin(0.021f * i + 0.3f) + 0.5f * std::cos(0.09f * i);
  parallel_z(nz, [&](int z) {
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
      {
        const float f = 0.5f + 0.16f * (sx[x] * sy[y] + sy[y] * sz[z] + sz[z] * sx[x]);
        const float noise = float(hash3(x, y, z) & 1023) - 512.f;
        const float val = 8000.f + 50000.f * std::min(std::max(f, 0.f), 1.f) + noise;
        v[(std::size_t(z) * ny + y) * nx + x] = std::uint16_t(val);
      }
  });
  return v;
}

// Sparse: nuclei (ellipsoids, radius 10–18) over camera noise below the visible range; about
// `fraction` of the voxels inside nuclei.
std::vector<std::uint16_t> sparse_volume(int nx, int ny, int nz, double fraction, double* measured)
{
  std::vector<std::uint16_t> v(std::size_t(nx) * ny * nz);
  struct Nucleus
  {
    float cx, cy, cz, rx, ry, rz, level;
  };
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<Nucleus> nuclei;
  double volume = 0;
  const double target = fraction * double(nx) * ny * nz;
  while (volume < target)
  {
    Nucleus n{ u(rng) * nx, u(rng) * ny, u(rng) * nz, 10 + 8 * u(rng), 10 + 8 * u(rng), 8 + 6 * u(rng), 25000 + 30000 * u(rng) };
    nuclei.push_back(n);
    volume += 4.18879 * n.rx * n.ry * n.rz;
  }
  std::vector<std::uint64_t> inside(std::size_t(nz), 0);
  parallel_z(nz, [&](int z) {
    std::uint16_t* layer = &v[std::size_t(z) * nx * ny];
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        layer[std::size_t(y) * nx + x] = std::uint16_t(300 + (hash3(x, y, z) % 1500)); // noise below 4000
    for (const Nucleus& n : nuclei)
    {
      const float dz = (z - n.cz) / n.rz;
      if (dz * dz >= 1.f)
        continue;
      const int y0 = std::max(0, int(n.cy - n.ry)), y1 = std::min(ny - 1, int(n.cy + n.ry) + 1);
      const int x0 = std::max(0, int(n.cx - n.rx)), x1 = std::min(nx - 1, int(n.cx + n.rx) + 1);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
        {
          const float dx = (x - n.cx) / n.rx, dy = (y - n.cy) / n.ry;
          const float r2 = dx * dx + dy * dy + dz * dz;
          if (r2 < 1.f)
          {
            const float val = n.level * (1.f - 0.4f * r2) + float(hash3(x, y, z) & 2047);
            std::uint16_t& d = layer[std::size_t(y) * nx + x];
            if (d < 4000)
              ++inside[std::size_t(z)];
            d = std::max<std::uint16_t>(d, std::uint16_t(std::min(val, 65535.f)));
          }
        }
    }
  });
  std::uint64_t total = 0;
  for (auto c : inside)
    total += c;
  *measured = double(total) / (double(nx) * ny * nz);
  return v;
}

// ---- helpers --------------------------------------------------------------------------------------

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

vc::ChannelTransfer transfer(bool sparse, vc::BlendMode mode)
{
  const int n = 1024;
  vc::ChannelTransfer t;
  t.rangeMin = 0;
  t.rangeMax = 65535;
  t.rgb.resize(3 * n);
  t.opacity.resize(n);
  for (int i = 0; i < n; ++i)
  {
    const double v = 65535.0 * i / (n - 1);
    const double c = double(i) / (n - 1);
    t.rgb[3 * i] = float(0.2 + 0.8 * c);
    t.rgb[3 * i + 1] = float(0.9 * c);
    t.rgb[3 * i + 2] = float(1.0 - 0.7 * c);
    double op;
    if (sparse)
      op = v < 4000 ? 0.0 : std::min(1.0, (v - 4000) / 40000);
    else
      op = c;
    // Composite: per unit distance, so that a dense ray of 1000 samples keeps some transparency
    // (mean opacity about 0.002 per sample); maximum and mean: the displayed opacity.
    if (mode == vc::BlendMode::Composite)
      op *= sparse ? 0.08 : 0.004;
    t.opacity[i] = float(op);
  }
  return t;
}

struct Result
{
  std::string scene, mode, variant;
  double kernelMs = 0, frameMs = 0, fps = 0, samplesPerFrame = 0, skippedPerFrame = 0, gsamplesPerS = 0;
  bool gridUsed = false; // the timed frames consulted the block grid (maximum: the tuner's choice)
  double floorMs = 0, ratio = 0;
  int frames = 0;
};

std::string json_escape(const std::string& s)
{
  std::string o;
  for (char c : s)
  {
    if (c == '"' || c == '\\')
      o += '\\';
    o += c;
  }
  return o;
}

} // namespace

int main(int argc, char** argv)
{
  int nx = 512, ny = 512, nz = 1000, size = 1024, frames = 30;
  std::string jsonPath;
  std::string command;
  for (int i = 0; i < argc; ++i)
    command += (i ? " " : "") + std::string(argv[i]);
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--nx")
      nx = std::atoi(next().c_str());
    else if (a == "--ny")
      ny = std::atoi(next().c_str());
    else if (a == "--nz")
      nz = std::atoi(next().c_str());
    else if (a == "--size")
      size = std::atoi(next().c_str());
    else if (a == "--frames")
      frames = std::atoi(next().c_str());
    else if (a == "--json")
      jsonPath = next();
    else
    {
      std::cerr << "usage: " << argv[0] << " [--nx N --ny N --nz N] [--size N] [--frames N] [--json FILE]\n";
      return 1;
    }
  }
  vc::DeviceInfo info;
  if (!first_device(info))
    return 3;
  int driver = 0, runtime = 0;
  cudaDriverGetVersion(&driver);
  cudaRuntimeGetVersion(&runtime);
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  std::cout << "device: " << info.name << " (sm_" << info.computeMajor << info.computeMinor << ", "
            << (info.totalMemory >> 20) << " MiB), driver " << driver << ", runtime " << runtime << ", " << date << "\n";
  std::cout << "volume " << nx << "x" << ny << "x" << nz << " uint16 -> " << size << "x" << size << ", rays down z, "
            << nz << " samples per ray, " << frames << " frames per case\n";

  const int W = size, H = size;
  // Orthographic down +z: pixel centres spread over the x-y face, rays from z = -1 to z = nz, so
  // that each ray has exactly nz samples (z = 0 .. nz − 1) at the sample distance 1.
  vc::RayCastParams base;
  base.width = W;
  base.height = H;
  const double sx = double(nx - 1) / W, sy = double(ny - 1) / H;
  const double n0[3] = { 0, 0, -1.0 }, f0[3] = { 0, 0, double(nz) };
  for (int a = 0; a < 3; ++a)
  {
    base.near0[a] = n0[a];
    base.far0[a] = f0[a];
  }
  base.nearDx[0] = base.farDx[0] = sx;
  base.nearDy[1] = base.farDy[1] = sy;
  base.sampleDistance = 1.0;

  std::vector<Result> results;
  struct UploadRecord
  {
    std::string scene;
    double seconds, gbPerS, occupancy;
    std::size_t deviceBytes;
    bool linearCopy, gather;
  };
  std::vector<UploadRecord> uploads;
  double floorDiffMax = 0;
  bool gatherCopyIdentical = true;

  for (int scene = 0; scene < 2; ++scene)
  {
    const bool sparse = scene == 1;
    const std::string sceneName = sparse ? "sparse" : "dense";
    const auto t0 = std::chrono::steady_clock::now();
    double occupancy = 1.0;
    std::vector<std::uint16_t> vol = sparse ? sparse_volume(nx, ny, nz, 0.05, &occupancy) : dense_volume(nx, ny, nz);
    std::cout << "\n" << sceneName << " volume generated in "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s"
              << (sparse ? " (" + std::to_string(100 * occupancy) + " % of voxels in nuclei)" : std::string()) << "\n";
    vc::VolumeDesc d;
    d.data = vol.data();
    d.type = vc::SampleType::UInt16;
    d.dims[0] = nx;
    d.dims[1] = ny;
    d.dims[2] = nz;
    d.components = 1;

    // ctx as the mapper uploads (the gather texture, where it fits); ctxCopy with the linear
    // copy instead, for the variant "exact-copy" (the same image).
    vc::Context ctxMain, ctxCopy;
    vc::Status s = ctxMain.initialize(0);
    if (s.ok)
      s = ctxCopy.initialize(0);
    if (!s.ok)
    {
      std::cerr << s.message << "\n";
      return 2;
    }
    // Upload: the first one pays for lazy driver set-up; time the second.
    vc::UploadStats us;
    for (int rep = 0; rep < 2; ++rep)
    {
      s = ctxMain.upload_volume(d, &us);
      if (!s.ok)
      {
        std::cerr << s.message << "\n";
        return 2;
      }
    }
    // The rate is of the volume read from the host; the device holds the array and, when it
    // fits, the linear copy of exact interpolation (us.bytes).
    const double hostBytes = double(vol.size() * sizeof(std::uint16_t));
    uploads.push_back(
      { sceneName, us.seconds, hostBytes / us.seconds / 1e9, occupancy, us.bytes, us.linearCopy, us.gather });
    {
      vc::UploadOptions copyOnly;
      copyOnly.exactGather = false;
      vc::UploadStats cs;
      s = ctxCopy.upload_volume(d, &cs, copyOnly);
      if (!s.ok)
      {
        std::cerr << s.message << "\n";
        return 2;
      }
      std::cout << "second context: linear copy " << (cs.linearCopy ? "yes" : "no") << "\n";
    }
    std::cout << "upload (array, linear copy " << (us.linearCopy ? "yes" : "no") << ", gather texture "
              << (us.gather ? "yes" : "no") << ", block grid): " << us.seconds * 1e3
              << " ms for " << (std::size_t(hostBytes) >> 20) << " MiB from the host (" << hostBytes / us.seconds / 1e9
              << " GB/s), " << (us.bytes >> 20) << " MiB on the device\n";

    // The floor's own texture of the same data.
    cudaArray_t arr;
    const cudaChannelFormatDesc cd = cudaCreateChannelDesc<unsigned short>();
    CHECK(cudaMalloc3DArray(&arr, &cd, make_cudaExtent(nx, ny, nz)));
    cudaMemcpy3DParms cp = {};
    cp.srcPtr = make_cudaPitchedPtr(vol.data(), std::size_t(nx) * 2, nx, ny);
    cp.dstArray = arr;
    cp.extent = make_cudaExtent(nx, ny, nz);
    cp.kind = cudaMemcpyHostToDevice;
    CHECK(cudaMemcpy3D(&cp));
    cudaResourceDesc rd = {};
    rd.resType = cudaResourceTypeArray;
    rd.res.array.array = arr;
    cudaTextureDesc td = {};
    td.addressMode[0] = td.addressMode[1] = td.addressMode[2] = cudaAddressModeClamp;
    td.filterMode = cudaFilterModeLinear;
    td.readMode = cudaReadModeNormalizedFloat;
    cudaTextureObject_t tex;
    CHECK(cudaCreateTextureObject(&tex, &rd, &td, nullptr));
    uchar4* floorOut;
    CHECK(cudaMalloc(&floorOut, std::size_t(W) * H * 4));
    float4* lutDev;
    CHECK(cudaMalloc(&lutDev, 1024 * sizeof(float4)));
    cudaEvent_t e0, e1;
    CHECK(cudaEventCreate(&e0));
    CHECK(cudaEventCreate(&e1));
    std::vector<unsigned char> floorImg(std::size_t(W) * H * 4);

    // The fourth: the mean over the values of nonzero opacity only (AverageIPScalarRange
    // 4000 and up, above the sparse scene's camera noise), which skips blocks holding none.
    for (int m = 0; m < 4; ++m)
    {
      const vc::BlendMode mode = m == 0 ? vc::BlendMode::Composite : (m == 1 ? vc::BlendMode::Maximum : vc::BlendMode::Average);
      const std::string modeName = m == 0 ? "composite" : (m == 1 ? "maximum" : (m == 2 ? "mean" : "mean-range"));
      vc::RayCastParams p = base;
      p.blend = mode;
      p.channels = { transfer(sparse, mode) };
      if (m == 3)
      {
        p.averageRange[0] = 4000;
        p.averageRange[1] = std::numeric_limits<double>::infinity();
      }

      // Floor LUT: the same table as ours (composite: opacity corrected for the step of 1).
      {
        const vc::ChannelTransfer& t = p.channels[0];
        std::vector<float4> lut(1024);
        for (int i = 0; i < 1024; ++i)
        {
          const float a = t.opacity[i];
          lut[i] = make_float4(a, a * t.rgb[3 * i], a * t.rgb[3 * i + 1], a * t.rgb[3 * i + 2]);
        }
        CHECK(cudaMemcpy(lutDev, lut.data(), lut.size() * sizeof(float4), cudaMemcpyHostToDevice));
      }
      const dim3 block(16, 8), grid((W + 15) / 16, (H + 7) / 8);
      const float3 o0 = make_float3(float(base.near0[0]), float(base.near0[1]), 0.f);
      const float3 ox = make_float3(float(sx), 0.f, 0.f), oy = make_float3(0.f, float(sy), 0.f), dpz = make_float3(0.f, 0.f, 1.f);
      auto launch_floor = [&]() {
        if (mode == vc::BlendMode::Composite)
          floor_kernel<0><<<grid, block>>>(tex, 65535.f, lutDev, 0.f, 1023.f / 65535.f, 1023.f, W, H, o0, ox, oy, dpz, nz, floorOut);
        else if (mode == vc::BlendMode::Maximum)
          floor_kernel<1><<<grid, block>>>(tex, 65535.f, lutDev, 0.f, 1023.f / 65535.f, 1023.f, W, H, o0, ox, oy, dpz, nz, floorOut);
        else
          floor_kernel<2><<<grid, block>>>(tex, 65535.f, lutDev, 0.f, 1023.f / 65535.f, 1023.f, W, H, o0, ox, oy, dpz, nz, floorOut);
        CHECK(cudaGetLastError());
      };
      std::vector<double> floorTimes;
      for (int f = 0; f < frames + 3; ++f)
      {
        CHECK(cudaEventRecord(e0));
        launch_floor();
        CHECK(cudaEventRecord(e1));
        CHECK(cudaEventSynchronize(e1));
        float ms;
        CHECK(cudaEventElapsedTime(&ms, e0, e1));
        if (f >= 3)
          floorTimes.push_back(ms);
      }
      CHECK(cudaMemcpy(floorImg.data(), floorOut, floorImg.size(), cudaMemcpyDeviceToHost));
      const double floorMs = median(floorTimes);

      struct Variant
      {
        const char* name;
        bool skip;
        double term;
        vc::Filtering filtering;
        bool copy; // rendered from ctxCopy (the linear copy)
      };
      // "exact": exact filtering with skipping and termination (the mapper's default until
      // 2026-12-25; since then "float" is);
      // "exact-no-skip": the same without empty-space skipping (what skipping costs or saves);
      // "hardware": the default with the texture unit's filtering; "no-skip-no-termination":
      // hardware filtering and every sample taken (the floor's work).
      // "exact-copy": the default read from the linear copy instead of the gather texture;
      // "float": Filtering::Float (full-precision weights with fused multiply-adds; not to the
      // bit), with and without skipping: as the mapper renders by default.
      const Variant variants[] = { { "exact", true, 0.99, vc::Filtering::Exact, false },
        { "exact-copy", true, 0.99, vc::Filtering::Exact, true },
        { "float", true, 0.99, vc::Filtering::Float, false },
        { "float-no-skip", false, 0.99, vc::Filtering::Float, false },
        { "exact-no-skip", false, 0.99, vc::Filtering::Exact, false },
        { "hardware", true, 0.99, vc::Filtering::Hardware, false },
        { "no-skip-no-termination", false, 1.0, vc::Filtering::Hardware, false } };
      std::vector<unsigned char> exactImg;
      for (const Variant& v : variants)
      {
        vc::Context& ctx = v.copy ? ctxCopy : ctxMain;
        p.emptySpaceSkipping = v.skip;
        p.maximumSkipTuning = true; // the maximum keeps the faster of with and without the grid
        p.earlyTerminationOpacity = v.term;
        p.filtering = v.filtering;
        // Warm-up (the maximum's skipping tuner probes its first SkipProbeFrames frames) and the
        // sample counts (the counters cost a little, so timed frames go without).
        vc::RayCastStats st;
        const unsigned char* img = nullptr;
        for (int w = 0; w < vc::Context::SkipProbeFrames + 1; ++w)
        {
          s = ctx.ray_cast_rgba8(p, &img, &st);
          if (!s.ok)
          {
            std::cerr << s.message << "\n";
            return 2;
          }
        }
        // The gather texture and the linear copy give the same image (bit for bit in float;
        // here the 8-bit one).
        if (std::string(v.name) == "exact")
          exactImg.assign(img, img + std::size_t(W) * H * 4);
        else if (v.copy)
        {
          const bool same = exactImg.size() == std::size_t(W) * H * 4 && std::memcmp(exactImg.data(), img, exactImg.size()) == 0;
          gatherCopyIdentical = gatherCopyIdentical && same;
          std::cout << "  " << modeName << ": gather texture and linear copy images " << (same ? "identical" : "DIFFER")
                    << "\n";
        }
        if (!v.skip && v.term == 1.0 && m != 3) // the floor averages every sample: no range
        {
          // Same samples as the floor: the images must agree (to the 8-bit rounding).
          int worst = 0;
          for (std::size_t i = 0; i < floorImg.size(); ++i)
            worst = std::max(worst, std::abs(int(floorImg[i]) - int(img[i])));
          floorDiffMax = std::max(floorDiffMax, double(worst));
          std::cout << "  " << modeName << ": max |floor - ours| (8-bit) = " << worst << "\n";
        }
        std::vector<double> kernel, frame;
        bool gridUsed = false;
        for (int f = 0; f < frames; ++f)
        {
          vc::RayCastStats ks;
          ks.countSamples = false; // the kernel time of an uncounted frame
          s = ctx.ray_cast_rgba8(p, &img, &ks); // kernel time (events)
          if (!s.ok)
          {
            std::cerr << s.message << "\n";
            return 2;
          }
          kernel.push_back(ks.kernelMilliseconds);
          gridUsed = ks.blockGridUsed;
        }
        for (int f = 0; f < frames; ++f)
        {
          const auto a = std::chrono::steady_clock::now();
          s = ctx.ray_cast_rgba8(p, &img, nullptr); // end to end: set-up, kernel, read-back
          const auto b = std::chrono::steady_clock::now();
          if (!s.ok)
          {
            std::cerr << s.message << "\n";
            return 2;
          }
          frame.push_back(std::chrono::duration<double, std::milli>(b - a).count());
        }
        Result r;
        r.scene = sceneName;
        r.mode = modeName;
        r.variant = v.name;
        r.kernelMs = median(kernel);
        r.frameMs = median(frame);
        r.fps = 1000.0 / r.frameMs;
        r.samplesPerFrame = double(st.samples);
        r.skippedPerFrame = double(st.samplesSkipped);
        r.gridUsed = gridUsed;
        r.gsamplesPerS = st.samples / (r.kernelMs * 1e-3) / 1e9;
        r.floorMs = floorMs;
        r.ratio = r.kernelMs / floorMs;
        r.frames = frames;
        results.push_back(r);
      }
    }
    CHECK(cudaDestroyTextureObject(tex));
    CHECK(cudaFreeArray(arr));
    CHECK(cudaFree(floorOut));
    CHECK(cudaFree(lutDev));
    CHECK(cudaEventDestroy(e0));
    CHECK(cudaEventDestroy(e1));
  }

  std::printf("\n%-7s %-10s %-24s %9s %9s %9s %8s %8s %12s %12s %5s\n", "scene", "mode", "variant", "floor ms",
    "kernel ms", "x floor", "frame ms", "fps", "samples/fr", "Gsamples/s", "grid");
  for (const Result& r : results)
    std::printf("%-7s %-10s %-24s %9.3f %9.3f %9.2f %8.3f %8.1f %12.4g %12.1f %5s\n", r.scene.c_str(), r.mode.c_str(),
      r.variant.c_str(), r.floorMs, r.kernelMs, r.ratio, r.frameMs, r.fps, r.samplesPerFrame, r.gsamplesPerS,
      r.gridUsed ? "yes" : "no");
  for (const auto& u : uploads)
    std::printf("upload %-7s %.1f ms (%.2f GB/s)\n", u.scene.c_str(), u.seconds * 1e3, u.gbPerS);

  if (!jsonPath.empty())
  {
    std::ofstream o(jsonPath);
    o << "{\n  \"benchmark\": \"voxx-cuda-bench-raycast\",\n";
    o << "  \"device\": \"" << json_escape(info.name) << "\",\n";
    o << "  \"compute_capability\": \"" << info.computeMajor << "." << info.computeMinor << "\",\n";
    o << "  \"device_memory_mib\": " << (info.totalMemory >> 20) << ",\n";
    o << "  \"cuda_driver\": " << driver << ",\n  \"cuda_runtime\": " << runtime << ",\n";
    o << "  \"date\": \"" << date << "\",\n";
    o << "  \"command\": \"" << json_escape(command) << "\",\n";
    o << "  \"volume\": [" << nx << ", " << ny << ", " << nz << "],\n  \"type\": \"uint16\",\n";
    o << "  \"image\": [" << W << ", " << H << "],\n  \"samples_per_ray\": " << nz << ",\n";
    o << "  \"frames_per_case\": " << frames << ",\n";
    o << "  \"floor_vs_ours_max_8bit_difference\": " << floorDiffMax << ",\n";
    o << "  \"mapper_default_variant\": \"float\",\n"; // vtkVoxxRayCastMapper's CUDAFiltering default
    o << "  \"gather_vs_copy_identical\": " << (gatherCopyIdentical ? "true" : "false") << ",\n";
    o << "  \"uploads\": [\n";
    for (std::size_t i = 0; i < uploads.size(); ++i)
      o << "    {\"scene\": \"" << uploads[i].scene << "\", \"seconds\": " << uploads[i].seconds
        << ", \"gb_per_s\": " << uploads[i].gbPerS << ", \"device_bytes\": " << uploads[i].deviceBytes
        << ", \"linear_copy\": " << (uploads[i].linearCopy ? "true" : "false")
        << ", \"gather_texture\": " << (uploads[i].gather ? "true" : "false") << ", \"occupancy\": " << uploads[i].occupancy << "}"
        << (i + 1 < uploads.size() ? "," : "") << "\n";
    o << "  ],\n  \"results\": [\n";
    for (std::size_t i = 0; i < results.size(); ++i)
    {
      const Result& r = results[i];
      o << "    {\"scene\": \"" << r.scene << "\", \"mode\": \"" << r.mode << "\", \"variant\": \"" << r.variant
        << "\", \"floor_kernel_ms\": " << r.floorMs << ", \"kernel_ms\": " << r.kernelMs
        << ", \"kernel_over_floor\": " << r.ratio << ", \"frame_ms\": " << r.frameMs << ", \"fps\": " << r.fps
        << ", \"samples_per_frame\": " << r.samplesPerFrame << ", \"skipped_per_frame\": " << r.skippedPerFrame
        << ", \"block_grid_used\": " << (r.gridUsed ? "true" : "false")
        << ", \"gsamples_per_s\": " << r.gsamplesPerS << ", \"frames\": " << r.frames << "}"
        << (i + 1 < results.size() ? "," : "") << "\n";
    }
    o << "  ]\n}\n";
    std::cout << "wrote " << jsonPath << "\n";
  }
  if (!gatherCopyIdentical)
  {
    std::cerr << "the gather texture's image differs from the linear copy's\n";
    return 4;
  }
  return 0;
}
