// The CPU ray caster against independent references: brute-force column maximum, mean and
// front-to-back composite of the same samples; an analytic slab under perspective; invariance
// of the image under empty-space skipping and thread count; edge cases.
#include "ChessboardDistance.h"
#include "RayCaster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <iostream>
#include <random>
#include <type_traits>

using namespace voxx;

namespace
{
// A ramp table over [lo, hi]: colour (c, 1 - c, 0.5) and opacity `opScale` * c, c = position.
ChannelTransfer ramp(int component, double lo, double hi, double opScale, int n = 256)
{
  ChannelTransfer t;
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

int entry(const ChannelTransfer& t, double v)
{
  const int n = int(t.opacity.size());
  double x = (v - t.rangeMin) / (t.rangeMax - t.rangeMin) * (n - 1) + 0.5;
  return std::clamp(int(std::floor(x)), 0, n - 1);
}

// Looking down +z, pixel (x, y) on voxel column (x, y).
RayCastParams down_z(int nx, int ny, int nz)
{
  RayCastParams p;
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

std::vector<uint8_t> random_volume(int nx, int ny, int nz, int nc, unsigned seed, double sparse = 0)
{
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(0, 255);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<uint8_t> v(std::size_t(nx) * ny * nz * nc);
  for (auto& x : v)
    x = u(rng) < sparse ? 0 : uint8_t(d(rng));
  return v;
}

float* px(std::vector<float>& img, int W, int x, int y)
{
  return &img[(std::size_t(y) * W + x) * 4];
}
} // namespace

// Rays along +x, +y or +z with one ray per voxel column: pixel (u, v) is the column at
// (u, v) of the two other axes, in order (y, z), (x, z), (x, y).
RayCastParams along_axis(int axis, const int n[3])
{
  const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
  RayCastParams p;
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

TEST(RayCaster, AxisAlignedMaximumMeanCompositeEqualBruteForce)
{
  const int nx = 9, ny = 7, nz = 13, nc = 2;
  const int n[3] = { nx, ny, nz };
  auto vol = random_volume(nx, ny, nz, nc, 1);
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz, nc);
  for (int axis = 0; axis < 3; ++axis)
  for (BlendMode mode : { BlendMode::Maximum, BlendMode::Average, BlendMode::Composite })
    for (Interpolation interp : { Interpolation::Linear, Interpolation::Nearest })
    {
      SCOPED_TRACE(100 * axis + int(mode) * 10 + int(interp));
      RayCastParams p = along_axis(axis, n);
      const int W = p.width, H = p.height, D = n[axis];
      p.blend = mode;
      p.interpolation = interp;
      p.earlyTerminationOpacity = 1.0;
      p.channels = { ramp(0, 0, 255, 0.6), ramp(1, 0, 255, 0.3) };
      p.channels[1].weight = 0.5;
      p.channels[0].opacityUnitDistance = 2.0;
      std::vector<float> img(std::size_t(W) * H * 4);
      std::string err;
      RayCastStats st;
      ASSERT_TRUE(ray_cast(view, p, nullptr, img.data(), &st, err)) << err;
      EXPECT_EQ(st.rays, std::uint64_t(W * H));
      EXPECT_EQ(st.samples, std::uint64_t(nx * ny * nz)) << "one sample per voxel centre";
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
        {
          double ref[4] = { 0, 0, 0, 0 };
          // Voxel s along the ray of pixel (x, y).
          auto val = [&](int s, int c) {
            int ijk[3];
            ijk[axis] = s;
            ijk[axis == 0 ? 1 : 0] = x;
            ijk[axis == 2 ? 1 : 2] = y;
            return double(vol[((std::size_t(ijk[2]) * ny + ijk[1]) * nx + ijk[0]) * nc + c]);
          };
          const int nz = D; // the column length, for the references below
          if (mode == BlendMode::Composite)
          {
            double A = 0;
            for (int z = 0; z < nz; ++z)
            {
              double a = 0, col[3] = { 0, 0, 0 };
              for (int c = 0; c < nc; ++c)
              {
                const auto& t = p.channels[c];
                const int e = entry(t, val(z, c));
                const double op = (1 - std::pow(1 - double(t.opacity[e]), 1.0 / t.opacityUnitDistance)) * t.weight;
                a += op;
                for (int k = 0; k < 3; ++k)
                  col[k] += op * t.rgb[3 * e + k];
              }
              if (a > 1)
              {
                for (double& cc : col)
                  cc /= a;
                a = 1;
              }
              for (int k = 0; k < 3; ++k)
                ref[k] += (1 - A) * col[k];
              A += (1 - A) * a;
            }
            ref[3] = A;
          }
          else
          {
            double a = 0, col[3] = { 0, 0, 0 };
            for (int c = 0; c < nc; ++c)
            {
              double v = mode == BlendMode::Maximum ? -1e300 : 0;
              for (int z = 0; z < nz; ++z)
                v = mode == BlendMode::Maximum ? std::max(v, val(z, c)) : v + val(z, c);
              if (mode == BlendMode::Average)
                v /= nz;
              const auto& t = p.channels[c];
              const int e = entry(t, v);
              const double op = t.opacity[e] * t.weight;
              a += op;
              for (int k = 0; k < 3; ++k)
                col[k] += op * t.rgb[3 * e + k];
            }
            if (a > 1)
            {
              for (double& cc : col)
                cc /= a;
              a = 1;
            }
            ref[0] = col[0];
            ref[1] = col[1];
            ref[2] = col[2];
            ref[3] = a;
          }
          const float* got = px(img, W, x, y);
          for (int k = 0; k < 4; ++k)
            ASSERT_NEAR(got[k], ref[k], 0.5 / 255) << "pixel " << x << "," << y << " channel " << k;
        }
    }
}

// Anisotropic spacing: with z spacing 2.5 and a world sample distance of 2.5, samples still sit
// on voxel centres and the opacity correction uses the world step.
TEST(RayCaster, AnisotropicStepIsInWorldUnits)
{
  const int nx = 4, ny = 3, nz = 10;
  std::vector<uint8_t> vol(std::size_t(nx) * ny * nz, 128);
  RayCastParams p = down_z(nx, ny, nz);
  p.indexToWorld = { 1, 0, 0, 0, 1, 0, 0, 0, 2.5 };
  p.sampleDistance = 2.5;
  p.channels = { ramp(0, 0, 255, 0.2) };
  p.earlyTerminationOpacity = 1.0;
  std::vector<float> img(std::size_t(nx) * ny * 4);
  std::string err;
  RayCastStats st;
  ASSERT_TRUE(ray_cast(make_volume_view(vol.data(), nx, ny, nz), p, nullptr, img.data(), &st, err)) << err;
  EXPECT_EQ(st.samples, std::uint64_t(nx * ny * nz));
  const double a = p.channels[0].opacity[entry(p.channels[0], 128)];
  const double step = 1 - std::pow(1 - a, 2.5); // unit distance 1, world step 2.5
  const double alpha = 1 - std::pow(1 - step, nz);
  EXPECT_NEAR(img[3], alpha, 1e-5);
  // Half the world distance: twice the samples, the same total opacity (the correction).
  p.sampleDistance = 1.25;
  ASSERT_TRUE(ray_cast(make_volume_view(vol.data(), nx, ny, nz), p, nullptr, img.data(), &st, err));
  EXPECT_EQ(st.samples, std::uint64_t(nx * ny * (2 * nz - 1)));
  const double step2 = 1 - std::pow(1 - a, 1.25);
  EXPECT_NEAR(img[3], 1 - std::pow(1 - step2, 2 * nz - 1), 1e-5);
}

// Perspective through a constant volume: the exact opacity is 1 - (1 - a)^(L / u) for the chord
// length L. The discrete sum misses at most one step of the chord, so the error falls about
// linearly with the sample distance (first order), and it must.
TEST(RayCaster, PerspectiveErrorFallsWithSampleDistance)
{
  const int n = 24;
  std::vector<uint8_t> vol(std::size_t(n) * n * n, 200);
  RayCastParams p;
  p.width = p.height = 32;
  // Eye at (11.5, 11.5, -30); near plane z = -20 covering the volume's face and more.
  const double ez = -30, nzp = -20, fzp = 60;
  const double half = 0.45; // half-width of the near plane per unit of distance from the eye
  auto plane = [&](double z, std::array<double, 3>& o, std::array<double, 3>& dx, std::array<double, 3>& dy) {
    const double w = 2 * half * (z - ez);
    o = { 11.5 - w / 2, 11.5 - w / 2, z };
    dx = { w / p.width, 0, 0 };
    dy = { 0, w / p.height, 0 };
  };
  plane(nzp, p.near0, p.nearDx, p.nearDy);
  plane(fzp, p.far0, p.farDx, p.farDy);
  ChannelTransfer t = ramp(0, 0, 255, 0.1);
  p.channels = { t };
  p.earlyTerminationOpacity = 1.0;
  const double a = t.opacity[entry(t, 200)];
  std::vector<double> errors;
  for (double sd : { 1.0, 0.5, 0.25, 0.125 })
  {
    p.sampleDistance = sd;
    std::vector<float> img(32 * 32 * 4);
    std::string err;
    ASSERT_TRUE(ray_cast(make_volume_view(vol.data(), n, n, n), p, nullptr, img.data(), nullptr, err));
    double sum = 0;
    int count = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x)
      {
        // Exact chord of this pixel's ray through the box [0, n-1]^3.
        std::array<double, 3> o, d;
        for (int k = 0; k < 3; ++k)
        {
          o[k] = p.near0[k] + (x + 0.5) * p.nearDx[k] + (y + 0.5) * p.nearDy[k];
          d[k] = p.far0[k] + (x + 0.5) * p.farDx[k] + (y + 0.5) * p.farDy[k] - o[k];
        }
        double t0 = 0, t1 = 1;
        for (int k = 0; k < 3; ++k)
        {
          double ta = (0 - o[k]) / d[k], tb = (n - 1 - o[k]) / d[k];
          if (ta > tb)
            std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
        }
        if (t1 <= t0)
          continue;
        const double L = (t1 - t0) * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        const double exact = 1 - std::pow(1 - a, L);
        sum += std::abs(img[(std::size_t(y) * 32 + x) * 4 + 3] - exact);
        ++count;
      }
    ASSERT_GT(count, 100);
    errors.push_back(sum / count);
  }
  for (std::size_t i = 0; i < errors.size(); ++i)
    std::cout << "sample distance " << (1.0 / (1 << i)) << ": mean |alpha error| " << errors[i] << "\n";
  // Every halving lowers the error, and the least-squares order (slope of log error against
  // log sample distance) is first order.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const int m = int(errors.size());
  for (int i = 0; i < m; ++i)
  {
    if (i > 0)
      EXPECT_LT(errors[i], errors[i - 1]);
    const double lx = std::log(1.0 / (1 << i)), ly = std::log(errors[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double order = (m * sxy - sx * sy) / (m * sxx - sx * sx);
  std::cout << "observed order " << order << "\n";
  EXPECT_GT(order, 0.75);
  EXPECT_LT(order, 1.3);
  EXPECT_LT(errors.back(), 3e-3);
}

TEST(RayCaster, SkippingAndThreadsDoNotChangeTheImage)
{
  const int nx = 40, ny = 36, nz = 44;
  // Sparse: a few bright blobs in zeros.
  std::vector<uint16_t> vol(std::size_t(nx) * ny * nz, 0);
  std::mt19937 rng(3);
  for (int b = 0; b < 6; ++b)
  {
    const int cx = 5 + rng() % 30, cy = 5 + rng() % 26, cz = 5 + rng() % 34;
    for (int z = cz - 3; z <= cz + 3; ++z)
      for (int y = cy - 3; y <= cy + 3; ++y)
        for (int x = cx - 3; x <= cx + 3; ++x)
          vol[(std::size_t(z) * ny + y) * nx + x] = uint16_t(1000 + rng() % 3000);
  }
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
  for (BlendMode mode : { BlendMode::Composite, BlendMode::Maximum, BlendMode::Average })
  {
    SCOPED_TRACE(int(mode));
    RayCastParams p;
    p.width = 48;
    p.height = 40;
    // An oblique parallel view.
    p.near0 = { -10, -8, -20 };
    p.nearDx = { 1.2, 0.1, 0 };
    p.nearDy = { 0.05, 1.1, 0.1 };
    p.far0 = { -2, 2, 70 };
    p.farDx = p.nearDx;
    p.farDy = p.nearDy;
    p.blend = mode;
    ChannelTransfer t = ramp(0, 0, 4000, 0.5);
    for (int i = 0; i < 40; ++i)
      t.opacity[i] = 0; // low values invisible: the zeros are empty space
    p.channels = { t };
    p.sampleDistance = 0.7;
    std::vector<float> ref(std::size_t(p.width) * p.height * 4), img(ref.size());
    std::string err;
    RayCastStats s0, s1;
    p.threads = 1;
    p.emptySpaceSkipping = false;
    ASSERT_TRUE(ray_cast(view, p, &grid, ref.data(), &s0, err)) << err;
    p.threads = 2;
    p.emptySpaceSkipping = true;
    ASSERT_TRUE(ray_cast(view, p, &grid, img.data(), &s1, err)) << err;
    EXPECT_EQ(s1.threads, 2);
    for (std::size_t i = 0; i < img.size(); ++i)
      ASSERT_FLOAT_EQ(img[i], ref[i]) << i;
    if (mode != BlendMode::Average)
    {
      EXPECT_LT(s1.samples, s0.samples / 2) << "skipping should save most samples on sparse data";
      EXPECT_GT(s1.samplesSkipped, 0u);
    }
    else
    {
      // The mean may pass over the blocks of zeros (where few blocks hold anything else, see
      // MeanPassesOverBlocksOfZerosBitExact), counting their samples; none is lost.
      EXPECT_LE(s1.samples, s0.samples);
      EXPECT_EQ(s1.samples + s1.samplesSkipped, s0.samples);
    }
  }
}

TEST(RayCaster, CroppingClippingDepthAndWeights)
{
  const int nx = 8, ny = 8, nz = 8;
  std::vector<uint8_t> vol(std::size_t(nx) * ny * nz * 2, 255);
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz, 2);
  RayCastParams p = down_z(nx, ny, nz);
  p.blend = BlendMode::Maximum;
  p.channels = { ramp(0, 0, 255, 1.0), ramp(1, 0, 255, 1.0) };
  std::vector<float> img(std::size_t(nx) * ny * 4);
  std::string err;
  RayCastStats st;
  // Cropping: keep only the centre region x in [2, 5] (all y, z): flags of regions with rx = 1.
  p.cropping = true;
  p.croppingPlanes = { 2, 5, -1, 100, -1, 100 };
  p.croppingRegionFlags = 0;
  for (int rz = 0; rz < 3; ++rz)
    for (int ry = 0; ry < 3; ++ry)
      p.croppingRegionFlags |= 1 << (1 + 3 * ry + 9 * rz);
  ASSERT_TRUE(ray_cast(view, p, nullptr, img.data(), &st, err));
  for (int x = 0; x < nx; ++x)
    EXPECT_EQ(px(img, nx, x, 3)[3] > 0, x >= 2 && x <= 5) << x;
  p.cropping = false;
  // Clipping: keep y >= 4.
  p.clipPlanes = { { 0, 1, 0, -4 } };
  ASSERT_TRUE(ray_cast(view, p, nullptr, img.data(), &st, err));
  for (int y = 0; y < ny; ++y)
    EXPECT_EQ(px(img, nx, 2, y)[3] > 0, y >= 4) << y;
  p.clipPlanes.clear();
  // Depth: a limit in front of the volume hides it; one inside shortens the ray.
  std::vector<float> limit(std::size_t(nx) * ny, 1.0f);
  limit[0] = 0.05f; // t of z = -0.55: before the volume
  p.tLimit = limit.data();
  p.blend = BlendMode::Average;
  ASSERT_TRUE(ray_cast(view, p, nullptr, img.data(), &st, err));
  EXPECT_EQ(px(img, nx, 0, 0)[3], 0.f);
  EXPECT_GT(px(img, nx, 1, 0)[3], 0.f);
  p.tLimit = nullptr;
  // Weight 0: that channel is never sampled.
  p.channels[1].weight = 0;
  ASSERT_TRUE(ray_cast(view, p, nullptr, img.data(), &st, err));
  EXPECT_EQ(st.samples, std::uint64_t(nx * ny * nz));
  const float withOne = px(img, nx, 1, 1)[0];
  p.channels[1].weight = 1;
  p.channels[0].weight = 0;
  for (int i = 0; i < 256; ++i) // channel 1 is blue: the colour tells which channel was drawn
  {
    p.channels[1].rgb[3 * i] = 0;
    p.channels[1].rgb[3 * i + 1] = 0;
    p.channels[1].rgb[3 * i + 2] = 1;
  }
  ASSERT_TRUE(ray_cast(view, p, nullptr, img.data(), &st, err));
  EXPECT_NE(px(img, nx, 1, 1)[0], withOne);
}

TEST(RayCaster, EdgeCasesGiveDefinedImages)
{
  std::string err;
  std::vector<float> img(16 * 16 * 4, -1.f);
  // 1×1×1 volume: a zero-size box; nothing or one sample, never garbage.
  uint8_t one = 200;
  RayCastParams p = down_z(16, 16, 1);
  p.channels = { ramp(0, 0, 255, 1.0) };
  ASSERT_TRUE(ray_cast(make_volume_view(&one, 1, 1, 1), p, nullptr, img.data(), nullptr, err)) << err;
  for (float v : img)
    ASSERT_TRUE(v >= 0.f && v <= 1.f);
  // NaN and infinities.
  std::vector<float> f(4 * 4 * 4, 1.0f);
  f[5] = std::numeric_limits<float>::quiet_NaN();
  f[6] = std::numeric_limits<float>::infinity();
  f[7] = -std::numeric_limits<float>::infinity();
  for (BlendMode m : { BlendMode::Composite, BlendMode::Maximum, BlendMode::Average })
  {
    RayCastParams q = down_z(4, 4, 4);
    q.blend = m;
    q.channels = { ramp(0, 0, 2, 0.5) };
    std::vector<float> im(4 * 4 * 4);
    ASSERT_TRUE(ray_cast(make_volume_view(f.data(), 4, 4, 4), q, nullptr, im.data(), nullptr, err));
    for (float v : im)
      ASSERT_TRUE(std::isfinite(v) && v >= 0.f && v <= 1.f) << int(m);
  }
  // All-zero opacity: an empty image.
  RayCastParams z = down_z(4, 4, 4);
  z.channels = { ramp(0, 0, 2, 0.0) };
  std::vector<float> im(4 * 4 * 4, 7.f);
  ASSERT_TRUE(ray_cast(make_volume_view(f.data(), 4, 4, 4), z, nullptr, im.data(), nullptr, err));
  for (float v : im)
    ASSERT_EQ(v, 0.f);
  // Camera inside the volume: rays start at the near plane.
  RayCastParams in = down_z(4, 4, 4);
  in.near0[2] = 1.5;
  in.channels = { ramp(0, 0, 2, 0.5) };
  RayCastStats st;
  ASSERT_TRUE(ray_cast(make_volume_view(f.data(), 4, 4, 4), in, nullptr, im.data(), &st, err));
  EXPECT_EQ(st.samples, 16u * 2u); // z = 1.5, 2.5 (3.5 is past the last voxel)
  // Bad arguments are errors, not crashes.
  RayCastParams bad = down_z(4, 4, 4);
  bad.channels = { ramp(0, 0, 2, 0.5) };
  bad.sampleDistance = 0;
  EXPECT_FALSE(ray_cast(make_volume_view(f.data(), 4, 4, 4), bad, nullptr, im.data(), nullptr, err));
  bad.sampleDistance = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(ray_cast(make_volume_view(f.data(), 4, 4, 4), bad, nullptr, im.data(), nullptr, err));
  bad.sampleDistance = 1e9; // huge: one sample per ray
  EXPECT_TRUE(ray_cast(make_volume_view(f.data(), 4, 4, 4), bad, nullptr, im.data(), &st, err));
  EXPECT_EQ(st.samples, 16u);
  bad.channels[0].component = 3;
  EXPECT_FALSE(ray_cast(make_volume_view(f.data(), 4, 4, 4), bad, nullptr, im.data(), nullptr, err));
}

// ---- the fast kernel (one component, one channel, trilinear, no cropping) ----------------------

namespace
{
// An oblique perspective view of an n³-ish volume, every pixel's ray crossing it at its own
// angle (so that samples fall everywhere inside the cells).
RayCastParams oblique_perspective(int nx, int ny, int nz, int W, int H)
{
  RayCastParams p;
  p.width = W;
  p.height = H;
  // Near plane just in front of the volume, far plane behind it, larger and sheared: diverging
  // rays, none parallel to an axis or to another.
  p.near0 = { -0.1 * nx, -0.1 * ny, -10.0 };
  p.nearDx = { 1.2 * nx / W, 0.05 * ny / W, 0 };
  p.nearDy = { 0.03 * nx / H, 1.2 * ny / H, 0.1 * nz / H };
  p.far0 = { -0.5 * nx, -0.3 * ny, nz + 10.0 };
  p.farDx = { 1.6 * nx / W, 0.1 * ny / W, 0.05 * nz / W };
  p.farDy = { 0.1 * nx / H, 1.5 * ny / H, 0 };
  return p;
}

// Blobs (values well inside the visible range) over a background below the first visible value,
// in the type T; float volumes also get NaN and infinities.
template <typename T>
std::vector<T> blob_volume(int nx, int ny, int nz, double lo, double hi, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<T> v(std::size_t(nx) * ny * nz);
  for (auto& x : v)
    x = T(lo + 0.1 * (hi - lo) * u(rng)); // background: below the threshold of `ramp_above`
  for (int b = 0; b < 3; ++b)
  {
    const int cx = int(u(rng) * nx), cy = int(u(rng) * ny), cz = int(u(rng) * nz);
    for (int z = std::max(0, cz - 4); z <= std::min(nz - 1, cz + 4); ++z)
      for (int y = std::max(0, cy - 4); y <= std::min(ny - 1, cy + 4); ++y)
        for (int x = std::max(0, cx - 4); x <= std::min(nx - 1, cx + 4); ++x)
          v[(std::size_t(z) * ny + y) * nx + x] = T(lo + (0.3 + 0.7 * u(rng)) * (hi - lo));
  }
  if (std::is_floating_point<T>::value)
  {
    v[v.size() / 3] = T(std::numeric_limits<float>::quiet_NaN());
    v[v.size() / 2] = T(std::numeric_limits<float>::infinity());
    v[v.size() / 2 + 7] = T(-std::numeric_limits<float>::infinity());
  }
  return v;
}

// A ramp over [lo, hi] transparent over its first 20 %.
ChannelTransfer ramp_above(double lo, double hi, double opScale)
{
  ChannelTransfer t = ramp(0, lo, hi, opScale);
  for (std::size_t i = 0; i < t.opacity.size() / 5; ++i)
    t.opacity[i] = 0;
  return t;
}

template <typename T>
void check_fast_kernel_invariance(double lo, double hi)
{
  const int nx = 69, ny = 45, nz = 77; // not multiples of the block size; wide empty regions
  const auto vol = blob_volume<T>(nx, ny, nz, lo, hi, 11);
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
  // The fourth variant: the average over a range (AverageIPScalarRange), which skips blocks
  // holding no value in it. The fifth: the maximum with every value but the lowest visible, so
  // that no block is empty and only the running maximum lets blocks be passed over.
  for (int variant = 0; variant < 5; ++variant)
    for (double sd : { 1.0, 0.37 })
      for (double term : { 0.99, 1.0 })
      {
        const BlendMode mode = variant == 0 ? BlendMode::Composite
          : (variant == 1 || variant == 4) ? BlendMode::Maximum
                                            : BlendMode::Average;
        SCOPED_TRACE(std::to_string(variant) + " sd " + std::to_string(sd) + " term " + std::to_string(term));
        RayCastParams p = oblique_perspective(nx, ny, nz, 53, 47);
        p.blend = mode;
        if (variant == 3)
          p.averageRange = { lo + 0.3 * (hi - lo), hi };
        p.sampleDistance = sd;
        p.earlyTerminationOpacity = term;
        p.channels = { variant == 4 ? ramp(0, lo, hi, 1.0) : ramp_above(lo, hi, mode == BlendMode::Composite ? 0.6 : 1.0) };
        const std::size_t n = std::size_t(p.width) * p.height * 4;
        std::vector<float> ref(n), img(n);
        std::string err;
        RayCastStats s0, s1;
        // Reference: portable kernel, one thread, no skipping.
        p.simd = false;
        p.threads = 1;
        p.emptySpaceSkipping = false;
        ASSERT_TRUE(ray_cast(view, p, &grid, ref.data(), &s0, err)) << err;
        EXPECT_GT(s0.rays, std::uint64_t(p.width * p.height / 2));
        // simd 0: portable; 1, 2: AVX2 reading with gathers or loads; 3, 4: the same on AVX-512
        // where it applies (the mean without skipping). Each falls back to AVX2 or the portable
        // kernel where the CPU lacks it.
        for (int simd : { 0, 1, 2, 3, 4 })
          for (bool skip : { false, true })
          {
            p.simd = simd > 0;
            p.avx512 = simd >= 3;
            p.gathers = simd % 2 ? RayCastParams::Gathers::Instructions : RayCastParams::Gathers::Loads;
            p.emptySpaceSkipping = skip;
            p.threads = 3;
            ASSERT_TRUE(ray_cast(view, p, &grid, img.data(), &s1, err)) << err;
            EXPECT_EQ(std::memcmp(img.data(), ref.data(), n * sizeof(float)), 0)
              << "simd " << simd << " (" << s1.kernel << ") skip " << skip
              << ": the image must be bit for bit the same";
            if (skip && variant != 2)
              EXPECT_GT(s1.samplesSkipped, 0u);
            if (!skip)
              EXPECT_EQ(s1.samples, s0.samples);
          }
      }
}
} // namespace

// The AVX2 kernel (where the CPU has it) and the portable one, with and without empty-space
// skipping and with 1 or 3 threads, give the same image bit for bit, for every sample type the
// fast kernel reads, every blend mode, with and without early termination.
TEST(RayCaster, FastKernelSimdSkippingAndThreadsBitExact)
{
  check_fast_kernel_invariance<std::uint8_t>(0, 255);
  check_fast_kernel_invariance<std::int8_t>(-128, 127);
  check_fast_kernel_invariance<std::uint16_t>(0, 60000);
  check_fast_kernel_invariance<std::int16_t>(-1000, 3000);
  check_fast_kernel_invariance<float>(-2, 5);
}

// The mean and the composite on AVX-512 march two rays a register (the composite giving a half
// whose ray ends to the next ray); rays of every length (none, one chunk, a chunk and a bit,
// long), in groups of every size (images of odd widths), NaN and infinite samples, with and
// without a range (mean), with early termination at several opacities and none (composite):
// the same image bit for bit as the AVX2 kernel and the portable one, and the same sample and
// termination counts. Skipped where the CPU lacks AVX-512 (the invariance test above then runs
// the same rays on AVX2).
TEST(RayCaster, Avx512MeanAndCompositeEqualAvx2AndPortable)
{
  RayCastParams probe;
  {
    std::vector<float> one(8 * 8 * 8, 1.f), img(4 * 4 * 4);
    probe = oblique_perspective(8, 8, 8, 4, 4);
    probe.blend = BlendMode::Average;
    probe.gathers = RayCastParams::Gathers::Instructions;
    probe.channels = { ramp_above(0, 1, 1.0) };
    RayCastStats st;
    std::string err;
    ASSERT_TRUE(ray_cast(make_volume_view(one.data(), 8, 8, 8), probe, nullptr, img.data(), &st, err)) << err;
    if (std::strcmp(st.kernel, "avx512") != 0)
      GTEST_SKIP() << "this CPU (or build) has no AVX-512 kernel; the mean ran on " << st.kernel;
  }
  std::mt19937 rng(41);
  for (int dims : { 2, 3, 9, 17, 40 })
  {
    const int nx = dims, ny = dims + 1, nz = 2 * dims + 3;
    std::vector<float> vol(std::size_t(nx) * ny * nz);
    for (float& v : vol)
      v = std::uniform_real_distribution<float>(-3, 7)(rng);
    vol[vol.size() / 3] = std::numeric_limits<float>::quiet_NaN();
    vol[vol.size() / 2] = std::numeric_limits<float>::infinity();
    vol[vol.size() / 2 + 5] = -std::numeric_limits<float>::infinity();
    const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
    for (int width : { 1, 3, 5, 7, 33 })
      for (int variant = 0; variant < 5; ++variant)
        for (double sd : { 1.0, 0.23 })
        {
          // 0, 1: the mean without and with a range; 2-4: composite, terminating at 0.99, at 0.5,
          // never.
          const bool composite = variant >= 2;
          SCOPED_TRACE(std::to_string(dims) + " w " + std::to_string(width) + " variant " + std::to_string(variant) +
            " sd " + std::to_string(sd));
          RayCastParams p = oblique_perspective(nx, ny, nz, width, width + 2);
          p.blend = composite ? BlendMode::Composite : BlendMode::Average;
          p.sampleDistance = sd;
          p.emptySpaceSkipping = false;
          if (variant == 1)
            p.averageRange = { -1.0, 4.0 };
          p.earlyTerminationOpacity = variant == 3 ? 0.5 : (variant == 4 ? 1.0 : 0.99);
          // Composite: values below 0 invisible (chunks of no opacity take the shortcuts), the
          // rest up to 0.7 opaque, so rays end at different samples.
          p.channels = { composite ? ramp_above(-3, 7, 0.7) : ramp_above(-3, 7, 1.0) };
          const std::size_t n = std::size_t(p.width) * p.height * 4;
          // portable; AVX2 with gathers, with loads; AVX-512 with gathers, with loads
          const char* expected[5] = { "portable", "avx2", "avx2+loads", "avx512", "avx512+loads" };
          std::vector<float> images[5];
          RayCastStats stats[5];
          for (int path = 0; path < 5; ++path)
          {
            images[path].assign(n, -1.f);
            p.simd = path > 0;
            p.avx512 = path >= 3;
            p.gathers = path % 2 ? RayCastParams::Gathers::Instructions : RayCastParams::Gathers::Loads;
            p.threads = 1 + path % 3;
            RayCastStats& st = stats[path];
            std::string err;
            ASSERT_TRUE(ray_cast(view, p, nullptr, images[path].data(), &st, err)) << err;
            EXPECT_STREQ(st.kernel, expected[path]);
            EXPECT_EQ(std::memcmp(images[path].data(), images[0].data(), n * sizeof(float)), 0)
              << expected[path] << " against the portable kernel";
            EXPECT_EQ(st.samples, stats[0].samples) << expected[path];
            EXPECT_EQ(st.raysTerminatedEarly, stats[0].raysTerminatedEarly) << expected[path];
          }
        }
  }
}

// One component, one channel: the fast kernel against brute force along each axis (voxel
// centres, so the samples are the voxels themselves), within 0.5/255, every blend mode.
TEST(RayCaster, FastKernelAxisAlignedEqualsBruteForce)
{
  const int nx = 11, ny = 9, nz = 14;
  const int n[3] = { nx, ny, nz };
  auto vol = random_volume(nx, ny, nz, 1, 5, 0.3);
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
  for (int axis = 0; axis < 3; ++axis)
    for (BlendMode mode : { BlendMode::Maximum, BlendMode::Average, BlendMode::Composite })
      for (bool simd : { false, true })
      {
        SCOPED_TRACE(100 * axis + int(mode) * 10 + int(simd));
        RayCastParams p = along_axis(axis, n);
        const int W = p.width, H = p.height, D = n[axis];
        p.blend = mode;
        p.simd = simd;
        p.earlyTerminationOpacity = 1.0;
        p.channels = { ramp(0, 0, 255, 0.6) };
        p.channels[0].opacityUnitDistance = 2.0;
        p.channels[0].weight = 0.8;
        std::vector<float> img(std::size_t(W) * H * 4);
        std::string err;
        RayCastStats st;
        ASSERT_TRUE(ray_cast(view, p, &grid, img.data(), &st, err)) << err;
        if (mode != BlendMode::Maximum)
          EXPECT_EQ(st.samples, std::uint64_t(nx * ny * nz));
        const auto& t = p.channels[0];
        for (int y = 0; y < H; ++y)
          for (int x = 0; x < W; ++x)
          {
            auto val = [&](int s) {
              int ijk[3];
              ijk[axis] = s;
              ijk[axis == 0 ? 1 : 0] = x;
              ijk[axis == 2 ? 1 : 2] = y;
              return double(vol[(std::size_t(ijk[2]) * ny + ijk[1]) * nx + ijk[0]]);
            };
            double ref[4] = { 0, 0, 0, 0 };
            if (mode == BlendMode::Composite)
            {
              double A = 0;
              for (int s = 0; s < D; ++s)
              {
                const int e = entry(t, val(s));
                const double op = (1 - std::pow(1 - double(t.opacity[e]), 1.0 / t.opacityUnitDistance)) * t.weight;
                for (int k = 0; k < 3; ++k)
                  ref[k] += (1 - A) * op * t.rgb[3 * e + k];
                A += (1 - A) * op;
              }
              ref[3] = A;
            }
            else
            {
              double v = mode == BlendMode::Maximum ? -1e300 : 0;
              for (int s = 0; s < D; ++s)
                v = mode == BlendMode::Maximum ? std::max(v, val(s)) : v + val(s);
              if (mode == BlendMode::Average)
                v /= D;
              const int e = entry(t, v);
              const double op = t.opacity[e] * t.weight;
              for (int k = 0; k < 3; ++k)
                ref[k] = op * t.rgb[3 * e + k];
              ref[3] = op;
            }
            const float* got = px(img, W, x, y);
            for (int k = 0; k < 4; ++k)
              ASSERT_NEAR(got[k], ref[k], 0.5 / 255) << "pixel " << x << "," << y << " channel " << k;
          }
      }
}

// The average range (VTK's AverageIPScalarRange): only samples inside [lo, hi] are averaged, both
// bounds included, in the fast kernel (SIMD and portable) and the general path (nearest
// interpolation: at voxel centres the same samples); a column with none inside stays black.
TEST(RayCaster, AverageRangeAveragesOnlyTheSamplesInside)
{
  const int nx = 11, ny = 9, nz = 14;
  const int n[3] = { nx, ny, nz };
  auto vol = random_volume(nx, ny, nz, 1, 17, 0.3);
  vol[0] = 60; // the bounds themselves occur and count
  vol[1] = 200;
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
  int blackColumns = 0;
  for (const std::array<double, 2> range : { std::array<double, 2>{ 60, 200 }, std::array<double, 2>{ 60.5, 199.5 },
         std::array<double, 2>{ 250, 255 } })
    for (int axis = 0; axis < 3; ++axis)
      for (int path = 0; path < 3; ++path) // fast SIMD, fast portable, general (nearest)
      {
        SCOPED_TRACE(std::to_string(range[0]) + " " + std::to_string(axis) + " " + std::to_string(path));
        RayCastParams p = along_axis(axis, n);
        const int W = p.width, H = p.height, D = n[axis];
        p.blend = BlendMode::Average;
        p.averageRange = range;
        p.simd = path == 0;
        p.interpolation = path == 2 ? Interpolation::Nearest : Interpolation::Linear;
        p.channels = { ramp(0, 0, 255, 0.6) };
        std::vector<float> img(std::size_t(W) * H * 4);
        std::string err;
        RayCastStats st;
        ASSERT_TRUE(ray_cast(view, p, &grid, img.data(), &st, err)) << err;
        const auto& t = p.channels[0];
        for (int y = 0; y < H; ++y)
          for (int x = 0; x < W; ++x)
          {
            double sum = 0;
            int count = 0;
            for (int sIdx = 0; sIdx < D; ++sIdx)
            {
              int ijk[3];
              ijk[axis] = sIdx;
              ijk[axis == 0 ? 1 : 0] = x;
              ijk[axis == 2 ? 1 : 2] = y;
              const double v = vol[(std::size_t(ijk[2]) * ny + ijk[1]) * nx + ijk[0]];
              if (v >= range[0] && v <= range[1])
              {
                sum += v;
                ++count;
              }
            }
            double ref[4] = { 0, 0, 0, 0 };
            if (count > 0)
            {
              const int e = entry(t, sum / count);
              const double op = t.opacity[e] * t.weight;
              for (int k = 0; k < 3; ++k)
                ref[k] = op * t.rgb[3 * e + k];
              ref[3] = op;
            }
            else
              blackColumns += path == 0;
            const float* got = px(img, W, x, y);
            for (int k = 0; k < 4; ++k)
              ASSERT_NEAR(got[k], ref[k], 0.5 / 255) << "pixel " << x << "," << y << " channel " << k;
          }
      }
  EXPECT_GT(blackColumns, 0); // the range 250-255 leaves columns with no sample inside

  // Tables kept between frames follow a change of the range: a narrow range, then a wide one,
  // through one cache, give the wide range's image as rendered afresh (a stale table would skip
  // blocks that now count).
  const int bn[3] = { 69, 45, 77 };
  // Background 10, a cube of values 50-99 and one of 210-249: the narrow range sees only the
  // second, the wide one both.
  std::vector<std::uint8_t> blobs(std::size_t(bn[0]) * bn[1] * bn[2], 10);
  for (int z = 20; z < 40; ++z)
    for (int y = 10; y < 30; ++y)
      for (int x = 0; x < 69; ++x)
        if (x >= 10 && x < 30)
          blobs[(std::size_t(z) * bn[1] + y) * bn[0] + x] = std::uint8_t(50 + (x * 7 + y * 3 + z) % 50);
        else if (x >= 40 && x < 60)
          blobs[(std::size_t(z) * bn[1] + y) * bn[0] + x] = std::uint8_t(210 + (x + y * 5 + z * 3) % 40);
  const VolumeView bview = make_volume_view(blobs.data(), bn[0], bn[1], bn[2]);
  BlockMinMaxGrid bgrid;
  ASSERT_EQ(bgrid.build(bview), BlockMinMaxGrid::Status::Ok);
  RayCastParams p = oblique_perspective(bn[0], bn[1], bn[2], 53, 47);
  p.blend = BlendMode::Average;
  p.channels = { ramp(0, 0, 255, 1.0) };
  const std::size_t count = std::size_t(p.width) * p.height * 4;
  std::vector<float> cached(count), fresh(count);
  std::string err;
  RayCastCache cache;
  p.cache = &cache;
  p.averageRange = { 200, 255 };
  ASSERT_TRUE(ray_cast(bview, p, &bgrid, cached.data(), nullptr, err)) << err;
  p.averageRange = { 40, 255 };
  RayCastStats st;
  ASSERT_TRUE(ray_cast(bview, p, &bgrid, cached.data(), &st, err)) << err;
  EXPECT_GT(st.samplesSkipped, 0u);
  p.cache = nullptr;
  ASSERT_TRUE(ray_cast(bview, p, &bgrid, fresh.data(), nullptr, err)) << err;
  EXPECT_EQ(std::memcmp(cached.data(), fresh.data(), count * sizeof(float)), 0);
}

// Early termination in the fast kernel: the ray stops at the sample that takes its opacity to
// the threshold, whichever lane of an eight-sample chunk that is.
TEST(RayCaster, FastKernelEarlyTerminationStopsAtTheThreshold)
{
  const int nx = 3, ny = 3, nz = 40;
  std::vector<uint8_t> vol(std::size_t(nx) * ny * nz, 255);
  for (double term : { 0.5, 0.9, 0.99 })
    for (bool simd : { false, true })
    {
      RayCastParams p = down_z(nx, ny, nz);
      p.simd = simd;
      p.earlyTerminationOpacity = term;
      p.channels = { ramp(0, 0, 255, 0.2) }; // 20 % per sample at 255
      std::vector<float> img(std::size_t(nx) * ny * 4);
      std::string err;
      RayCastStats st;
      ASSERT_TRUE(ray_cast(make_volume_view(vol.data(), nx, ny, nz), p, nullptr, img.data(), &st, err)) << err;
      // Samples needed: the first m with 1 - 0.8^m >= term.
      const int m = int(std::ceil(std::log(1 - term) / std::log(0.8) - 1e-9));
      EXPECT_EQ(st.samples, std::uint64_t(nx * ny * m)) << term;
      EXPECT_EQ(st.raysTerminatedEarly, std::uint64_t(nx * ny));
      EXPECT_NEAR(img[3], 1 - std::pow(0.8, m), 1e-5);
      EXPECT_GE(img[3], term - 1e-6);
    }
}

namespace
{
template <typename T>
void check_tiny(int nx, int ny, int nz)
{
  std::vector<T> vol(std::size_t(nx) * ny * nz);
  for (std::size_t i = 0; i < vol.size(); ++i)
    vol[i] = T(std::is_signed<T>::value ? int(i * 37 % 200) - 100 : int(i * 37 % 250));
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
  for (BlendMode mode : { BlendMode::Composite, BlendMode::Maximum, BlendMode::Average })
  {
    RayCastParams p = oblique_perspective(nx, ny, nz, 19, 17);
    p.blend = mode;
    p.sampleDistance = 0.3;
    p.channels = { ramp_above(-100, 250, 0.5) };
    const std::size_t n = std::size_t(p.width) * p.height * 4;
    std::vector<float> a(n), b(n);
    std::string err;
    p.simd = false;
    ASSERT_TRUE(ray_cast(view, p, &grid, a.data(), nullptr, err)) << err;
    p.simd = true;
    ASSERT_TRUE(ray_cast(view, p, &grid, b.data(), nullptr, err)) << err;
    EXPECT_EQ(std::memcmp(a.data(), b.data(), n * sizeof(float)), 0) << nx << "x" << ny << "x" << nz;
    for (float v : a)
      ASSERT_TRUE(v >= 0.f && v <= 1.f);
  }
}
} // namespace

// The smallest volumes the fast kernel takes (2 voxels on an axis): every load stays inside the
// volume (the 8-bit kernel reads 4 bytes at a time; run under AddressSanitizer to see it), and
// both kernels agree.
TEST(RayCaster, FastKernelTinyVolumes)
{
  for (const auto& d : { std::array<int, 3>{ 2, 2, 2 }, std::array<int, 3>{ 2, 3, 5 }, std::array<int, 3>{ 3, 2, 2 },
         std::array<int, 3>{ 5, 2, 3 } })
  {
    check_tiny<std::uint8_t>(d[0], d[1], d[2]);
    check_tiny<std::int8_t>(d[0], d[1], d[2]);
    check_tiny<std::uint16_t>(d[0], d[1], d[2]);
    check_tiny<std::int16_t>(d[0], d[1], d[2]);
    check_tiny<float>(d[0], d[1], d[2]);
  }
}

// The directed empty-space field against a brute-force search for the largest cube of empty
// blocks at each block, on random masks of several densities, every octant, with and without a
// cap that binds.
TEST(RayCaster, CornerCubeDistanceEqualsBruteForce)
{
  std::mt19937 rng(29);
  const int X = 9, Y = 6, Z = 7;
  for (double density : { 0.0, 0.5, 0.85, 0.97, 1.0 })
  {
    std::vector<std::uint8_t> empty(std::size_t(X) * Y * Z);
    for (auto& e : empty)
      e = std::uniform_real_distribution<double>(0, 1)(rng) < density ? 1 : 0;
    auto isEmpty = [&](int x, int y, int z) {
      if (x < 0 || y < 0 || z < 0 || x >= X || y >= Y || z >= Z)
        return true; // outside the grid
      return empty[(std::size_t(z) * Y + y) * X + x] != 0;
    };
    for (int cap : { 3, 255 })
      for (int octant = 0; octant < 8; ++octant)
      {
        SCOPED_TRACE(std::to_string(density) + " cap " + std::to_string(cap) + " octant " + std::to_string(octant));
        const std::vector<std::uint8_t> d = corner_cube_distance(empty, X, Y, Z, octant, cap);
        ASSERT_EQ(d.size(), empty.size());
        const int s[3] = { octant & 1 ? -1 : 1, octant & 2 ? -1 : 1, octant & 4 ? -1 : 1 };
        for (int z = 0; z < Z; ++z)
          for (int y = 0; y < Y; ++y)
            for (int x = 0; x < X; ++x)
            {
              // Grow the cube one shell at a time while the new shell is empty; once it reaches
              // past the grid on every axis, all further shells lie outside: the cap.
              const int b[3] = { x, y, z }, dims[3] = { X, Y, Z };
              int e = 0;
              while (e < cap)
              {
                bool outside = true;
                for (int a = 0; a < 3; ++a)
                  outside = outside && (s[a] > 0 ? b[a] + e >= dims[a] : b[a] - e < 0);
                if (outside)
                {
                  e = cap;
                  break;
                }
                bool ok = true; // the shell: cells of the cube of edge e + 1 with a coordinate e
                for (int k = 0; k <= e && ok; ++k)
                  for (int j = 0; j <= e && ok; ++j)
                    for (int i = 0; i <= e && ok; ++i)
                      if (i == e || j == e || k == e)
                        ok = isEmpty(x + s[0] * i, y + s[1] * j, z + s[2] * k);
                if (!ok)
                  break;
                ++e;
              }
              ASSERT_EQ(int(d[(std::size_t(z) * Y + y) * X + x]), e) << x << "," << y << "," << z;
            }
      }
  }
}

namespace
{
using V3d = std::array<double, 3>;

// A pinhole camera at `eye` looking at `target` (index space), the image's up as close to +y as
// the view allows.
RayCastParams pinhole(const V3d& eye, const V3d& target, int W, int H, double fov, double nearD, double farD)
{
  RayCastParams p;
  p.width = W;
  p.height = H;
  const V3d f = { target[0] - eye[0], target[1] - eye[1], target[2] - eye[2] };
  const double l = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  const V3d up = std::abs(f[1]) < 0.9 * l ? V3d{ 0, 1, 0 } : V3d{ 1, 0, 0 };
  EXPECT_TRUE(set_pinhole_camera(p, eye, target, up, fov, nearD, farD));
  return p;
}

// A few small blobs of values in [lo, hi] (signed where lo < 0) in zeros, in the type T: almost
// every block holds only zeros.
template <typename T>
std::vector<T> blobs_in_zeros(int nx, int ny, int nz, double lo, double hi, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<T> v(std::size_t(nx) * ny * nz, T(0));
  for (int b = 0; b < 3; ++b)
  {
    const int cx = 3 + int(u(rng) * (nx - 6)), cy = 3 + int(u(rng) * (ny - 6)), cz = 3 + int(u(rng) * (nz - 6));
    for (int z = cz - 2; z <= cz + 2; ++z)
      for (int y = cy - 2; y <= cy + 2; ++y)
        for (int x = cx - 2; x <= cx + 2; ++x)
          v[(std::size_t(z) * ny + y) * nx + x] = T(std::lround(lo + u(rng) * (hi - lo)));
  }
  return v;
}

// The mean without a range on integer samples passes over the blocks that hold only zeros and
// counts their samples (every one exactly 0): the same image bit for bit as without skipping,
// on every kernel, for the rays that are culled whole (their pixel is the colour of 0, here
// visible) and those cut to their span; fewer samples taken, none lost from the count. Float
// volumes (NaN would not count) sample everything.
template <typename T>
void check_mean_over_zeros(double lo, double hi, bool skips)
{
  SCOPED_TRACE(scalar_type_name(scalar_type_of<T>()));
  const int nx = 61, ny = 50, nz = 67;
  const std::vector<T> vol = blobs_in_zeros<T>(nx, ny, nz, lo, hi, 17);
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
  const V3d c = { 0.5 * (nx - 1), 0.5 * (ny - 1), 0.5 * (nz - 1) };
  std::vector<RayCastParams> views;
  views.push_back(oblique_perspective(nx, ny, nz, 45, 38));
  views.push_back(pinhole({ c[0] + 40, c[1] - 70, c[2] - 140 }, c, 41, 37, 30, 1.0, 400.0));
  std::uint64_t culled[2][3] = {};
  for (std::size_t vi = 0; vi < views.size(); ++vi)
    for (bool zeroVisible : { true, false })
      for (int path = 0; path < 3; ++path) // portable, AVX2, AVX-512 where there is one
      {
        SCOPED_TRACE("view " + std::to_string(vi) + " zero visible " + std::to_string(zeroVisible) + " path " +
          std::to_string(path));
        RayCastParams p = views[vi];
        p.blend = BlendMode::Average;
        p.sampleDistance = 0.6;
        ChannelTransfer t = ramp(0, lo, hi, 1.0);
        if (zeroVisible)
          for (float& o : t.opacity)
            o = std::max(o, 0.25f); // the mean of zeros (a culled ray) gets a colour
        p.channels = { t };
        p.simd = path > 0;
        p.avx512 = path == 2;
        p.threads = 1 + path % 2;
        const std::size_t n = std::size_t(p.width) * p.height * 4;
        std::vector<float> ref(n, -1.f), img(n, -2.f);
        RayCastStats s0, s1;
        std::string err;
        p.emptySpaceSkipping = false;
        ASSERT_TRUE(ray_cast(view, p, &grid, ref.data(), &s0, err)) << err;
        p.emptySpaceSkipping = true;
        ASSERT_TRUE(ray_cast(view, p, &grid, img.data(), &s1, err)) << err;
        EXPECT_EQ(std::memcmp(img.data(), ref.data(), n * sizeof(float)), 0) << s1.kernel;
        EXPECT_EQ(s1.samples + s1.samplesSkipped, s0.samples);
        if (skips)
        {
          // Culled rays, of which zeroVisible's pixels must have the colour of 0 to equal ref.
          EXPECT_LT(s1.samples, s0.samples / 4) << s1.kernel << ": the zeros should be passed over";
          culled[zeroVisible][path] += s1.raysCulled;
        }
        else
          EXPECT_EQ(s1.samples, s0.samples);
      }
  for (int v = 0; v < 2 && skips; ++v)
    for (int path = 0; path < 3; ++path)
      EXPECT_GT(culled[v][path], 0u) << "some rays meet no nonzero block (path " << path << ")";
}

TEST(RayCaster, MeanPassesOverBlocksOfZerosBitExact)
{
  check_mean_over_zeros<std::uint8_t>(10, 255, true);
  check_mean_over_zeros<std::uint16_t>(100, 60000, true);
  check_mean_over_zeros<std::int16_t>(-3000, 3000, true);
  check_mean_over_zeros<std::int16_t>(-3000, -10, true); // blocks of zeros and negatives: max 0
  check_mean_over_zeros<float>(-2, 5, false);
}

// Several components in the maximum and the mean: the per-channel fast passes against the
// general double-precision loop (RayCastParams::channelPasses = false), within single precision
// (1e-4 per channel; 0.5/255 on float data, a table bin), for 2 and 3 components of every fast sample type (float with NaN and
// infinities), with a channel of weight 0 and one sharing another's component, skipping on and
// off, the mean with and without a range; one cache kept across frames, data changed in place
// with a new grid (the copies must follow), and the 8-bit image.
template <typename T>
void check_channel_passes(double lo, double hi)
{
  SCOPED_TRACE(scalar_type_name(scalar_type_of<T>()));
  const int nx = 37, ny = 29, nz = 41;
  for (int nc : { 2, 3 })
  {
    std::vector<T> vol(std::size_t(nx) * ny * nz * nc);
    for (int c = 0; c < nc; ++c)
    {
      const std::vector<T> one = blob_volume<T>(nx, ny, nz, lo, hi, unsigned(7 + 3 * c));
      for (std::size_t i = 0; i < one.size(); ++i)
        vol[i * nc + c] = one[i];
    }
    const VolumeView view = make_volume_view(vol.data(), nx, ny, nz, nc);
    BlockMinMaxGrid grid;
    ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
    for (BlendMode mode : { BlendMode::Maximum, BlendMode::Average })
      for (int variant = 0; variant < 3; ++variant)
      {
        SCOPED_TRACE(std::to_string(nc) + " components, mode " + std::to_string(int(mode)) + ", variant " +
          std::to_string(variant));
        RayCastParams p = oblique_perspective(nx, ny, nz, 33, 27);
        p.blend = mode;
        p.sampleDistance = 0.7;
        p.channels.clear();
        for (int c = 0; c < nc; ++c)
        {
          ChannelTransfer t = ramp_above(lo, hi, 0.6);
          t.component = c;
          t.weight = c == 1 && variant == 2 ? 0.0 : 0.5 + 0.25 * c; // variant 2: a channel left out
          for (std::size_t i = 0; i < t.rgb.size(); i += 3)
            t.rgb[i + std::size_t(c % 3)] = 1.f; // a colour of its own
          p.channels.push_back(t);
        }
        if (variant == 1)
        {
          ChannelTransfer t = p.channels[0]; // a fourth channel on component 0, another table
          t.opacity.assign(t.opacity.size(), 0.3f);
          t.weight = 0.4;
          p.channels.push_back(t);
          if (mode == BlendMode::Average)
            p.averageRange = { lo + 0.2 * (hi - lo), hi };
        }
        p.emptySpaceSkipping = variant != 2;
        const std::size_t n = std::size_t(p.width) * p.height * 4;
        std::vector<float> ref(n), img(n, -1.f);
        std::vector<std::uint8_t> ref8(n), img8(n);
        RayCastStats s0, s1;
        std::string err;
        p.channelPasses = false;
        p.rgba8 = ref8.data();
        ASSERT_TRUE(ray_cast(view, p, &grid, ref.data(), &s0, err)) << err;
        EXPECT_STREQ(s0.kernel, "general");
        p.channelPasses = true;
        p.rgba8 = img8.data();
        RayCastCache cache;
        p.cache = &cache;
        for (int frame = 0; frame < 2; ++frame)
        {
          ASSERT_TRUE(ray_cast(view, p, &grid, img.data(), &s1, err)) << err;
          EXPECT_STRNE(s1.kernel, "general");
          float worst = 0;
          for (std::size_t i = 0; i < n; ++i)
            worst = std::max(worst, std::abs(img[i] - ref[i]));
          // Integers: within 1e-4. Floats: a value within rounding of a table bin's edge may
          // fall in the next bin in single precision (as in the one-channel fast kernel).
          EXPECT_LE(worst, std::is_floating_point<T>::value ? 0.5f / 255 : 1e-4f) << "frame " << frame;
          int worst8 = 0;
          for (std::size_t i = 0; i < n; ++i)
            worst8 = std::max(worst8, std::abs(int(img8[i]) - int(ref8[i])));
          EXPECT_LE(worst8, 1) << "frame " << frame;
          if (mode == BlendMode::Average) // (the maximum's fast kernel also samples a hint chunk)
            EXPECT_EQ(s1.samples + s1.samplesSkipped, s0.samples + s0.samplesSkipped);
          EXPECT_EQ(s1.rays, s0.rays);
        }
      }
    // The data change in place and the grid is built again: the cached copies follow.
    RayCastParams p = oblique_perspective(nx, ny, nz, 33, 27);
    p.blend = BlendMode::Maximum;
    for (int c = 0; c < nc; ++c)
    {
      ChannelTransfer t = ramp_above(lo, hi, 0.6);
      t.component = c;
      p.channels.push_back(t);
    }
    RayCastCache cache;
    p.cache = &cache;
    const std::size_t n = std::size_t(p.width) * p.height * 4;
    std::vector<float> before(n), after(n), fresh(n);
    std::string err;
    ASSERT_TRUE(ray_cast(view, p, &grid, before.data(), nullptr, err)) << err;
    for (std::size_t i = 0; i < vol.size(); i += 5)
      vol[i] = T(hi);
    ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
    ASSERT_TRUE(ray_cast(view, p, &grid, after.data(), nullptr, err)) << err;
    p.cache = nullptr;
    ASSERT_TRUE(ray_cast(view, p, &grid, fresh.data(), nullptr, err)) << err;
    EXPECT_EQ(std::memcmp(after.data(), fresh.data(), n * sizeof(float)), 0) << "a stale copy was used";
    EXPECT_NE(std::memcmp(after.data(), before.data(), n * sizeof(float)), 0) << "the change should show";
  }
}

TEST(RayCaster, ChannelPassesMatchTheGeneralLoop)
{
  check_channel_passes<std::uint8_t>(0, 255);
  check_channel_passes<std::uint16_t>(0, 60000);
  check_channel_passes<std::int16_t>(-1000, 3000);
  check_channel_passes<float>(-2, 5);
}

template <typename T>
void check_culling(double lo, double hi)
{
  const int nx = 70, ny = 45, nz = 57;
  const auto vol = blob_volume<T>(nx, ny, nz, lo, hi, 5);
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
  const V3d c = { 0.5 * (nx - 1), 0.5 * (ny - 1), 0.5 * (nz - 1) };
  // The brightest voxel: an eye there has a block to sample across its eye plane.
  const std::size_t hot = std::size_t(std::max_element(vol.begin(), vol.end(), [](T a, T b) {
    return (a == a ? a : T(0)) < (b == b ? b : T(0)); // NaN: not the brightest
  }) - vol.begin());
  const V3d hotPoint = { double(hot % nx) + 0.3, double(hot / nx % ny) + 0.2, double(hot / (std::size_t(nx) * ny)) + 0.4 };
  enum Expect
  {
    Culls, // a good part of the rays is not cast
    NoCulling, // a block to sample lies across the eye plane: every ray is cast
    Either // eye close to or inside the volume: culling where the projection holds
  };
  struct View
  {
    const char* name;
    V3d eye, target;
    double fov;
    Expect expect;
  };
  const View views[] = {
    { "front", { c[0] + 3, c[1] - 2, c[2] - 160 }, c, 30, Culls },
    { "back", { c[0] - 4, c[1] + 3, c[2] + 170 }, c, 30, Culls },
    { "left", { c[0] - 150, c[1] + 1, c[2] + 5 }, c, 35, Culls },
    { "above, oblique", { c[0] + 90, c[1] + 110, c[2] - 80 }, c, 30, Culls },
    { "below, wide", { c[0] - 60, c[1] - 90, c[2] + 70 }, c, 70, Culls },
    { "close", { c[0] + 20, c[1], -3 }, c, 100, Either },
    { "inside", { c[0] + 5, c[1] - 3, c[2] + 2 }, hotPoint, 90, Either },
    { "in a blob", hotPoint, c, 90, NoCulling },
  };
  for (BlendMode mode : { BlendMode::Composite, BlendMode::Maximum, BlendMode::Average })
    for (const View& v : views)
      for (double sd : { 1.0, 0.45 })
      {
        SCOPED_TRACE(std::string(v.name) + " mode " + std::to_string(int(mode)) + " sd " + std::to_string(sd));
        RayCastParams p = pinhole(v.eye, v.target, 61, 53, v.fov, 1.0, 400.0);
        p.blend = mode;
        p.sampleDistance = sd;
        p.earlyTerminationOpacity = sd < 1 ? 1.0 : 0.99; // with and without early termination
        p.channels = { ramp_above(lo, hi, mode == BlendMode::Composite ? 0.6 : 1.0) };
        const std::size_t n = std::size_t(p.width) * p.height * 4;
        std::vector<float> ref(n), img(n);
        std::string err;
        RayCastStats s0, s1;
        p.emptySpaceSkipping = false;
        ASSERT_TRUE(ray_cast(view, p, &grid, ref.data(), &s0, err)) << err;
        p.emptySpaceSkipping = true;
        p.threads = 2;
        ASSERT_TRUE(ray_cast(view, p, &grid, img.data(), &s1, err)) << err;
        EXPECT_EQ(std::memcmp(img.data(), ref.data(), n * sizeof(float)), 0) << "the image must be bit for bit the same";
        EXPECT_EQ(s0.raysCulled, 0u);
        EXPECT_EQ(s1.rays, s0.rays);
        double lit = 0;
        for (std::size_t i = 3; i < n; i += 4)
          lit += ref[i] > 0 ? 1 : 0;
        if (mode != BlendMode::Average) // (the means lie below the visible range)
          EXPECT_GT(lit, 0) << "the view must show something";
        if (mode == BlendMode::Average || v.expect == NoCulling)
          EXPECT_EQ(s1.raysCulled, 0u);
        else if (v.expect == Culls)
          EXPECT_GT(s1.raysCulled, s1.rays / 10) << "rays through empty space only should not be cast";
        if (mode == BlendMode::Composite && p.earlyTerminationOpacity >= 1)
          EXPECT_EQ(s1.samples + s1.samplesSkipped, s0.samples) << "a culled ray's samples count as skipped";
      }
  // A parallel view culls too.
  const V3d eye = { c[0] + 50, c[1] + 40, c[2] - 150 };
  RayCastParams p = pinhole(eye, c, 50, 44, 30, 80.0, 400.0); // a near plane the volume's size
  p.farDx = p.nearDx;
  p.farDy = p.nearDy;
  for (int a = 0; a < 3; ++a)
    p.far0[a] = p.near0[a] + 2.0 * (c[a] - eye[a]);
  p.blend = BlendMode::Composite;
  p.channels = { ramp_above(lo, hi, 0.6) };
  const std::size_t n = std::size_t(p.width) * p.height * 4;
  std::vector<float> ref(n), img(n);
  std::string err;
  RayCastStats s1;
  p.emptySpaceSkipping = false;
  ASSERT_TRUE(ray_cast(view, p, &grid, ref.data(), nullptr, err)) << err;
  p.emptySpaceSkipping = true;
  ASSERT_TRUE(ray_cast(view, p, &grid, img.data(), &s1, err)) << err;
  EXPECT_EQ(std::memcmp(img.data(), ref.data(), n * sizeof(float)), 0);
  EXPECT_GT(s1.rays, std::uint64_t(p.width * p.height / 2));
  EXPECT_GT(s1.raysCulled, s1.rays / 10);

  // Each cast ray takes only the samples between its first and last block to sample (the
  // span from the blocks' projections): with opaque geometry cutting the rays at a slant and a
  // clipping plane, in both modes that skip, the image is still the one without skipping.
  for (BlendMode mode : { BlendMode::Composite, BlendMode::Maximum })
  {
    SCOPED_TRACE("spans, mode " + std::to_string(int(mode)));
    RayCastParams q = pinhole({ c[0] + 30, c[1] - 20, c[2] - 150 }, c, 64, 52, 32, 1.0, 400.0);
    q.blend = mode;
    q.sampleDistance = 0.7;
    q.earlyTerminationOpacity = 1.0;
    q.channels = { ramp_above(lo, hi, mode == BlendMode::Composite ? 0.6 : 1.0) };
    q.clipPlanes = { { { 0.3, 1.0, 0.2, -0.4 * ny } } };
    std::vector<float> limit(std::size_t(q.width) * q.height);
    for (int y = 0; y < q.height; ++y)
      for (int x = 0; x < q.width; ++x)
        limit[std::size_t(y) * q.width + x] = float(0.36 + 0.08 * x / q.width + 0.03 * y / q.height);
    q.tLimit = limit.data();
    const std::size_t m = std::size_t(q.width) * q.height * 4;
    std::vector<float> a(m), b(m);
    RayCastStats t0, t1;
    q.emptySpaceSkipping = false;
    ASSERT_TRUE(ray_cast(view, q, &grid, a.data(), &t0, err)) << err;
    q.emptySpaceSkipping = true;
    ASSERT_TRUE(ray_cast(view, q, &grid, b.data(), &t1, err)) << err;
    EXPECT_EQ(std::memcmp(a.data(), b.data(), m * sizeof(float)), 0) << "the image must be bit for bit the same";
    double lit = 0;
    for (std::size_t i = 3; i < m; i += 4)
      lit += a[i] > 0 ? 1 : 0;
    EXPECT_GT(lit, 0) << "the view must show something";
    EXPECT_LT(t1.samples, t0.samples / 2) << "samples outside the spans should not be taken";
    if (mode == BlendMode::Composite)
      EXPECT_EQ(t1.samples + t1.samplesSkipped, t0.samples);
  }
}
} // namespace

// Rays that meet no block to sample are not cast: the image is bit for bit the one without
// any skipping, from outside in every direction, in perspective and parallel, and where the
// projection cannot be used (eye next to or inside the volume) nothing is culled.
TEST(RayCaster, FastKernelCulledRaysChangeNothing)
{
  check_culling<std::uint8_t>(0, 255);
  check_culling<std::uint16_t>(0, 60000);
  check_culling<float>(-2, 5);
}

// The tables kept between frames (RayCastCache) and the grid's block size change no image: with
// grids of 2-, 4-, 8- and 16-voxel blocks and one cache carried across views, transfer functions
// and grid rebuilds, every frame is bit for bit the frame without skipping; the cache is reused
// exactly when the grid build and the visible value ranges are those it holds; smaller blocks
// take no more samples (composite).
TEST(RayCaster, CacheAndBlockSizeChangeNothing)
{
  const int nx = 70, ny = 45, nz = 57;
  const auto vol = blob_volume<std::uint8_t>(nx, ny, nz, 0, 255, 5);
  const VolumeView view = make_volume_view(vol.data(), nx, ny, nz);
  const V3d c = { 0.5 * (nx - 1), 0.5 * (ny - 1), 0.5 * (nz - 1) };
  const V3d eyes[] = { { c[0] + 3, c[1] - 2, c[2] - 160 }, { c[0] + 90, c[1] + 110, c[2] - 80 },
    { c[0] - 150, c[1] + 1, c[2] + 5 } };
  for (BlendMode mode : { BlendMode::Composite, BlendMode::Maximum, BlendMode::Average })
  {
    const double top = mode == BlendMode::Composite ? 0.6 : 1.0;
    const ChannelTransfer tf[2] = { ramp_above(0, 255, top), ramp_above(-100, 200, top) };
    // The references: no skipping, no cache.
    std::vector<std::vector<float>> ref[2];
    RayCastParams p = pinhole(eyes[0], c, 57, 43, 30, 1.0, 400.0);
    const std::size_t n = std::size_t(p.width) * p.height * 4;
    std::string err;
    for (int t = 0; t < 2; ++t)
      for (const V3d& eye : eyes)
      {
        RayCastParams q = pinhole(eye, c, 57, 43, 30, 1.0, 400.0);
        q.blend = mode;
        q.channels = { tf[t] };
        q.emptySpaceSkipping = false;
        ref[t].emplace_back(n);
        ASSERT_TRUE(ray_cast(view, q, nullptr, ref[t].back().data(), nullptr, err)) << err;
      }
    RayCastCache cache;
    std::uint64_t samples8 = 0, samples4 = 0;
    for (int bs : { 8, 2, 4, 16 })
    {
      SCOPED_TRACE("mode " + std::to_string(int(mode)) + ", block size " + std::to_string(bs));
      BlockMinMaxGrid grid;
      BlockMinMaxGrid::Options o;
      o.blockSize = bs;
      ASSERT_EQ(grid.build(view, o), BlockMinMaxGrid::Status::Ok);
      for (int rebuild = 0; rebuild < 2; ++rebuild)
      {
        if (rebuild)
        {
          const std::uint64_t before = grid.serial();
          ASSERT_EQ(grid.build(view, o), BlockMinMaxGrid::Status::Ok);
          EXPECT_NE(grid.serial(), before) << "a rebuilt grid must not pass for the one cached";
        }
        for (int t = 0; t < 2; ++t)
          for (int round = 0; round < 2; ++round)
            for (std::size_t e = 0; e < 3; ++e)
            {
              RayCastParams q = pinhole(eyes[e], c, 57, 43, 30, 1.0, 400.0);
              q.blend = mode;
              q.channels = { tf[t] };
              q.cache = &cache;
              q.threads = 2;
              std::vector<float> img(n);
              RayCastStats st;
              const std::uint64_t hits = cache.hits(), misses = cache.misses();
              ASSERT_TRUE(ray_cast(view, q, &grid, img.data(), &st, err)) << err;
              EXPECT_EQ(std::memcmp(img.data(), ref[t][e].data(), n * sizeof(float)), 0)
                << "tf " << t << " view " << e << " round " << round << ": the image must be bit for bit the same";
              // A new grid or transfer function: computed (a miss); then reused.
              const bool fresh = round == 0 && e == 0;
              EXPECT_EQ(cache.misses() - misses, fresh ? 1u : 0u);
              EXPECT_EQ(cache.hits() - hits, fresh ? 0u : 1u);
              if (mode == BlendMode::Composite && t == 0 && round == 0 && rebuild == 0)
              {
                if (bs == 8)
                  samples8 += st.samples;
                if (bs == 4)
                  samples4 += st.samples;
              }
            }
      }
    }
    if (mode == BlendMode::Composite)
    {
      EXPECT_GT(samples4, 0u);
      EXPECT_LE(samples4, samples8) << "4-voxel blocks must not take more samples than 8-voxel ones";
    }
    // Without a grid nothing is cached or looked up.
    RayCastParams q = pinhole(eyes[0], c, 57, 43, 30, 1.0, 400.0);
    q.blend = mode;
    q.channels = { tf[0] };
    q.cache = &cache;
    std::vector<float> img(n);
    const std::uint64_t calls = cache.hits() + cache.misses();
    ASSERT_TRUE(ray_cast(view, q, nullptr, img.data(), nullptr, err)) << err;
    EXPECT_EQ(cache.hits() + cache.misses(), calls);
    EXPECT_EQ(std::memcmp(img.data(), ref[0][0].data(), n * sizeof(float)), 0);
  }
}

// RayCastParams::rgba8: every byte of the 8-bit image is written (it starts as garbage) and is
// the float image's value times 255, rounded (within half a unit), clamped to [0, 255] — on the
// fast kernel, on the general loop (two channels, nearest interpolation) and where every channel
// has weight 0; the float image is the same with and without it.
TEST(RayCaster, EightBitImageMatchesTheFloatImage)
{
  const int nx = 40, ny = 33, nz = 29;
  const auto vol = blob_volume<std::uint8_t>(nx, ny, nz, 0, 255, 3);
  const VolumeView one = make_volume_view(vol.data(), nx, ny, nz);
  std::vector<std::uint8_t> two(vol.size() * 2);
  for (std::size_t i = 0; i < vol.size(); ++i)
  {
    two[2 * i] = vol[i];
    two[2 * i + 1] = std::uint8_t(255 - vol[i]);
  }
  const VolumeView twoView = make_volume_view(two.data(), nx, ny, nz, 2);
  BlockMinMaxGrid grid1, grid2;
  ASSERT_EQ(grid1.build(one), BlockMinMaxGrid::Status::Ok);
  ASSERT_EQ(grid2.build(twoView), BlockMinMaxGrid::Status::Ok);
  const V3d c = { 0.5 * (nx - 1), 0.5 * (ny - 1), 0.5 * (nz - 1) };
  for (int variant = 0; variant < 4; ++variant)
    for (BlendMode mode : { BlendMode::Composite, BlendMode::Maximum, BlendMode::Average })
    {
      SCOPED_TRACE("variant " + std::to_string(variant) + " mode " + std::to_string(int(mode)));
      RayCastParams p = pinhole({ c[0] + 20, c[1] + 30, c[2] - 120 }, c, 37, 29, 30, 1.0, 400.0);
      p.blend = mode;
      p.threads = 2;
      p.channels = { ramp(0, 0, 255, 2.0) }; // opacities above 1: clamped colours near 1
      const VolumeView* view = &one;
      const BlockMinMaxGrid* grid = &grid1;
      if (variant == 1) // the general loop: two channels
      {
        ChannelTransfer second = ramp(1, 0, 255, 0.5);
        p.channels.push_back(second);
        view = &twoView;
        grid = &grid2;
      }
      if (variant == 2)
        p.interpolation = Interpolation::Nearest;
      if (variant == 3)
        p.channels[0].weight = 0; // nothing to see
      const std::size_t n = std::size_t(p.width) * p.height * 4;
      std::vector<float> ref(n, -1.f), img(n, -1.f);
      std::vector<std::uint8_t> bytes(n, 0xAB);
      std::string err;
      ASSERT_TRUE(ray_cast(*view, p, grid, ref.data(), nullptr, err)) << err;
      p.rgba8 = bytes.data();
      ASSERT_TRUE(ray_cast(*view, p, grid, img.data(), nullptr, err)) << err;
      EXPECT_EQ(std::memcmp(img.data(), ref.data(), n * sizeof(float)), 0);
      int bad = 0, full = 0, mid = 0;
      for (std::size_t i = 0; i < n; ++i)
      {
        const double v = img[i], b = bytes[i];
        const bool ok = v <= 0 ? b == 0 : (v >= 1 ? b == 255 : std::abs(b - 255.0 * v) <= 0.5 + 1e-4);
        bad += ok ? 0 : 1;
        full += b == 255 ? 1 : 0;
        mid += (b > 0 && b < 255) ? 1 : 0;
      }
      EXPECT_EQ(bad, 0);
      if (variant != 3)
        EXPECT_GT(mid, 0) << "the view must show something";
      else
        EXPECT_EQ(mid + full, 0);
    }
}

// The pinhole camera: every pixel's ray passes through the eye, the image centre looks at the
// target, the field of view spans the requested angle, up is up; bad arguments are refused.
TEST(RayCaster, PinholeCameraRaysMeetAtTheEye)
{
  const V3d eye = { 10, -20, 30 }, target = { 40, 5, -12 }, up = { 0.1, 1, 0.2 };
  RayCastParams p;
  p.width = 64;
  p.height = 48;
  ASSERT_TRUE(set_pinhole_camera(p, eye, target, up, 40, 2.0, 300.0));
  auto nearAt = [&](double u, double v, int a) { return p.near0[a] + u * p.nearDx[a] + v * p.nearDy[a]; };
  auto farAt = [&](double u, double v, int a) { return p.far0[a] + u * p.farDx[a] + v * p.farDy[a]; };
  const V3d view = { target[0] - eye[0], target[1] - eye[1], target[2] - eye[2] };
  const double lv = std::sqrt(view[0] * view[0] + view[1] * view[1] + view[2] * view[2]);
  for (double u : { 0.0, 17.5, 64.0 })
    for (double v : { 0.0, 31.0, 48.0 })
    {
      // near = eye + 2 d and far = eye + 300 d for the same d: the line passes through the eye.
      for (int a = 0; a < 3; ++a)
        EXPECT_NEAR((nearAt(u, v, a) - eye[a]) / 2.0, (farAt(u, v, a) - eye[a]) / 300.0, 1e-9);
      // The near point's distance along the view direction is the near distance.
      double along = 0;
      for (int a = 0; a < 3; ++a)
        along += (nearAt(u, v, a) - eye[a]) * view[a] / lv;
      EXPECT_NEAR(along, 2.0, 1e-9);
    }
  // The image centre looks at the target.
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR((nearAt(32, 24, a) - eye[a]) / 2.0, view[a] / lv, 1e-9);
  // Vertical field of view: the angle between the bottom and top centre rays; up is up.
  V3d bottom, top;
  for (int a = 0; a < 3; ++a)
  {
    bottom[a] = nearAt(32, 0, a) - eye[a];
    top[a] = nearAt(32, 48, a) - eye[a];
  }
  const double cosAngle = (bottom[0] * top[0] + bottom[1] * top[1] + bottom[2] * top[2]) /
    std::sqrt((bottom[0] * bottom[0] + bottom[1] * bottom[1] + bottom[2] * bottom[2]) *
      (top[0] * top[0] + top[1] * top[1] + top[2] * top[2]));
  EXPECT_NEAR(std::acos(cosAngle) * 180 / M_PI, 40.0, 1e-9);
  EXPECT_GT(p.nearDy[0] * up[0] + p.nearDy[1] * up[1] + p.nearDy[2] * up[2], 0) << "row 0 at the bottom";
  // Square pixels.
  EXPECT_NEAR(std::sqrt(p.nearDx[0] * p.nearDx[0] + p.nearDx[1] * p.nearDx[1] + p.nearDx[2] * p.nearDx[2]),
    std::sqrt(p.nearDy[0] * p.nearDy[0] + p.nearDy[1] * p.nearDy[1] + p.nearDy[2] * p.nearDy[2]), 1e-12);
  // Refusals leave the parameters as they were.
  const RayCastParams before = p;
  EXPECT_FALSE(set_pinhole_camera(p, eye, eye, up, 40, 2, 300));
  EXPECT_FALSE(set_pinhole_camera(p, eye, target, view, 40, 2, 300)); // up along the view
  EXPECT_FALSE(set_pinhole_camera(p, eye, target, up, 0, 2, 300));
  EXPECT_FALSE(set_pinhole_camera(p, eye, target, up, 180, 2, 300));
  EXPECT_FALSE(set_pinhole_camera(p, eye, target, up, 40, 0, 300));
  EXPECT_FALSE(set_pinhole_camera(p, eye, target, up, 40, 5, 5));
  RayCastParams empty;
  EXPECT_FALSE(set_pinhole_camera(empty, eye, target, up, 40, 2, 300));
  EXPECT_EQ(p.near0, before.near0);
  EXPECT_EQ(p.farDy, before.farDy);
}
