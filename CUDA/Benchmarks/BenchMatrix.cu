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
// From the labels (the same uint16 volume, no region image): Context::intervoxel_matrix_of_labels
// (2 bytes a voxel uploaded instead of 4; "labels_*") and the CPU's intervoxel_matrix_of_labels
// ("labels_cpu_ms"); "identical" also requires both of their matrices to be the region image's.
// "gpu_bits_kernel_ms": the first kernel alone; "chain_pointels" and "chains_listed": the loop
// pass's list (MatrixStats); "gpu_kernel_ms_whole_matrix_loops": the same pass with the list off
// (Context::set_matrix_chain_list_capacity(0)), its matrix also required to be the CPU's.
#include "BenchMatrix.h"

#include "VoxxCuda.h"

#include "CMap/MinimalMap.h"
#include "CMapScenes.h" // Testing/Benchmarks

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

using voxx_bench::median;

double ms_since(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The label volumes: Testing/Benchmarks/CMapScenes.h, the same as voxx-bench-cmap's.
using voxx_bench::scene_few;
using voxx_bench::scene_noise;
void scene_voronoi(int n, int seeds, std::uint32_t seed, std::vector<std::uint16_t>& L)
{
  int used = 0;
  voxx_bench::scene_voronoi(n, seeds, seed, L, used);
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
  return "\"" + voxx_bench::json_escape(s) + "\"";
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
      std::vector<std::uint16_t> labels(voxels);
      {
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

      // GPU: a warm-up call, then `repeats`; `call` runs one pass into `into` with stats `st`.
      struct GpuTimes
      {
        std::vector<double> kernel, bits, upload, download, e2e;
        vc::MatrixStats st;
      };
      auto time_gpu = [&](const char* what, std::vector<std::uint8_t>& into, GpuTimes& t, const auto& call) {
        for (int r = 0; error.empty() && r < repeats + 1; ++r)
        {
          const auto t0 = std::chrono::steady_clock::now();
          const vc::Status s = call(into.data(), &t.st);
          const double e2e = ms_since(t0);
          if (!s.ok)
          {
            error = std::string(what) + ": " + s.message;
            break;
          }
          if (r == 0)
            continue;
          t.kernel.push_back(t.st.kernelMilliseconds);
          t.bits.push_back(t.st.bitsMilliseconds);
          t.upload.push_back(t.st.uploadMilliseconds);
          t.download.push_back(t.st.downloadMilliseconds);
          t.e2e.push_back(e2e);
        }
      };
      // CPU: fewer repeats as the volume grows.
      const int cpuRepeats = n >= 1024 ? 1 : (n >= 512 ? std::min(repeats, 2) : std::min(repeats, 5));
      voxx::MapOptions opt;
      opt.numberOfThreads = cpuThreads;
      auto time_cpu = [&](const char* what, std::vector<std::uint8_t>& into, std::vector<double>& ms, const auto& call) {
        for (int r = 0; error.empty() && r < cpuRepeats; ++r)
        {
          std::vector<std::uint8_t> m;
          const auto t0 = std::chrono::steady_clock::now();
          const voxx::MapStatus s = call(m);
          ms.push_back(ms_since(t0));
          if (!s.ok)
            error = std::string(what) + ": " + s.message;
          into = std::move(m);
        }
      };
      std::vector<std::uint8_t> gpu(error.empty() ? pointels : 0), cpu;
      GpuTimes G;
      std::vector<double> cpuMs;
      time_gpu("GPU", gpu, G, [&](std::uint8_t* m, vc::MatrixStats* st) { return ctx.intervoxel_matrix(regions.data(), dims, m, st); });
      time_cpu("CPU", cpu, cpuMs, [&](std::vector<std::uint8_t>& m) { return voxx::compute_intervoxel_matrix(regions.data(), dims, m, opt); });
      // The loop pass over the whole matrix instead of the chain list (the same matrix).
      std::vector<std::uint8_t> gpuW(error.empty() ? pointels : 0);
      GpuTimes W;
      ctx.set_matrix_chain_list_capacity(0);
      time_gpu("GPU, loops over the whole matrix", gpuW, W, [&](std::uint8_t* m, vc::MatrixStats* st) { return ctx.intervoxel_matrix(regions.data(), dims, m, st); });
      ctx.set_matrix_chain_list_capacity(vc::Context::AutoChainListCapacity);
      std::vector<std::int32_t>().swap(regions);
      // The same matrix from the uint16 labels (no region image): GPU, then the CPU's labels way.
      std::vector<std::uint8_t> gpuL(error.empty() ? pointels : 0), cpuFromLabels;
      GpuTimes L;
      std::vector<double> cpuL;
      time_gpu("GPU from labels", gpuL, L, [&](std::uint8_t* m, vc::MatrixStats* st) { return ctx.intervoxel_matrix_of_labels(labels.data(), dims, m, st); });
      time_cpu("CPU from labels", cpuFromLabels, cpuL, [&](std::vector<std::uint8_t>& m) { return voxx::intervoxel_matrix_of_labels(labels.data(), dims, m, opt); });
      const std::vector<double>& kernelMs = G.kernel;
      const std::vector<double>& uploadMs = G.upload;
      const std::vector<double>& downloadMs = G.download;
      const std::vector<double>& e2eMs = G.e2e;
      const vc::MatrixStats& st = G.st;
      const std::vector<double>& kernelL = L.kernel;
      const std::vector<double>& uploadL = L.upload;
      const std::vector<double>& e2eL = L.e2e;
      std::vector<std::uint16_t>().swap(labels);

      if (error.empty())
      {
        const bool same = cpu.size() == gpu.size() && std::memcmp(cpu.data(), gpu.data(), cpu.size()) == 0 &&
          gpuL == cpu && gpuW == cpu && cpuFromLabels == cpu;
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
          << ", \"gpu_bits_kernel_ms\": " << num(median(G.bits)) << ", \"chain_pointels\": " << st.chainPointels
          << ", \"chains_listed\": " << (st.chainsListed ? "true" : "false")
          << ", \"gpu_kernel_ms_whole_matrix_loops\": " << num(median(W.kernel))
          << ", \"degree_two_tests\": " << st.degreeTwoTests << ", \"loops_closed\": " << st.loopsClosed
          << ", \"device_bytes\": " << st.deviceBytes << ", \"floor_bytes_moved\": " << 2 * floorBytes
          << ", \"floor_ms\": " << num(floorMs) << ", \"kernel_over_floor\": " << num(floorMs > 0 ? k / floorMs : NAN, 3)
          << ", \"labels_gpu_kernel_ms\": " << num(median(kernelL)) << ", \"labels_upload_ms\": " << num(median(uploadL))
          << ", \"labels_end_to_end_ms\": " << num(median(e2eL)) << ", \"labels_device_bytes\": " << L.st.deviceBytes
          << ", \"labels_cpu_ms\": " << num(median(cpuL))
          << ", \"labels_cpu_ms_all\": " << list(cpuL);
        std::printf("%-12s %5d %10.3f %10.3f %9.2f %9.2f %9.2f %10.1f %9.1f %6s | bits %.3f, %llu chain pointels%s, "
                    "whole-matrix loops %.3f | labels: kernel %.3f upload %.2f e2e %.2f (regions e2e %.2f) CPU %.1f\n",
          scene, n, floorMs, k, floorMs > 0 ? k / floorMs : 0.0, median(uploadMs), median(downloadMs), c, c / k,
          same ? "yes" : "NO", median(G.bits), static_cast<unsigned long long>(st.chainPointels),
          st.chainsListed ? " (listed)" : " (not listed)", median(W.kernel), median(kernelL), median(uploadL),
          median(e2eL), median(e2eMs), median(cpuL));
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
