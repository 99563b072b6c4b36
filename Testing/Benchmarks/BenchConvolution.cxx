// voxx-bench-convolution: time, peak memory and error of vtkVoxxConvolution against VTK's
// vtkImageGaussianSmooth and vtkImageConvolve, one case per process (so that peak memory is that
// case's alone). Driven by Documentation/benchmarks/convolution/run_convolution_benchmark.py.
//
//   voxx-bench-convolution <gauss|box5|custom3> <voxx|voxx-float|vtk> <uint16|float32> <N>
//                          [repeats] [radius factor] [reference radius factor]
// gauss: sigma 2 voxels, cut at `radius factor` sigmas (default 3, radius 6); the reference is
// the Gaussian cut at `reference radius factor` sigmas (default: the same), so a sweep of the
// factor against a wide reference charts truncation error against time.
//
// Data: an N^3 synthetic microscopy-like volume (smooth structure plus hashed noise), made in the
// process, untimed. Every filter runs through the VTK pipeline (SetInputData, Update) with 2
// threads or the machine's cores. Time: wall time of Update(), median of `repeats` runs (the
// filter is marked modified between runs). Peak memory: /proc/self/status VmHWM during the first
// run after resetting it (clear_refs 5), minus VmRSS before the run; reported beside the input and
// output sizes. Error: against a double-precision direct convolution (the full 3D kernel summed
// voxel by voxel, no separability) at 20000 pseudo-random voxels at least the kernel radius from
// the faces (VTK's filters treat borders differently; the interior is where all agree on the
// definition). Prints one JSON object.
#include "vtkVoxxConvolution.h"

#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkImageConvolve.h"
#include "vtkImageData.h"
#include "vtkImageGaussianSmooth.h"
#include "vtkMultiThreader.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkUnsignedShortArray.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "BenchUtil.h"

using namespace voxx_bench;

namespace
{


std::uint64_t mix(std::uint64_t x)
{
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

double value_at(int x, int y, int z)
{
  const double s = 1000 + 700 * std::sin(0.05 * x) * std::cos(0.07 * y) * std::sin(0.03 * z + 1) +
    300 * std::cos(0.011 * (x + 2 * y + 3 * z));
  const double noise = static_cast<double>(mix((static_cast<std::uint64_t>(z) << 40) ^
                         (static_cast<std::uint64_t>(y) << 20) ^ static_cast<std::uint64_t>(x)) >> 11) /
    9007199254740992.0; // [0, 1)
  return s + 400 * (noise - 0.5);
}

struct Kernel
{
  int n = 1; // cube size
  std::vector<double> w; // n^3, x fastest, convolution orientation
};

Kernel make_kernel(const std::string& name, double radiusFactor)
{
  Kernel k;
  if (name == "gauss")
  {
    const int r = static_cast<int>(std::ceil(2.0 * radiusFactor - 1e-9)); // sigma 2
    k.n = 2 * r + 1;
    std::vector<double> g(k.n);
    double sum = 0;
    for (int i = -r; i <= r; ++i)
    {
      g[i + r] = std::exp(-i * i / 8.0);
      sum += g[i + r];
    }
    for (double& v : g)
    {
      v /= sum;
    }
    for (int c = 0; c < k.n; ++c)
      for (int b = 0; b < k.n; ++b)
        for (int a = 0; a < k.n; ++a)
        {
          k.w.push_back(g[a] * g[b] * g[c]);
        }
  }
  else if (name == "box5")
  {
    k.n = 5;
    k.w.assign(125, 1.0 / 125);
  }
  else
  {
    // custom3: non-separable and asymmetric (an oriented edge/ridge detector plus a bias).
    k.n = 3;
    for (int c = 0; c < 3; ++c)
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a)
        {
          k.w.push_back((a == 1 && b == 1 && c == 1) ? 0.5 : 0.02 * (a - 1) + 0.03 * (b - c) + 0.01 * a * b);
        }
  }
  return k;
}

template <class T>
vtkSmartPointer<vtkImageData> make_volume(int n)
{
  vtkSmartPointer<vtkImageData> img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(n, n, n);
  vtkSmartPointer<vtkDataArray> a;
  if (std::is_same<T, float>::value)
  {
    a = vtkSmartPointer<vtkFloatArray>::New();
  }
  else
  {
    a = vtkSmartPointer<vtkUnsignedShortArray>::New();
  }
  a->SetName("values");
  a->SetNumberOfTuples(static_cast<vtkIdType>(n) * n * n);
  T* p = static_cast<T*>(a->GetVoidPointer(0));
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        *p++ = static_cast<T>(std::min(65535.0, std::max(0.0, std::floor(value_at(x, y, z)))));
      }
  img->GetPointData()->SetScalars(a);
  return img;
}

double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
} // namespace

int main(int argc, char** argv)
{
  if (argc < 5)
  {
    std::fprintf(stderr,
      "usage: %s <gauss|box5|custom3> <voxx|voxx-float|vtk> <uint16|float32> <N> [repeats]\n", argv[0]);
    return 2;
  }
  const std::string kname = argv[1], impl = argv[2], type = argv[3];
  const int n = std::atoi(argv[4]);
  const int repeats = argc > 5 ? std::max(1, std::atoi(argv[5])) : 3;
  const double rf = argc > 6 ? std::atof(argv[6]) : 3.0;
  const double refRf = argc > 7 ? std::atof(argv[7]) : rf;
  if (!(rf > 0 && rf <= 8 && refRf >= rf && refRf <= 8))
  {
    std::fprintf(stderr, "bad radius factors\n");
    return 2;
  }
  if (n < 16 || (type != "uint16" && type != "float32"))
  {
    std::fprintf(stderr, "bad size or type\n");
    return 2;
  }
  const Kernel kernel = make_kernel(kname, rf);
  const Kernel reference = make_kernel(kname, refRf);
  const int r = reference.n / 2; // samples at least the reference's radius from the faces
  vtkSmartPointer<vtkImageData> input =
    type == "uint16" ? make_volume<std::uint16_t>(n) : make_volume<float>(n);
  const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  vtkMultiThreader::SetGlobalMaximumNumberOfThreads(threads);

  vtkSmartPointer<vtkImageAlgorithm> filter;
  if (impl == "voxx" || impl == "voxx-float")
  {
    auto f = vtkSmartPointer<vtkVoxxConvolution>::New();
    if (kname == "gauss")
    {
      f->SetKernelTypeToGaussian();
      f->SetStandardDeviation(2, 2, 2);
      f->SetRadiusFactor(rf);
    }
    else
    {
      f->SetKernelTypeToCustom();
      f->SetKernel(kernel.n, kernel.n, kernel.n, kernel.w);
    }
    f->SetBoundaryModeToClamp();
    f->SetNumberOfThreads(threads);
    if (impl == "voxx-float")
    {
      f->SetOutputScalarTypeToFloat();
    }
    filter = f;
  }
  else if (kname == "gauss")
  {
    auto f = vtkSmartPointer<vtkImageGaussianSmooth>::New();
    f->SetDimensionality(3);
    f->SetStandardDeviations(2, 2, 2);
    f->SetRadiusFactors(rf, rf, rf);
    f->SetNumberOfThreads(threads);
    filter = f;
  }
  else
  {
    // vtkImageConvolve correlates (no flip): give it the mirrored kernel.
    auto f = vtkSmartPointer<vtkImageConvolve>::New();
    std::vector<double> flipped(kernel.w.rbegin(), kernel.w.rend());
    if (kernel.n == 3)
    {
      f->SetKernel3x3x3(flipped.data());
    }
    else
    {
      f->SetKernel5x5x5(flipped.data());
    }
    f->SetNumberOfThreads(threads);
    filter = f;
  }
  filter->SetInputData(input);

  const long rssBefore = status_kib("VmRSS");
  const bool peakOk = reset_peak_rss();
  std::vector<double> times;
  double t0 = now();
  filter->Update();
  times.push_back(now() - t0);
  const long hwm = status_kib("VmHWM");
  for (int i = 1; i < repeats; ++i)
  {
    filter->Modified();
    t0 = now();
    filter->Update();
    times.push_back(now() - t0);
  }
  std::vector<double> sorted = times;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];

  vtkImageData* out = filter->GetOutput();
  vtkDataArray* oa = out->GetPointData()->GetScalars();
  if (!oa || oa->GetNumberOfTuples() != static_cast<vtkIdType>(n) * n * n)
  {
    std::fprintf(stderr, "no output\n");
    return 1;
  }
  vtkDataArray* ia = input->GetPointData()->GetScalars();
  // Error at interior sample voxels against the direct double-precision sum.
  double sumAbs = 0, maxAbs = 0, sumSq = 0;
  const int samples = 20000;
  std::uint64_t seed = 12345;
  for (int s = 0; s < samples; ++s)
  {
    seed = mix(seed);
    const int x = r + static_cast<int>(seed % (n - 2 * r));
    const int y = r + static_cast<int>((seed >> 21) % (n - 2 * r));
    const int z = r + static_cast<int>((seed >> 42) % (n - 2 * r));
    double ref = 0;
    int idx = 0;
    for (int c = 0; c < reference.n; ++c)
      for (int b = 0; b < reference.n; ++b)
        for (int a = 0; a < reference.n; ++a)
        {
          const vtkIdType at = (static_cast<vtkIdType>(z - (c - r)) * n + (y - (b - r))) * n + (x - (a - r));
          ref += reference.w[idx++] * ia->GetComponent(at, 0);
        }
    const double got = oa->GetComponent((static_cast<vtkIdType>(z) * n + y) * n + x, 0);
    // Integer outputs hold the clamped value at best.
    const double want = oa->GetDataType() == VTK_UNSIGNED_SHORT ? std::min(65535.0, std::max(0.0, ref)) : ref;
    const double e = std::abs(got - want);
    sumAbs += e;
    sumSq += e * e;
    maxAbs = std::max(maxAbs, e);
  }
  const double inMiB = ia->GetNumberOfTuples() * ia->GetDataTypeSize() / 1048576.0;
  const double outMiB = oa->GetNumberOfTuples() * oa->GetDataTypeSize() / 1048576.0;
  std::printf("{\"kernel\": \"%s\", \"impl\": \"%s\", \"filter\": \"%s\", \"type\": \"%s\", \"n\": %d, "
              "\"threads\": %d, \"repeats\": %d, \"radius_factor\": %g, \"reference_radius_factor\": %g, "
              "\"kernel_size\": %d, \"seconds_median\": %.4f, \"seconds_all\": [",
    kname.c_str(), impl.c_str(), filter->GetClassName(), type.c_str(), n, threads, repeats, rf, refRf,
    kernel.n, median);
  for (std::size_t i = 0; i < times.size(); ++i)
  {
    std::printf("%s%.4f", i ? ", " : "", times[i]);
  }
  std::printf("], \"output_type\": \"%s\", \"input_mib\": %.1f, \"output_mib\": %.1f, "
              "\"peak_run_mib\": %.1f, \"peak_valid\": %s, \"extra_mib\": %.1f, "
              "\"error_mean\": %.6g, \"error_rms\": %.6g, \"error_max\": %.6g, \"error_samples\": %d}\n",
    oa->GetDataTypeAsString(), inMiB, outMiB, (hwm - rssBefore) / 1024.0, peakOk ? "true" : "false",
    (hwm - rssBefore) / 1024.0 - outMiB, sumAbs / samples, std::sqrt(sumSq / samples), maxAbs, samples);
  return 0;
}
