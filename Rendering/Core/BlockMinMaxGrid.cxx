#include "BlockMinMaxGrid.h"

#include <algorithm>
#include <atomic>
#include <limits>
#include <thread>

namespace voxx
{

namespace
{

// Start values of a running minimum/maximum. For float types these are ±inf, so that a NaN (for
// which every comparison is false) never replaces them and a block of NaNs stays "no values".
template <typename T>
constexpr T running_min_start()
{
  return std::numeric_limits<T>::has_infinity ? std::numeric_limits<T>::infinity()
                                              : std::numeric_limits<T>::max();
}
template <typename T>
constexpr T running_max_start()
{
  return std::numeric_limits<T>::has_infinity ? -std::numeric_limits<T>::infinity()
                                              : std::numeric_limits<T>::lowest();
}

// One z layer of blocks (all bx, by for one bz). Each layer writes only its own blocks, so layers
// run on different threads without locks. Reductions stay in T (exact, and NaN-safe by the
// comparisons above) and become double once per block.
template <typename T>
bool compute_layer(const T* data, const std::array<int, 3>& dims, int comps, int bs,
  const std::array<int, 3>& bdims, int bz, double* outMin, double* outMax,
  const std::atomic<bool>& abort)
{
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const int nbx = bdims[0], nby = bdims[1];
  const int z0 = bz * bs;
  const int z1 = std::min(z0 + bs, nz - 1);

  const std::size_t layerSize = static_cast<std::size_t>(nbx) * nby * comps;
  std::vector<T> bMin(layerSize, running_min_start<T>());
  std::vector<T> bMax(layerSize, running_max_start<T>());
  std::vector<T> rMin(static_cast<std::size_t>(nbx) * comps);
  std::vector<T> rMax(static_cast<std::size_t>(nbx) * comps);

  for (int z = z0; z <= z1; ++z)
  {
    if (abort.load(std::memory_order_relaxed))
    {
      return false;
    }
    for (int y = 0; y < ny; ++y)
    {
      const T* row = data + (static_cast<std::size_t>(z) * ny + y) * nx * comps;
      // Row minima/maxima per block column, overlap voxel included.
      for (int bx = 0; bx < nbx; ++bx)
      {
        T mn[4], mx[4];
        for (int c = 0; c < comps; ++c)
        {
          mn[c] = running_min_start<T>();
          mx[c] = running_max_start<T>();
        }
        const int x0 = bx * bs;
        const int x1 = std::min(x0 + bs, nx - 1);
        const T* p = row + static_cast<std::size_t>(x0) * comps;
        for (int x = x0; x <= x1; ++x, p += comps)
        {
          for (int c = 0; c < comps; ++c)
          {
            const T v = p[c];
            if (v < mn[c])
            {
              mn[c] = v;
            }
            if (v > mx[c])
            {
              mx[c] = v;
            }
          }
        }
        for (int c = 0; c < comps; ++c)
        {
          rMin[bx * comps + c] = mn[c];
          rMax[bx * comps + c] = mx[c];
        }
      }
      // Row y belongs to block row y / bs, and is the overlap row of the block row before when
      // it starts a block row.
      const int byOwn = std::min(y / bs, nby - 1);
      const int byFirst = (y % bs == 0 && y > 0) ? byOwn - 1 : byOwn;
      for (int by = byFirst; by <= byOwn; ++by)
      {
        T* lMin = bMin.data() + static_cast<std::size_t>(by) * nbx * comps;
        T* lMax = bMax.data() + static_cast<std::size_t>(by) * nbx * comps;
        for (int i = 0; i < nbx * comps; ++i)
        {
          if (rMin[i] < lMin[i])
          {
            lMin[i] = rMin[i];
          }
          if (rMax[i] > lMax[i])
          {
            lMax[i] = rMax[i];
          }
        }
      }
    }
  }
  for (std::size_t i = 0; i < layerSize; ++i)
  {
    outMin[i] = static_cast<double>(bMin[i]);
    outMax[i] = static_cast<double>(bMax[i]);
  }
  return true;
}

} // namespace

BlockMinMaxGrid::Status BlockMinMaxGrid::fail(Status s, const std::string& text)
{
  this->clear();
  this->ErrorText = text;
  return s;
}

namespace
{
// Serials of grid builds: unique within the process, never 0.
std::uint64_t next_serial()
{
  static std::atomic<std::uint64_t> builds{ 0 };
  return ++builds;
}
} // namespace

bool BlockMinMaxGrid::component_grid(int component, BlockMinMaxGrid& out) const
{
  out.clear();
  if (this->empty() || component < 0 || component >= this->Components)
    return false;
  const std::size_t nb = this->block_count();
  out.Min.resize(nb);
  out.Max.resize(nb);
  for (std::size_t b = 0; b < nb; ++b)
  {
    out.Min[b] = this->min(b, component);
    out.Max[b] = this->max(b, component);
  }
  out.BlockSize = this->BlockSize;
  out.Components = 1;
  out.VolumeDims = this->VolumeDims;
  out.BlockDims = this->BlockDims;
  out.Serial = next_serial();
  return true;
}

void BlockMinMaxGrid::clear()
{
  this->Min.clear();
  this->Max.clear();
  this->Serial = 0;
  this->Components = 0;
  this->ThreadsUsed = 0;
  this->VolumeDims = { { 0, 0, 0 } };
  this->BlockDims = { { 0, 0, 0 } };
}

BlockMinMaxGrid::Status BlockMinMaxGrid::build(const VolumeView& volume, const Options& options)
{
  this->ErrorText.clear();
  if (!volume.data)
  {
    return this->fail(Status::InvalidArgument, "BlockMinMaxGrid: no volume data");
  }
  if (volume.dims[0] < 1 || volume.dims[1] < 1 || volume.dims[2] < 1)
  {
    return this->fail(Status::InvalidArgument,
      "BlockMinMaxGrid: dimensions must be at least 1, got " + std::to_string(volume.dims[0]) +
        "x" + std::to_string(volume.dims[1]) + "x" + std::to_string(volume.dims[2]));
  }
  if (volume.components < 1 || volume.components > 4)
  {
    return this->fail(Status::InvalidArgument,
      "BlockMinMaxGrid: 1 to 4 components supported, got " + std::to_string(volume.components));
  }
  if (options.blockSize < 1)
  {
    return this->fail(Status::InvalidArgument,
      "BlockMinMaxGrid: block size must be at least 1, got " + std::to_string(options.blockSize));
  }

  this->clear();
  const int bs = options.blockSize;
  std::array<int, 3> bdims;
  for (int a = 0; a < 3; ++a)
  {
    bdims[a] = (volume.dims[a] + bs - 1) / bs;
  }
  const int comps = volume.components;
  const std::size_t count = static_cast<std::size_t>(bdims[0]) * bdims[1] * bdims[2];
  std::vector<double> mins(count * comps);
  std::vector<double> maxs(count * comps);
  const std::size_t layerSize = static_cast<std::size_t>(bdims[0]) * bdims[1] * comps;

  int threads = options.maxThreads > 0 ? options.maxThreads
                                       : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min(threads, bdims[2]));

  std::atomic<int> nextLayer(0);
  std::atomic<int> doneLayers(0);
  std::atomic<bool> abort(false);
  const int layers = bdims[2];
  bool reportedAll = false; // written by the calling thread only

  auto work = [&](bool reportsProgress) {
    dispatch_scalar_type(volume.type, [&](auto sample) {
      using T = decltype(sample);
      const T* data = static_cast<const T*>(volume.data);
      while (!abort.load(std::memory_order_relaxed))
      {
        const int bz = nextLayer.fetch_add(1);
        if (bz >= layers)
        {
          break;
        }
        if (!compute_layer<T>(data, volume.dims, comps, bs, bdims, bz,
              mins.data() + bz * layerSize, maxs.data() + bz * layerSize, abort))
        {
          break;
        }
        const int done = doneLayers.fetch_add(1) + 1;
        // Only the calling thread talks to the callback: callers need not be thread-safe.
        if (reportsProgress && options.progress)
        {
          reportedAll = done == layers;
          if (!options.progress(static_cast<double>(done) / layers))
          {
            abort.store(true);
          }
        }
      }
    });
  };

  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t)
  {
    pool.emplace_back(work, false);
  }
  work(true);
  for (auto& th : pool)
  {
    th.join();
  }

  if (abort.load())
  {
    return this->fail(Status::Aborted, "BlockMinMaxGrid: aborted by the progress callback");
  }
  if (options.progress && !reportedAll)
  {
    // Another thread finished the last layer: report completion from here.
    options.progress(1.0);
  }

  this->BlockSize = bs;
  this->Components = comps;
  this->VolumeDims = volume.dims;
  this->BlockDims = bdims;
  this->ThreadsUsed = threads;
  this->Min = std::move(mins);
  this->Max = std::move(maxs);
  this->Serial = next_serial();
  return Status::Ok;
}

std::array<int, 6> BlockMinMaxGrid::block_extent(int bx, int by, int bz) const
{
  const int b[3] = { bx, by, bz };
  std::array<int, 6> e;
  for (int a = 0; a < 3; ++a)
  {
    e[2 * a] = b[a] * this->BlockSize;
    e[2 * a + 1] = std::min(e[2 * a] + this->BlockSize, this->VolumeDims[a] - 1);
  }
  return e;
}

bool BlockMinMaxGrid::is_block_visible(std::size_t block, const VisibleRanges& visible) const
{
  const int comps = std::min(this->Components, static_cast<int>(visible.size()));
  for (int c = 0; c < comps; ++c)
  {
    const double lo = this->min(block, c);
    const double hi = this->max(block, c);
    if (!(lo <= hi))
    {
      continue; // no values (all NaN)
    }
    for (const ValueInterval& iv : visible[c])
    {
      if (lo <= iv.high && hi >= iv.low)
      {
        return true;
      }
    }
  }
  return false;
}

std::vector<std::uint8_t> BlockMinMaxGrid::visibility_mask(const VisibleRanges& visible) const
{
  std::vector<std::uint8_t> mask(this->block_count());
  for (std::size_t b = 0; b < mask.size(); ++b)
  {
    mask[b] = this->is_block_visible(b, visible) ? 1 : 0;
  }
  return mask;
}

std::size_t BlockMinMaxGrid::count_empty_blocks(const VisibleRanges& visible) const
{
  std::size_t n = 0;
  for (std::size_t b = 0; b < this->block_count(); ++b)
  {
    n += this->is_block_visible(b, visible) ? 0 : 1;
  }
  return n;
}

} // namespace voxx
