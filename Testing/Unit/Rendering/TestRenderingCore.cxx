// Unit tests of the VTK-free Rendering core: BlockMinMaxGrid against brute force, percentiles
// against a sort, channel tables against their formulas.
#include "BlockMinMaxGrid.h"
#include "ChannelLut.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <type_traits>
#include <vector>

namespace
{

using voxx::BlockMinMaxGrid;
using voxx::VolumeView;

template <typename T>
std::vector<T> random_volume(std::size_t n, std::mt19937& rng, double nanFraction = 0.0)
{
  std::vector<T> v(n);
  if constexpr (std::is_floating_point<T>::value)
  {
    std::uniform_real_distribution<double> d(-1000.0, 1000.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (auto& x : v)
    {
      x = u(rng) < nanFraction ? std::numeric_limits<T>::quiet_NaN() : static_cast<T>(d(rng));
    }
  }
  else
  {
    std::uniform_int_distribution<long long> d(
      std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max());
    for (auto& x : v)
    {
      x = static_cast<T>(d(rng));
    }
  }
  return v;
}

// The definition, voxel by voxel: block b covers [b·B, min(b·B + B, n − 1)] on each axis.
template <typename T>
void brute_force(const std::vector<T>& data, const std::array<int, 3>& dims, int comps, int bs,
  std::vector<double>& mins, std::vector<double>& maxs, std::array<int, 3>& bdims)
{
  for (int a = 0; a < 3; ++a)
  {
    bdims[a] = (dims[a] + bs - 1) / bs;
  }
  const std::size_t count = static_cast<std::size_t>(bdims[0]) * bdims[1] * bdims[2];
  mins.assign(count * comps, std::numeric_limits<double>::infinity());
  maxs.assign(count * comps, -std::numeric_limits<double>::infinity());
  for (int bz = 0; bz < bdims[2]; ++bz)
    for (int by = 0; by < bdims[1]; ++by)
      for (int bx = 0; bx < bdims[0]; ++bx)
      {
        const std::size_t b = (static_cast<std::size_t>(bz) * bdims[1] + by) * bdims[0] + bx;
        for (int z = bz * bs; z <= std::min(bz * bs + bs, dims[2] - 1); ++z)
          for (int y = by * bs; y <= std::min(by * bs + bs, dims[1] - 1); ++y)
            for (int x = bx * bs; x <= std::min(bx * bs + bs, dims[0] - 1); ++x)
              for (int c = 0; c < comps; ++c)
              {
                const double v = static_cast<double>(
                  data[((static_cast<std::size_t>(z) * dims[1] + y) * dims[0] + x) * comps + c]);
                if (std::isnan(v))
                {
                  continue;
                }
                mins[b * comps + c] = std::min(mins[b * comps + c], v);
                maxs[b * comps + c] = std::max(maxs[b * comps + c], v);
              }
      }
}

template <typename T>
void check_against_brute_force(std::mt19937& rng, double nanFraction = 0.0)
{
  const std::array<int, 3> shapes[] = { { { 1, 1, 1 } }, { { 8, 8, 8 } }, { { 17, 9, 5 } },
    { { 33, 20, 13 } }, { { 9, 1, 16 } }, { { 2, 31, 7 } } };
  const int blockSizes[] = { 8, 4, 3, 1 };
  int run = 0;
  for (const auto& dims : shapes)
  {
    for (int comps = 1; comps <= 4; ++comps)
    {
      for (int bs : blockSizes)
      {
        const std::size_t n = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2] * comps;
        const std::vector<T> data = random_volume<T>(n, rng, nanFraction);
        VolumeView view;
        view.data = data.data();
        view.type = voxx::scalar_type_of<T>();
        view.dims = dims;
        view.components = comps;
        BlockMinMaxGrid::Options opt;
        opt.blockSize = bs;
        opt.maxThreads = 1 + (run++ % 3);
        BlockMinMaxGrid grid;
        ASSERT_EQ(grid.build(view, opt), BlockMinMaxGrid::Status::Ok) << grid.error();

        std::vector<double> mins, maxs;
        std::array<int, 3> bdims;
        brute_force(data, dims, comps, bs, mins, maxs, bdims);
        ASSERT_EQ(grid.block_dims(), bdims);
        ASSERT_EQ(grid.components(), comps);
        ASSERT_EQ(grid.block_count() * comps, mins.size());
        for (std::size_t i = 0; i < mins.size(); ++i)
        {
          ASSERT_EQ(grid.min_values()[i], mins[i])
            << voxx::scalar_type_name(view.type) << " dims " << dims[0] << "x" << dims[1] << "x"
            << dims[2] << " comps " << comps << " block " << bs << " entry " << i;
          ASSERT_EQ(grid.max_values()[i], maxs[i]);
        }
      }
    }
  }
}

TEST(BlockMinMaxGrid, MatchesBruteForceUInt8)
{
  std::mt19937 rng(1);
  check_against_brute_force<std::uint8_t>(rng);
}
TEST(BlockMinMaxGrid, MatchesBruteForceInt8)
{
  std::mt19937 rng(2);
  check_against_brute_force<std::int8_t>(rng);
}
TEST(BlockMinMaxGrid, MatchesBruteForceUInt16)
{
  std::mt19937 rng(3);
  check_against_brute_force<std::uint16_t>(rng);
}
TEST(BlockMinMaxGrid, MatchesBruteForceInt16)
{
  std::mt19937 rng(4);
  check_against_brute_force<std::int16_t>(rng);
}
TEST(BlockMinMaxGrid, MatchesBruteForceInt32AndUInt32)
{
  std::mt19937 rng(5);
  check_against_brute_force<std::int32_t>(rng);
  check_against_brute_force<std::uint32_t>(rng);
}
TEST(BlockMinMaxGrid, MatchesBruteForceFloatWithNaN)
{
  std::mt19937 rng(6);
  check_against_brute_force<float>(rng, 0.05);
  check_against_brute_force<double>(rng, 0.05);
}

// component_grid gives what build() gives for that component copied out alone.
TEST(BlockMinMaxGrid, ComponentGridEqualsTheGridOfTheComponent)
{
  const int nx = 21, ny = 10, nz = 13, nc = 3;
  std::mt19937 rng(11);
  std::vector<float> v(std::size_t(nx) * ny * nz * nc);
  for (float& x : v)
    x = std::uniform_real_distribution<float>(-5, 5)(rng);
  v[7 * nc + 1] = std::numeric_limits<float>::quiet_NaN();
  BlockMinMaxGrid::Options o;
  o.blockSize = 4;
  BlockMinMaxGrid all;
  ASSERT_EQ(all.build(voxx::make_volume_view(v.data(), nx, ny, nz, nc), o), BlockMinMaxGrid::Status::Ok);
  for (int c = 0; c < nc; ++c)
  {
    std::vector<float> one(std::size_t(nx) * ny * nz);
    for (std::size_t i = 0; i < one.size(); ++i)
      one[i] = v[i * nc + std::size_t(c)];
    BlockMinMaxGrid ref, part;
    ASSERT_EQ(ref.build(voxx::make_volume_view(one.data(), nx, ny, nz), o), BlockMinMaxGrid::Status::Ok);
    ASSERT_TRUE(all.component_grid(c, part));
    EXPECT_EQ(part.components(), 1);
    EXPECT_EQ(part.block_size(), ref.block_size());
    EXPECT_EQ(part.volume_dims(), ref.volume_dims());
    EXPECT_EQ(part.block_dims(), ref.block_dims());
    ASSERT_EQ(part.block_count(), ref.block_count());
    for (std::size_t b = 0; b < ref.block_count(); ++b)
    {
      const double m0 = ref.min(b, 0), m1 = part.min(b, 0), x0 = ref.max(b, 0), x1 = part.max(b, 0);
      EXPECT_TRUE(m0 == m1 || (m0 != m0 && m1 != m1)) << "component " << c << " block " << b;
      EXPECT_TRUE(x0 == x1 || (x0 != x0 && x1 != x1)) << "component " << c << " block " << b;
    }
    EXPECT_NE(part.serial(), 0u);
    EXPECT_NE(part.serial(), all.serial());
  }
  BlockMinMaxGrid none;
  EXPECT_FALSE(all.component_grid(nc, none));
  EXPECT_TRUE(none.empty());
  EXPECT_FALSE(BlockMinMaxGrid().component_grid(0, none));
}

TEST(BlockMinMaxGrid, OverlapCoversTheNextVoxel)
{
  // One bright voxel on a block border (x = 8) is in block 0 (as its overlap) and block 1.
  std::vector<std::uint16_t> v(20 * 3 * 3, 0);
  v[(1 * 3 + 1) * 20 + 8] = 1000;
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(voxx::make_volume_view(v.data(), 20, 3, 3)), BlockMinMaxGrid::Status::Ok);
  EXPECT_EQ(grid.block_dims(), (std::array<int, 3>{ { 3, 1, 1 } }));
  EXPECT_EQ(grid.max(grid.block_index(0, 0, 0), 0), 1000.0);
  EXPECT_EQ(grid.max(grid.block_index(1, 0, 0), 0), 1000.0);
  EXPECT_EQ(grid.max(grid.block_index(2, 0, 0), 0), 0.0);
  EXPECT_EQ(grid.block_of_voxel(8, 1, 1), grid.block_index(1, 0, 0));
  EXPECT_EQ(grid.block_extent(0, 0, 0), (std::array<int, 6>{ { 0, 8, 0, 2, 0, 2 } }));
  EXPECT_EQ(grid.block_extent(2, 0, 0), (std::array<int, 6>{ { 16, 19, 0, 2, 0, 2 } }));
}

TEST(BlockMinMaxGrid, EmptyBlocksUnderOpacity)
{
  // Two channels: channel 0 has a bright spot at (20, 5, 11); channel 1 is dim everywhere.
  const int nx = 32, ny = 12, nz = 24;
  std::vector<std::uint8_t> v(static_cast<std::size_t>(nx) * ny * nz * 2, 10);
  v[((11 * ny + 5) * nx + 20) * 2] = 200;
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(voxx::make_volume_view(v.data(), nx, ny, nz, 2)),
    BlockMinMaxGrid::Status::Ok);

  voxx::VisibleRanges visible(2);
  visible[0].push_back({ 100.0, std::numeric_limits<double>::infinity() });
  // Channel 1 visible only at [50, 60]: never present.
  visible[1].push_back({ 50.0, 60.0 });
  const auto mask = grid.visibility_mask(visible);
  std::size_t visibleCount = 0;
  for (int bz = 0; bz < grid.block_dims()[2]; ++bz)
    for (int by = 0; by < grid.block_dims()[1]; ++by)
      for (int bx = 0; bx < grid.block_dims()[0]; ++bx)
      {
        const auto e = grid.block_extent(bx, by, bz);
        const bool covers = 20 >= e[0] && 20 <= e[1] && 5 >= e[2] && 5 <= e[3] && 11 >= e[4] &&
          11 <= e[5];
        const std::size_t b = grid.block_index(bx, by, bz);
        EXPECT_EQ(mask[b] != 0, covers) << bx << " " << by << " " << bz;
        EXPECT_EQ(grid.is_block_empty(b, visible), !covers);
        visibleCount += covers;
      }
  EXPECT_EQ(visibleCount, 1u); // (20, 5, 11) lies inside one block only
  EXPECT_EQ(grid.count_empty_blocks(visible), grid.block_count() - 1);

  // Channel 1 visible at its value: everything visible. No ranges at all: everything empty.
  visible[1] = { { 10.0, 10.0 } };
  EXPECT_EQ(grid.count_empty_blocks(visible), 0u);
  EXPECT_EQ(grid.count_empty_blocks(voxx::VisibleRanges()), grid.block_count());
}

TEST(BlockMinMaxGrid, AllNaNBlockIsEmpty)
{
  std::vector<float> v(4 * 4 * 4, std::numeric_limits<float>::quiet_NaN());
  BlockMinMaxGrid grid;
  ASSERT_EQ(grid.build(voxx::make_volume_view(v.data(), 4, 4, 4)), BlockMinMaxGrid::Status::Ok);
  voxx::VisibleRanges all(1, { voxx::ValueInterval() });
  EXPECT_TRUE(grid.is_block_empty(0, all));
}

TEST(BlockMinMaxGrid, InvalidArguments)
{
  std::vector<std::uint8_t> v(8, 0);
  BlockMinMaxGrid grid;
  VolumeView view = voxx::make_volume_view(v.data(), 2, 2, 2);
  view.components = 5;
  EXPECT_EQ(grid.build(view), BlockMinMaxGrid::Status::InvalidArgument);
  EXPECT_NE(grid.error().find("components"), std::string::npos);
  view.components = 1;
  view.dims = { { 2, 0, 2 } };
  EXPECT_EQ(grid.build(view), BlockMinMaxGrid::Status::InvalidArgument);
  view.dims = { { 2, 2, 2 } };
  view.data = nullptr;
  EXPECT_EQ(grid.build(view), BlockMinMaxGrid::Status::InvalidArgument);
  view.data = v.data();
  BlockMinMaxGrid::Options opt;
  opt.blockSize = 0;
  EXPECT_EQ(grid.build(view, opt), BlockMinMaxGrid::Status::InvalidArgument);
  EXPECT_TRUE(grid.empty());
  EXPECT_EQ(grid.build(view), BlockMinMaxGrid::Status::Ok);
  EXPECT_FALSE(grid.empty());
}

TEST(BlockMinMaxGrid, ProgressThreadsAndAbort)
{
  const int nx = 40, ny = 40, nz = 130; // 17 z layers of blocks
  std::mt19937 rng(7);
  const auto v = random_volume<std::uint16_t>(static_cast<std::size_t>(nx) * ny * nz, rng);
  BlockMinMaxGrid grid;
  BlockMinMaxGrid::Options opt;
  opt.maxThreads = 2;
  std::vector<double> seen;
  opt.progress = [&](double f) {
    seen.push_back(f);
    return true;
  };
  ASSERT_EQ(grid.build(voxx::make_volume_view(v.data(), nx, ny, nz), opt),
    BlockMinMaxGrid::Status::Ok);
  EXPECT_EQ(grid.threads_used(), 2);
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1.0), 1); // completion reported once

  // More threads than layers: bounded by the layers.
  opt.maxThreads = 64;
  ASSERT_EQ(grid.build(voxx::make_volume_view(v.data(), nx, ny, 9), opt),
    BlockMinMaxGrid::Status::Ok);
  EXPECT_EQ(grid.threads_used(), 2);

  int calls = 0;
  opt.maxThreads = 1;
  opt.progress = [&](double) { return ++calls < 3; };
  EXPECT_EQ(grid.build(voxx::make_volume_view(v.data(), nx, ny, nz), opt),
    BlockMinMaxGrid::Status::Aborted);
  EXPECT_EQ(calls, 3);
  EXPECT_TRUE(grid.empty());
  EXPECT_FALSE(grid.error().empty());
}

// ---- percentiles -------------------------------------------------------------------------------

template <typename T>
std::vector<double> sorted_reference(const std::vector<T>& data, int comps, int c)
{
  std::vector<double> s;
  for (std::size_t i = c; i < data.size(); i += comps)
  {
    const double v = static_cast<double>(data[i]);
    if (!std::isnan(v))
    {
      s.push_back(v);
    }
  }
  std::sort(s.begin(), s.end());
  return s;
}

double reference_percentile(const std::vector<double>& sorted, double p)
{
  const auto r = static_cast<std::size_t>(std::floor(p / 100.0 * (sorted.size() - 1)));
  return sorted[r];
}

template <typename T>
void check_percentiles(std::mt19937& rng, std::size_t voxels, double nanFraction = 0.0)
{
  const std::vector<double> ps = { 0.0, 0.5, 1.0, 25.0, 50.0, 99.8, 100.0 };
  for (int comps = 1; comps <= 3; ++comps)
  {
    const auto data = random_volume<T>(voxels * comps, rng, nanFraction);
    VolumeView view = voxx::make_volume_view(data.data(), static_cast<int>(voxels), 1, 1, comps);
    for (int c = 0; c < comps; ++c)
    {
      const auto sorted = sorted_reference(data, comps, c);
      const auto r = voxx::compute_percentiles(view, c, ps);
      ASSERT_TRUE(r.ok) << r.error;
      ASSERT_EQ(r.sampleCount, sorted.size());
      for (std::size_t k = 0; k < ps.size(); ++k)
      {
        EXPECT_EQ(r.values[k], reference_percentile(sorted, ps[k]))
          << voxx::scalar_type_name(view.type) << " p " << ps[k] << " comp " << c;
      }
    }
  }
}

TEST(Percentiles, MatchSortedReferenceAllTypes)
{
  std::mt19937 rng(11);
  check_percentiles<std::uint8_t>(rng, 5001);
  check_percentiles<std::int8_t>(rng, 777);
  check_percentiles<std::uint16_t>(rng, 20000);
  check_percentiles<std::int16_t>(rng, 20000);
  check_percentiles<std::uint32_t>(rng, 20000);
  check_percentiles<std::int32_t>(rng, 20000);
  check_percentiles<float>(rng, 20000, 0.01);
  check_percentiles<double>(rng, 20000, 0.01);
  check_percentiles<float>(rng, 1);
}

TEST(Percentiles, RefinesCrowdedBinsAndInfinities)
{
  // 300 000 values packed in [1, 1.001] plus outliers at ±1e30 and ±inf: one histogram bin over
  // the whole range holds nearly all samples, so the search must refine several times.
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> d(1.0, 1.001);
  std::vector<double> v(300000);
  for (auto& x : v)
  {
    x = d(rng);
  }
  v[5] = 1e30;
  v[6] = -1e30;
  v[7] = std::numeric_limits<double>::infinity();
  v[8] = -std::numeric_limits<double>::infinity();
  v[9] = std::numeric_limits<double>::quiet_NaN();
  for (int i = 10; i < 100000; ++i)
  {
    v[i] = 1.0005; // a crowd of equal values too
  }
  const auto sorted = sorted_reference(v, 1, 0);
  const std::vector<double> ps = { 0.0, 0.0001, 0.5, 10.0, 33.3, 50.0, 99.8, 99.9999, 100.0 };
  const auto r =
    voxx::compute_percentiles(voxx::make_volume_view(v.data(), 300000, 1, 1), 0, ps);
  ASSERT_TRUE(r.ok) << r.error;
  for (std::size_t k = 0; k < ps.size(); ++k)
  {
    EXPECT_EQ(r.values[k], reference_percentile(sorted, ps[k])) << "p " << ps[k];
  }
}

TEST(Percentiles, Errors)
{
  std::vector<float> nan(10, std::numeric_limits<float>::quiet_NaN());
  auto r = voxx::compute_percentiles(voxx::make_volume_view(nan.data(), 10, 1, 1), 0, { 50.0 });
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.error.empty());
  std::vector<std::uint8_t> v(10, 1);
  const auto view = voxx::make_volume_view(v.data(), 5, 1, 1, 2);
  EXPECT_FALSE(voxx::compute_percentiles(view, 2, { 50.0 }).ok);
  EXPECT_FALSE(voxx::compute_percentiles(view, 0, { 101.0 }).ok);
  EXPECT_FALSE(voxx::auto_contrast(view, 0, 60.0, 40.0).ok);
  EXPECT_TRUE(voxx::auto_contrast(view, 1).ok);
}

TEST(AutoContrast, DefaultPercentiles)
{
  // 0..999 each once: rank floor(0.005·999) = 4 and floor(0.998·999) = 997.
  std::vector<std::uint16_t> v(1000);
  for (int i = 0; i < 1000; ++i)
  {
    v[(i * 7919) % 1000] = static_cast<std::uint16_t>(i);
  }
  const auto range = voxx::auto_contrast(voxx::make_volume_view(v.data(), 10, 10, 10), 0);
  ASSERT_TRUE(range.ok);
  EXPECT_EQ(range.low, 4.0);
  EXPECT_EQ(range.high, 997.0);
}

// ---- dyes and tables ---------------------------------------------------------------------------

TEST(ChannelLut, DyesNamesAndDefaults)
{
  for (int i = 0; i < voxx::DyeCount; ++i)
  {
    const auto d = static_cast<voxx::Dye>(i);
    voxx::Dye back;
    ASSERT_TRUE(voxx::dye_from_name(voxx::dye_name(d), back)) << voxx::dye_name(d);
    EXPECT_EQ(back, d);
  }
  voxx::Dye d;
  EXPECT_TRUE(voxx::dye_from_name("Alexa Fluor 488", d));
  EXPECT_EQ(d, voxx::Dye::Alexa488);
  EXPECT_TRUE(voxx::dye_from_name("far-red", d));
  EXPECT_EQ(d, voxx::Dye::Cy5);
  EXPECT_TRUE(voxx::dye_from_name("hoechst", d));
  EXPECT_EQ(d, voxx::Dye::Hoechst);
  EXPECT_FALSE(voxx::dye_from_name("unobtainium", d));

  EXPECT_EQ(voxx::dye_colour(voxx::Dye::GFP).g, 1.0);
  EXPECT_EQ(voxx::dye_colour(voxx::Dye::GFP).r, 0.0);
  EXPECT_GT(voxx::dye_colour(voxx::Dye::DAPI).b, voxx::dye_colour(voxx::Dye::DAPI).g);
  EXPECT_EQ(voxx::dye_colour(voxx::Dye::Cy5).r, 1.0);
  EXPECT_EQ(voxx::dye_colour(voxx::Dye::Cy5).b, 1.0);

  EXPECT_EQ(voxx::default_dye(0, 1), voxx::Dye::Grey);
  EXPECT_EQ(voxx::default_dye(0, 2), voxx::Dye::GFP);
  EXPECT_EQ(voxx::default_dye(1, 2), voxx::Dye::Cy5);
  EXPECT_EQ(voxx::default_dye(0, 3), voxx::Dye::DAPI);
  EXPECT_EQ(voxx::default_dye(2, 3), voxx::Dye::mCherry);
  EXPECT_EQ(voxx::default_dye(3, 4), voxx::Dye::Cy5);
}

TEST(ChannelLut, TableValues)
{
  voxx::ChannelLutParams p;
  p.colour = voxx::dye_colour(voxx::Dye::mCherry);
  p.low = 100.0;
  p.high = 300.0;
  p.maxOpacity = 0.8;
  const auto t = voxx::build_channel_table(p, 5);
  ASSERT_EQ(t.size(), 5);
  const float expected[5] = { 0.0f, 0.2f, 0.4f, 0.6f, 0.8f };
  for (int i = 0; i < 5; ++i)
  {
    EXPECT_DOUBLE_EQ(t.value_of(i), 100.0 + 50.0 * i);
    EXPECT_FLOAT_EQ(t.opacity[i], expected[i]);
    EXPECT_FLOAT_EQ(t.rgb[3 * i + 0], 1.0f);
    EXPECT_FLOAT_EQ(t.rgb[3 * i + 1], 0.0f);
    EXPECT_FLOAT_EQ(t.rgb[3 * i + 2], 0.0f);
  }
  EXPECT_EQ(voxx::opacity_at(p, 50.0), 0.0);
  EXPECT_DOUBLE_EQ(voxx::opacity_at(p, 1e9), 0.8);

  p.opacityGamma = 2.0;
  p.colourRamp = voxx::ColourRamp::FromBlack;
  const auto g = voxx::build_channel_table(p, 3);
  EXPECT_FLOAT_EQ(g.opacity[1], 0.8f * 0.25f);
  EXPECT_FLOAT_EQ(g.rgb[3 * 1 + 0], 0.5f);
  EXPECT_FLOAT_EQ(g.rgb[3 * 2 + 0], 1.0f);
  EXPECT_FLOAT_EQ(g.rgb[0], 0.0f);

  // Degenerate contrast (constant channel): a step at low.
  p.high = p.low;
  EXPECT_EQ(voxx::opacity_at(p, p.low), 0.0);
  EXPECT_DOUBLE_EQ(voxx::opacity_at(p, p.low + 1e-9), 0.8);
  const auto s = voxx::build_channel_table(p, 2);
  EXPECT_EQ(s.rangeHigh, p.low + 1.0);
}

TEST(ChannelLut, VisibleIntervalsAgreeWithTheRamp)
{
  voxx::ChannelLutParams p;
  p.low = 10.0;
  p.high = 20.0;
  const auto iv = voxx::visible_intervals(p);
  ASSERT_EQ(iv.size(), 1u);
  EXPECT_EQ(iv[0].low, 10.0);
  EXPECT_TRUE(std::isinf(iv[0].high));
  p.maxOpacity = 0.0;
  EXPECT_TRUE(voxx::visible_intervals(p).empty());

  // A hand-made table 0 0 1 1 0 0 1 over [0, 6].
  voxx::ChannelTable t;
  t.rangeLow = 0.0;
  t.rangeHigh = 6.0;
  t.opacity = { 0, 0, 1, 1, 0, 0, 1 };
  t.rgb.assign(21, 1.0f);
  const auto tv = voxx::visible_intervals(t);
  ASSERT_EQ(tv.size(), 2u);
  EXPECT_EQ(tv[0].low, 1.0);
  EXPECT_EQ(tv[0].high, 4.0);
  EXPECT_EQ(tv[1].low, 5.0);
  EXPECT_TRUE(std::isinf(tv[1].high));
  t.opacity = { 1, 0, 0, 0, 0, 0, 0 };
  const auto first = voxx::visible_intervals(t);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_TRUE(std::isinf(first[0].low) && first[0].low < 0);
  EXPECT_EQ(first[0].high, 1.0);
}

} // namespace
