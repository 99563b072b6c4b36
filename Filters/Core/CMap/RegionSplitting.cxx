#include "CMap/RegionSplitting.h"

#include "CMap/RegionStatistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

namespace voxx
{

namespace
{
// One line of the separable transform: d(p) = min_q ((s (p - q))^2 + f(q)), f = 0 or infinity
// (Felzenszwalb and Huttenlocher's lower envelope of parabolas; positions scaled by s).
void distance_1d(const double* f, int n, double s, double* d, std::vector<int>& v, std::vector<double>& z)
{
  const double inf = std::numeric_limits<double>::infinity();
  v.resize(std::size_t(n));
  z.resize(std::size_t(n) + 1);
  int k = -1;
  for (int q = 0; q < n; ++q)
  {
    if (!(f[q] < inf))
      continue;
    const double xq = s * q;
    while (k >= 0)
    {
      const double xv = s * v[std::size_t(k)];
      const double cross = ((f[q] + xq * xq) - (f[v[std::size_t(k)]] + xv * xv)) / (2 * xq - 2 * xv);
      if (cross <= z[std::size_t(k)])
        --k;
      else
      {
        ++k;
        v[std::size_t(k)] = q;
        z[std::size_t(k)] = cross;
        z[std::size_t(k) + 1] = inf;
        break;
      }
    }
    if (k < 0)
    {
      k = 0;
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
    }
  }
  if (k < 0)
  {
    for (int p = 0; p < n; ++p)
      d[p] = inf;
    return;
  }
  int j = 0;
  for (int p = 0; p < n; ++p)
  {
    const double xp = s * p;
    while (z[std::size_t(j) + 1] < xp)
      ++j;
    const double dx = xp - s * v[std::size_t(j)];
    d[p] = dx * dx + f[v[std::size_t(j)]];
  }
}
} // namespace

void squared_distance_transform(const std::vector<std::uint8_t>& mask, const int dims[3],
  const double spacing[3], std::vector<double>& distance)
{
  // Padded by one outside voxel on every side: the box's exterior is outside the mask.
  const int n[3] = { dims[0] + 2, dims[1] + 2, dims[2] + 2 };
  const std::size_t total = std::size_t(n[0]) * n[1] * n[2];
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> g(total, 0.0);
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
        if (mask[std::size_t(x) + std::size_t(dims[0]) * (std::size_t(y) + std::size_t(dims[1]) * z)])
          g[std::size_t(x + 1) + std::size_t(n[0]) * (std::size_t(y + 1) + std::size_t(n[1]) * (z + 1))] = inf;
  std::vector<int> v;
  std::vector<double> zs, line, out;
  const std::size_t stride[3] = { 1, std::size_t(n[0]), std::size_t(n[0]) * n[1] };
  for (int axis = 0; axis < 3; ++axis)
  {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    line.resize(std::size_t(n[axis]));
    out.resize(std::size_t(n[axis]));
    for (int j = 0; j < n[a2]; ++j)
      for (int i = 0; i < n[a1]; ++i)
      {
        const std::size_t base = std::size_t(i) * stride[a1] + std::size_t(j) * stride[a2];
        for (int p = 0; p < n[axis]; ++p)
          line[std::size_t(p)] = g[base + std::size_t(p) * stride[axis]];
        distance_1d(line.data(), n[axis], std::fabs(spacing[axis]), out.data(), v, zs);
        for (int p = 0; p < n[axis]; ++p)
          g[base + std::size_t(p) * stride[axis]] = out[std::size_t(p)];
      }
  }
  distance.assign(std::size_t(dims[0]) * dims[1] * dims[2], 0.0);
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
        distance[std::size_t(x) + std::size_t(dims[0]) * (std::size_t(y) + std::size_t(dims[1]) * z)] =
          g[std::size_t(x + 1) + std::size_t(n[0]) * (std::size_t(y + 1) + std::size_t(n[1]) * (z + 1))];
}

SplitSettings split_settings_for(std::int64_t minimumRegionSize, const double spacing[3])
{
  SplitSettings s;
  s.minimumPieceSize = std::max<std::int64_t>(64, minimumRegionSize);
  for (int a = 0; a < 3; ++a)
    s.spacing[a] = spacing[a];
  return s;
}

MapStatus split_touching_regions(std::vector<std::int32_t>& regions, std::int32_t& numberOfRegions,
  const int dims[3], const SplitSettings& settings, const MapOptions& options, SplitReport& report)
{
  report = SplitReport{};
  const std::size_t voxels = std::size_t(dims[0]) * dims[1] * dims[2];
  if (regions.size() != voxels)
    return MapStatus::failure("the region image does not match its dimensions");
  std::vector<RegionStats> stats;
  region_statistics<float>(regions.data(), numberOfRegions, dims, nullptr, 1, 0, stats);
  std::vector<std::int32_t> candidates;
  for (std::int32_t r = 1; r <= numberOfRegions; ++r)
  {
    const RegionStats& s = stats[std::size_t(r)];
    // Objects cut by the image's border are examined too (in a stack many nuclei are); a region
    // reaching two opposite faces of the image along two axes or more is a background, not an
    // object (one axis may be spanned: nuclei through a stack of a few slices).
    int spanned = 0;
    for (int a = 0; a < 3; ++a)
      spanned += s.bounds[2 * a] == 0 && s.bounds[2 * a + 1] == dims[a] - 1;
    if (spanned < 2 && s.voxels >= 2 * settings.minimumPieceSize && ellipsoid_fill(s, settings.spacing) < settings.fillBelow)
      candidates.push_back(r);
  }
  report.examined = std::int32_t(candidates.size());
  std::int32_t next = numberOfRegions;
  std::vector<std::uint8_t> mask;
  std::vector<double> depth;
  std::vector<std::int32_t> piece;
  std::vector<std::size_t> order, parent, peak;
  constexpr std::size_t kNone = ~std::size_t(0);
  for (std::size_t c = 0; c < candidates.size(); ++c)
  {
    if (options.progress && !options.progress(double(c) / double(candidates.size())))
      return MapStatus{ false, true, "aborted" };
    const std::int32_t r = candidates[c];
    const RegionStats& s = stats[std::size_t(r)];
    const int lo[3] = { s.bounds[0], s.bounds[2], s.bounds[4] };
    const int box[3] = { s.bounds[1] - s.bounds[0] + 1, s.bounds[3] - s.bounds[2] + 1, s.bounds[5] - s.bounds[4] + 1 };
    const std::size_t bn = std::size_t(box[0]) * box[1] * box[2];
    auto global = [&](int x, int y, int z) {
      return std::size_t(x + lo[0]) + std::size_t(dims[0]) * (std::size_t(y + lo[1]) + std::size_t(dims[1]) * std::size_t(z + lo[2]));
    };
    mask.assign(bn, 0);
    for (int z = 0; z < box[2]; ++z)
      for (int y = 0; y < box[1]; ++y)
        for (int x = 0; x < box[0]; ++x)
          mask[std::size_t(x) + std::size_t(box[0]) * (std::size_t(y) + std::size_t(box[1]) * z)] =
            regions[global(x, y, z)] == r;
    squared_distance_transform(mask, box, settings.spacing, depth);
    const double minimumDynamic = settings.minimumDynamicVoxels *
      std::min({ std::fabs(settings.spacing[0]), std::fabs(settings.spacing[1]), std::fabs(settings.spacing[2]) });
    // Depth in world units (the transform is squared).
    for (auto& d : depth)
      d = std::sqrt(d);
    // The maxima of the depth and their dynamics: the voxels in decreasing depth joined into
    // 26-connected components by a union-find; a component is born at its first (deepest)
    // voxel, and when two meet at a voxel of depth s, the one with the lower peak dies there:
    // its dynamic is its peak minus s (the deepest component never dies). A maximum is an
    // object's core when its dynamic is at least `dynamicFraction` of its peak and at least
    // `minimumDynamicVoxels` voxels (boundary noise makes maxima of a voxel's depth or so).
    order.clear();
    for (std::size_t i = 0; i < bn; ++i)
      if (mask[i])
        order.push_back(i);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return depth[a] > depth[b] || (depth[a] == depth[b] && a < b);
    });
    parent.assign(bn, kNone);
    peak.assign(bn, kNone);
    auto find = [&](std::size_t i) {
      while (parent[i] != i)
      {
        parent[i] = parent[parent[i]];
        i = parent[i];
      }
      return i;
    };
    std::vector<std::size_t> seeds;
    std::size_t roots[26];
    for (const std::size_t v : order)
    {
      const int x = int(v % std::size_t(box[0])), y = int((v / std::size_t(box[0])) % std::size_t(box[1])),
                z = int(v / (std::size_t(box[0]) * box[1]));
      int nr = 0;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
          {
            const int X = x + dx, Y = y + dy, Z = z + dz;
            if ((dx == 0 && dy == 0 && dz == 0) || X < 0 || Y < 0 || Z < 0 || X >= box[0] || Y >= box[1] || Z >= box[2])
              continue;
            const std::size_t k = std::size_t(X) + std::size_t(box[0]) * (std::size_t(Y) + std::size_t(box[1]) * Z);
            if (parent[k] == kNone)
              continue; // outside the region, or not reached yet
            const std::size_t r = find(k);
            bool seen = false;
            for (int q = 0; q < nr && !seen; ++q)
              seen = roots[q] == r;
            if (!seen)
              roots[nr++] = r;
          }
      if (nr == 0)
      {
        parent[v] = v; // a maximum
        peak[v] = v;
        continue;
      }
      std::size_t best = roots[0];
      for (int q = 1; q < nr; ++q)
      {
        const std::size_t a = peak[roots[q]], b = peak[best];
        if (depth[a] > depth[b] || (depth[a] == depth[b] && a < b))
          best = roots[q];
      }
      for (int q = 0; q < nr; ++q)
        if (roots[q] != best)
        {
          const std::size_t m = peak[roots[q]];
          const double dynamic = depth[m] - depth[v];
          if (dynamic >= settings.dynamicFraction * depth[m] && dynamic >= minimumDynamic)
            seeds.push_back(m);
          parent[roots[q]] = best;
        }
      parent[v] = best;
    }
    if (seeds.empty())
      continue; // one core: the deepest maximum alone
    seeds.push_back(order.front());
    // Flood from the cores, deepest voxels first (6-connected): a watershed of -depth. A piece
    // smaller than minimumPieceSize gives up its core (the smallest first) and the flood is
    // run again, until every piece is large enough or one core is left.
    std::int32_t cores = 0;
    for (;;)
    {
      piece.assign(bn, 0);
      cores = 0;
      for (const std::size_t m : seeds)
        piece[m] = ++cores;
      std::priority_queue<std::pair<double, std::size_t>> front;
      for (const std::size_t m : seeds)
        front.push({ depth[m], m });
      while (!front.empty())
      {
        const std::size_t j = front.top().second;
        front.pop();
        const int x = int(j % std::size_t(box[0])), y = int((j / std::size_t(box[0])) % std::size_t(box[1])),
                  z = int(j / (std::size_t(box[0]) * box[1]));
        const int step[6][3] = { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 }, { 0, 0, 1 }, { 0, 0, -1 } };
        for (const auto& d : step)
        {
          const int X = x + d[0], Y = y + d[1], Z = z + d[2];
          if (X < 0 || Y < 0 || Z < 0 || X >= box[0] || Y >= box[1] || Z >= box[2])
            continue;
          const std::size_t k = std::size_t(X) + std::size_t(box[0]) * (std::size_t(Y) + std::size_t(box[1]) * Z);
          if (mask[k] && !piece[k])
          {
            piece[k] = piece[j];
            front.push({ depth[k], k });
          }
        }
      }
      std::vector<std::int64_t> sizes(std::size_t(cores) + 1, 0);
      for (std::size_t i = 0; i < bn; ++i)
        sizes[std::size_t(piece[i])] += mask[i] ? 1 : 0;
      const auto smallest = std::min_element(sizes.begin() + 1, sizes.end());
      if (*smallest >= settings.minimumPieceSize)
        break;
      seeds.erase(seeds.begin() + (smallest - sizes.begin() - 1));
      if (seeds.size() < 2)
        break;
    }
    if (seeds.size() < 2)
      continue;
    for (int z = 0; z < box[2]; ++z)
      for (int y = 0; y < box[1]; ++y)
        for (int x = 0; x < box[0]; ++x)
        {
          const std::size_t i = std::size_t(x) + std::size_t(box[0]) * (std::size_t(y) + std::size_t(box[1]) * z);
          if (mask[i] && piece[i] > 1)
            regions[global(x, y, z)] = next + piece[i] - 1;
        }
    next += cores - 1;
    report.split += 1;
    report.piecesAdded += cores - 1;
  }
  if (report.split == 0)
    return MapStatus{};
  // Renumbered as label_regions numbers (and each piece 6-connected).
  const std::vector<std::int32_t> labels = std::move(regions);
  MapOptions quiet;
  quiet.numberOfThreads = options.numberOfThreads;
  quiet.maximumVoxels = options.maximumVoxels;
  return label_regions(labels.data(), dims, regions, numberOfRegions, quiet);
}

} // namespace voxx
