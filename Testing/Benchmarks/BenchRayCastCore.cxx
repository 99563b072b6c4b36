// voxx-bench-raycast-core: the Rendering core's ray caster alone (voxx::ray_cast, no VTK, no
// display) on the sparse benchmark scene, with the thread count chosen: for measuring the core's
// own changes on a shared machine, where the whole-mapper benchmark (voxx-bench-raycast, driven by
// Documentation/benchmarks/raycast/run_raycast_benchmark.py) is the one that compares mappers.
//
//   voxx-bench-raycast-core [--scene sparse|masked|dense] [--blend composite|maximum|average] [--sample-distance 1]
//       [--size 512] [--frames 8] [--threads 1] [--block-size 4]
//       [--no-cache] [--no-skipping] [--average-range LO,HI] [--no-avx512] [--gathers auto|instructions|loads]
//
// --no-avx512 keeps the mean and the composite on the AVX2 kernel where the CPU has AVX-512 (RayCastParams::avx512)
// and --gathers chooses how the SIMD kernels read (RayCastParams::gathers), for side-by-side
// comparisons; "kernel" in the output names the code that marched the rays.
//
// --no-skipping turns empty-space skipping off (RayCastParams::emptySpaceSkipping).
//
// The sparse scene of voxx-bench-raycast (RayCastScenes.h) and its transfer function (a ramp
// from 30; opacity 0.4 at 255 in composite, 1 otherwise); --scene masked: the same with the
// background (every value below 16) set to 0, as a thresholded stack; or with --scene dense its 512³ uint16
// phantom and an opacity ramp like its (0.001 - 0.004 - 0.03 over 0 - 30000 - 65535 in composite,
// 0.3 - 0.6 - 1 otherwise; block size 8 as the mapper chooses there), a pinhole camera like the VTK
// benchmark's (reset to the bounding sphere, elevation 20, view angle 30 / 1.4) orbiting 360
// degrees in `frames` steps after one warm-up frame. Prints one JSON object: per-frame wall and
// process CPU milliseconds, their minimum and median, the last frame's statistics and an FNV-1a
// hash of every frame's image (equal hashes: bit-identical images).
#include "BlockMinMaxGrid.h"
#include "RayCaster.h"
#include "RayCastScenes.h"

#include <algorithm>
#include <chrono>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <limits>
#include <string>
#include <vector>

namespace
{
double process_cpu_ms()
{
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

int usage(const char* argv0)
{
  std::fprintf(stderr,
    "usage: %s [--scene sparse|masked|dense] [--blend composite|maximum|average] [--sample-distance 1] [--size 512] [--frames 8] "
    "[--threads 1] [--block-size 4] [--no-cache] [--no-skipping] [--average-range LO,HI] [--no-avx512]\n"
    "       [--gathers auto|instructions|loads]\n",
    argv0);
  return 1;
}
} // namespace

int main(int argc, char** argv)
{
  std::string blend = "composite", scene = "sparse";
  double sd = 1.0;
  bool useCache = true; // a RayCastCache across frames, as the mapper keeps one per volume
  bool avx512 = true, blockSizeGiven = false, skipping = true;
  voxx::RayCastParams::Gathers gathers = voxx::RayCastParams::Gathers::Auto;
  int size = 512, frames = 8, threads = 1, blockSize = 4; // the mapper's automatic choice for 256^3
  std::array<double, 2> averageRange{ -std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::infinity() };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--no-cache")
    {
      useCache = false;
      continue;
    }
    if (a == "--no-avx512")
    {
      avx512 = false;
      continue;
    }
    if (a == "--no-skipping")
    {
      skipping = false;
      continue;
    }
    if (i + 1 >= argc)
      return usage(argv[0]);
    const char* v = argv[++i];
    if (a == "--blend")
      blend = v;
    else if (a == "--scene")
      scene = v;
    else if (a == "--gathers")
    {
      const std::string g = v;
      if (g == "auto")
        gathers = voxx::RayCastParams::Gathers::Auto;
      else if (g == "instructions")
        gathers = voxx::RayCastParams::Gathers::Instructions;
      else if (g == "loads")
        gathers = voxx::RayCastParams::Gathers::Loads;
      else
        return usage(argv[0]);
    }
    else if (a == "--sample-distance")
      sd = std::atof(v);
    else if (a == "--size")
      size = std::atoi(v);
    else if (a == "--frames")
      frames = std::atoi(v);
    else if (a == "--threads")
      threads = std::atoi(v);
    else if (a == "--block-size")
    {
      blockSize = std::atoi(v);
      blockSizeGiven = true;
    }
    else if (a == "--average-range")
    {
      if (std::sscanf(v, "%lf,%lf", &averageRange[0], &averageRange[1]) != 2 || !(averageRange[0] <= averageRange[1]))
        return usage(argv[0]);
    }
    else
      return usage(argv[0]);
  }
  if ((blend != "composite" && blend != "maximum" && blend != "average") || (scene != "sparse" && scene != "masked" && scene != "dense") ||
    !(sd > 0) || size < 1 || size > 8192 ||
    frames < 1 || threads < 0 || blockSize < 1 || blockSize > 256)
    return usage(argv[0]);

  const bool dense = scene == "dense";
  const int n = dense ? 512 : 256;
  std::vector<std::uint8_t> sparseVol;
  std::vector<std::uint16_t> denseVol;
  if (dense)
    denseVol = voxx_bench::dense_phantom(n);
  else
    sparseVol = voxx_bench::sparse_nuclei(n);
  if (scene == "masked")
    for (std::uint8_t& v : sparseVol)
      v = v < 16 ? 0 : v;
  const voxx::VolumeView view = dense ? voxx::make_volume_view(denseVol.data(), n, n, n)
                                      : voxx::make_volume_view(sparseVol.data(), n, n, n);
  voxx::BlockMinMaxGrid grid;
  voxx::BlockMinMaxGrid::Options gridOptions;
  gridOptions.blockSize = dense && !blockSizeGiven ? 8 : blockSize;
  if (grid.build(view, gridOptions) != voxx::BlockMinMaxGrid::Status::Ok)
  {
    std::fprintf(stderr, "block grid: %s\n", grid.error().c_str());
    return 2;
  }
  voxx::RayCastParams P;
  P.width = P.height = size;
  P.sampleDistance = sd;
  P.threads = threads;
  voxx::RayCastCache cache;
  P.cache = useCache ? &cache : nullptr;
  P.avx512 = avx512;
  P.emptySpaceSkipping = skipping;
  P.gathers = gathers;
  P.blend = blend == "maximum" ? voxx::BlendMode::Maximum
                               : (blend == "average" ? voxx::BlendMode::Average : voxx::BlendMode::Composite);
  voxx::ChannelTransfer ch;
  ch.rangeMin = 0;
  ch.rangeMax = dense ? 65535 : 255;
  for (int i = 0; i < 256 && dense; ++i)
  {
    const double x = 65535.0 * i / 255, t = double(i) / 255;
    const bool comp = P.blend == voxx::BlendMode::Composite;
    const double lo = comp ? 0.001 : 0.3, mid = comp ? 0.004 : 0.6, top = comp ? 0.03 : 1.0;
    ch.opacity.push_back(float(x <= 30000 ? lo + (mid - lo) * x / 30000 : mid + (top - mid) * (x - 30000) / 35535));
    ch.rgb.push_back(float(0.9 * t));
    ch.rgb.push_back(float(0.3 + 0.5 * t));
    ch.rgb.push_back(float(0.9 - 0.6 * t));
  }
  for (int i = 0; i < 256 && !dense; ++i)
  {
    const double x = double(i);
    const double top = P.blend == voxx::BlendMode::Composite ? 0.4 : 1.0;
    ch.opacity.push_back(float(x <= 30 ? 0.0 : (x - 30) / 225.0 * top));
    const double t = x / 255.0;
    ch.rgb.push_back(float(0.8 * t));
    ch.rgb.push_back(float(std::min(1.0, 1.5 * t)));
    ch.rgb.push_back(float(0.6 * t));
  }
  P.channels = { ch };
  P.averageRange = averageRange;

  std::vector<float> img(std::size_t(size) * size * 4);
  std::vector<double> wall, cpu;
  std::uint64_t hash = 1469598103934665603ull;
  voxx::RayCastStats st;
  const double pi = std::acos(-1.0);
  const double c = 0.5 * (n - 1), radius = 0.5 * (n - 1) * std::sqrt(3.0);
  const double dist = radius / std::sin(15 * pi / 180); // VTK's ResetCamera for a 30-degree view
  for (int f = 0; f <= frames; ++f)
  {
    const double az = 2 * pi * f / frames, el = 20 * pi / 180;
    const double eye[3] = { c + dist * std::cos(el) * std::sin(az), c + dist * std::sin(el),
      c + dist * std::cos(el) * std::cos(az) };
    const double nearD = dist - 1.2 * radius, farD = dist + 1.2 * radius;
    voxx::set_pinhole_camera(P, { eye[0], eye[1], eye[2] }, { c, c, c }, { 0, 1, 0 }, 30 / 1.4, nearD, farD);
    std::string err;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = process_cpu_ms();
    if (!voxx::ray_cast(view, P, &grid, img.data(), &st, err))
    {
      std::fprintf(stderr, "ray_cast: %s\n", err.c_str());
      return 2;
    }
    const double c1 = process_cpu_ms();
    const auto t1 = std::chrono::steady_clock::now();
    if (f > 0)
    {
      wall.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      cpu.push_back(c1 - c0);
    }
    const unsigned char* bytes = reinterpret_cast<const unsigned char*>(img.data());
    for (std::size_t i = 0; i < img.size() * sizeof(float); ++i)
      hash = (hash ^ bytes[i]) * 1099511628211ull;
  }
  auto list = [](const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i)
    {
      char b[32];
      std::snprintf(b, sizeof(b), "%s%.3f", i ? ", " : "", v[i]);
      s += b;
    }
    return s + "]";
  };
  std::printf("{\"scene\": \"%s\", \"blend\": \"%s\", \"sample_distance\": %g, \"size\": %d, \"frames\": %d, \"threads\": %d, "
              "\"wall_ms\": %s, \"cpu_ms\": %s, \"min_wall_ms\": %.3f, \"median_wall_ms\": %.3f, "
              "\"min_cpu_ms\": %.3f, \"median_cpu_ms\": %.3f, \"rays\": %llu, \"rays_culled\": %llu, "
              "\"samples\": %llu, \"samples_skipped\": %llu, \"kernel\": \"%s\", \"image_hash\": \"%016llx\"}\n",
    scene.c_str(), blend.c_str(), sd, size, frames, st.threads, list(wall).c_str(), list(cpu).c_str(),
    *std::min_element(wall.begin(), wall.end()), median(wall), *std::min_element(cpu.begin(), cpu.end()),
    median(cpu), (unsigned long long)st.rays, (unsigned long long)st.raysCulled, (unsigned long long)st.samples,
    (unsigned long long)st.samplesSkipped, st.kernel, (unsigned long long)hash);
  return 0;
}
