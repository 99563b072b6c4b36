// GPU block_min_max against a brute-force CPU reference written here. Tests that need a GPU
// call GTEST_SKIP() when there is none (ctest shows them as skipped); argument checks and
// device errors need no GPU and run everywhere.
#include "CudaTestSupport.h"
#include "VoxxCuda.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <iostream>
#include <random>
#include <type_traits>
#include <vector>

namespace
{

using voxx::cuda::BlockMinMaxResult;
using voxx::cuda::Context;
using voxx::cuda::SampleType;
using voxx::cuda::VolumeDesc;

template <typename T>
constexpr SampleType sample_type_of()
{
  if constexpr (std::is_same<T, std::uint8_t>::value)
    return SampleType::UInt8;
  else if constexpr (std::is_same<T, std::uint16_t>::value)
    return SampleType::UInt16;
  else if constexpr (std::is_same<T, std::int16_t>::value)
    return SampleType::Int16;
  else
    return SampleType::Float32;
}

template <typename T>
std::vector<T> random_volume(std::size_t n, std::mt19937& rng, double nanFraction)
{
  std::vector<T> v(n);
  if constexpr (std::is_floating_point<T>::value)
  {
    std::uniform_real_distribution<float> d(-1e4f, 1e4f);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (auto& x : v)
    {
      x = u(rng) < nanFraction ? std::numeric_limits<float>::quiet_NaN() : d(rng);
    }
  }
  else
  {
    std::uniform_int_distribution<int> d(std::numeric_limits<T>::lowest(),
      std::numeric_limits<T>::max());
    for (auto& x : v)
    {
      x = static_cast<T>(d(rng));
    }
  }
  return v;
}

// The definition, voxel by voxel (same as voxx::BlockMinMaxGrid's).
template <typename T>
void cpu_reference(const std::vector<T>& data, const int dims[3], int comps, int bs,
  std::vector<float>& mins, std::vector<float>& maxs, int bdims[3])
{
  for (int a = 0; a < 3; ++a)
  {
    bdims[a] = (dims[a] + bs - 1) / bs;
  }
  const std::size_t count = static_cast<std::size_t>(bdims[0]) * bdims[1] * bdims[2];
  mins.assign(count * comps, std::numeric_limits<float>::infinity());
  maxs.assign(count * comps, -std::numeric_limits<float>::infinity());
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
                const float v = static_cast<float>(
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
void check_type(double nanFraction = 0.0)
{
  std::mt19937 rng(42);
  const int shapes[][3] = { { 1, 1, 1 }, { 8, 8, 8 }, { 17, 9, 5 }, { 33, 20, 13 },
    { 9, 1, 16 }, { 130, 67, 41 } };
  const int blockSizes[] = { 8, 4, 3, 1, 16 };
  Context ctx;
  for (const auto& dims : shapes)
    for (int comps = 1; comps <= 4; ++comps)
      for (int bs : blockSizes)
      {
        const std::size_t n = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2] * comps;
        const auto data = random_volume<T>(n, rng, nanFraction);
        VolumeDesc v;
        v.data = data.data();
        v.type = sample_type_of<T>();
        std::copy(dims, dims + 3, v.dims);
        v.components = comps;
        BlockMinMaxResult r;
        const auto status = ctx.block_min_max(v, bs, r);
        ASSERT_TRUE(status.ok) << status.message;

        std::vector<float> mins, maxs;
        int bdims[3];
        cpu_reference(data, dims, comps, bs, mins, maxs, bdims);
        for (int a = 0; a < 3; ++a)
        {
          ASSERT_EQ(r.blockDims[a], bdims[a]);
        }
        ASSERT_EQ(r.blockSize, bs);
        ASSERT_EQ(r.components, comps);
        ASSERT_EQ(r.min.size(), mins.size());
        ASSERT_EQ(r.max.size(), maxs.size());
        for (std::size_t i = 0; i < mins.size(); ++i)
        {
          ASSERT_EQ(r.min[i], mins[i]) << voxx::cuda::sample_type_name(v.type) << " dims "
                                       << dims[0] << "x" << dims[1] << "x" << dims[2] << " comps "
                                       << comps << " block " << bs << " entry " << i;
          ASSERT_EQ(r.max[i], maxs[i]);
        }
      }
}

TEST(Device, CountIsReportedWithoutAborting)
{
  std::string reason;
  const int n = voxx::cuda::device_count(&reason);
  EXPECT_GE(n, 0);
  if (n == 0)
  {
    EXPECT_FALSE(reason.empty());
  }
  else
  {
    voxx::cuda::DeviceInfo info;
    const auto s = voxx::cuda::device_info(0, info);
    ASSERT_TRUE(s.ok) << s.message;
    EXPECT_FALSE(info.name.empty());
    EXPECT_GT(info.totalMemory, 0u);
    std::cout << "device 0: " << info.name << ", compute " << info.computeMajor << "."
              << info.computeMinor << "\n";
  }
}

TEST(Device, BadDeviceIsAClearError)
{
  Context ctx;
  const auto s = ctx.initialize(9999);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("device 9999"), std::string::npos) << s.message;
  EXPECT_FALSE(ctx.initialized());
  voxx::cuda::DeviceInfo info;
  EXPECT_FALSE(voxx::cuda::device_info(-1, info).ok);
}

TEST(BlockMinMax, RejectsBadArgumentsBeforeTouchingTheDevice)
{
  Context ctx;
  std::vector<std::uint8_t> data(8, 0);
  VolumeDesc v;
  BlockMinMaxResult r;
  auto s = ctx.block_min_max(v, r);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("no volume data"), std::string::npos) << s.message;
  v.data = data.data();
  v.dims[0] = v.dims[1] = 2;
  v.dims[2] = 0;
  s = ctx.block_min_max(v, r);
  EXPECT_NE(s.message.find("dimensions"), std::string::npos) << s.message;
  v.dims[2] = 2;
  v.components = 5;
  s = ctx.block_min_max(v, r);
  EXPECT_NE(s.message.find("components"), std::string::npos) << s.message;
  v.components = 1;
  s = ctx.block_min_max(v, 0, r);
  EXPECT_NE(s.message.find("block size"), std::string::npos) << s.message;
  s = ctx.block_min_max(v, voxx::cuda::MaxBlockSize + 1, r);
  EXPECT_FALSE(s.ok);
  EXPECT_FALSE(ctx.initialized());
}

TEST(BlockMinMax, WithoutADeviceFailsWithAMessage)
{
  std::string reason;
  if (voxx::cuda::device_count(&reason) > 0)
  {
    GTEST_SKIP() << "a CUDA device is present: this checks the no-device path";
  }
  Context ctx;
  std::vector<std::uint8_t> data(8, 0);
  VolumeDesc v;
  v.data = data.data();
  v.dims[0] = v.dims[1] = v.dims[2] = 2;
  BlockMinMaxResult r;
  const auto s = ctx.block_min_max(v, r);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("device"), std::string::npos) << s.message;
}

TEST(BlockMinMax, MatchesCpuUInt8)
{
  VOXX_REQUIRE_GPU();
  check_type<std::uint8_t>();
}

TEST(BlockMinMax, MatchesCpuUInt16)
{
  VOXX_REQUIRE_GPU();
  check_type<std::uint16_t>();
}

TEST(BlockMinMax, MatchesCpuInt16)
{
  VOXX_REQUIRE_GPU();
  check_type<std::int16_t>();
}

TEST(BlockMinMax, MatchesCpuFloat32WithNaN)
{
  VOXX_REQUIRE_GPU();
  check_type<float>(0.02);
}

TEST(BlockMinMax, OverlapAndAllNaNBlocks)
{
  VOXX_REQUIRE_GPU();
  // 20×3×3 float: NaN everywhere except a bright voxel on the x = 8 block border.
  std::vector<float> data(20 * 3 * 3, std::numeric_limits<float>::quiet_NaN());
  data[(1 * 3 + 1) * 20 + 8] = 5.0f;
  VolumeDesc v;
  v.data = data.data();
  v.type = SampleType::Float32;
  v.dims[0] = 20;
  v.dims[1] = v.dims[2] = 3;
  Context ctx;
  BlockMinMaxResult r;
  const auto s = ctx.block_min_max(v, 8, r);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(r.block_count(), 3u);
  EXPECT_EQ(r.max[0], 5.0f); // as block 0's overlap voxel
  EXPECT_EQ(r.max[1], 5.0f); // as block 1's own
  EXPECT_TRUE(std::isinf(r.min[2]) && r.min[2] > 0); // all NaN: no values
  EXPECT_TRUE(std::isinf(r.max[2]) && r.max[2] < 0);
}

TEST(BlockMinMax, ContextReusesAndReleasesBuffers)
{
  VOXX_REQUIRE_GPU();
  Context ctx;
  ASSERT_TRUE(ctx.initialize(0).ok);
  EXPECT_EQ(ctx.device(), 0);
  std::mt19937 rng(3);
  for (int n : { 64, 16, 100, 32 })
  {
    const auto data = random_volume<std::uint16_t>(static_cast<std::size_t>(n) * n * n * 2, rng, 0);
    VolumeDesc v;
    v.data = data.data();
    v.type = SampleType::UInt16;
    v.dims[0] = v.dims[1] = v.dims[2] = n;
    v.components = 2;
    BlockMinMaxResult r;
    const auto s = ctx.block_min_max(v, r);
    ASSERT_TRUE(s.ok) << s.message;
    std::vector<float> mins, maxs;
    int bdims[3];
    cpu_reference(data, v.dims, 2, 8, mins, maxs, bdims);
    EXPECT_EQ(r.min, mins);
    EXPECT_EQ(r.max, maxs);
  }
  EXPECT_TRUE(ctx.release().ok);
  Context moved(std::move(ctx));
  EXPECT_TRUE(moved.initialized());
}

} // namespace
