// voxx-cuda-bench-filters: the GPU convolution and intervoxel matrix against their floors and
// against the CPU core on the same machine (Documentation/benchmarks/cuda/). Nothing here
// asserts anything about time.
//
// Convolution: Gaussian sigma 2 voxels (radius 6, Clamp) of N^3 uint16 volumes (a smooth
// microscopy-like structure plus hashed noise). GPU: the kernel alone (CUDA events, median of
// --repeats) and end to end (upload, kernel, download); the floor: a device-to-device copy of the
// volume (each voxel read once and written once, the least any filter moves), measured here.
// CPU: voxx::convolve with --cpu-threads threads (0: all cores), median of fewer repeats for the
// large sizes. Every GPU result is compared with the CPU's (identical: "identical": true).
// Matrix: bench_matrix_json (BenchMatrix.cu).
//
//   voxx-cuda-bench-filters [--sizes 128,256,512,1024] [--matrix-sizes 128,256,512,1024]
//                           [--repeats 10] [--cpu-threads 0] [--json results.json]
#include "BenchCheck.h"
#include "BenchMatrix.h"
#include "BenchUtil.h" // Testing/Benchmarks
#include "CpuConvolution.h"
#include "VoxxCuda.h"

#include "Convolution/Convolution.h"

#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace vc = voxx::cuda;

namespace
{

using voxx_bench::median;

double seconds_since(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Smooth blobs on a grid plus hashed noise, filled by all cores.
std::vector<std::uint16_t> make_volume(int n)
{
  std::vector<std::uint16_t> v(std::size_t(n) * n * n);
  const int threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
  {
    pool.emplace_back([&, t]() {
      for (int z = t; z < n; z += threads)
        for (int y = 0; y < n; ++y)
          for (int x = 0; x < n; ++x)
          {
            const std::size_t i = (std::size_t(z) * n + y) * n + x;
            std::uint32_t h = std::uint32_t(i) * 2654435761u;
            h ^= h >> 15;
            h *= 2246822519u;
            h ^= h >> 13;
            const int bx = (x % 24) - 12, by = (y % 24) - 12, bz = (z % 24) - 12;
            const int r2 = bx * bx + by * by + bz * bz;
            const int blob = r2 < 64 ? 3000 - 40 * r2 : 200;
            v[i] = static_cast<std::uint16_t>(blob + (h & 511));
          }
    });
  }
  for (auto& th : pool)
    th.join();
  return v;
}

// A device-to-device copy of `bytes` (read once, written once): the floor of a filter of that
// volume. Median of `repeats`, milliseconds.
double copy_floor_ms(std::size_t bytes, int repeats)
{
  void *a = nullptr, *b = nullptr;
  CHECK(cudaMalloc(&a, bytes));
  CHECK(cudaMalloc(&b, bytes));
  CHECK(cudaMemset(a, 1, bytes));
  cudaEvent_t e0, e1;
  CHECK(cudaEventCreate(&e0));
  CHECK(cudaEventCreate(&e1));
  std::vector<double> t;
  for (int r = 0; r < repeats + 1; ++r)
  {
    CHECK(cudaEventRecord(e0));
    CHECK(cudaMemcpyAsync(b, a, bytes, cudaMemcpyDeviceToDevice));
    CHECK(cudaEventRecord(e1));
    CHECK(cudaEventSynchronize(e1));
    float ms = 0;
    CHECK(cudaEventElapsedTime(&ms, e0, e1));
    if (r > 0) // the first warms up
      t.push_back(ms);
  }
  CHECK(cudaEventDestroy(e0));
  CHECK(cudaEventDestroy(e1));
  CHECK(cudaFree(a));
  CHECK(cudaFree(b));
  return median(t);
}

std::vector<int> parse_list(const std::string& s)
{
  std::vector<int> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty())
      v.push_back(std::atoi(item.c_str()));
  return v;
}

using voxx_bench::json_escape;

} // namespace

int main(int argc, char** argv)
{
  std::vector<int> sizes{ 128, 256, 512, 1024 }, matrixSizes{ 128, 256, 512, 1024 };
  int repeats = 10, cpuThreads = 0;
  std::string jsonPath, command;
  for (int i = 0; i < argc; ++i)
    command += (i ? " " : "") + std::string(argv[i]);
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--sizes")
      sizes = parse_list(next());
    else if (a == "--matrix-sizes")
      matrixSizes = parse_list(next());
    else if (a == "--repeats")
      repeats = std::max(1, std::atoi(next().c_str()));
    else if (a == "--cpu-threads")
      cpuThreads = std::atoi(next().c_str());
    else if (a == "--json")
      jsonPath = next();
    else
    {
      std::cerr << "usage: " << argv[0]
                << " [--sizes 128,256,...] [--matrix-sizes 128,...] [--repeats N] [--cpu-threads N] [--json FILE]\n";
      return 1;
    }
  }
  vc::DeviceInfo info;
  if (!first_device(info))
    return 3;
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("device: %s; host: %u hardware threads; CPU threads used: %d\n", info.name.c_str(), cores,
    cpuThreads > 0 ? cpuThreads : int(cores));

  // ---- convolution -----------------------------------------------------------------------------
  voxx::ConvolutionSettings s;
  s.kernel = voxx::KernelType::Gaussian;
  s.standardDeviation = { 2, 2, 2 };
  s.radiusFactor = 3;
  s.boundary = voxx::BoundaryMode::Clamp;
  std::ostringstream conv;
  conv << "[";
  vc::Context ctx;
  std::printf("%6s %10s %10s %10s %10s %10s %8s %10s %8s %6s\n", "N", "floor ms", "kernel ms", "ring ms", "e2e ms",
    "upload", "x floor", "CPU ms", "CPU/e2e", "same");
  for (std::size_t si = 0; si < sizes.size(); ++si)
  {
    const int n = sizes[si];
    const std::vector<std::uint16_t> vol = make_volume(n);
    const voxx::Extent6 whole{ 0, n - 1, 0, n - 1, 0, n - 1 };
    std::vector<std::uint16_t> gpu(vol.size()), cpu(vol.size());
    const voxx::ImageSpan<const std::uint16_t> in{ vol.data(), whole, 1 };
    std::vector<double> kernelMs, e2eMs, upMs, downMs;
    std::string kernelName;
    for (int r = 0; r < repeats + 1; ++r)
    {
      vc::ConvolutionStats st;
      const auto t0 = std::chrono::steady_clock::now();
      const vc::Status status = vc::convolve_like_cpu<std::uint16_t, std::uint16_t>(ctx, s, in, whole,
        voxx::ImageSpan<std::uint16_t>{ gpu.data(), whole, 1 }, &st, true);
      const double e2e = seconds_since(t0) * 1e3;
      if (!status.ok)
      {
        std::cerr << "GPU convolution failed: " << status.message << "\n";
        return 2;
      }
      if (r == 0)
        continue; // warm-up: buffers allocated, kernel loaded
      kernelMs.push_back(st.kernelMilliseconds);
      kernelName = st.kernel;
      e2eMs.push_back(e2e);
      upMs.push_back(st.uploadMilliseconds);
      downMs.push_back(st.downloadMilliseconds);
    }
    // The shared-ring kernel on the same data (what ran before the register-blocked one).
    std::vector<double> ringMs;
    {
      std::vector<std::uint16_t> ring(vol.size());
      for (int r = 0; r < std::max(2, repeats / 2) + 1; ++r)
      {
        vc::ConvolutionStats st;
        const vc::Status status = vc::convolve_like_cpu<std::uint16_t, std::uint16_t>(ctx, s, in, whole,
          voxx::ImageSpan<std::uint16_t>{ ring.data(), whole, 1 }, &st, false);
        if (!status.ok || st.kernel != "separable, shared ring")
        {
          std::cerr << "GPU convolution (shared ring) failed: " << status.message << " " << st.kernel << "\n";
          return 2;
        }
        if (r > 0)
          ringMs.push_back(st.kernelMilliseconds);
      }
      if (std::memcmp(ring.data(), gpu.data(), ring.size() * 2) != 0)
      {
        std::cerr << "the two GPU kernels differ at N = " << n << "\n";
        return 2;
      }
    }
    const int cpuRepeats = n >= 512 ? 1 : 3;
    std::vector<double> cpuMs;
    voxx::ConvolutionRun run;
    run.threads = cpuThreads;
    for (int r = 0; r < cpuRepeats; ++r)
    {
      const auto t0 = std::chrono::steady_clock::now();
      const voxx::ConvolutionStatus cs = voxx::convolve<std::uint16_t, std::uint16_t>(s, in, whole,
        voxx::ImageSpan<std::uint16_t>{ cpu.data(), whole, 1 }, run);
      cpuMs.push_back(seconds_since(t0) * 1e3);
      if (!cs.ok)
      {
        std::cerr << "CPU convolution failed: " << cs.error << "\n";
        return 2;
      }
    }
    const bool same = std::memcmp(cpu.data(), gpu.data(), cpu.size() * 2) == 0;
    const double floorMs = copy_floor_ms(vol.size() * 2, repeats);
    const double k = median(kernelMs), e = median(e2eMs), c = median(cpuMs);
    std::printf("%6d %10.3f %10.3f %10.3f %10.2f %10.2f %8.2f %10.1f %8.1f %6s\n", n, floorMs, k, median(ringMs), e,
      median(upMs), k / floorMs, c, c / e, same ? "yes" : "NO");
    conv << (si ? "," : "") << "\n    {\"n\": " << n << ", \"voxels\": " << vol.size() << ", \"kernel_ms\": " << k
         << ", \"end_to_end_ms\": " << e << ", \"upload_ms\": " << median(upMs) << ", \"download_ms\": " << median(downMs)
         << ", \"kernel\": \"" << kernelName << "\", \"shared_ring_kernel_ms\": " << median(ringMs)
         << ", \"floor_copy_ms\": " << floorMs << ", \"kernel_over_floor\": " << k / floorMs
         << ", \"gpu_voxels_per_s\": " << vol.size() / (k * 1e-3) << ", \"cpu_ms\": " << c
         << ", \"cpu_repeats\": " << cpuRepeats << ", \"cpu_voxels_per_s\": " << vol.size() / (c * 1e-3)
         << ", \"identical\": " << (same ? "true" : "false") << "}";
  }
  conv << "\n  ]";
  ctx.release();

  // ---- intervoxel matrix -------------------------------------------------------------------------
  const std::string matrix = bench_matrix_json(matrixSizes, repeats, cpuThreads);

  if (!jsonPath.empty())
  {
    char date[64];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    std::ofstream o(jsonPath);
    o << "{\n  \"benchmark\": \"voxx-cuda-bench-filters\",\n";
    o << "  \"device\": \"" << json_escape(info.name) << "\",\n";
    o << "  \"compute_capability\": \"" << info.computeMajor << "." << info.computeMinor << "\",\n";
    o << "  \"host_threads\": " << cores << ",\n  \"cpu_threads\": " << (cpuThreads > 0 ? cpuThreads : int(cores)) << ",\n";
    o << "  \"date\": \"" << date << "\",\n  \"command\": \"" << json_escape(command) << "\",\n";
    o << "  \"convolution\": {\"kernel\": \"Gaussian sigma 2 voxels, radius 6, Clamp\", \"type\": \"uint16\", \"cases\": "
      << conv.str() << "},\n";
    o << "  \"matrix\": " << matrix << "\n}\n";
    std::cout << "wrote " << jsonPath << "\n";
  }
  return 0;
}
