// Per-region measurements over a region image (as label_regions makes it): voxel count, first
// voxel, index bounding box, centroid, second moments and the ellipsoid fill, intensity
// statistics of one component of a value array, and the boundary area from the intervoxel
// matrix's face bits. Plain C++17, no VTK.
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
  // Second moments of the voxel indices about the first voxel's (x, y, z): xx, yy, zz, xy, xz, yz
  // (about a voxel of the region, so that the variances keep their precision far from 0).
  double indexSquares[6] = { 0, 0, 0, 0, 0, 0 };
  int origin[3] = { 0, 0, 0 };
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
        {
          s.firstVoxel = i;
          s.origin[0] = x;
          s.origin[1] = y;
          s.origin[2] = z;
        }
        s.bounds[0] = x < s.bounds[0] ? x : s.bounds[0];
        s.bounds[1] = x > s.bounds[1] ? x : s.bounds[1];
        s.bounds[2] = y < s.bounds[2] ? y : s.bounds[2];
        s.bounds[3] = y > s.bounds[3] ? y : s.bounds[3];
        s.bounds[4] = z < s.bounds[4] ? z : s.bounds[4];
        s.bounds[5] = z > s.bounds[5] ? z : s.bounds[5];
        s.indexSum[0] += x;
        s.indexSum[1] += y;
        s.indexSum[2] += z;
        {
          const double dx = x - s.origin[0], dy = y - s.origin[1], dz = z - s.origin[2];
          s.indexSquares[0] += dx * dx;
          s.indexSquares[1] += dy * dy;
          s.indexSquares[2] += dz * dz;
          s.indexSquares[3] += dx * dy;
          s.indexSquares[4] += dx * dz;
          s.indexSquares[5] += dy * dz;
        }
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

// How much of its moment ellipsoid a region fills: its volume over that of the solid ellipsoid
// with the region's covariance (a solid ellipsoid of semi-axes a_i has variances a_i^2 / 5, so the
// ellipsoid is 4/3 pi 5^(3/2) sqrt(det C)). The covariance is in world units (`spacing`; a rotation
// of the grid changes neither volume) with each voxel taken as a solid box (s^2 / 12 added per
// axis). 1 for an ellipsoid (0.99-1.0 once digitised), about 0.82 for two equal touching balls,
// lower for chains and thin shapes. NaN for an empty region.
inline double ellipsoid_fill(const RegionStats& s, const double spacing[3])
{
  if (s.voxels <= 0)
    return std::numeric_limits<double>::quiet_NaN();
  const double n = double(s.voxels);
  double mean[3], c[3][3];
  for (int a = 0; a < 3; ++a)
    mean[a] = s.indexSum[a] / n - s.origin[a];
  const int pair[6][2] = { { 0, 0 }, { 1, 1 }, { 2, 2 }, { 0, 1 }, { 0, 2 }, { 1, 2 } };
  for (int m = 0; m < 6; ++m)
  {
    const int a = pair[m][0], b = pair[m][1];
    double v = (s.indexSquares[m] / n - mean[a] * mean[b]) * spacing[a] * spacing[b];
    if (a == b)
      v += spacing[a] * spacing[a] / 12.0;
    c[a][b] = c[b][a] = v;
  }
  const double det = c[0][0] * (c[1][1] * c[2][2] - c[1][2] * c[2][1]) -
    c[0][1] * (c[1][0] * c[2][2] - c[1][2] * c[2][0]) + c[0][2] * (c[1][0] * c[2][1] - c[1][1] * c[2][0]);
  const double volume = n * std::fabs(spacing[0] * spacing[1] * spacing[2]);
  const double ellipsoid = 4.0 / 3.0 * 3.14159265358979323846 * std::pow(5.0, 1.5) * std::sqrt(std::max(det, 0.0));
  return ellipsoid > 0 ? volume / ellipsoid : std::numeric_limits<double>::quiet_NaN();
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
