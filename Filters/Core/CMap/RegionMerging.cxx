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

  // 2. The initial partition's minimal map.
  MinimalMap map;
  {
    std::vector<std::uint8_t> matrix;
    st = compute_intervoxel_matrix(initial.data(), dims, matrix, stage(0.1, 0.2));
    if (!st.ok)
      return st;
    st = map.build(std::move(initial), N, dims, std::move(matrix), stage(0.2, 0.6));
    if (!st.ok)
      return st;
    report.initialDarts = map.map().number_of_darts();
  }

  // 3. Threshold merging, most similar pair first, over the map's adjacency.
  std::vector<std::int64_t> count(static_cast<std::size_t>(N) + 1, 0);
  std::vector<double> sum(static_cast<std::size_t>(N) + 1, 0.0);
  std::vector<std::int64_t> valid(static_cast<std::size_t>(N) + 1, 0);
  {
    const std::vector<std::int32_t>& region = map.regions(); // the initial partition, now the map's
    for (std::size_t i = 0; i < n; ++i)
    {
      const double v = double(values[i]);
      count[std::size_t(region[i])]++;
      if (!std::isnan(v))
      {
        sum[std::size_t(region[i])] += v;
        valid[std::size_t(region[i])]++;
      }
    }
  }
  // NaN regions have no mean: they never merge by threshold.
  auto find = [&](std::int32_t r) { return map.find_region(r); };
  auto mean = [&](std::int32_t r) {
    return valid[std::size_t(r)] > 0 ? sum[std::size_t(r)] / double(valid[std::size_t(r)])
                                     : std::numeric_limits<double>::quiet_NaN();
  };
  std::vector<std::uint32_t> stamp(static_cast<std::size_t>(N) + 1, 0);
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
  auto push = [&](std::int32_t a, std::int32_t b) {
    if (a == b || a <= 0 || b <= 0)
      return;
    const double d = std::fabs(mean(a) - mean(b));
    if (d <= settings.threshold)
    {
      const std::int32_t lo = std::min(a, b), hi = std::max(a, b);
      queue.push({ d, lo, hi, stamp[std::size_t(lo)], stamp[std::size_t(hi)] });
    }
  };
  for (std::int32_t a = 1; a <= N; ++a)
    for (std::int32_t b : map.neighbours(a))
      if (a < b)
        push(a, b);
  // Merges `absorbed` into `keep` in the map and in the statistics.
  auto unite = [&](std::int32_t a, std::int32_t b) {
    if (count[std::size_t(a)] < count[std::size_t(b)])
      std::swap(a, b);
    if (!map.merge_regions(a, b))
      return std::int32_t(-1);
    count[std::size_t(a)] += count[std::size_t(b)];
    sum[std::size_t(a)] += sum[std::size_t(b)];
    valid[std::size_t(a)] += valid[std::size_t(b)];
    stamp[std::size_t(a)]++;
    return a;
  };
  std::int64_t steps = 0;
  while (!queue.empty())
  {
    if ((++steps & 0xFFFF) == 0 && options.progress &&
      !options.progress(0.6 + 0.2 * std::min(1.0, double(steps) / double(N + 1))))
      return MapStatus{ false, true, "aborted" };
    const Candidate c = queue.top();
    queue.pop();
    const std::int32_t a = find(c.a), b = find(c.b);
    if (a == b)
      continue;
    if (a != c.a || b != c.b || stamp[std::size_t(a)] != c.sa || stamp[std::size_t(b)] != c.sb)
    {
      push(a, b); // stale: re-evaluate with the current means
      continue;
    }
    const std::int32_t r = unite(a, b);
    if (r < 0)
      continue;
    report.thresholdMerges++;
    // New candidate pairs of the merged region. For a large region only every 16th merge
    // re-queues all its neighbours (its earlier pairs are still queued and are re-evaluated
    // with the new mean when they come up, through the stamps).
    if (map.face_list_size(r) <= 256 || (stamp[std::size_t(r)] & 15u) == 0)
      for (std::int32_t q : map.neighbours(r))
        push(r, q);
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
      for (std::int32_t q : map.neighbours(r))
      {
        if (q == r || q <= 0)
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
      if (m < 0)
        continue;
      report.sizeMerges++;
      if (count[std::size_t(m)] < settings.minimumRegionSize)
        small.push({ count[std::size_t(m)], m });
    }
  }
  report.finalDarts = map.map().number_of_darts();
  if (settings.checkMap)
    report.mapCheck = map.check_valid();

  // 5. Canonical numbering of the merged partition.
  initial = map.release_regions();
  for (std::size_t i = 0; i < n; ++i)
    initial[i] = find(initial[i]);
  st = label_regions(initial.data(), dims, regions, numberOfRegions, stage(0.8, 1.0));
  if (!st.ok)
    return st;
  report.finalRegions = numberOfRegions;
  return {};
}

} // namespace voxx
