// Unit tests of the VTK-free nuclei phantom (Filters/Core/Phantom).
#include "Phantom/NucleiPhantom.h"
#include "Phantom/PhantomRandom.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace
{

using voxx::NucleiPhantom;
using voxx::NucleiPhantomParams;

NucleiPhantom make(const NucleiPhantomParams& p)
{
  NucleiPhantom out;
  std::string error;
  const bool ok = voxx::generate_nuclei_phantom(p, out, error);
  EXPECT_TRUE(ok) << error;
  return out;
}

NucleiPhantomParams noiseless()
{
  NucleiPhantomParams p;
  p.peakPhotons = 0.0;
  return p;
}

std::size_t voxel_count(const NucleiPhantom& ph)
{
  return static_cast<std::size_t>(ph.dims[0]) * ph.dims[1] * ph.dims[2];
}

// Calls f(index, point) for every voxel centre.
template <typename F>
void for_each_voxel(const NucleiPhantom& ph, F&& f)
{
  std::size_t idx = 0;
  for (int k = 0; k < ph.dims[2]; ++k)
  {
    for (int j = 0; j < ph.dims[1]; ++j)
    {
      for (int i = 0; i < ph.dims[0]; ++i, ++idx)
      {
        const double pt[3] = { i * ph.spacing[0], j * ph.spacing[1], k * ph.spacing[2] };
        f(idx, pt);
      }
    }
  }
}

voxx::Nucleus sphere(double x, double y, double z, double r)
{
  voxx::Nucleus n;
  n.center = { x, y, z };
  n.semiAxes = { r, r, r };
  return n;
}

struct Moments
{
  double mean = 0.0;
  double variance = 0.0;
};

template <typename Sample>
Moments moments(int count, Sample&& sample)
{
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < count; ++i)
  {
    const double v = sample();
    sum += v;
    sum2 += v * v;
  }
  Moments m;
  m.mean = sum / count;
  m.variance = (sum2 - count * m.mean * m.mean) / (count - 1);
  return m;
}

} // namespace

TEST(NucleiPhantom, DefaultsProduceRequestedLayout)
{
  const NucleiPhantomParams p;
  const NucleiPhantom ph = make(p);
  EXPECT_EQ(ph.dims[0], 128);
  EXPECT_EQ(ph.dims[1], 128);
  EXPECT_EQ(ph.dims[2], 48);
  EXPECT_EQ(ph.numberOfChannels, 2);
  EXPECT_EQ(ph.intensities.size(), 128u * 128u * 48u * 2u);
  EXPECT_EQ(ph.labels.size(), 128u * 128u * 48u);
  EXPECT_EQ(ph.nuclei.size(), 12u) << ph.warning;
  EXPECT_TRUE(ph.warning.empty()) << ph.warning;
  for (std::size_t n = 0; n < ph.nuclei.size(); ++n)
  {
    EXPECT_EQ(ph.nuclei[n].label, static_cast<int>(n + 1));
    for (int k = 0; k < 3; ++k)
    {
      EXPECT_GE(ph.nuclei[n].semiAxes[k], p.radiusMin);
      EXPECT_LE(ph.nuclei[n].semiAxes[k], p.radiusMax);
    }
    EXPECT_EQ(ph.nuclei[n].puncta.size(), static_cast<std::size_t>(p.punctaPerNucleus));
  }
}

TEST(NucleiPhantom, LabelsAreVoxelCentresInsideEllipsoids)
{
  NucleiPhantomParams p = noiseless();
  p.numberOfChannels = 1;
  const NucleiPhantom ph = make(p);
  std::size_t mismatches = 0;
  for_each_voxel(ph, [&](std::size_t idx, const double pt[3]) {
    int inside = 0;
    for (const auto& n : ph.nuclei)
    {
      if (voxx::nucleus_radius2(n, pt) < 1.0)
      {
        inside = n.label;
      }
    }
    mismatches += inside != ph.labels[idx];
  });
  EXPECT_EQ(mismatches, 0u);
}

TEST(NucleiPhantom, LabelVolumesMatchAnalyticEllipsoidVolumes)
{
  NucleiPhantomParams p = noiseless();
  p.numberOfChannels = 1;
  p.numberOfNuclei = 20;
  const NucleiPhantom ph = make(p);
  ASSERT_GE(ph.nuclei.size(), 10u) << ph.warning;
  std::map<int, double> count;
  for (std::int32_t l : ph.labels)
  {
    if (l)
    {
      count[l] += 1.0;
    }
  }
  const double voxelVolume = p.spacing[0] * p.spacing[1] * p.spacing[2];
  double totalExpected = 0.0, totalCounted = 0.0;
  for (const auto& n : ph.nuclei)
  {
    const double expected = voxx::nucleus_volume(n) / voxelVolume;
    EXPECT_NEAR(count[n.label], expected, 0.04 * expected) << "nucleus " << n.label;
    totalExpected += expected;
    totalCounted += count[n.label];
  }
  EXPECT_NEAR(totalCounted, totalExpected, 0.01 * totalExpected);
}

TEST(NucleiPhantom, NucleiDoNotOverlapUnlessAllowed)
{
  NucleiPhantomParams p = noiseless();
  p.numberOfChannels = 1;
  p.numberOfNuclei = 60;
  p.radiusMin = 2.5;
  p.radiusMax = 4.0;
  p.maxPlacementAttempts = 5000;
  const NucleiPhantom separate = make(p);
  ASSERT_GE(separate.nuclei.size(), 20u);
  for (std::size_t a = 0; a < separate.nuclei.size(); ++a)
  {
    for (std::size_t b = a + 1; b < separate.nuclei.size(); ++b)
    {
      EXPECT_FALSE(voxx::nuclei_overlap(separate.nuclei[a], separate.nuclei[b]))
        << a << " and " << b;
    }
  }

  p.allowTouching = true;
  const NucleiPhantom touching = make(p);
  EXPECT_EQ(touching.nuclei.size(), 60u);
  int overlaps = 0;
  for (std::size_t a = 0; a < touching.nuclei.size(); ++a)
  {
    for (std::size_t b = a + 1; b < touching.nuclei.size(); ++b)
    {
      overlaps += voxx::nuclei_overlap(touching.nuclei[a], touching.nuclei[b]);
    }
  }
  EXPECT_GT(overlaps, 0) << "60 nuclei of radius 2.5-4 um in 25x25x24 um must collide";
}

TEST(NucleiPhantom, OverlapTestIsExactForSpheresAndAlignedEllipsoids)
{
  EXPECT_FALSE(voxx::nuclei_overlap(sphere(0, 0, 0, 1), sphere(2.01, 0, 0, 1)));
  EXPECT_TRUE(voxx::nuclei_overlap(sphere(0, 0, 0, 1), sphere(1.99, 0, 0, 1)));
  EXPECT_FALSE(voxx::nuclei_overlap(sphere(0, 0, 0, 1), sphere(0, 3.2, 0, 2)));
  EXPECT_TRUE(voxx::nuclei_overlap(sphere(0, 0, 0, 1), sphere(0, 2.9, 0, 2)));
  // Gap: two unit spheres 2.5 apart collide once each grows by 0.3.
  EXPECT_FALSE(voxx::nuclei_overlap(sphere(0, 0, 0, 1), sphere(2.5, 0, 0, 1), 0.2));
  EXPECT_TRUE(voxx::nuclei_overlap(sphere(0, 0, 0, 1), sphere(2.5, 0, 0, 1), 0.3));

  // Long thin ellipsoids side by side: bounding spheres overlap, the bodies do not.
  voxx::Nucleus a, b;
  a.semiAxes = b.semiAxes = { 4.0, 1.0, 1.0 };
  a.center = { 0, 0, 0 };
  b.center = { 0, 2.05, 0 };
  EXPECT_FALSE(voxx::nuclei_overlap(a, b));
  b.center = { 0, 1.95, 0 };
  EXPECT_TRUE(voxx::nuclei_overlap(a, b));
  // End to end along x: they meet at distance 8.
  b.center = { 8.05, 0, 0 };
  EXPECT_FALSE(voxx::nuclei_overlap(a, b));
  b.center = { 7.95, 0, 0 };
  EXPECT_TRUE(voxx::nuclei_overlap(a, b));
}

TEST(NucleiPhantom, OverlapTestAgreesWithPointSampling)
{
  // Random rotated pairs: whenever a sampled point lies in both, the test must say overlap;
  // whenever the test says disjoint, no sampled point may lie in both.
  voxx::PhantomRandom rng(99);
  NucleiPhantomParams p = noiseless();
  p.numberOfChannels = 1;
  p.numberOfNuclei = 2;
  p.allowTouching = true;
  p.dims[0] = p.dims[1] = p.dims[2] = 64;
  p.spacing[0] = p.spacing[1] = p.spacing[2] = 0.25;
  p.generateLabels = false;
  int disagreements = 0, overlapping = 0, disjoint = 0;
  for (int trial = 0; trial < 200; ++trial)
  {
    p.seed = 1000 + trial;
    NucleiPhantom ph;
    std::string error;
    ASSERT_TRUE(voxx::generate_nuclei_phantom(p, ph, error)) << error;
    ASSERT_EQ(ph.nuclei.size(), 2u);
    const auto& a = ph.nuclei[0];
    const auto& b = ph.nuclei[1];
    bool shared = false;
    for (int s = 0; s < 20000 && !shared; ++s)
    {
      // Uniform in a's bounding sphere.
      const double r = std::max({ a.semiAxes[0], a.semiAxes[1], a.semiAxes[2] });
      const double pt[3] = { a.center[0] + rng.uniform(-r, r), a.center[1] + rng.uniform(-r, r),
        a.center[2] + rng.uniform(-r, r) };
      shared = voxx::nucleus_radius2(a, pt) < 1.0 && voxx::nucleus_radius2(b, pt) < 1.0;
    }
    const bool overlap = voxx::nuclei_overlap(a, b);
    overlapping += overlap;
    disjoint += !overlap;
    disagreements += shared && !overlap;
  }
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(overlapping, 10);
  EXPECT_GT(disjoint, 10);
}

TEST(NucleiPhantom, CrowdedVolumeReportsFewerNuclei)
{
  NucleiPhantomParams p = noiseless();
  p.numberOfChannels = 1;
  p.numberOfNuclei = 500;
  p.maxPlacementAttempts = 200;
  const NucleiPhantom ph = make(p);
  EXPECT_LT(ph.nuclei.size(), 500u);
  EXPECT_GT(ph.nuclei.size(), 5u);
  EXPECT_NE(ph.warning.find("of 500"), std::string::npos) << ph.warning;
  std::int32_t maxLabel = 0;
  for (std::int32_t l : ph.labels)
  {
    maxLabel = std::max(maxLabel, l);
  }
  EXPECT_EQ(maxLabel, static_cast<std::int32_t>(ph.nuclei.size()));
}

TEST(NucleiPhantom, NucleiLieInsideTheVolume)
{
  NucleiPhantomParams p = noiseless();
  p.numberOfChannels = 1;
  p.numberOfNuclei = 30;
  const NucleiPhantom ph = make(p);
  for (const auto& n : ph.nuclei)
  {
    for (int k = 0; k < 3; ++k)
    {
      double h2 = 0.0;
      for (int j = 0; j < 3; ++j)
      {
        h2 += std::pow(n.rotation[3 * k + j] * n.semiAxes[j], 2);
      }
      const double h = std::sqrt(h2);
      EXPECT_GE(n.center[k] - h, -1e-9);
      EXPECT_LE(n.center[k] + h, (p.dims[k] - 1) * p.spacing[k] + 1e-9);
    }
  }
}

TEST(NucleiPhantom, AxisAlignedWhenOrientationIsNotRandom)
{
  NucleiPhantomParams p = noiseless();
  p.randomOrientation = false;
  p.numberOfChannels = 1;
  const NucleiPhantom ph = make(p);
  ASSERT_FALSE(ph.nuclei.empty());
  for (const auto& n : ph.nuclei)
  {
    const std::array<double, 9> identity{ 1, 0, 0, 0, 1, 0, 0, 0, 1 };
    EXPECT_EQ(n.rotation, identity);
  }
}

TEST(NucleiPhantom, SameSeedSameBytesOtherSeedOtherBytes)
{
  NucleiPhantomParams p;
  p.numberOfChannels = 4;
  p.numberOfThreads = 1;
  const NucleiPhantom a = make(p);
  p.numberOfThreads = 3;
  const NucleiPhantom b = make(p);
  EXPECT_EQ(a.intensities, b.intensities);
  EXPECT_EQ(a.labels, b.labels);
  ASSERT_EQ(a.nuclei.size(), b.nuclei.size());
  for (std::size_t n = 0; n < a.nuclei.size(); ++n)
  {
    EXPECT_EQ(a.nuclei[n].center, b.nuclei[n].center);
  }
  p.seed = 2;
  const NucleiPhantom c = make(p);
  EXPECT_NE(a.intensities, c.intensities);
  EXPECT_NE(a.labels, c.labels);
  EXPECT_NE(a.nuclei.front().center, c.nuclei.front().center);
}

TEST(NucleiPhantom, NoiselessLevelsMatchTheModel)
{
  NucleiPhantomParams p = noiseless();
  p.numberOfChannels = 4;
  p.background = 100.0;
  p.peakIntensity = 1000.0;
  const NucleiPhantom ph = make(p);
  ASSERT_FALSE(ph.nuclei.empty());
  const int nc = ph.numberOfChannels;
  const double innerDepth = 3.0 * p.edgeWidth + 0.5; // um
  double insideError = 0.0, insideCount = 0.0;
  double bgSum = 0.0, bgCount = 0.0;
  std::vector<double> envelopeSum(ph.nuclei.size()), envelopeCount(ph.nuclei.size());
  std::vector<double> punctaMax(ph.nuclei.size(), 0.0);
  double deepEnvelope = 0.0, deepCytoplasm = 0.0, deepCount = 0.0;
  double haloSum = 0.0, haloCount = 0.0;
  for_each_voxel(ph, [&](std::size_t idx, const double pt[3]) {
    const std::uint16_t* v = &ph.intensities[idx * nc];
    double nearest = std::numeric_limits<double>::infinity(); // lower bound on distance (um)
    for (std::size_t n = 0; n < ph.nuclei.size(); ++n)
    {
      const auto& nu = ph.nuclei[n];
      const double r = std::sqrt(voxx::nucleus_radius2(nu, pt));
      const double amin = std::min({ nu.semiAxes[0], nu.semiAxes[1], nu.semiAxes[2] });
      const double amax = std::max({ nu.semiAxes[0], nu.semiAxes[1], nu.semiAxes[2] });
      if (r < 1.0)
      {
        punctaMax[n] = std::max(punctaMax[n], double(v[2]));
      }
      if (std::fabs(r - 1.0) < 0.02)
      {
        envelopeSum[n] += v[1];
        envelopeCount[n] += 1.0;
      }
      // A point at normalized radius r is at least |1 - r| * amin from the surface.
      if (r < 1.0 - innerDepth / amin)
      {
        const double expected = p.background + p.peakIntensity * nu.brightness[0];
        insideError += std::fabs(v[0] - expected);
        insideCount += 1.0;
        deepEnvelope += v[1];
        deepCytoplasm += v[3];
        deepCount += 1.0;
      }
      if (r > 1.0)
      {
        nearest = std::min(nearest, (r - 1.0) * amin);
        // Within 1 um outside (at most (r - 1) * amax from the surface): cytoplasm.
        if ((r - 1.0) * amax < 1.0 && (r - 1.0) * amin > 3.0 * p.edgeWidth)
        {
          haloSum += v[3] - p.background;
          haloCount += 1.0;
        }
      }
      else
      {
        nearest = 0.0;
      }
    }
    if (nearest > 3.0 * p.cytoplasmThickness)
    {
      for (int c = 0; c < nc; ++c)
      {
        bgSum += v[c];
        bgCount += 1.0;
      }
    }
  });
  ASSERT_GT(insideCount, 1000.0);
  EXPECT_LT(insideError / insideCount, 1.0) << "stain inside deviates from the expected level";
  ASSERT_GT(bgCount, 1000.0);
  EXPECT_NEAR(bgSum / bgCount, p.background, 0.5);
  for (std::size_t n = 0; n < ph.nuclei.size(); ++n)
  {
    ASSERT_GT(envelopeCount[n], 0.0);
    EXPECT_GT(envelopeSum[n] / envelopeCount[n],
      p.background + 0.8 * p.peakIntensity * ph.nuclei[n].brightness[1])
      << "envelope at the surface of nucleus " << n + 1;
    EXPECT_GT(punctaMax[n], p.background + 0.5 * p.peakIntensity * ph.nuclei[n].brightness[2])
      << "puncta of nucleus " << n + 1;
  }
  EXPECT_LT(deepEnvelope / deepCount, p.background + 0.02 * p.peakIntensity);
  EXPECT_LT(deepCytoplasm / deepCount, p.background + 0.02 * p.peakIntensity);
  ASSERT_GT(haloCount, 100.0);
  EXPECT_GT(haloSum / haloCount, 0.15 * p.peakIntensity);
}

TEST(NucleiPhantom, ShotNoiseVarianceFollowsTheCameraModel)
{
  // A flat field (no nuclei): value = g * Poisson(E / g) + N(0, readNoise).
  struct Case
  {
    double background, peakIntensity, peakPhotons, readNoise;
  };
  for (const Case& c : { Case{ 50, 100, 100, 0 }, Case{ 50, 100, 100, 3 }, Case{ 500, 1000, 200, 2 },
         Case{ 10, 1000, 200, 0 }, Case{ 3000, 1000, 1000, 5 } })
  {
    NucleiPhantomParams p;
    p.numberOfNuclei = 0;
    p.numberOfChannels = 1;
    p.dims[0] = p.dims[1] = 128;
    p.dims[2] = 16;
    p.background = c.background;
    p.peakIntensity = c.peakIntensity;
    p.peakPhotons = c.peakPhotons;
    p.readNoise = c.readNoise;
    const NucleiPhantom ph = make(p);
    std::size_t i = 0;
    const Moments m = moments(static_cast<int>(ph.intensities.size()),
      [&] { return static_cast<double>(ph.intensities[i++]); });
    const double gain = c.peakIntensity / c.peakPhotons;
    // Rounding to integers adds 1/12 once read noise makes the values continuous.
    const double expectedVariance =
      gain * c.background + c.readNoise * c.readNoise + (c.readNoise > 0 ? 1.0 / 12.0 : 0.0);
    EXPECT_NEAR(m.mean, c.background, 0.01 * c.background + 0.05) << "background " << c.background;
    EXPECT_NEAR(m.variance, expectedVariance, 0.03 * expectedVariance)
      << "background " << c.background << " gain " << gain << " read noise " << c.readNoise;
  }
}

TEST(NucleiPhantom, NoiseInsideNucleiScalesWithTheSignal)
{
  // Gain 1: variance equals the mean (plus read noise) inside nuclei too.
  NucleiPhantomParams p;
  p.numberOfChannels = 1;
  p.peakIntensity = 400.0;
  p.peakPhotons = 400.0;
  p.readNoise = 0.0;
  p.brightnessVariation = 0.0;
  p.edgeWidth = 0.0;
  p.numberOfNuclei = 20;
  const NucleiPhantom ph = make(p);
  double sum = 0.0, sum2 = 0.0, n = 0.0;
  for (std::size_t idx = 0; idx < ph.labels.size(); ++idx)
  {
    if (ph.labels[idx])
    {
      sum += ph.intensities[idx];
      sum2 += double(ph.intensities[idx]) * ph.intensities[idx];
      n += 1.0;
    }
  }
  ASSERT_GT(n, 10000.0);
  const double mean = sum / n, variance = sum2 / n - mean * mean;
  const double expected = p.background + p.peakIntensity;
  EXPECT_NEAR(mean, expected, 0.01 * expected);
  EXPECT_NEAR(variance, mean, 0.05 * mean);
}

TEST(PhantomRandom, PoissonAndNormalMoments)
{
  voxx::PhantomRandom rng(7);
  for (double mean : { 0.3, 2.0, 9.99, 10.0, 37.5, 1000.0, 1e5 })
  {
    const Moments m = moments(400000, [&] { return rng.poisson(mean); });
    EXPECT_NEAR(m.mean, mean, 5.0 * std::sqrt(mean / 400000.0)) << "mean " << mean;
    EXPECT_NEAR(m.variance, mean, 0.02 * mean) << "mean " << mean;
  }
  EXPECT_EQ(rng.poisson(0.0), 0.0);
  EXPECT_EQ(rng.poisson(-1.0), 0.0);
  const Moments g = moments(400000, [&] { return rng.normal(); });
  EXPECT_NEAR(g.mean, 0.0, 0.01);
  EXPECT_NEAR(g.variance, 1.0, 0.01);
  // Integers only, never negative.
  for (int i = 0; i < 10000; ++i)
  {
    const double k = rng.poisson(25.0);
    ASSERT_GE(k, 0.0);
    ASSERT_EQ(k, std::floor(k));
  }
}

TEST(NucleiPhantom, InvalidParametersGiveErrorsNotCrashes)
{
  struct Case
  {
    const char* expect; // a word the message must contain
    void (*edit)(NucleiPhantomParams&);
  };
  const Case cases[] = {
    { "dims[0]", [](NucleiPhantomParams& p) { p.dims[0] = 0; } },
    { "dims[2]", [](NucleiPhantomParams& p) { p.dims[2] = -5; } },
    { "spacing[1]", [](NucleiPhantomParams& p) { p.spacing[1] = 0.0; } },
    { "spacing[2]", [](NucleiPhantomParams& p) { p.spacing[2] = std::nan(""); } },
    { "numberOfChannels", [](NucleiPhantomParams& p) { p.numberOfChannels = 0; } },
    { "numberOfChannels", [](NucleiPhantomParams& p) { p.numberOfChannels = 5; } },
    { "numberOfNuclei", [](NucleiPhantomParams& p) { p.numberOfNuclei = -1; } },
    { "radius", [](NucleiPhantomParams& p) { p.radiusMin = 0.0; } },
    { "radius", [](NucleiPhantomParams& p) { p.radiusMin = 5.0; p.radiusMax = 4.0; } },
    { "radius", [](NucleiPhantomParams& p) { p.radiusMax = std::numeric_limits<double>::infinity(); } },
    { "readNoise", [](NucleiPhantomParams& p) { p.readNoise = -1.0; } },
    { "background", [](NucleiPhantomParams& p) { p.background = -3.0; } },
    { "edgeWidth", [](NucleiPhantomParams& p) { p.edgeWidth = -0.1; } },
    { "peakPhotons", [](NucleiPhantomParams& p) { p.peakPhotons = std::nan(""); } },
    { "brightnessVariation", [](NucleiPhantomParams& p) { p.brightnessVariation = 1.5; } },
    { "maxOutputBytes", [](NucleiPhantomParams& p) { p.dims[0] = p.dims[1] = p.dims[2] = 100000; } },
    { "2^64", [](NucleiPhantomParams& p) { p.dims[0] = p.dims[1] = p.dims[2] = INT_MAX; } },
    { "maxOutputBytes", [](NucleiPhantomParams& p) { p.maxOutputBytes = 1000; } },
    { "maxPlacementAttempts", [](NucleiPhantomParams& p) { p.maxPlacementAttempts = 0; } },
  };
  for (const Case& c : cases)
  {
    NucleiPhantomParams p;
    c.edit(p);
    NucleiPhantom out;
    out.intensities.assign(10, 1); // must be cleared
    std::string error;
    EXPECT_FALSE(voxx::generate_nuclei_phantom(p, out, error)) << c.expect;
    EXPECT_NE(error.find(c.expect), std::string::npos) << "message: " << error;
    EXPECT_TRUE(out.intensities.empty());
    EXPECT_TRUE(out.labels.empty());
    EXPECT_TRUE(out.nuclei.empty());
    std::string again;
    EXPECT_FALSE(voxx::validate_nuclei_phantom_params(p, again));
    EXPECT_EQ(again, error);
  }
  // Edge cases that are valid: a single voxel, no nuclei, nuclei that cannot fit.
  NucleiPhantomParams p;
  p.dims[0] = p.dims[1] = p.dims[2] = 1;
  const NucleiPhantom one = make(p);
  EXPECT_EQ(one.intensities.size(), 2u);
  EXPECT_TRUE(one.nuclei.empty());
  EXPECT_FALSE(one.warning.empty());
}

TEST(NucleiPhantom, ProgressIsMonotonicAndAbortStops)
{
  NucleiPhantomParams p;
  p.numberOfThreads = 1; // with more, only the calling thread's slices report
  std::vector<double> seen;
  NucleiPhantom out;
  std::string error;
  ASSERT_TRUE(voxx::generate_nuclei_phantom(p, out, error, [&](double f) {
    seen.push_back(f);
    return true;
  })) << error;
  ASSERT_GE(seen.size(), static_cast<std::size_t>(p.dims[2]));
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_GE(seen.front(), 0.0);
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);

  for (double abortAt : { 0.0, 0.5 })
  {
    int calls = 0;
    NucleiPhantom aborted;
    std::string why;
    EXPECT_FALSE(voxx::generate_nuclei_phantom(p, aborted, why, [&](double f) {
      ++calls;
      return f <= abortAt ? abortAt > 0.0 : false;
    }));
    EXPECT_EQ(why, "aborted");
    EXPECT_TRUE(aborted.intensities.empty());
    EXPECT_TRUE(aborted.labels.empty());
    EXPECT_TRUE(aborted.nuclei.empty());
    EXPECT_LT(calls, static_cast<int>(seen.size()));
  }
}

TEST(NucleiPhantom, WithoutLabelsAndIntoCallerBuffers)
{
  NucleiPhantomParams p;
  p.generateLabels = false;
  const NucleiPhantom ph = make(p);
  EXPECT_TRUE(ph.labels.empty());
  EXPECT_FALSE(ph.nuclei.empty());

  p.generateLabels = true;
  const NucleiPhantom ref = make(p);
  std::vector<std::uint16_t> values(ref.intensities.size());
  std::vector<std::int32_t> labels(ref.labels.size(), -7);
  std::vector<voxx::Nucleus> nuclei;
  std::string warning, error;
  ASSERT_TRUE(voxx::generate_nuclei_phantom_into(
    p, values.data(), labels.data(), nuclei, warning, error))
    << error;
  EXPECT_EQ(values, ref.intensities);
  EXPECT_EQ(labels, ref.labels);
  EXPECT_EQ(values, ph.intensities) << "labels must not change the intensities";
  EXPECT_FALSE(voxx::generate_nuclei_phantom_into(p, nullptr, nullptr, nuclei, warning, error));
}

