#include "CMap/RegionMerging.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>

namespace voxx
{

MapStatus segment_by_intensity(const float* values, const int dims[3], const MergeSettings& settings,
  const MapOptions& options, std::vector<std::int32_t>& regions, std::int32_t& numberOfRegions,
  MergeReport& report)
{
  report = MergeReport{};
  if (!(settings.threshold > 0) || !std::isfinite(settings.threshold))
    return MapStatus::failure("the intensity threshold must be a finite number > 0 (it is " +
      std::to_string(settings.threshold) + ")");
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    return MapStatus::failure("the image is empty");
  const std::size_t n = std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]);
  auto stage = [&](double lo, double hi) {
    MapOptions o = options;
    if (options.progress)
      o.progress = [&options, lo, hi](double f) { return options.progress(lo + (hi - lo) * f); };
    return o;
  };

  // 1. Bins and their components.
  std::vector<std::int32_t> bins(n);
  const double inv = 1.0 / settings.threshold;
  for (std::size_t i = 0; i < n; ++i)
  {
    const double v = double(values[i]);
    if (std::isnan(v))
      bins[i] = std::numeric_limits<std::int32_t>::min();
    else
    {
      const double b = std::floor(v * inv);
      bins[i] = std::int32_t(std::max(-2147483647.0, std::min(2147483647.0, b)));
    }
  }
  std::vector<std::int32_t> initial;
  std::int32_t N = 0;
  MapStatus st = label_regions(bins.data(), dims, initial, N, stage(0.0, 0.1));
  if (!st.ok)
    return st;
  bins.clear();
  bins.shrink_to_fit();
  report.initialRegions = N;

  // 2. Adjacency from the initial partition's minimal map.
  std::vector<std::vector<std::int32_t>> adjacent(std::size_t(N) + 1);
  {
    std::vector<std::uint8_t> matrix;
    st = compute_intervoxel_matrix(initial.data(), dims, matrix, stage(0.1, 0.2));
    if (!st.ok)
      return st;
    MinimalMap map;
    st = map.build(initial.data(), N, dims, std::move(matrix), stage(0.2, 0.6));
    if (!st.ok)
      return st;
    report.initialDarts = map.map().number_of_darts();
    for (const MapFace& f : map.faces())
      if (f.regionA != 0 && f.regionB != 0)
      {
        adjacent[std::size_t(f.regionA)].push_back(f.regionB);
        adjacent[std::size_t(f.regionB)].push_back(f.regionA);
      }
  }

  // 3. Threshold merging, most similar pair first.
  std::vector<std::int64_t> count(std::size_t(N) + 1, 0);
  std::vector<double> sum(std::size_t(N) + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i)
  {
    const double v = double(values[i]);
    count[std::size_t(initial[i])]++;
    if (!std::isnan(v))
      sum[std::size_t(initial[i])] += v;
  }
  // NaN regions have no mean: they never merge by threshold.
  std::vector<std::int64_t> valid(std::size_t(N) + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    valid[std::size_t(initial[i])] += std::isnan(double(values[i])) ? 0 : 1;
  std::vector<std::int32_t> parent(std::size_t(N) + 1);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::int32_t r) {
    while (parent[std::size_t(r)] != r)
    {
      parent[std::size_t(r)] = parent[std::size_t(parent[std::size_t(r)])];
      r = parent[std::size_t(r)];
    }
    return r;
  };
  auto mean = [&](std::int32_t r) {
    return valid[std::size_t(r)] > 0 ? sum[std::size_t(r)] / double(valid[std::size_t(r)])
                                     : std::numeric_limits<double>::quiet_NaN();
  };
  std::vector<std::uint32_t> stamp(std::size_t(N) + 1, 0);
  struct Candidate
  {
    double diff;
    std::int32_t a, b;
    std::uint32_t sa, sb;
    bool operator>(const Candidate& o) const
    {
      return diff != o.diff ? diff > o.diff : (a != o.a ? a > o.a : b > o.b);
    }
  };
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> queue;
  for (std::int32_t a = 1; a <= N; ++a)
    for (std::int32_t b : adjacent[std::size_t(a)])
      if (a < b)
      {
        const double d = std::fabs(mean(a) - mean(b));
        if (d <= settings.threshold)
          queue.push({ d, a, b, 0, 0 });
      }
  std::vector<std::size_t> compacted(std::size_t(N) + 1, 0);
  std::vector<std::int32_t> fresh; // the absorbed region's neighbours, after each unite
  auto unite = [&](std::int32_t a, std::int32_t b) {
    // Larger absorbs smaller; adjacency lists are concatenated (duplicates resolved by find).
    if (count[std::size_t(a)] < count[std::size_t(b)])
      std::swap(a, b);
    parent[std::size_t(b)] = a;
    count[std::size_t(a)] += count[std::size_t(b)];
    sum[std::size_t(a)] += sum[std::size_t(b)];
    valid[std::size_t(a)] += valid[std::size_t(b)];
    auto& la = adjacent[std::size_t(a)];
    auto& lb = adjacent[std::size_t(b)];
    fresh.assign(lb.begin(), lb.end());
    la.insert(la.end(), lb.begin(), lb.end());
    lb.clear();
    lb.shrink_to_fit();
    // Compact a's list when it has doubled since the last time (amortised linear: a large
    // region absorbing many small ones is not re-sorted at every merge).
    if (la.size() > 2 * compacted[std::size_t(a)] + 16)
    {
      for (auto& r : la)
        r = find(r);
      std::sort(la.begin(), la.end());
      la.erase(std::unique(la.begin(), la.end()), la.end());
      la.erase(std::remove(la.begin(), la.end(), a), la.end());
      compacted[std::size_t(a)] = la.size();
    }
    stamp[std::size_t(a)]++;
    return a;
  };
  std::int64_t steps = 0;
  while (!queue.empty())
  {
    if ((++steps & 0xFFFF) == 0 && options.progress && !options.progress(0.6 + 0.2 * std::min(1.0, double(steps) / double(N + 1))))
      return MapStatus{ false, true, "aborted" };
    const Candidate c = queue.top();
    queue.pop();
    const std::int32_t a = find(c.a), b = find(c.b);
    if (a == b)
      continue;
    if (a != c.a || b != c.b || stamp[std::size_t(a)] != c.sa || stamp[std::size_t(b)] != c.sb)
    {
      const double d = std::fabs(mean(a) - mean(b));
      if (d <= settings.threshold)
        queue.push({ d, std::min(a, b), std::max(a, b),
          stamp[std::size_t(std::min(a, b))], stamp[std::size_t(std::max(a, b))] });
      continue;
    }
    const std::int32_t r = unite(a, b);
    report.thresholdMerges++;
    // New candidate pairs: every neighbour of a small merged region; for a large one only the
    // absorbed region's neighbours (its own earlier pairs are still queued and are re-evaluated
    // with the new mean when they come up, through the stamps).
    const auto& around = adjacent[std::size_t(r)].size() <= 256 ? adjacent[std::size_t(r)] : fresh;
    for (std::int32_t q0 : around)
    {
      const std::int32_t q = find(q0);
      if (q == r)
        continue;
      const double d = std::fabs(mean(r) - mean(q));
      if (d <= settings.threshold)
        queue.push({ d, std::min(r, q), std::max(r, q), stamp[std::size_t(std::min(r, q))],
          stamp[std::size_t(std::max(r, q))] });
    }
  }

  // 4. Small regions into their most similar neighbour, smallest first.
  if (settings.minimumRegionSize > 1)
  {
    using Small = std::pair<std::int64_t, std::int32_t>;
    std::priority_queue<Small, std::vector<Small>, std::greater<Small>> small;
    for (std::int32_t r = 1; r <= N; ++r)
      if (find(r) == r && count[std::size_t(r)] < settings.minimumRegionSize)
        small.push({ count[std::size_t(r)], r });
    while (!small.empty())
    {
      const auto [size, r0] = small.top();
      small.pop();
      const std::int32_t r = find(r0);
      if (r != r0 || count[std::size_t(r)] != size || size >= settings.minimumRegionSize)
        continue;
      std::int32_t best = -1;
      double bestDiff = std::numeric_limits<double>::infinity();
      for (std::int32_t q0 : adjacent[std::size_t(r)])
      {
        const std::int32_t q = find(q0);
        if (q == r)
          continue;
        double d = std::fabs(mean(r) - mean(q));
        if (std::isnan(d))
          d = std::numeric_limits<double>::max();
        if (best < 0 || d < bestDiff || (d == bestDiff && q < best))
        {
          best = q;
          bestDiff = d;
        }
      }
      if (best < 0)
        continue; // alone in the image (or only the outside around it)
      const std::int32_t m = unite(r, best);
      report.sizeMerges++;
      if (count[std::size_t(m)] < settings.minimumRegionSize)
        small.push({ count[std::size_t(m)], m });
    }
  }

  // 5. Canonical numbering of the merged partition.
  for (std::size_t i = 0; i < n; ++i)
    initial[i] = find(initial[i]);
  st = label_regions(initial.data(), dims, regions, numberOfRegions, stage(0.8, 1.0));
  if (!st.ok)
    return st;
  report.finalRegions = numberOfRegions;
  return {};
}

} // namespace voxx
