// bench_matrix_json (BenchMatrix.h): the GPU intervoxel matrix (Context::intervoxel_matrix)
// against the CPU core (voxx::compute_intervoxel_matrix) and against a bandwidth floor.
//
// Label volumes: those of voxx-bench-cmap (Testing/Benchmarks/BenchCMap.cxx, "labels" mode),
// made by the same formulas so that the two benchmarks time the same data:
//   few          8 axis-aligned ellipsoids painted in order (three nested), label 0 around;
//   voronoi1000  Voronoi cells of 1000 seeds jittered on a 10^3 grid (ties to the lower seed);
//   noise        an independent hashed label in 0..3 per voxel.
// Then voxx::label_regions (untimed) gives the region image both sides take.
//
// GPU: one warm-up call (buffers allocated), then `repeats` calls; the kernels' time is
// MatrixStats::kernelMilliseconds (CUDA events around the three kernels), upload and download
// likewise, end to end the call's wall clock (pageable host memory, as a caller has it).
// CPU: compute_intervoxel_matrix with MapOptions::numberOfThreads = cpuThreads.
// Floor: the pass must read the 4-byte region of every voxel and write one matrix byte per
// pointel, 5 bytes a voxel; a device-to-device cudaMemcpy of 2.5 bytes a voxel moves that many
// (it reads and writes each byte), so its time is the least the pass could take at the copy's
// bandwidth: "floor_ms", and "kernel_over_floor" = kernel_ms / floor_ms.
#include "BenchMatrix.h"

#include "VoxxCuda.h"

#include "CMap/MinimalMap.h"

#include <cuda_runtime.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace
{

namespace vc = voxx::cuda;

// Noise volumes stop here: above it the CPU's label_regions and matrix take minutes.
constexpr int MaxNoiseSize = 512;

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

double ms_since(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// ---- the label volumes of BenchCMap.cxx (same formulas) ---------------------------------------
std::uint32_t hash32(std::uint32_t x) // Testing/Benchmarks/BenchUtil.h's
{
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

double unit(std::uint32_t h)
{
  return double(h) / 4294967296.0; // [0, 1)
}

template <class F>
void parallel_z(int nz, F f)
{
  const int threads = std::max(1, std::min(nz, int(std::thread::hardware_concurrency())));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([=, &f] {
      for (int z = t; z < nz; z += threads)
        f(z);
    });
  for (auto& th : pool)
    th.join();
}

void scene_few(int n, std::vector<std::uint16_t>& L)
{
  struct E
  {
    double c[3], r[3];
  };
  const E es[8] = {
    { { 0.50, 0.50, 0.50 }, { 0.40, 0.36, 0.33 } },
    { { 0.45, 0.50, 0.50 }, { 0.20, 0.18, 0.16 } },
    { { 0.45, 0.50, 0.50 }, { 0.08, 0.07, 0.06 } },
    { { 0.86, 0.22, 0.30 }, { 0.16, 0.14, 0.20 } },
    { { 0.20, 0.80, 0.72 }, { 0.15, 0.20, 0.12 } },
    { { 0.68, 0.62, 0.58 }, { 0.12, 0.10, 0.14 } },
    { { 0.30, 0.25, 0.80 }, { 0.10, 0.24, 0.12 } },
    { { 0.80, 0.80, 0.16 }, { 0.14, 0.12, 0.10 } },
  };
  parallel_z(n, [&](int z) {
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double u[3] = { (x + 0.5) / n, (y + 0.5) / n, (z + 0.5) / n };
        std::uint16_t l = 0;
        for (int e = 0; e < 8; ++e)
        {
          double s = 0;
          for (int a = 0; a < 3; ++a)
          {
            const double d = (u[a] - es[e].c[a]) / es[e].r[a];
            s += d * d;
          }
          if (s <= 1.0)
            l = std::uint16_t(e + 1);
        }
        L[std::size_t(x) + std::size_t(n) * (std::size_t(y) + std::size_t(n) * std::size_t(z))] = l;
      }
  });
}

void scene_voronoi(int n, int seeds, std::uint32_t seed, std::vector<std::uint16_t>& L)
{
  const int s = std::max(1, int(std::lround(std::cbrt(double(seeds)))));
  const int seedsUsed = s * s * s;
  const double c = double(n) / s;
  std::vector<std::array<double, 3>> P(static_cast<std::size_t>(seedsUsed));
  for (int k = 0; k < s; ++k)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i)
      {
        const std::uint32_t id = std::uint32_t(i + s * (j + s * k));
        const int g[3] = { i, j, k };
        for (int a = 0; a < 3; ++a)
          P[id][std::size_t(a)] =
            (g[a] + 0.15 + 0.7 * unit(hash32(hash32(seed * 0x9e3779b9u + id) + std::uint32_t(a)))) * c;
      }
  // Candidates per grid cell (exact: see BenchCMap.cxx).
  std::vector<std::vector<std::uint16_t>> cand(static_cast<std::size_t>(seedsUsed));
  for (int k = 0; k < s; ++k)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i)
      {
        const int g[3] = { i, j, k };
        double lo[3], hi[3];
        for (int a = 0; a < 3; ++a)
        {
          lo[a] = g[a] * c;
          hi[a] = (g[a] + 1) * c;
        }
        std::vector<std::pair<int, double>> near;
        double U = 1e300;
        for (int kk = std::max(0, k - 2); kk <= std::min(s - 1, k + 2); ++kk)
          for (int jj = std::max(0, j - 2); jj <= std::min(s - 1, j + 2); ++jj)
            for (int ii = std::max(0, i - 2); ii <= std::min(s - 1, i + 2); ++ii)
            {
              const int id = ii + s * (jj + s * kk);
              double dmin = 0, dmax = 0;
              for (int a = 0; a < 3; ++a)
              {
                const double p = P[std::size_t(id)][std::size_t(a)];
                const double e = p < lo[a] ? lo[a] - p : (p > hi[a] ? p - hi[a] : 0.0);
                const double f = std::max(std::abs(p - lo[a]), std::abs(p - hi[a]));
                dmin += e * e;
                dmax += f * f;
              }
              U = std::min(U, dmax);
              near.emplace_back(id, dmin);
            }
        std::vector<std::uint16_t>& C = cand[std::size_t(i + s * (j + s * k))];
        for (const auto& q : near)
          if (q.second <= U + 1e-9)
            C.push_back(std::uint16_t(q.first));
        std::sort(C.begin(), C.end());
      }
  parallel_z(n, [&](int z) {
    const int gz = std::min(s - 1, int((z + 0.5) / c));
    for (int y = 0; y < n; ++y)
    {
      const int gy = std::min(s - 1, int((y + 0.5) / c));
      for (int x = 0; x < n; ++x)
      {
        const int gx = std::min(s - 1, int((x + 0.5) / c));
        const std::vector<std::uint16_t>& C = cand[std::size_t(gx + s * (gy + s * gz))];
        double best = 1e300;
        int arg = 0;
        for (std::uint16_t id : C)
        {
          const auto& p = P[id];
          const double dx = x + 0.5 - p[0], dy = y + 0.5 - p[1], dz = z + 0.5 - p[2];
          const double d = dx * dx + dy * dy + dz * dz;
          if (d < best)
          {
            best = d;
            arg = id;
          }
        }
        L[std::size_t(x) + std::size_t(n) * (std::size_t(y) + std::size_t(n) * std::size_t(z))] =
          std::uint16_t(arg + 1);
      }
    }
  });
}

void scene_noise(int n, int alphabet, std::uint32_t seed, std::vector<std::uint16_t>& L)
{
  const std::uint32_t base = hash32(seed ^ 0x5bd1e995u);
  parallel_z(n, [&](int z) {
    std::size_t i = std::size_t(n) * std::size_t(n) * std::size_t(z);
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x, ++i)
        L[i] = std::uint16_t(hash32(std::uint32_t(i) * 0x9e3779b1u ^ base) % std::uint32_t(alphabet));
  });
}

// ---- the floor ----------------------------------------------------------------------------------
// Median time of a device-to-device copy of `bytes` (after one warm-up), or a negative value
// with `error` set.
double copy_ms(std::size_t bytes, int repeats, std::string& error)
{
  void* a = nullptr;
  void* b = nullptr;
  cudaEvent_t e0 = nullptr, e1 = nullptr;
  std::vector<double> t;
  cudaError_t e = cudaMalloc(&a, bytes);
  if (e == cudaSuccess)
    e = cudaMalloc(&b, bytes);
  if (e == cudaSuccess)
    e = cudaMemset(a, 1, bytes);
  if (e == cudaSuccess)
    e = cudaEventCreate(&e0);
  if (e == cudaSuccess)
    e = cudaEventCreate(&e1);
  for (int r = 0; e == cudaSuccess && r < repeats + 1; ++r)
  {
    float ms = 0;
    e = cudaEventRecord(e0);
    if (e == cudaSuccess)
      e = cudaMemcpyAsync(b, a, bytes, cudaMemcpyDeviceToDevice);
    if (e == cudaSuccess)
      e = cudaEventRecord(e1);
    if (e == cudaSuccess)
      e = cudaEventSynchronize(e1);
    if (e == cudaSuccess)
      e = cudaEventElapsedTime(&ms, e0, e1);
    if (e == cudaSuccess && r > 0)
      t.push_back(ms);
  }
  if (e != cudaSuccess)
    error = std::string("floor copy: ") + cudaGetErrorString(e);
  cudaGetLastError();
  if (e0)
    cudaEventDestroy(e0);
  if (e1)
    cudaEventDestroy(e1);
  if (a)
    cudaFree(a);
  if (b)
    cudaFree(b);
  return e == cudaSuccess ? median(t) : -1.0;
}

std::string json_string(const std::string& s)
{
  std::string o = "\"";
  for (char ch : s)
  {
    if (ch == '"' || ch == '\\')
      o += '\\';
    if (static_cast<unsigned char>(ch) >= 0x20)
      o += ch;
  }
  return o + "\"";
}

std::string num(double v, int digits = 4)
{
  if (!std::isfinite(v))
    return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string list(const std::vector<double>& v)
{
  std::string o = "[";
  for (std::size_t i = 0; i < v.size(); ++i)
    o += (i ? ", " : "") + num(v[i]);
  return o + "]";
}

} // namespace

std::string bench_matrix_json(const std::vector<int>& sizes, int repeats, int cpuThreads)
{
  repeats = std::max(1, repeats);
  const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
  const int threadsUsed = cpuThreads > 0 ? cpuThreads : hw;
  std::ostringstream out;
  out << "[";
  bool firstCase = true;
  vc::Context ctx;
  std::printf("%-12s %5s %10s %10s %9s %9s %9s %10s %9s %6s\n", "scene", "N", "floor ms", "kernel ms",
    "x floor", "upload", "download", "CPU ms", "CPU/GPU", "same");
  for (const char* scene : { "few", "voronoi1000", "noise" })
  {
    for (const int n : sizes)
    {
      if (n < 4 || n > 2048)
        continue;
      const bool noise = std::strcmp(scene, "noise") == 0;
      std::ostringstream o;
      o << "\n    {\"scene\": " << json_string(scene) << ", \"n\": " << n;
      if (noise && n > MaxNoiseSize)
      {
        o << ", \"skipped\": \"noise above " << MaxNoiseSize << "^3: the CPU would take minutes\"}";
        out << (firstCase ? "" : ",") << o.str();
        firstCase = false;
        continue;
      }
      const std::size_t voxels = std::size_t(n) * n * n;
      const std::size_t pointels = std::size_t(n + 1) * (n + 1) * (n + 1);
      const int dims[3] = { n, n, n };
      std::string error;
      std::vector<std::int32_t> regions;
      std::int32_t regionCount = 0;
      {
        std::vector<std::uint16_t> labels(voxels);
        if (noise)
          scene_noise(n, 4, 1, labels);
        else if (std::strcmp(scene, "few") == 0)
          scene_few(n, labels);
        else
          scene_voronoi(n, 1000, 1, labels);
        const voxx::MapStatus ls = voxx::label_regions(labels.data(), dims, regions, regionCount);
        if (!ls.ok)
          error = "label_regions: " + ls.message;
      }
      o << ", \"voxels\": " << voxels << ", \"regions\": " << regionCount;

      // GPU: a warm-up call, then `repeats`.
      std::vector<std::uint8_t> gpu(error.empty() ? pointels : 0);
      std::vector<double> kernelMs, uploadMs, downloadMs, e2eMs;
      vc::MatrixStats st;
      for (int r = 0; error.empty() && r < repeats + 1; ++r)
      {
        const auto t0 = std::chrono::steady_clock::now();
        const vc::Status s = ctx.intervoxel_matrix(regions.data(), dims, gpu.data(), &st);
        const double e2e = ms_since(t0);
        if (!s.ok)
        {
          error = "GPU: " + s.message;
          break;
        }
        if (r == 0)
          continue;
        kernelMs.push_back(st.kernelMilliseconds);
        uploadMs.push_back(st.uploadMilliseconds);
        downloadMs.push_back(st.downloadMilliseconds);
        e2eMs.push_back(e2e);
      }

      // CPU: fewer repeats as the volume grows.
      const int cpuRepeats = n >= 1024 ? 1 : (n >= 512 ? std::min(repeats, 2) : std::min(repeats, 5));
      std::vector<double> cpuMs;
      std::vector<std::uint8_t> cpu;
      voxx::MapOptions opt;
      opt.numberOfThreads = cpuThreads;
      for (int r = 0; error.empty() && r < cpuRepeats; ++r)
      {
        std::vector<std::uint8_t> m;
        const auto t0 = std::chrono::steady_clock::now();
        const voxx::MapStatus s = voxx::compute_intervoxel_matrix(regions.data(), dims, m, opt);
        cpuMs.push_back(ms_since(t0));
        if (!s.ok)
          error = "CPU: " + s.message;
        cpu = std::move(m);
      }
      std::vector<std::int32_t>().swap(regions);

      if (error.empty())
      {
        const bool same = cpu.size() == gpu.size() && std::memcmp(cpu.data(), gpu.data(), cpu.size()) == 0;
        std::size_t differing = 0;
        for (std::size_t i = 0; !same && i < cpu.size(); ++i)
          differing += cpu[i] != gpu[i];
        // The floor needs 2 x 2.5 bytes a voxel of device memory: give the context's back first.
        ctx.release();
        const std::size_t floorBytes = (voxels * 5 + 1) / 2;
        const double floorMs = copy_ms(floorBytes, repeats, error);
        const double k = median(kernelMs), c = median(cpuMs);
        o << ", \"gpu_kernel_ms\": " << num(k) << ", \"gpu_kernel_ms_all\": " << list(kernelMs)
          << ", \"upload_ms\": " << num(median(uploadMs)) << ", \"download_ms\": " << num(median(downloadMs))
          << ", \"end_to_end_ms\": " << num(median(e2eMs)) << ", \"gpu_voxels_per_s\": " << num(voxels / (k * 1e-3), 0)
          << ", \"repeats\": " << repeats << ", \"cpu_ms\": " << num(c) << ", \"cpu_ms_all\": " << list(cpuMs)
          << ", \"cpu_threads\": " << threadsUsed << ", \"cpu_repeats\": " << cpuRepeats
          << ", \"cpu_voxels_per_s\": " << num(voxels / (c * 1e-3), 0) << ", \"cpu_over_gpu_kernel\": " << num(c / k, 2)
          << ", \"identical\": " << (same ? "true" : "false") << ", \"differing_pointels\": " << differing
          << ", \"degree_two_tests\": " << st.degreeTwoTests << ", \"loops_closed\": " << st.loopsClosed
          << ", \"device_bytes\": " << st.deviceBytes << ", \"floor_bytes_moved\": " << 2 * floorBytes
          << ", \"floor_ms\": " << num(floorMs) << ", \"kernel_over_floor\": " << num(floorMs > 0 ? k / floorMs : NAN, 3);
        std::printf("%-12s %5d %10.3f %10.3f %9.2f %9.2f %9.2f %10.1f %9.1f %6s\n", scene, n, floorMs, k,
          floorMs > 0 ? k / floorMs : 0.0, median(uploadMs), median(downloadMs), c, c / k, same ? "yes" : "NO");
      }
      else
        std::printf("%-12s %5d  failed: %s\n", scene, n, error.c_str());
      std::fflush(stdout);
      if (!error.empty())
        o << ", \"error\": " << json_string(error);
      o << "}";
      out << (firstCase ? "" : ",") << o.str();
      firstCase = false;
    }
  }
  ctx.release();
  out << "\n  ]";
  return out.str();
}
