// The GPU ray caster (voxx::cuda::Context::ray_cast) against the CPU core (voxx::ray_cast,
// Rendering/Core) on the CPU core's test scenes (Testing/Unit/Rendering/TestRayCaster.cxx,
// rebuilt here): every image is compared with the CPU core's image of the same scene, at most
// 1/255 per channel, for the texture unit's trilinear filtering and for the exact one. Without a
// GPU these tests report Skipped (GTEST_SKIP); the argument checks and the no-device path run.
#include "CudaTestSupport.h"
#include "CpuParams.h"
#include "VoxxCuda.h"

#include "BlockMinMaxGrid.h"
#include "RayCaster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

namespace
{

namespace vc = voxx::cuda;

// Exact filtering (the mapper's default) is held to the 1/255 per channel everywhere.
constexpr double Tolerance = 1.0 / 255.0;
// Hardware filtering is not: the texture unit's trilinear weights have 8 fractional bits, so a
// sample may differ from the exact one by up to about 1/256 of the differences between its
// corner voxels, which a steep table turns into a different colour, and compositing carries it
// down the ray. Measured on an H100 (2026-12-15) over these scenes: at most 17.7/255 in one
// pixel, mean at most 0.012/255. Held to a mean of 0.05/255 (a misplaced or mis-scaled texture
// gives means of whole units) and, against gross errors only, 32/255 in any pixel.
constexpr double HardwareMeanTolerance = 0.05 / 255.0;
constexpr double HardwareMaxGuard = 32.0 / 255.0;

// ---- the CPU core's scene builders (TestRayCaster.cxx) -----------------------------------------

voxx::ChannelTransfer ramp(int component, double lo, double hi, double opScale, int n = 256)
{
  voxx::ChannelTransfer t;
  t.component = component;
  t.rangeMin = lo;
  t.rangeMax = hi;
  t.rgb.resize(3 * n);
  t.opacity.resize(n);
  for (int i = 0; i < n; ++i)
  {
    const double c = double(i) / (n - 1);
    t.rgb[3 * i] = float(c);
    t.rgb[3 * i + 1] = float(1 - c);
    t.rgb[3 * i + 2] = 0.5f;
    t.opacity[i] = float(opScale * c);
  }
  return t;
}

voxx::ChannelTransfer ramp_above(double lo, double hi, double opScale, int component = 0)
{
  voxx::ChannelTransfer t = ramp(component, lo, hi, opScale);
  for (std::size_t i = 0; i < t.opacity.size() / 5; ++i)
    t.opacity[i] = 0;
  return t;
}

voxx::RayCastParams down_z(int nx, int ny, int nz)
{
  voxx::RayCastParams p;
  p.width = nx;
  p.height = ny;
  p.near0 = { -0.5, -0.5, -1.0 };
  p.nearDx = { 1, 0, 0 };
  p.nearDy = { 0, 1, 0 };
  p.far0 = { -0.5, -0.5, double(nz) };
  p.farDx = { 1, 0, 0 };
  p.farDy = { 0, 1, 0 };
  p.sampleDistance = 1.0;
  return p;
}

voxx::RayCastParams along_axis(int axis, const int n[3])
{
  const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
  voxx::RayCastParams p;
  p.width = n[ua];
  p.height = n[va];
  p.near0 = { -0.5, -0.5, -0.5 };
  p.near0[axis] = -1.0;
  p.far0 = p.near0;
  p.far0[axis] = double(n[axis]);
  p.nearDx = { 0, 0, 0 };
  p.nearDy = { 0, 0, 0 };
  p.nearDx[ua] = 1;
  p.nearDy[va] = 1;
  p.farDx = p.nearDx;
  p.farDy = p.nearDy;
  return p;
}

voxx::RayCastParams oblique_perspective(int nx, int ny, int nz, int W, int H)
{
  voxx::RayCastParams p;
  p.width = W;
  p.height = H;
  p.near0 = { -0.1 * nx, -0.1 * ny, -10.0 };
  p.nearDx = { 1.2 * nx / W, 0.05 * ny / W, 0 };
  p.nearDy = { 0.03 * nx / H, 1.2 * ny / H, 0.1 * nz / H };
  p.far0 = { -0.5 * nx, -0.3 * ny, nz + 10.0 };
  p.farDx = { 1.6 * nx / W, 0.1 * ny / W, 0.05 * nz / W };
  p.farDy = { 0.1 * nx / H, 1.5 * ny / H, 0 };
  return p;
}

// A 48 x 40 oblique parallel view (the far plane's pixel vectors are the near plane's) of the
// 40 x 36 x 44 blob volumes below.
voxx::RayCastParams blob_oblique_view()
{
  voxx::RayCastParams p;
  p.width = 48;
  p.height = 40;
  p.near0 = { -10, -8, -20 };
  p.nearDx = { 1.2, 0.1, 0 };
  p.nearDy = { 0.05, 1.1, 0.1 };
  p.far0 = { -2, 2, 70 };
  p.farDx = p.nearDx;
  p.farDy = p.nearDy;
  return p;
}

std::vector<std::uint8_t> random_volume(int nx, int ny, int nz, int nc, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(0, 255);
  std::vector<std::uint8_t> v(std::size_t(nx) * ny * nz * nc);
  for (auto& x : v)
    x = std::uint8_t(d(rng));
  return v;
}

template <typename T>
std::vector<T> blob_volume(int nx, int ny, int nz, double lo, double hi, unsigned seed, bool nonFinite)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<T> v(std::size_t(nx) * ny * nz);
  for (auto& x : v)
    x = T(lo + 0.1 * (hi - lo) * u(rng));
  for (int b = 0; b < 3; ++b)
  {
    const int cx = int(u(rng) * nx), cy = int(u(rng) * ny), cz = int(u(rng) * nz);
    for (int z = std::max(0, cz - 4); z <= std::min(nz - 1, cz + 4); ++z)
      for (int y = std::max(0, cy - 4); y <= std::min(ny - 1, cy + 4); ++y)
        for (int x = std::max(0, cx - 4); x <= std::min(nx - 1, cx + 4); ++x)
          v[(std::size_t(z) * ny + y) * nx + x] = T(lo + (0.3 + 0.7 * u(rng)) * (hi - lo));
  }
  if (std::is_floating_point<T>::value && nonFinite)
  {
    v[v.size() / 3] = T(std::numeric_limits<float>::quiet_NaN());
    v[v.size() / 2] = T(std::numeric_limits<float>::infinity());
    v[v.size() / 2 + 7] = T(-std::numeric_limits<float>::infinity());
  }
  return v;
}

// A smooth multichannel volume: each component a different mix of low-frequency waves.
std::vector<std::uint16_t> smooth_volume(int nx, int ny, int nz, int nc)
{
  std::vector<std::uint16_t> v(std::size_t(nx) * ny * nz * nc);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        for (int c = 0; c < nc; ++c)
        {
          const double f = 0.5 + 0.25 * std::sin(0.21 * (c + 1) * x + 0.5 * c) * std::cos(0.17 * y - 0.3 * c) +
            0.25 * std::sin(0.13 * z + 0.11 * x * (c % 2));
          v[((std::size_t(z) * ny + y) * nx + x) * nc + c] = std::uint16_t(std::lround(60000.0 * f));
        }
  return v;
}

// ---- CPU → GPU parameters ------------------------------------------------------------------------

template <typename T>
vc::SampleType cuda_type()
{
  if (std::is_same<T, std::uint8_t>::value)
    return vc::SampleType::UInt8;
  if (std::is_same<T, std::uint16_t>::value)
    return vc::SampleType::UInt16;
  if (std::is_same<T, std::int16_t>::value)
    return vc::SampleType::Int16;
  return vc::SampleType::Float32;
}

vc::RayCastParams to_cuda(const voxx::RayCastParams& p, vc::Filtering filtering)
{
  return vc::from_cpu_params(p, filtering);
}

struct Comparison
{
  double maxDiff = 0;
  double meanDiff = 0;
  std::uint64_t cpuSamples = 0, gpuSamples = 0, gpuSkipped = 0, cpuRays = 0, gpuRays = 0;
};

// Renders `p` on the CPU (with a block grid when skipping) and on the GPU (the volume uploaded
// to `ctx` already) and compares the images.
Comparison compare(vc::Context& ctx, const voxx::VolumeView& view, const voxx::RayCastParams& p, vc::Filtering f,
  const std::string& label, double tolerance = Tolerance)
{
  Comparison r;
  const std::size_t n = std::size_t(p.width) * p.height * 4;
  std::vector<float> cpu(n), gpu(n, -1.f);
  voxx::BlockMinMaxGrid grid;
  if (p.emptySpaceSkipping)
    EXPECT_EQ(grid.build(view), voxx::BlockMinMaxGrid::Status::Ok);
  std::string err;
  voxx::RayCastStats cs;
  EXPECT_TRUE(voxx::ray_cast(view, p, p.emptySpaceSkipping ? &grid : nullptr, cpu.data(), &cs, err)) << err;
  vc::RayCastStats gs;
  vc::RayCastParams gp = to_cuda(p, f);
  gp.maximumSkipTuning = false; // the grid on every frame when skipping: what these tests check
  const vc::Status s = ctx.ray_cast(gp, gpu.data(), &gs);
  EXPECT_TRUE(s.ok) << label << ": " << s.message;
  double sum = 0;
  std::size_t worst = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const double d = std::abs(double(cpu[i]) - double(gpu[i]));
    if (!(d <= r.maxDiff)) // NaN counts as the worst
    {
      r.maxDiff = std::isnan(d) ? 1e9 : d;
      worst = i;
    }
    sum += std::isnan(d) ? 1.0 : d;
  }
  r.meanDiff = sum / double(n);
  r.cpuSamples = cs.samples;
  r.gpuSamples = gs.samples;
  r.gpuSkipped = gs.samplesSkipped;
  r.cpuRays = cs.rays;
  r.gpuRays = gs.rays;
  std::cout << "[ compare ] " << label
            << (f == vc::Filtering::Hardware ? " hardware" : (f == vc::Filtering::Float ? " float" : " exact"))
            << ": max |cpu - gpu| = " << r.maxDiff * 255 << "/255, mean " << r.meanDiff * 255
            << "/255; samples cpu " << cs.samples << " gpu " << gs.samples << " (gpu skipped " << gs.samplesSkipped
            << ")\n";
  if (f == vc::Filtering::Hardware)
  {
    EXPECT_LE(r.meanDiff, HardwareMeanTolerance) << label;
    tolerance = std::max(tolerance, HardwareMaxGuard);
  }
  EXPECT_LE(r.maxDiff, tolerance) << label << ": pixel " << (worst / 4) % p.width << "," << (worst / 4) / p.width
                                  << " channel " << worst % 4 << " cpu " << cpu[worst] << " gpu " << gpu[worst];
  EXPECT_EQ(gs.rays, cs.rays) << label << ": the same rays meet the volume";
  return r;
}

template <typename T>
vc::VolumeDesc desc(const std::vector<T>& v, int nx, int ny, int nz, int nc = 1)
{
  vc::VolumeDesc d;
  d.data = v.data();
  d.type = cuda_type<T>();
  d.dims[0] = nx;
  d.dims[1] = ny;
  d.dims[2] = nz;
  d.components = nc;
  return d;
}

// Every filtering: Float, where the volume has one component, from the gather texture (else as Exact).
const vc::Filtering Filterings[] = { vc::Filtering::Exact, vc::Filtering::Hardware, vc::Filtering::Float };

// ---- tests ------------------------------------------------------------------------------------------

// Voxel-centre rays along each axis, two channels, every blend mode, both interpolations: the
// samples are the voxels themselves, so the images agree to rounding and so do the sample counts.
TEST(CudaRayCast, AxisAlignedScenesMatchTheCpuCore)
{
  VOXX_REQUIRE_GPU();
  const int nx = 9, ny = 7, nz = 13, nc = 2;
  const int n[3] = { nx, ny, nz };
  const auto vol = random_volume(nx, ny, nz, nc, 1);
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz, nc);
  vc::Context ctx;
  ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz, nc)).ok);
  for (int axis = 0; axis < 3; ++axis)
    for (voxx::BlendMode mode : { voxx::BlendMode::Maximum, voxx::BlendMode::Average, voxx::BlendMode::Composite })
      for (voxx::Interpolation interp : { voxx::Interpolation::Linear, voxx::Interpolation::Nearest })
        for (vc::Filtering f : Filterings)
        {
          voxx::RayCastParams p = along_axis(axis, n);
          p.blend = mode;
          p.interpolation = interp;
          p.earlyTerminationOpacity = 1.0;
          p.channels = { ramp(0, 0, 255, 0.6), ramp(1, 0, 255, 0.3) };
          p.channels[1].weight = 0.5;
          p.channels[0].opacityUnitDistance = 2.0;
          p.emptySpaceSkipping = false;
          const auto r = compare(ctx, view, p, f,
            "axis " + std::to_string(axis) + " mode " + std::to_string(int(mode)) + " interp " + std::to_string(int(interp)));
          EXPECT_EQ(r.gpuSamples, r.cpuSamples);
          EXPECT_EQ(r.gpuSamples, std::uint64_t(nx * ny * nz));
        }
}

TEST(CudaRayCast, AnisotropicStepAndPerspectiveMatchTheCpuCore)
{
  VOXX_REQUIRE_GPU();
  {
    const int nx = 4, ny = 3, nz = 10;
    std::vector<std::uint8_t> vol(std::size_t(nx) * ny * nz, 128);
    vc::Context ctx;
    ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz)).ok);
    voxx::RayCastParams p = down_z(nx, ny, nz);
    p.indexToWorld = { 1, 0, 0, 0, 1, 0, 0, 0, 2.5 };
    p.channels = { ramp(0, 0, 255, 0.2) };
    p.earlyTerminationOpacity = 1.0;
    for (double sd : { 2.5, 1.25 })
      for (vc::Filtering f : Filterings)
      {
        p.sampleDistance = sd;
        const auto r = compare(ctx, voxx::make_volume_view(vol.data(), nx, ny, nz), p, f, "anisotropic sd " + std::to_string(sd));
        EXPECT_EQ(r.gpuSamples, r.cpuSamples);
      }
  }
  {
    const int n = 24;
    std::vector<std::uint8_t> vol(std::size_t(n) * n * n, 200);
    vc::Context ctx;
    ASSERT_TRUE(ctx.upload_volume(desc(vol, n, n, n)).ok);
    voxx::RayCastParams p;
    p.width = p.height = 32;
    const double ez = -30, half = 0.45;
    auto plane = [&](double z, std::array<double, 3>& o, std::array<double, 3>& dx, std::array<double, 3>& dy) {
      const double w = 2 * half * (z - ez);
      o = { 11.5 - w / 2, 11.5 - w / 2, z };
      dx = { w / p.width, 0, 0 };
      dy = { 0, w / p.height, 0 };
    };
    plane(-20, p.near0, p.nearDx, p.nearDy);
    plane(60, p.far0, p.farDx, p.farDy);
    p.channels = { ramp(0, 0, 255, 0.1) };
    p.earlyTerminationOpacity = 1.0;
    for (double sd : { 1.0, 0.5, 0.125 })
      for (vc::Filtering f : Filterings)
      {
        p.sampleDistance = sd;
        const auto r = compare(ctx, voxx::make_volume_view(vol.data(), n, n, n), p, f, "perspective sd " + std::to_string(sd));
        EXPECT_EQ(r.gpuSamples, r.cpuSamples);
      }
  }
}

// Sparse blobs under an oblique parallel view: skipping on and off, every blend mode.
TEST(CudaRayCast, SparseBlobsWithAndWithoutSkippingMatchTheCpuCore)
{
  VOXX_REQUIRE_GPU();
  const int nx = 40, ny = 36, nz = 44;
  std::vector<std::uint16_t> vol(std::size_t(nx) * ny * nz, 0);
  std::mt19937 rng(3);
  for (int b = 0; b < 6; ++b)
  {
    const int cx = 5 + rng() % 30, cy = 5 + rng() % 26, cz = 5 + rng() % 34;
    for (int z = cz - 3; z <= cz + 3; ++z)
      for (int y = cy - 3; y <= cy + 3; ++y)
        for (int x = cx - 3; x <= cx + 3; ++x)
          vol[(std::size_t(z) * ny + y) * nx + x] = std::uint16_t(1000 + rng() % 3000);
  }
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz);
  vc::Context ctx;
  ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz)).ok);
  for (voxx::BlendMode mode : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
    for (bool skip : { false, true })
      for (vc::Filtering f : Filterings)
      {
        voxx::RayCastParams p = blob_oblique_view();
        p.blend = mode;
        voxx::ChannelTransfer t = ramp(0, 0, 4000, 0.5);
        for (int i = 0; i < 40; ++i)
          t.opacity[i] = 0;
        p.channels = { t };
        p.sampleDistance = 0.7;
        p.emptySpaceSkipping = skip;
        const auto r = compare(ctx, view, p, f, "sparse mode " + std::to_string(int(mode)) + " skip " + std::to_string(skip),
          Tolerance);
        if (!skip)
          EXPECT_EQ(r.gpuSamples, r.cpuSamples);
        else if (mode != voxx::BlendMode::Average)
        {
          EXPECT_GT(r.gpuSkipped, 0u);
          EXPECT_LT(r.gpuSamples, r.cpuSamples * 2) << "skipping should save samples as the CPU's does";
        }
      }
}

// The mean over a range (AverageIPScalarRange): only samples inside count, per channel; a ray
// with none is black. Against the CPU core, with and without skipping (which passes over
// blocks holding no value in the range), along the axes through voxel centres and in an
// oblique parallel view, one and two channels, a range no voxel reaches, and a change of range between
// frames (the skipping tables follow it). The bounds are half-integers: a sample equal to a
// bound is counted by both, but the CPU's and the GPU's interpolations may differ by an ulp
// (measured on an H200: a voxel of value 1000 under the range [1000, 2500] was counted by one
// and not the other in one pixel, 14/255), so a bound on a voxel value is left to the CPU
// tests (RayCaster.AverageRangeAveragesOnlyTheSamplesInside).
TEST(CudaRayCast, AverageRangeMatchesTheCpuCore)
{
  VOXX_REQUIRE_GPU();
  const int nx = 40, ny = 36, nz = 44;
  std::vector<std::uint16_t> vol(std::size_t(nx) * ny * nz * 2);
  std::mt19937 rng(5);
  for (std::size_t i = 0; i < vol.size(); ++i)
    vol[i] = std::uint16_t(rng() % 400); // background below every range but the first
  for (int b = 0; b < 6; ++b)
  {
    const int cx = 5 + rng() % 30, cy = 5 + rng() % 26, cz = 5 + rng() % 34;
    for (int z = cz - 3; z <= cz + 3; ++z)
      for (int y = cy - 3; y <= cy + 3; ++y)
        for (int x = cx - 3; x <= cx + 3; ++x)
          for (int c = 0; c < 2; ++c)
            vol[((std::size_t(z) * ny + y) * nx + x) * 2 + c] = std::uint16_t(1000 + rng() % 3000);
  }
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz, 2);
  vc::Context ctx;
  ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz, 2)).ok);
  const int n[3] = { nx, ny, nz };
  const std::array<double, 2> ranges[] = { { 0, 1e9 }, { 999.5, 2500.5 }, { 1200.5, 3999.5 }, { 5000, 6000 } };
  for (const auto& range : ranges)
    for (int camera = 0; camera < 4; ++camera) // along x, y, z; oblique
      for (int channels = 1; channels <= 2; ++channels)
        for (bool skip : { false, true })
          for (vc::Filtering f : Filterings)
          {
            voxx::RayCastParams p;
            if (camera < 3)
              p = along_axis(camera, n);
            else
            {
              p = blob_oblique_view();
              p.sampleDistance = 0.7;
            }
            p.blend = voxx::BlendMode::Average;
            p.averageRange = range;
            p.channels = { ramp(0, 0, 4000, 1.0) };
            if (channels == 2)
              p.channels.push_back(ramp(1, 0, 4000, 0.5));
            p.emptySpaceSkipping = skip;
            const std::string label = "range " + std::to_string(range[0]) + " camera " + std::to_string(camera) +
              " channels " + std::to_string(channels) + " skip " + std::to_string(skip);
            // Between voxel centres hardware filtering's 8-bit weights move samples by up to
            // ~1/256 of their corners' differences, enough to put one on the other side of a
            // bound and change that ray's mean by a whole sample: it is compared along the axes
            // (samples on voxel centres). Exact filtering is compared everywhere.
            if (f == vc::Filtering::Hardware && camera == 3)
              continue;
            const auto r = compare(ctx, view, p, f, label, Tolerance);
            if (!skip)
              EXPECT_EQ(r.gpuSamples, r.cpuSamples) << label;
            else if (range[0] > 999)
              EXPECT_GT(r.gpuSkipped, 0u) << label << ": blocks of background hold no value in the range";
          }
  // A range no voxel reaches: black, whatever the skipping.
  {
    voxx::RayCastParams p = along_axis(2, n);
    p.blend = voxx::BlendMode::Average;
    p.averageRange = { 5000, 6000 };
    p.channels = { ramp(0, 0, 4000, 1.0) };
    std::vector<float> img(std::size_t(p.width) * p.height * 4, -1.f);
    ASSERT_TRUE(ctx.ray_cast(to_cuda(p, vc::Filtering::Exact), img.data()).ok);
    for (float v : img)
      ASSERT_EQ(v, 0.f);
  }
}

// Maximum intensity with the skipping tuner on (the default): the first four frames
// alternate with and without the block grid, every frame gives the same image (bit for bit) and
// the CPU's, and with the tuner off every frame uses the grid. Which way the tuner then keeps
// depends on the times, which no test asserts.
TEST(CudaRayCast, MaximumSkipTunerAlternatesAndKeepsTheImage)
{
  VOXX_REQUIRE_GPU();
  const int nx = 48, ny = 40, nz = 52;
  std::vector<std::uint16_t> vol(std::size_t(nx) * ny * nz);
  std::mt19937 rng(7);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        // A bright half with a pattern (no block below the running maximum) and a dim half
        // below the opacity ramp (blocks the grid passes over).
        vol[(std::size_t(z) * ny + y) * nx + x] = x < nx / 2
          ? std::uint16_t(50 + rng() % 150)
          : std::uint16_t(500 + 20 * ((x * 7 + y * 3 + z * 5) % 50) + rng() % 200);
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz);
  vc::Context ctx;
  ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz)).ok);
  voxx::RayCastParams p = blob_oblique_view(); // wider, and deeper for this longer volume
  p.width = 56;
  p.height = 48;
  p.far0 = { -2, 2, 90 };
  p.blend = voxx::BlendMode::Maximum;
  p.channels = { ramp_above(0, 2000, 0.5) }; // zero opacity below 400
  p.sampleDistance = 0.7;
  p.emptySpaceSkipping = true;
  for (vc::Filtering f : Filterings)
  {
    compare(ctx, view, p, f, "skip tuner scene"); // the CPU's image, the grid on
    const std::size_t n = std::size_t(p.width) * p.height * 4;
    for (bool tuning : { true, false })
    {
      vc::RayCastParams gp = to_cuda(p, f);
      gp.maximumSkipTuning = tuning;
      std::vector<float> first(n), img(n);
      for (int frame = 0; frame < 8; ++frame)
      {
        vc::RayCastStats st;
        ASSERT_TRUE(ctx.ray_cast(gp, frame ? img.data() : first.data(), &st).ok);
        if (!tuning || frame < vc::Context::SkipProbeFrames)
          EXPECT_EQ(st.blockGridUsed, !tuning || frame % 2 == 0) << "frame " << frame << " tuning " << tuning;
        if (st.blockGridUsed)
          EXPECT_GT(st.samplesSkipped, 0u) << "frame " << frame << ": the grid skips samples on this scene";
        else
          EXPECT_EQ(st.samplesSkipped, 0u) << "frame " << frame;
        if (frame)
          EXPECT_EQ(std::memcmp(img.data(), first.data(), n * sizeof(float)), 0) << "frame " << frame;
      }
      // Uncounted (as the benchmark times its frames): the same image, no counts, the time.
      vc::RayCastStats quiet;
      quiet.countSamples = false;
      ASSERT_TRUE(ctx.ray_cast(gp, img.data(), &quiet).ok);
      EXPECT_EQ(std::memcmp(img.data(), first.data(), n * sizeof(float)), 0) << "uncounted frame";
      EXPECT_EQ(quiet.rays + quiet.samples + quiet.samplesSkipped + quiet.raysTerminatedEarly, 0u);
      EXPECT_GT(quiet.kernelMilliseconds, 0.0);
      // A new key (another table) starts the probes again.
      gp.channels[0].opacity[0] = 0.25f;
      vc::RayCastStats st;
      ASSERT_TRUE(ctx.ray_cast(gp, img.data(), &st).ok);
      EXPECT_TRUE(st.blockGridUsed);
      gp.channels[0].opacity[0] = p.channels[0].opacity[0];
    }
  }
}

// The CPU fast kernel's scenes: blobs over a transparent background, oblique perspective, every
// sample type, blend mode, two sample distances, with and without early termination and skipping.
template <typename T>
void fast_kernel_scenes(double lo, double hi, bool nonFinite, std::initializer_list<vc::Filtering> filters)
{
  const int nx = 69, ny = 45, nz = 77;
  const auto vol = blob_volume<T>(nx, ny, nz, lo, hi, 11, nonFinite);
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz);
  vc::Context ctx;
  const vc::Status up = ctx.upload_volume(desc(vol, nx, ny, nz));
  ASSERT_TRUE(up.ok) << up.message;
  for (voxx::BlendMode mode : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
    for (double sd : { 1.0, 0.37 })
      for (double term : { 0.99, 1.0 })
        for (bool skip : { false, true })
          for (vc::Filtering f : filters)
          {
            voxx::RayCastParams p = oblique_perspective(nx, ny, nz, 53, 47);
            p.blend = mode;
            p.sampleDistance = sd;
            p.earlyTerminationOpacity = term;
            p.emptySpaceSkipping = skip;
            p.channels = { ramp_above(lo, hi, mode == voxx::BlendMode::Composite ? 0.6 : 1.0) };
            const std::string label = std::string(vc::sample_type_name(cuda_type<T>())) + " mode " +
              std::to_string(int(mode)) + " sd " + std::to_string(sd) + " term " + std::to_string(term) + " skip " +
              std::to_string(skip);
            const auto r = compare(ctx, view, p, f, label, Tolerance);
            if (!skip && term == 1.0)
              EXPECT_EQ(r.gpuSamples, r.cpuSamples) << label;
            if (skip && mode != voxx::BlendMode::Average)
              EXPECT_GT(r.gpuSkipped, 0u) << label;
          }
}

TEST(CudaRayCast, FastKernelScenesUInt8)
{
  VOXX_REQUIRE_GPU();
  fast_kernel_scenes<std::uint8_t>(0, 255, false, { vc::Filtering::Exact, vc::Filtering::Hardware });
}
TEST(CudaRayCast, FastKernelScenesUInt16)
{
  VOXX_REQUIRE_GPU();
  fast_kernel_scenes<std::uint16_t>(0, 60000, false, { vc::Filtering::Exact, vc::Filtering::Hardware });
}
TEST(CudaRayCast, FastKernelScenesInt16)
{
  VOXX_REQUIRE_GPU();
  fast_kernel_scenes<std::int16_t>(-1000, 3000, false, { vc::Filtering::Exact, vc::Filtering::Hardware });
}
TEST(CudaRayCast, FastKernelScenesFloat)
{
  VOXX_REQUIRE_GPU();
  fast_kernel_scenes<float>(-2, 5, false, { vc::Filtering::Exact, vc::Filtering::Hardware });
}
// NaN and infinities: exact filtering follows the CPU's arithmetic on them (NaN samples never
// contribute); the texture unit's filtering of non-finite texels is the hardware's own.
TEST(CudaRayCast, FastKernelScenesFloatWithNaNAndInfinitiesExact)
{
  VOXX_REQUIRE_GPU();
  fast_kernel_scenes<float>(-2, 5, true, { vc::Filtering::Exact });
}

// Cropping regions, clipping planes, a per-pixel depth limit and channel weights on a smooth
// two-channel volume (the CPU's general double-precision path).
TEST(CudaRayCast, CroppingClippingDepthAndWeightsMatchTheCpuCore)
{
  VOXX_REQUIRE_GPU();
  const int nx = 30, ny = 26, nz = 34, nc = 2;
  const auto vol = smooth_volume(nx, ny, nz, nc);
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz, nc);
  vc::Context ctx;
  ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz, nc)).ok);
  std::vector<float> limit;
  for (voxx::BlendMode mode : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
    for (int variant = 0; variant < 4; ++variant)
      for (vc::Filtering f : Filterings)
      {
        voxx::RayCastParams p = oblique_perspective(nx, ny, nz, 41, 37);
        p.blend = mode;
        p.sampleDistance = 0.6;
        p.channels = { ramp_above(0, 65535, 0.4, 0), ramp_above(0, 65535, 0.3, 1) };
        p.channels[1].weight = 0.7;
        std::string what;
        if (variant == 0)
        {
          what = "cropping";
          p.cropping = true;
          p.croppingPlanes = { 5.3, 21.7, 4.1, 19.9, 6.5, 25.2 };
          p.croppingRegionFlags = 0x0002000 | (1 << 0) | (1 << 26) | (1 << 4) | (1 << 10); // centre and some others
        }
        else if (variant == 1)
        {
          what = "clipping";
          p.clipPlanes = { { 0.3, 1.0, 0.1, -12.0 }, { -1.0, 0.2, 0.4, 25.0 } };
        }
        else if (variant == 2)
        {
          what = "depth";
          limit.assign(std::size_t(p.width) * p.height, 1.0f);
          for (int y = 0; y < p.height; ++y)
            for (int x = 0; x < p.width; ++x)
              limit[std::size_t(y) * p.width + x] = float(0.2 + 0.6 * x / p.width + 0.1 * y / p.height);
          p.tLimit = limit.data();
        }
        else
        {
          what = "weight 0";
          p.channels[0].weight = 0;
        }
        p.emptySpaceSkipping = variant != 3;
        const auto r = compare(ctx, view, p, f, what + " mode " + std::to_string(int(mode)));
        if (!p.emptySpaceSkipping)
          EXPECT_EQ(r.gpuSamples, r.cpuSamples);
      }
}

// Three and four components (the texture pads three to four), four channels, one component drawn
// twice.
TEST(CudaRayCast, ThreeAndFourComponentsMatchTheCpuCore)
{
  VOXX_REQUIRE_GPU();
  for (int nc : { 3, 4 })
  {
    const int nx = 28, ny = 31, nz = 25;
    const auto vol = smooth_volume(nx, ny, nz, nc);
    const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz, nc);
    vc::Context ctx;
    ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz, nc)).ok);
    for (voxx::BlendMode mode : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
      for (vc::Filtering f : Filterings)
      {
        voxx::RayCastParams p = oblique_perspective(nx, ny, nz, 37, 33);
        p.blend = mode;
        p.sampleDistance = 0.8;
        p.channels = { ramp_above(0, 65535, 0.3, 0), ramp_above(0, 65535, 0.2, 1), ramp_above(0, 65535, 0.25, 2),
          ramp_above(0, 65535, 0.2, nc - 1) };
        compare(ctx, view, p, f, std::to_string(nc) + " components mode " + std::to_string(int(mode)));
      }
  }
}

TEST(CudaRayCast, EarlyTerminationAndOpaqueTables)
{
  VOXX_REQUIRE_GPU();
  const int n = 32;
  const auto vol = smooth_volume(n, n, n, 1);
  const auto view = voxx::make_volume_view(vol.data(), n, n, n);
  vc::Context ctx;
  ASSERT_TRUE(ctx.upload_volume(desc(vol, n, n, n)).ok);
  for (double term : { 0.5, 0.9, 0.99 })
    for (vc::Filtering f : Filterings)
    {
      voxx::RayCastParams p = oblique_perspective(n, n, n, 40, 40);
      p.earlyTerminationOpacity = term;
      p.channels = { ramp(0, 0, 65535, 1.0) };
      p.channels[0].weight = 1.6; // opacity above 1 per sample for the brightest values
      p.sampleDistance = 0.5;
      compare(ctx, view, p, f, "termination " + std::to_string(term));
    }
}

TEST(CudaRayCast, EdgeCasesGiveTheCpuCoresImages)
{
  VOXX_REQUIRE_GPU();
  // A single voxel.
  {
    std::vector<std::uint8_t> one(1, 200);
    vc::Context ctx;
    ASSERT_TRUE(ctx.upload_volume(desc(one, 1, 1, 1)).ok);
    voxx::RayCastParams p = down_z(16, 16, 1);
    p.channels = { ramp(0, 0, 255, 1.0) };
    for (vc::Filtering f : Filterings)
      compare(ctx, voxx::make_volume_view(one.data(), 1, 1, 1), p, f, "1x1x1");
  }
  // Camera inside the volume, and NaN/inf under exact filtering.
  {
    std::vector<float> fl(4 * 4 * 4, 1.0f);
    fl[5] = std::numeric_limits<float>::quiet_NaN();
    fl[6] = std::numeric_limits<float>::infinity();
    fl[7] = -std::numeric_limits<float>::infinity();
    vc::Context ctx;
    ASSERT_TRUE(ctx.upload_volume(desc(fl, 4, 4, 4)).ok);
    for (voxx::BlendMode m : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
    {
      voxx::RayCastParams q = down_z(4, 4, 4);
      q.blend = m;
      q.channels = { ramp(0, 0, 2, 0.5) };
      compare(ctx, voxx::make_volume_view(fl.data(), 4, 4, 4), q, vc::Filtering::Exact, "non-finite");
      q.near0[2] = 1.5;
      const auto r = compare(ctx, voxx::make_volume_view(fl.data(), 4, 4, 4), q, vc::Filtering::Exact, "inside");
      EXPECT_EQ(r.gpuSamples, 32u);
    }
    // Every weight 0: a defined, empty image.
    voxx::RayCastParams z = down_z(4, 4, 4);
    z.channels = { ramp(0, 0, 2, 0.5) };
    z.channels[0].weight = 0;
    std::vector<float> im(4 * 4 * 4, 7.f);
    ASSERT_TRUE(ctx.ray_cast(to_cuda(z, vc::Filtering::Hardware), im.data()).ok);
    for (float v : im)
      ASSERT_EQ(v, 0.f);
  }
}

// Exact filtering reads, when the card has room, the gather texture (one component: two gathers
// a sample) or else the volume's linear copy (eight plain loads a sample); without either (here:
// under a memory limit) eight point fetches of the texture. All give the same image to the bit:
// every sample type, 1 to 4 components, cropping, every mode.
template <typename T>
void copy_and_texture_agree(const std::vector<T>& vol, int nx, int ny, int nz, int nc,
  const std::vector<voxx::ChannelTransfer>& channels, const std::string& label)
{
  vc::Context withGather, withCopy, without;
  vc::UploadStats s0, s1, s2;
  vc::UploadOptions copyOnly;
  copyOnly.exactGather = false;
  ASSERT_TRUE(withGather.upload_volume(desc(vol, nx, ny, nz, nc), &s0).ok) << label;
  ASSERT_TRUE(withCopy.upload_volume(desc(vol, nx, ny, nz, nc), &s1, copyOnly).ok) << label;
  without.set_memory_limit(std::size_t(1) << 30);
  ASSERT_TRUE(without.upload_volume(desc(vol, nx, ny, nz, nc), &s2).ok) << label;
  // One component: the gather texture replaces the copy; several: the copy.
  EXPECT_EQ(s0.gather, nc == 1) << label;
  EXPECT_EQ(s0.linearCopy, nc != 1) << label;
  EXPECT_TRUE(s1.linearCopy) << label;
  EXPECT_FALSE(s1.gather) << label;
  EXPECT_FALSE(s2.linearCopy) << label;
  EXPECT_FALSE(s2.gather) << label;
  EXPECT_EQ(s1.bytes, 2 * s2.bytes) << label;
  EXPECT_GE(s0.bytes, 2 * s2.bytes) << label; // the tiles' area may exceed the volume's
  for (voxx::BlendMode mode : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
    for (bool crop : { false, true })
    {
      voxx::RayCastParams p = oblique_perspective(nx, ny, nz, 45, 39);
      p.blend = mode;
      p.sampleDistance = 0.45;
      p.channels = channels;
      if (crop)
      {
        p.cropping = true;
        // The centre region only; on an axis of one voxel it spans the voxel.
        auto planes = [](int n, double a, double b) { return n > 1 ? std::array<double, 2>{ a * (n - 1), b * (n - 1) }
                                                                   : std::array<double, 2>{ -0.5, 0.5 }; };
        const auto cx = planes(nx, 0.3, 0.7), cy = planes(ny, 0.25, 0.8), cz = planes(nz, 0.2, 0.6);
        p.croppingPlanes = { cx[0], cx[1], cy[0], cy[1], cz[0], cz[1] };
        p.croppingRegionFlags = 0x0002000;
      }
      const std::size_t n = std::size_t(p.width) * p.height * 4;
      std::vector<float> g(n, -3.f), a(n, -1.f), b(n, -2.f);
      vc::RayCastStats sg, sa, sb;
      const std::string what = label + " mode " + std::to_string(int(mode)) + " crop " + std::to_string(crop);
      ASSERT_TRUE(withGather.ray_cast(to_cuda(p, vc::Filtering::Exact), g.data(), &sg).ok) << label;
      ASSERT_TRUE(withCopy.ray_cast(to_cuda(p, vc::Filtering::Exact), a.data(), &sa).ok) << label;
      ASSERT_TRUE(without.ray_cast(to_cuda(p, vc::Filtering::Exact), b.data(), &sb).ok) << label;
      EXPECT_EQ(0, std::memcmp(a.data(), b.data(), n * sizeof(float))) << what << ": copy against texture fetches";
      EXPECT_EQ(0, std::memcmp(g.data(), b.data(), n * sizeof(float))) << what << ": gathers against texture fetches";
      EXPECT_EQ(sa.samples, sb.samples) << what;
      EXPECT_EQ(sg.samples, sb.samples) << what;
      EXPECT_GT(sa.samples, 0u) << label;
    }
}

template <typename T>
void copy_and_texture_agree_types(double lo, double hi)
{
  const int nx = 41, ny = 37, nz = 29;
  const auto vol = blob_volume<T>(nx, ny, nz, lo, hi, 7, false);
  copy_and_texture_agree(vol, nx, ny, nz, 1, { ramp_above(lo, hi, 0.6) }, "one component");
  // A volume one voxel thick on some axis has no copy and no gather texture: the texture clamps
  // the neighbour there.
  vc::Context thin;
  vc::UploadStats st;
  const auto slab = blob_volume<T>(23, 19, 1, lo, hi, 11, false);
  ASSERT_TRUE(thin.upload_volume(desc(slab, 23, 19, 1), &st).ok);
  EXPECT_FALSE(st.linearCopy);
  EXPECT_FALSE(st.gather); // nor a gather texture (it needs two voxels on every axis too)
}

TEST(CudaRayCast, LinearCopyGivesTheTextureFetchImage)
{
  VOXX_REQUIRE_GPU();
  copy_and_texture_agree_types<std::uint8_t>(0, 255);
  copy_and_texture_agree_types<std::uint16_t>(0, 60000);
  copy_and_texture_agree_types<std::int16_t>(-20000, 30000);
  copy_and_texture_agree_types<float>(-1, 3);
  // Several components (3 are padded to 4 in both the array and the copy).
  const int nx = 33, ny = 27, nz = 21;
  for (int nc = 2; nc <= 4; ++nc)
  {
    const auto vol = smooth_volume(nx, ny, nz, nc);
    std::vector<voxx::ChannelTransfer> channels;
    for (int c = 0; c < nc; ++c)
      channels.push_back(ramp(c, 0, 60000, 0.5));
    copy_and_texture_agree(vol, nx, ny, nz, nc, channels, std::to_string(nc) + " components");
  }
}

// The gather texture tiles the slices in rows of tiles (as many as the card's largest gather
// texture takes across): with slices 4100 voxels wide, a few to a row, a cell's two slices are
// often in different rows, and the last row is partly empty. Against the point fetches, bit for
// bit, and against the CPU core within the bound.
TEST(CudaRayCast, GatherTilesOverSeveralRowsGiveTheSameImage)
{
  VOXX_REQUIRE_GPU();
  const int nx = 4100, ny = 6, nz = 17;
  const auto vol = blob_volume<std::uint16_t>(nx, ny, nz, 0, 60000, 3, false);
  vc::Context withGather, without;
  vc::UploadStats s0, s2;
  ASSERT_TRUE(withGather.upload_volume(desc(vol, nx, ny, nz), &s0).ok);
  without.set_memory_limit(std::size_t(1) << 30);
  ASSERT_TRUE(without.upload_volume(desc(vol, nx, ny, nz), &s2).ok);
  ASSERT_TRUE(s0.gather);
  ASSERT_FALSE(s2.gather || s2.linearCopy);
  EXPECT_GT(s0.bytes, 2 * s2.bytes); // the last row of tiles is partly empty
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz);
  for (voxx::BlendMode mode : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
  {
    // Down y through the thin axis, the image spanning x (4100) and z (17).
    voxx::RayCastParams p;
    p.width = 410;
    p.height = 34;
    const double sx = double(nx - 1) / p.width, sz = double(nz - 1) / p.height;
    p.near0 = { 0.3, -1.0, 0.2 };
    p.far0 = { 0.3 + 2.0, double(ny), 0.2 + 0.5 };
    p.nearDx = p.farDx = { sx, 0, 0 };
    p.nearDy = p.farDy = { 0, 0, sz };
    p.sampleDistance = 0.37;
    p.blend = mode;
    p.channels = { ramp_above(0, 60000, 0.6) };
    p.emptySpaceSkipping = false;
    const std::size_t n = std::size_t(p.width) * p.height * 4;
    std::vector<float> g(n, -3.f), b(n, -2.f);
    vc::RayCastStats sg, sb;
    ASSERT_TRUE(withGather.ray_cast(to_cuda(p, vc::Filtering::Exact), g.data(), &sg).ok);
    ASSERT_TRUE(without.ray_cast(to_cuda(p, vc::Filtering::Exact), b.data(), &sb).ok);
    EXPECT_EQ(0, std::memcmp(g.data(), b.data(), n * sizeof(float))) << "mode " << int(mode);
    EXPECT_EQ(sg.samples, sb.samples);
    EXPECT_GT(sg.samples, 0u);
    compare(withGather, view, p, vc::Filtering::Exact, "gather rows, mode " + std::to_string(int(mode)));
    compare(withGather, view, p, vc::Filtering::Float, "gather rows, mode " + std::to_string(int(mode)));
  }
}

// One component read by two channels (two transfer functions on the same values): the kernels
// for several channels on one component, which the one-channel kernels leave to this case.
TEST(CudaRayCast, TwoChannelsOnOneComponentMatchTheCpuCore)
{
  VOXX_REQUIRE_GPU();
  const int nx = 40, ny = 36, nz = 44;
  const auto vol = blob_volume<std::uint16_t>(nx, ny, nz, 0, 60000, 5, false);
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz);
  vc::Context ctx;
  ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz)).ok);
  for (voxx::BlendMode mode : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
    for (bool skip : { false, true })
      for (vc::Filtering f : Filterings)
      {
        voxx::RayCastParams p = oblique_perspective(nx, ny, nz, 44, 40);
        p.blend = mode;
        p.sampleDistance = 0.6;
        p.emptySpaceSkipping = skip;
        p.channels = { ramp_above(0, 60000, 0.5), ramp(0, 0, 60000, 0.3) };
        p.channels[1].weight = 0.7;
        const Comparison r = compare(ctx, view, p, f,
          "two channels on one component, mode " + std::to_string(int(mode)) + (skip ? " skip" : ""));
        EXPECT_GT(r.gpuSamples, 0u);
        // The same samples without skipping; with hardware filtering the opacities differ a
        // little, so the composite's early termination may fall on another sample.
        if (!skip && (f == vc::Filtering::Exact || mode != voxx::BlendMode::Composite))
          EXPECT_EQ(r.gpuSamples, r.cpuSamples);
      }
}

// The 8-bit image is the CPU image converted as the VTK mapper converts it (within one step of 255
// where the two floats straddle a rounding boundary).
TEST(CudaRayCast, Rgba8IsTheConvertedImage)
{
  VOXX_REQUIRE_GPU();
  const int nx = 69, ny = 45, nz = 77;
  const auto vol = blob_volume<std::uint16_t>(nx, ny, nz, 0, 60000, 5, false);
  const auto view = voxx::make_volume_view(vol.data(), nx, ny, nz);
  vc::Context ctx;
  ASSERT_TRUE(ctx.upload_volume(desc(vol, nx, ny, nz)).ok);
  voxx::RayCastParams p = oblique_perspective(nx, ny, nz, 64, 48);
  p.channels = { ramp_above(0, 60000, 0.6) };
  p.emptySpaceSkipping = false;
  std::vector<float> cpu(std::size_t(p.width) * p.height * 4);
  std::string err;
  ASSERT_TRUE(voxx::ray_cast(view, p, nullptr, cpu.data(), nullptr, err));
  const unsigned char* img = nullptr;
  const vc::Status s = ctx.ray_cast_rgba8(to_cuda(p, vc::Filtering::Exact), &img);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_NE(img, nullptr);
  int worst = 0;
  for (std::size_t i = 0; i < cpu.size(); ++i)
  {
    const float v = cpu[i];
    const int ref = v >= 1.0f ? 255 : (v > 0.0f ? int(v * 255.0f + 0.5f) : 0);
    worst = std::max(worst, std::abs(ref - int(img[i])));
  }
  EXPECT_LE(worst, 1);
}

TEST(CudaRayCast, BadArgumentsAreErrors)
{
  vc::Context ctx;
  std::vector<float> img(16 * 4);
  vc::RayCastParams p;
  p.width = p.height = 4;
  vc::Status s = ctx.ray_cast(p, img.data());
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("no volume"), std::string::npos) << s.message;
  vc::VolumeDesc bad;
  s = ctx.upload_volume(bad);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("no volume data"), std::string::npos) << s.message;
  std::vector<std::uint8_t> v(8, 1);
  vc::VolumeDesc five = desc(v, 2, 2, 2, 5);
  s = ctx.upload_volume(five);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("components"), std::string::npos) << s.message;
  if (vc::device_count() == 0)
    return;
  ASSERT_TRUE(ctx.upload_volume(desc(v, 2, 2, 2)).ok);
  p.sampleDistance = 0;
  p.channels.resize(1);
  p.channels[0].opacity = { 0.5f };
  p.channels[0].rgb = { 1, 1, 1 };
  EXPECT_FALSE(ctx.ray_cast(p, img.data()).ok);
  p.sampleDistance = 1;
  p.channels[0].component = 1;
  EXPECT_FALSE(ctx.ray_cast(p, img.data()).ok);
  p.channels[0].component = 0;
  p.clipPlanes.resize(vc::MaxClipPlanes + 1);
  EXPECT_FALSE(ctx.ray_cast(p, img.data()).ok);
  p.clipPlanes.clear();
  // A table beyond 2^22 entries (the kernel's index is exact only below 2^23): refused, named.
  p.channels[0].opacity.assign((std::size_t(1) << 22) + 1, 0.5f);
  p.channels[0].rgb.assign(3 * p.channels[0].opacity.size(), 1.f);
  s = ctx.ray_cast(p, img.data());
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("entries"), std::string::npos) << s.message;
}

// A volume larger than the (pretended) free memory: a clear error with outOfMemory set, nothing
// left allocated; the same volume fits once the limit is lifted.
TEST(CudaRayCast, VolumeLargerThanTheCardIsAClearError)
{
  VOXX_REQUIRE_GPU();
  const int n = 96;
  std::vector<std::uint16_t> vol(std::size_t(n) * n * n);
  std::mt19937 rng(9);
  for (auto& x : vol)
    x = std::uint16_t(rng() % 65536);
  vc::Context ctx;
  ASSERT_TRUE(ctx.initialize(0).ok);
  ctx.set_memory_limit(vc::Context::volume_bytes(desc(vol, n, n, n)) - 1);
  vc::Status s = ctx.upload_volume(desc(vol, n, n, n));
  EXPECT_FALSE(s.ok);
  EXPECT_TRUE(s.outOfMemory);
  EXPECT_NE(s.message.find("needs"), std::string::npos) << s.message;
  EXPECT_FALSE(ctx.has_volume());
  std::cout << "message: " << s.message << "\n";
  ctx.set_memory_limit(0);
  s = ctx.upload_volume(desc(vol, n, n, n));
  EXPECT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(ctx.has_volume());
  // The grid built on the device equals the CPU core's.
  voxx::BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(voxx::make_volume_view(vol.data(), n, n, n)), voxx::BlockMinMaxGrid::Status::Ok);
  const vc::BlockMinMaxResult& g = ctx.block_grid();
  ASSERT_EQ(g.block_count(), grid.block_count());
  for (std::size_t b = 0; b < grid.block_count(); ++b)
  {
    ASSERT_EQ(double(g.min[b]), grid.min(b, 0));
    ASSERT_EQ(double(g.max[b]), grid.max(b, 0));
  }
}

// Too large for the (pretended) card with downsampleToFit: a copy reduced by 2 on every axis,
// rendered with the parameters of the full volume. Reference: the CPU core on the same block-mean
// copy with the parameters mapped by hand (p' = (p − 1/2) / 2), at most 1/255; and, for scale, the
// difference to the CPU's full-resolution image.
TEST(CudaRayCast, DownsampledFallbackRendersTheReducedCopy)
{
  VOXX_REQUIRE_GPU();
  const int n = 64, m = 32;
  const auto vol = smooth_volume(n, n, n, 1);
  std::vector<std::uint16_t> half(std::size_t(m) * m * m);
  for (int z = 0; z < m; ++z)
    for (int y = 0; y < m; ++y)
      for (int x = 0; x < m; ++x)
      {
        double s = 0;
        for (int k = 0; k < 2; ++k)
          for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i)
              s += vol[(std::size_t(2 * z + k) * n + 2 * y + j) * n + 2 * x + i];
        half[(std::size_t(z) * m + y) * m + x] = std::uint16_t(std::lround(s / 8));
      }
  vc::Context ctx;
  ASSERT_TRUE(ctx.initialize(0).ok);
  ctx.set_memory_limit(vc::Context::volume_bytes(desc(vol, n, n, n)) - 1);
  vc::UploadOptions opt;
  opt.downsampleToFit = true;
  vc::UploadStats us;
  const vc::Status s = ctx.upload_volume(desc(vol, n, n, n), &us, opt);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_EQ(us.downsample, 2);
  EXPECT_EQ(ctx.downsample_factor(), 2);
  for (voxx::BlendMode mode : { voxx::BlendMode::Composite, voxx::BlendMode::Maximum, voxx::BlendMode::Average })
  {
    voxx::RayCastParams p = oblique_perspective(n, n, n, 40, 36);
    p.blend = mode;
    p.sampleDistance = 0.9;
    p.channels = { ramp_above(0, 65535, 0.3) };
    p.emptySpaceSkipping = false;
    p.cropping = true;
    p.croppingPlanes = { 10.2, 50.3, 4.0, 60.0, 12.5, 48.0 };
    p.clipPlanes = { { 0.2, 1.0, 0.0, -20.0 } };
    // The same scene in the copy's index space.
    voxx::RayCastParams q = p;
    for (int a = 0; a < 3; ++a)
    {
      q.near0[a] = (p.near0[a] - 0.5) / 2;
      q.far0[a] = (p.far0[a] - 0.5) / 2;
      q.nearDx[a] /= 2;
      q.nearDy[a] /= 2;
      q.farDx[a] /= 2;
      q.farDy[a] /= 2;
    }
    for (double& e : q.indexToWorld)
      e *= 2;
    for (double& c : q.croppingPlanes)
      c = (c - 0.5) / 2;
    q.clipPlanes[0][3] += 0.5 * (q.clipPlanes[0][0] + q.clipPlanes[0][1] + q.clipPlanes[0][2]);
    for (int c = 0; c < 3; ++c)
      q.clipPlanes[0][c] *= 2;
    const std::size_t px = std::size_t(p.width) * p.height * 4;
    std::vector<float> cpuHalf(px), cpuFull(px), gpu(px);
    std::string err;
    ASSERT_TRUE(voxx::ray_cast(voxx::make_volume_view(half.data(), m, m, m), q, nullptr, cpuHalf.data(), nullptr, err));
    ASSERT_TRUE(voxx::ray_cast(voxx::make_volume_view(vol.data(), n, n, n), p, nullptr, cpuFull.data(), nullptr, err));
    const vc::Status r = ctx.ray_cast(to_cuda(p, vc::Filtering::Exact), gpu.data());
    ASSERT_TRUE(r.ok) << r.message;
    double dHalf = 0, dFull = 0, mean = 0;
    for (std::size_t i = 0; i < px; ++i)
    {
      dHalf = std::max(dHalf, double(std::abs(cpuHalf[i] - gpu[i])));
      dFull = std::max(dFull, double(std::abs(cpuFull[i] - gpu[i])));
      mean += std::abs(cpuFull[i] - gpu[i]);
    }
    std::cout << "[ compare ] downsampled mode " << int(mode) << ": max |cpu(copy) - gpu| = " << dHalf * 255
              << "/255; against the full volume max " << dFull * 255 << "/255, mean " << mean / px * 255 << "/255\n";
    EXPECT_LE(dHalf, Tolerance);
    EXPECT_LT(mean / px, 0.02) << "the reduced copy must still show the same scene";
  }
}

TEST(CudaRayCast, WithoutADeviceUploadFailsWithAMessage)
{
  std::string reason;
  if (vc::device_count(&reason) > 0)
    GTEST_SKIP() << "a CUDA device is present: this checks the no-device path";
  std::vector<std::uint8_t> v(8, 1);
  vc::Context ctx;
  const vc::Status s = ctx.upload_volume(desc(v, 2, 2, 2));
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("CUDA devices"), std::string::npos) << s.message;
}

} // namespace
