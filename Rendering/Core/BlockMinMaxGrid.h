// BlockMinMaxGrid: per-block minimum and maximum of each component of a volume, the
// empty-space-skipping structure of the ray caster.
//
// The volume is cut into blocks of B×B×B voxels (B = block size, default 8). Block b along an
// axis spans the voxels [b·B, min(b·B + B, n − 1)], inclusive: B voxels of its own plus the first
// voxel of the next block. That one-voxel overlap is what a trilinear sample needs: a sample in
// the cell between voxels i and i+1 reads both, and both lie in the block of cell i. So a ray
// segment inside a block whose ranges are all transparent can be skipped without missing any
// interpolated value. Blocks per axis: ceil(n / B).
//
// NaN samples (float types) are ignored; a block of NaNs only has min = +inf, max = −inf, which
// every query treats as empty.
#pragma once

#include "VolumeView.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace voxx
{

// A closed interval of scalar values. Infinite bounds are allowed.
struct ValueInterval
{
  double low = -std::numeric_limits<double>::infinity();
  double high = std::numeric_limits<double>::infinity();
};

// Per component, the values where that component's opacity is > 0 (a union of intervals). A
// component with no intervals is fully transparent. Components beyond the list are transparent.
using VisibleRanges = std::vector<std::vector<ValueInterval>>;

// Progress in [0,1]; return false to abort. Always called from the calling thread.
using ProgressCallback = std::function<bool(double)>;

class BlockMinMaxGrid
{
public:
  static constexpr int DefaultBlockSize = 8;

  enum class Status
  {
    Ok,
    InvalidArgument, // null data, dims < 1, components outside 1..4, block size < 1
    Aborted          // the progress callback returned false; the grid is left empty
  };

  struct Options
  {
    int blockSize = DefaultBlockSize;
    // Worker threads, the calling thread included. 0: std::thread::hardware_concurrency().
    // Never more than there are z layers of blocks.
    int maxThreads = 0;
    ProgressCallback progress;
  };

  BlockMinMaxGrid() = default;

  // Computes the grid of `volume`. Replaces any previous grid. On failure the grid is empty and
  // error() says why.
  Status build(const VolumeView& volume, const Options& options);
  Status build(const VolumeView& volume) { return this->build(volume, Options()); }

  bool empty() const { return this->Min.empty(); }
  void clear();

  // Makes `out` the grid of one component of this grid's volume, as build() would make it from
  // that component alone (the same blocks, minima and maxima), without reading the volume; with
  // a serial of its own. False (and `out` empty) when this grid is empty or has no such component.
  bool component_grid(int component, BlockMinMaxGrid& out) const;

  int block_size() const { return this->BlockSize; }
  // A number unique to this build of this grid within the process (0: empty grid): caches of
  // things derived from the grid (RayCastCache) compare it to know that the grid is the same.
  std::uint64_t serial() const { return this->Serial; }
  int components() const { return this->Components; }
  const std::array<int, 3>& volume_dims() const { return this->VolumeDims; }
  const std::array<int, 3>& block_dims() const { return this->BlockDims; }
  std::size_t block_count() const
  {
    return static_cast<std::size_t>(this->BlockDims[0]) * this->BlockDims[1] * this->BlockDims[2];
  }
  // Threads the last build() used.
  int threads_used() const { return this->ThreadsUsed; }
  const std::string& error() const { return this->ErrorText; }

  std::size_t block_index(int bx, int by, int bz) const
  {
    return (static_cast<std::size_t>(bz) * this->BlockDims[1] + by) * this->BlockDims[0] + bx;
  }
  // The block holding voxel (x, y, z) as its own (not as overlap).
  std::size_t block_of_voxel(int x, int y, int z) const
  {
    return this->block_index(x / this->BlockSize, y / this->BlockSize, z / this->BlockSize);
  }
  // Inclusive voxel extent of block (bx, by, bz): x0, x1, y0, y1, z0, z1 (overlap included).
  std::array<int, 6> block_extent(int bx, int by, int bz) const;

  double min(std::size_t block, int component) const
  {
    return this->Min[block * this->Components + component];
  }
  double max(std::size_t block, int component) const
  {
    return this->Max[block * this->Components + component];
  }
  // Flat arrays, index block * components() + component (x fastest, then y, then z blocks):
  // the layout the CUDA backend produces and a GPU upload wants.
  const std::vector<double>& min_values() const { return this->Min; }
  const std::vector<double>& max_values() const { return this->Max; }

  // Whether some voxel the block covers could be visible: its [min, max] of some component
  // meets one of that component's visible intervals.
  bool is_block_visible(std::size_t block, const VisibleRanges& visible) const;
  bool is_block_empty(std::size_t block, const VisibleRanges& visible) const
  {
    return !this->is_block_visible(block, visible);
  }
  // One byte per block (1 = visible), same order as block_index().
  std::vector<std::uint8_t> visibility_mask(const VisibleRanges& visible) const;
  std::size_t count_empty_blocks(const VisibleRanges& visible) const;

private:
  Status fail(Status s, const std::string& text);

  int BlockSize = DefaultBlockSize;
  std::uint64_t Serial = 0;
  int Components = 0;
  int ThreadsUsed = 0;
  std::array<int, 3> VolumeDims = { { 0, 0, 0 } };
  std::array<int, 3> BlockDims = { { 0, 0, 0 } };
  std::vector<double> Min;
  std::vector<double> Max;
  std::string ErrorText;
};

} // namespace voxx
