// Per-region measurements over a region image (as label_regions makes it): voxel count, first
// voxel, index bounding box, centroid, intensity statistics of one component of a value array, and the
// boundary area from the intervoxel matrix's face bits. Plain C++17, no VTK.
#ifndef voxx_RegionStatistics_h
#define voxx_RegionStatistics_h

#include "CMap/MinimalMap.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace voxx
{

struct RegionStats
{
  std::int64_t voxels = 0;
  double sum = 0, sumSquares = 0;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  std::int64_t nanCount = 0;
  int bounds[6] = { std::numeric_limits<int>::max(), std::numeric_limits<int>::min(),
    std::numeric_limits<int>::max(), std::numeric_limits<int>::min(),
    std::numeric_limits<int>::max(), std::numeric_limits<int>::min() };
  double indexSum[3] = { 0, 0, 0 };
  std::size_t firstVoxel = 0; // index of the region's first voxel in x-fastest order
  double surfaceArea = 0; // world units squared (faces against any other region or outside)
  double mean() const
  {
    const std::int64_t n = voxels - nanCount;
    return n > 0 ? sum / double(n) : std::numeric_limits<double>::quiet_NaN();
  }
};

// out gets numberOfRegions + 1 entries (index 0: the infinite region, left empty). `values`
// may be null (no intensity statistics); otherwise `components` values per voxel and component
// `component` is measured. NaN values are counted in nanCount and left out of the statistics.
template <class V>
void region_statistics(const std::int32_t* regions, std::int32_t numberOfRegions, const int dims[3],
  const V* values, int components, int component, std::vector<RegionStats>& out)
{
  out.assign(std::size_t(numberOfRegions) + 1, RegionStats{});
  std::size_t i = 0;
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x, ++i)
      {
        RegionStats& s = out[std::size_t(regions[i])];
        if (s.voxels++ == 0)
          s.firstVoxel = i;
        s.bounds[0] = x < s.bounds[0] ? x : s.bounds[0];
        s.bounds[1] = x > s.bounds[1] ? x : s.bounds[1];
        s.bounds[2] = y < s.bounds[2] ? y : s.bounds[2];
        s.bounds[3] = y > s.bounds[3] ? y : s.bounds[3];
        s.bounds[4] = z < s.bounds[4] ? z : s.bounds[4];
        s.bounds[5] = z > s.bounds[5] ? z : s.bounds[5];
        s.indexSum[0] += x;
        s.indexSum[1] += y;
        s.indexSum[2] += z;
        if (values)
        {
          const double v = double(values[i * std::size_t(components) + std::size_t(component)]);
          if (std::isnan(v))
          {
            s.nanCount++;
            continue;
          }
          s.sum += v;
          s.sumSquares += v * v;
          s.min = v < s.min ? v : s.min;
          s.max = v > s.max ? v : s.max;
        }
      }
}

// Adds each surfel's area (spacing of the two axes it spans) to the regions on both sides.
inline void region_surface_areas(const std::vector<std::uint8_t>& matrix, const std::int32_t* regions,
  const int dims[3], const double spacing[3], std::vector<RegionStats>& out)
{
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const std::size_t PX = std::size_t(nx) + 1, PY = std::size_t(ny) + 1;
  auto region = [&](int x, int y, int z) -> std::int32_t {
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz)
      return 0;
    return regions[std::size_t(x) + std::size_t(nx) * (std::size_t(y) + std::size_t(ny) * std::size_t(z))];
  };
  const double area[3] = { spacing[1] * spacing[2], spacing[0] * spacing[2], spacing[0] * spacing[1] };
  for (int z = 0; z <= nz; ++z)
    for (int y = 0; y <= ny; ++y)
      for (int x = 0; x <= nx; ++x)
      {
        const std::uint8_t m = matrix[std::size_t(x) + PX * (std::size_t(y) + PY * std::size_t(z))];
        if (!(m & 7u))
          continue;
        for (int a = 0; a < 3; ++a)
          if (m & (kFaceX << a))
          {
            const std::int32_t hi = region(x, y, z);
            const std::int32_t lo = region(x - (a == 0), y - (a == 1), z - (a == 2));
            out[std::size_t(hi)].surfaceArea += area[a];
            out[std::size_t(lo)].surfaceArea += area[a];
          }
      }
}

} // namespace voxx

#endif
