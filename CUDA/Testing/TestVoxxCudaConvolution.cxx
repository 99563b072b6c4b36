// The GPU convolution (voxx::cuda::Context::convolve) against the CPU core (voxx::convolve,
// Filters/Core) on random images: every kernel of the linear paths (Gaussian, box, sharpen,
// Laplacian, Sobel, separable and non-separable custom), every boundary policy, 8/16-bit and
// float samples, one and two components, 2D and 3D, odd sizes that end tiles mid-way, pieces
// (an output extent inside the whole one) and radii large enough to shrink the GPU's tiles.
// Integer outputs must be identical; float outputs within 2 ulp (the GPU repeats the CPU's
// operations in order, so they are expected identical too; the printed worst case says so).
// Without a GPU the device tests report Skipped; the argument checks run everywhere.
#include "CudaTestSupport.h"
#include "CpuConvolution.h"
#include "VoxxCuda.h"

#include "Convolution/Convolution.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace
{

namespace vc = voxx::cuda;

// Distance in units in the last place between two floats of one sign (inf when NaN-ness or
// sign differ, 0 for +0/-0).
double ulps(float a, float b)
{
  if (std::isnan(a) || std::isnan(b))
    return std::isnan(a) && std::isnan(b) ? 0 : std::numeric_limits<double>::infinity();
  if (a == b)
    return 0;
  if ((a < 0) != (b < 0))
    return std::numeric_limits<double>::infinity();
  std::int32_t ia, ib;
  std::memcpy(&ia, &a, 4);
  std::memcpy(&ib, &b, 4);
  return std::abs(double(ia) - double(ib));
}

template <class T>
std::vector<T> random_image(std::size_t n, std::mt19937& rng)
{
  std::vector<T> v(n);
  if constexpr (std::is_floating_point<T>::value)
  {
    std::normal_distribution<float> d(100.f, 40.f);
    for (auto& x : v)
      x = d(rng);
  }
  else
  {
    // Smooth-ish values with noise, covering the type's range near both ends (clamping tested).
    std::uniform_int_distribution<long long> d(std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max());
    for (auto& x : v)
      x = static_cast<T>(d(rng));
  }
  return v;
}

struct Case
{
  voxx::ConvolutionSettings settings;
  int dims[3];
  int components = 1;
  bool piece = false; // output: an inner sub-extent; input: what it requires
  std::string name;
};

// Runs one case on both and compares; returns the worst float ulp difference seen.
template <class In, class Out>
void compare(vc::Context& ctx, const Case& c, std::mt19937& rng, double& worstUlps, int& refusals,
  std::string* kernelUsed = nullptr, bool registerBlocked = false)
{
  const voxx::Extent6 whole{ 0, c.dims[0] - 1, 0, c.dims[1] - 1, 0, c.dims[2] - 1 };
  voxx::Extent6 outExt = whole;
  if (c.piece)
  {
    for (int a = 0; a < 3; ++a)
    {
      const std::int64_t n = c.dims[a];
      outExt[2 * a] = n / 4;
      outExt[2 * a + 1] = std::max<std::int64_t>(n / 4, (3 * n) / 4 - 1);
    }
  }
  voxx::BuiltKernel k;
  const std::string refused = voxx::build_kernel(c.settings, { c.dims[0], c.dims[1], c.dims[2] }, k);
  if (!refused.empty())
  {
    // A kernel longer than the image along an axis (e.g. a Gaussian on a one-voxel-thick image):
    // the CPU refuses it, and the GPU must refuse it with the same message, writing nothing.
    const std::vector<In> input(std::size_t(c.dims[0]) * c.dims[1] * c.dims[2] * c.components, In(1));
    const voxx::ImageSpan<const In> is{ input.data(), whole, c.components };
    std::vector<Out> cpu(input.size(), Out(7)), gpu(input.size(), Out(7));
    const voxx::ConvolutionStatus cs =
      voxx::convolve<In, Out>(c.settings, is, whole, voxx::ImageSpan<Out>{ cpu.data(), whole, c.components });
    EXPECT_FALSE(cs.ok) << c.name;
    EXPECT_EQ(cs.error, refused) << c.name;
    const vc::Status gs =
      vc::convolve_like_cpu<In, Out>(ctx, c.settings, is, whole, voxx::ImageSpan<Out>{ gpu.data(), whole, c.components });
    EXPECT_FALSE(gs.ok) << c.name;
    EXPECT_NE(gs.message.find(refused), std::string::npos) << c.name << ": " << gs.message;
    EXPECT_EQ(gpu, std::vector<Out>(input.size(), Out(7))) << c.name << ": the output was written";
    ++refusals;
    return;
  }
  const voxx::Extent6 inExt = voxx::required_input_extent(k.radius, c.settings.boundary, whole, outExt);
  std::size_t inN = c.components, outN = c.components;
  for (int a = 0; a < 3; ++a)
  {
    inN *= std::size_t(inExt[2 * a + 1] - inExt[2 * a] + 1);
    outN *= std::size_t(outExt[2 * a + 1] - outExt[2 * a] + 1);
  }
  const std::vector<In> input = random_image<In>(inN, rng);
  std::vector<Out> cpu(outN), gpu(outN);
  const voxx::ImageSpan<const In> is{ input.data(), inExt, c.components };
  const voxx::ConvolutionStatus cs =
    voxx::convolve<In, Out>(c.settings, is, whole, voxx::ImageSpan<Out>{ cpu.data(), outExt, c.components });
  ASSERT_TRUE(cs.ok) << c.name << ": " << cs.error;
  vc::ConvolutionStats st;
  const vc::Status gs =
    vc::convolve_like_cpu<In, Out>(ctx, c.settings, is, whole, voxx::ImageSpan<Out>{ gpu.data(), outExt, c.components }, &st,
      registerBlocked);
  ASSERT_TRUE(gs.ok) << c.name << ": " << gs.message;
  if (kernelUsed)
  {
    *kernelUsed = st.kernel;
  }
  for (std::size_t i = 0; i < outN; ++i)
  {
    if constexpr (std::is_floating_point<Out>::value)
    {
      const double u = ulps(cpu[i], gpu[i]);
      worstUlps = std::max(worstUlps, u);
      ASSERT_LE(u, 2.0) << c.name << ": element " << i << " CPU " << cpu[i] << " GPU " << gpu[i];
    }
    else
    {
      ASSERT_EQ(+cpu[i], +gpu[i]) << c.name << ": element " << i << " of " << outN;
    }
  }
}

// The CPU refuses a kernel longer than the image along an axis. On thin images the case is made
// to fit as a user would: 2D filtering when the image is at most 3 voxels deep, then narrower
// Gaussians and shorter box/sharpen kernels along the axes too short for them (a custom kernel
// keeps its coefficients). What still does not fit stays a refusal case (both must refuse).
void fit_to_image(voxx::ConvolutionSettings& s, const int dims[3])
{
  voxx::BuiltKernel k;
  if (voxx::build_kernel(s, { dims[0], dims[1], dims[2] }, k).empty())
    return;
  if (dims[2] <= 3 && s.kernel != voxx::KernelType::Custom)
    s.dimensionality = 2;
  for (int attempt = 0; attempt < 8 && !voxx::build_kernel(s, { dims[0], dims[1], dims[2] }, k).empty(); ++attempt)
    for (int a = 0; a < 3; ++a)
      if (dims[a] < 15)
      {
        s.standardDeviation[a] *= 0.6;
        if (s.kernel != voxx::KernelType::Custom)
          s.kernelSize[a] = std::max(1, std::min(s.kernelSize[a], dims[a] % 2 ? dims[a] : dims[a] - 1));
      }
}

std::vector<Case> cases()
{
  std::vector<Case> all;
  const voxx::BoundaryMode policies[] = { voxx::BoundaryMode::Zero, voxx::BoundaryMode::Clamp,
    voxx::BoundaryMode::Mirror, voxx::BoundaryMode::Wrap };
  const voxx::KernelType kernels[] = { voxx::KernelType::Gaussian, voxx::KernelType::Box,
    voxx::KernelType::Sharpen, voxx::KernelType::Laplacian, voxx::KernelType::Sobel, voxx::KernelType::Custom };
  const int sizes[][3] = { { 37, 23, 19 }, { 1, 17, 9 }, { 70, 5, 1 }, { 33, 41, 3 } };
  int n = 0;
  for (voxx::KernelType kt : kernels)
  {
    for (voxx::BoundaryMode b : policies)
    {
      for (const auto& d : sizes)
      {
        Case c;
        c.settings.kernel = kt;
        c.settings.boundary = b;
        c.settings.spacing = { 0.8, 1.1, 2.0 };
        c.settings.standardDeviation = { 1.3, 1.0, 2.1 };
        c.settings.kernelSize = { 3, 5, 3 };
        c.settings.sharpenAmount = 0.7;
        c.settings.dimensionality = (n % 5 == 4) ? 2 : 3;
        if (kt == voxx::KernelType::Custom)
        {
          // Alternate a separable kernel (outer product) and a general one.
          std::mt19937 r(n);
          std::uniform_real_distribution<double> u(-1, 1);
          const int kx = 3, ky = 5, kz = c.settings.dimensionality == 2 ? 1 : 3;
          c.settings.kernelSize = { kx, ky, kz };
          std::vector<double> fx(kx), fy(ky), fz(kz);
          for (auto* f : { &fx, &fy, &fz })
            for (auto& v : *f)
              v = u(r);
          c.settings.coefficients.resize(std::size_t(kx) * ky * kz);
          for (int z = 0; z < kz; ++z)
            for (int y = 0; y < ky; ++y)
              for (int x = 0; x < kx; ++x)
                c.settings.coefficients[(z * ky + y) * kx + x] = (n % 2) ? u(r) : fx[x] * fy[y] * fz[z];
        }
        c.dims[0] = d[0];
        c.dims[1] = d[1];
        c.dims[2] = d[2];
        fit_to_image(c.settings, c.dims);
        c.components = (n % 3 == 2) ? 2 : 1;
        c.piece = n % 4 == 1;
        std::ostringstream os;
        os << voxx::kernel_type_name(kt) << "/" << voxx::boundary_mode_name(b) << "/" << d[0] << "x" << d[1] << "x"
           << d[2] << "/" << c.components << "c/" << c.settings.dimensionality << "D" << (c.piece ? "/piece" : "");
        c.name = os.str();
        all.push_back(c);
        ++n;
      }
    }
  }
  // Wide Gaussians: radius 18 along every axis (the GPU's tile shrinks to fit shared memory).
  for (voxx::BoundaryMode b : policies)
  {
    Case c;
    c.settings.kernel = voxx::KernelType::Gaussian;
    c.settings.boundary = b;
    c.settings.standardDeviation = { 6, 6, 6 };
    c.dims[0] = 45;
    c.dims[1] = 40;
    c.dims[2] = 38;
    c.name = std::string("wide Gaussian/") + voxx::boundary_mode_name(b);
    all.push_back(c);
  }
  return all;
}

template <class In, class Out>
void run_all(const char* label)
{
  vc::Context ctx;
  std::mt19937 rng(20261215);
  double worst = 0;
  int count = 0, refusals = 0;
  for (const Case& c : cases())
  {
    SCOPED_TRACE(c.name);
    compare<In, Out>(ctx, c, rng, worst, refusals);
    if (::testing::Test::HasFatalFailure())
      return;
    ++count;
  }
  std::cout << "[ compare ] " << label << ": " << count - refusals << " cases compared, "
            << (std::is_floating_point<Out>::value ? "worst float difference " + std::to_string(worst) + " ulp"
                                                   : std::string("integer outputs identical"))
            << "; " << refusals << " kernels longer than their image refused by both" << std::endl;
  EXPECT_GE(count - refusals, count / 2) << "most cases must be compared, not refused";
}

TEST(CudaConvolution, UInt8) { VOXX_REQUIRE_GPU(); run_all<std::uint8_t, std::uint8_t>("uint8 -> uint8"); }
TEST(CudaConvolution, UInt8ToFloat) { VOXX_REQUIRE_GPU(); run_all<std::uint8_t, float>("uint8 -> float"); }
TEST(CudaConvolution, UInt16) { VOXX_REQUIRE_GPU(); run_all<std::uint16_t, std::uint16_t>("uint16 -> uint16"); }
TEST(CudaConvolution, UInt16ToFloat) { VOXX_REQUIRE_GPU(); run_all<std::uint16_t, float>("uint16 -> float"); }
TEST(CudaConvolution, Int16) { VOXX_REQUIRE_GPU(); run_all<std::int16_t, std::int16_t>("int16 -> int16"); }
TEST(CudaConvolution, Float32) { VOXX_REQUIRE_GPU(); run_all<float, float>("float32 -> float32"); }

// The register-blocked separable kernel (one radius R = 1 … 8 on every axis, 8/16-bit samples):
// box, Gaussian and sharpen kernels of each radius under every boundary policy, on images whose
// tiles end mid-way in x and y, runs of slices split between blocks (the tallest image), pieces
// and two components. Each case must have run that kernel (float32 samples and the wider radii
// run the shared-ring kernel, covered above) and give the CPU's output.
std::vector<Case> isotropic_cases()
{
  std::vector<Case> all;
  const voxx::BoundaryMode policies[] = { voxx::BoundaryMode::Zero, voxx::BoundaryMode::Clamp,
    voxx::BoundaryMode::Mirror, voxx::BoundaryMode::Wrap };
  const voxx::KernelType kernels[] = { voxx::KernelType::Box, voxx::KernelType::Gaussian, voxx::KernelType::Sharpen };
  const int sizes[][3] = { { 37, 45, 29 }, { 70, 33, 21 }, { 40, 36, 80 }, { 17, 65, 19 } };
  int n = 0;
  for (int r = 1; r <= 8; ++r)
  {
    for (voxx::KernelType kt : kernels)
    {
      for (voxx::BoundaryMode b : policies)
      {
        Case c;
        c.settings.kernel = kt;
        c.settings.boundary = b;
        c.settings.spacing = { 1.0, 1.0, 1.0 };
        // Gaussian: radius ceil(3 sigma) = r; box and sharpen: 2 r + 1 taps.
        c.settings.standardDeviation = { r / 3.0 - 0.01, r / 3.0 - 0.01, r / 3.0 - 0.01 };
        c.settings.kernelSize = { 2 * r + 1, 2 * r + 1, 2 * r + 1 };
        c.settings.sharpenAmount = 0.7;
        const auto& d = sizes[n % 4];
        for (int a = 0; a < 3; ++a)
          c.dims[a] = d[a];
        c.components = (n % 3 == 2) ? 2 : 1;
        c.piece = n % 5 == 1;
        std::ostringstream os;
        os << "isotropic r" << r << "/" << voxx::kernel_type_name(kt) << "/" << voxx::boundary_mode_name(b) << "/"
           << d[0] << "x" << d[1] << "x" << d[2] << "/" << c.components << "c" << (c.piece ? "/piece" : "");
        c.name = os.str();
        all.push_back(c);
        ++n;
      }
    }
  }
  return all;
}

template <class In, class Out>
void run_isotropic(const char* label)
{
  vc::Context ctx;
  std::mt19937 rng(20261216);
  double worst = 0;
  int compared = 0, refusals = 0;
  for (const Case& c : isotropic_cases())
  {
    SCOPED_TRACE(c.name);
    voxx::BuiltKernel k;
    ASSERT_EQ(voxx::build_kernel(c.settings, { c.dims[0], c.dims[1], c.dims[2] }, k), "") << c.name;
    const int r = c.settings.kernelSize[0] / 2;
    ASSERT_TRUE(k.radius[0] == r && k.radius[1] == r && k.radius[2] == r) << c.name << ": the case's radius";
    std::string used;
    compare<In, Out>(ctx, c, rng, worst, refusals, &used, true);
    if (::testing::Test::HasFatalFailure())
      return;
    EXPECT_EQ(used, "separable, register-blocked") << c.name;
    ++compared;
  }
  EXPECT_EQ(refusals, 0);
  std::cout << "[ compare ] register-blocked " << label << ": " << compared << " cases compared, "
            << (std::is_floating_point<Out>::value ? "worst float difference " + std::to_string(worst) + " ulp"
                                                   : std::string("integer outputs identical"))
            << std::endl;
}

// Runs without a device: every case above has the one radius it names (else the kernel check
// in run_isotropic would test the wrong thing).
TEST(CudaConvolutionRegisterBlocked, CasesHaveOneRadius)
{
  int count = 0;
  for (const Case& c : isotropic_cases())
  {
    voxx::BuiltKernel k;
    ASSERT_EQ(voxx::build_kernel(c.settings, { c.dims[0], c.dims[1], c.dims[2] }, k), "") << c.name;
    const int r = c.settings.kernelSize[0] / 2;
    EXPECT_TRUE(k.separable) << c.name;
    EXPECT_TRUE(k.radius[0] == r && k.radius[1] == r && k.radius[2] == r)
      << c.name << ": radius " << k.radius[0] << " " << k.radius[1] << " " << k.radius[2];
    ++count;
  }
  EXPECT_EQ(count, 8 * 3 * 4);
}

TEST(CudaConvolutionRegisterBlocked, UInt8) { VOXX_REQUIRE_GPU(); run_isotropic<std::uint8_t, std::uint8_t>("uint8 -> uint8"); }
TEST(CudaConvolutionRegisterBlocked, UInt8ToFloat) { VOXX_REQUIRE_GPU(); run_isotropic<std::uint8_t, float>("uint8 -> float"); }
TEST(CudaConvolutionRegisterBlocked, UInt16) { VOXX_REQUIRE_GPU(); run_isotropic<std::uint16_t, std::uint16_t>("uint16 -> uint16"); }
TEST(CudaConvolutionRegisterBlocked, UInt16ToFloat) { VOXX_REQUIRE_GPU(); run_isotropic<std::uint16_t, float>("uint16 -> float"); }
TEST(CudaConvolutionRegisterBlocked, Int16) { VOXX_REQUIRE_GPU(); run_isotropic<std::int16_t, std::int16_t>("int16 -> int16"); }
TEST(CudaConvolutionRegisterBlocked, Int16ToFloat) { VOXX_REQUIRE_GPU(); run_isotropic<std::int16_t, float>("int16 -> float"); }

// ---- argument checks: no device needed --------------------------------------------------------

vc::ConvolutionImage small_image(const std::vector<std::uint16_t>& in, std::vector<std::uint16_t>& out)
{
  vc::ConvolutionImage im;
  im.input = in.data();
  im.output = out.data();
  im.inputType = im.outputType = vc::SampleType::UInt16;
  const std::int64_t e[6] = { 0, 7, 0, 7, 0, 7 };
  for (int i = 0; i < 6; ++i)
    im.inputExtent[i] = im.outputExtent[i] = im.wholeExtent[i] = e[i];
  return im;
}

vc::ConvolutionKernel box3()
{
  vc::ConvolutionKernel k;
  for (int a = 0; a < 3; ++a)
  {
    k.radius[a] = 1;
    k.factors[a] = { 1.0 / 3, 1.0 / 3, 1.0 / 3 };
  }
  return k;
}

TEST(CudaConvolutionArguments, MissingBuffer)
{
  std::vector<std::uint16_t> in(512), out(512);
  vc::ConvolutionImage im = small_image(in, out);
  im.output = nullptr;
  vc::Context ctx;
  const vc::Status s = ctx.convolve(box3(), im);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("missing input or output"), std::string::npos) << s.message;
}

TEST(CudaConvolutionArguments, OutputType)
{
  std::vector<std::uint16_t> in(512), out(512);
  vc::ConvolutionImage im = small_image(in, out);
  im.outputType = vc::SampleType::UInt8;
  vc::Context ctx;
  const vc::Status s = ctx.convolve(box3(), im);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("input type or float32"), std::string::npos) << s.message;
}

TEST(CudaConvolutionArguments, InputDoesNotCover)
{
  std::vector<std::uint16_t> in(512), out(512);
  vc::ConvolutionImage im = small_image(in, out);
  // A piece [2, 5]^3 needs [1, 6]^3 under Clamp; give it [2, 5] only.
  for (int a = 0; a < 3; ++a)
  {
    im.outputExtent[2 * a] = im.inputExtent[2 * a] = 2;
    im.outputExtent[2 * a + 1] = im.inputExtent[2 * a + 1] = 5;
  }
  vc::Context ctx;
  const vc::Status s = ctx.convolve(box3(), im);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("does not cover"), std::string::npos) << s.message;
}

TEST(CudaConvolutionArguments, WrongWeightCount)
{
  std::vector<std::uint16_t> in(512), out(512);
  vc::ConvolutionImage im = small_image(in, out);
  vc::ConvolutionKernel k = box3();
  k.factors[1].pop_back();
  vc::Context ctx;
  const vc::Status s = ctx.convolve(k, im);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("weights for radius"), std::string::npos) << s.message;
}

TEST(CudaConvolutionArguments, MedianStaysOnTheCpu)
{
  voxx::ConvolutionSettings s;
  s.kernel = voxx::KernelType::Median;
  std::vector<std::uint16_t> in(512), out(512);
  const voxx::Extent6 whole{ 0, 7, 0, 7, 0, 7 };
  vc::Context ctx;
  const vc::Status st = vc::convolve_like_cpu<std::uint16_t, std::uint16_t>(ctx, s,
    voxx::ImageSpan<const std::uint16_t>{ in.data(), whole, 1 }, whole, voxx::ImageSpan<std::uint16_t>{ out.data(), whole, 1 });
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("median"), std::string::npos) << st.message;
}

} // namespace
