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
  // PreserveTopology: every region's box, Euler characteristic and Betti numbers (from the
  // initial map), and the union of each candidate pair checked before the merge.
  std::vector<RegionShape> shapes;
  std::vector<std::int32_t> mark;
  const std::function<std::int32_t(std::int32_t)> findFn = find;
  if (settings.preserveTopology)
  {
    shapes.resize(std::size_t(N) + 1);
    for (auto& sh : shapes)
    {
      sh.bounds[0] = sh.bounds[2] = sh.bounds[4] = std::numeric_limits<int>::max();
      sh.bounds[1] = sh.bounds[3] = sh.bounds[5] = -1;
    }
    const std::vector<std::int32_t>& region = map.regions();
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x)
        {
          int* bb = shapes[std::size_t(region[std::size_t(x) + std::size_t(dims[0]) * (std::size_t(y) + std::size_t(dims[1]) * std::size_t(z))])].bounds;
          bb[0] = std::min(bb[0], x);
          bb[1] = std::max(bb[1], x);
          bb[2] = std::min(bb[2], y);
          bb[3] = std::max(bb[3], y);
          bb[4] = std::min(bb[4], z);
          bb[5] = std::max(bb[5], z);
        }
    const std::vector<RegionTopology> topo = map.region_topology();
    for (std::int32_t r = 1; r <= N; ++r)
    {
      shapes[std::size_t(r)].euler = topo[std::size_t(r)].euler;
      shapes[std::size_t(r)].betti1 = topo[std::size_t(r)].betti1;
      shapes[std::size_t(r)].betti2 = topo[std::size_t(r)].betti2;
    }
    mark.assign(n, 0);
  }
  RegionShape merged; // the union of the pair last checked
  // Whether merging a and b (current, adjacent) keeps both regions' Betti numbers.
  auto topology_allows = [&](std::int32_t a, std::int32_t b) {
    if (!settings.preserveTopology)
      return true;
    const RegionShape& A = shapes[std::size_t(a)];
    const RegionShape& B = shapes[std::size_t(b)];
    if (A.betti1 != B.betti1 || A.betti2 != B.betti2)
      return false;
    merged = union_topology(map.regions().data(), dims, findFn, a, b, shapes, mark);
    return merged.betti1 == A.betti1 && merged.betti2 == A.betti2;
  };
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
  // Merges `absorbed` into `keep` in the map and in the statistics (with PreserveTopology, after
  // topology_allows(a, b): `merged` is the union's shape).
  auto unite = [&](std::int32_t a, std::int32_t b) {
    if (count[std::size_t(a)] < count[std::size_t(b)])
      std::swap(a, b);
    if (!map.merge_regions(a, b))
      return std::int32_t(-1);
    if (settings.preserveTopology)
      shapes[std::size_t(a)] = merged;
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
    if (!topology_allows(a, b))
    {
      report.topologyRefusals++;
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
      // Neighbours by closeness of mean (ties: lower id); with PreserveTopology the closest one
      // whose union keeps the topology.
      std::vector<std::pair<double, std::int32_t>> order;
      for (std::int32_t q : map.neighbours(r))
      {
        if (q == r || q <= 0)
          continue;
        double d = std::fabs(mean(r) - mean(q));
        if (std::isnan(d))
          d = std::numeric_limits<double>::max();
        order.push_back({ d, q });
      }
      std::sort(order.begin(), order.end());
      std::int32_t best = -1;
      for (const auto& [d, q] : order)
      {
        if (topology_allows(r, q))
        {
          best = q;
          break;
        }
        report.topologyRefusals++;
      }
      if (best < 0)
        continue; // alone in the image (or only the outside around it), or no merge keeps the topology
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

namespace voxx
{

RegionShape union_topology(const std::int32_t* image, const int dims[3],
  const std::function<std::int32_t(std::int32_t)>& find, std::int32_t a, std::int32_t b,
  const std::vector<RegionShape>& shapes, std::vector<std::int32_t>& mark)
{
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const std::size_t sy = std::size_t(nx), sz = std::size_t(nx) * std::size_t(ny);
  auto volume = [](const RegionShape& s) {
    return std::int64_t(s.bounds[1] - s.bounds[0] + 1) * (s.bounds[3] - s.bounds[2] + 1) * (s.bounds[5] - s.bounds[4] + 1);
  };
  // `small` is the region with the smaller box: every scan below stays around it.
  const std::int32_t small = volume(shapes[std::size_t(a)]) <= volume(shapes[std::size_t(b)]) ? a : b;
  const std::int32_t big = small == a ? b : a;
  const RegionShape& S = shapes[std::size_t(small)];
  const RegionShape& B = shapes[std::size_t(big)];
  auto cls = [&](int x, int y, int z) -> int { // 1: small, 2: big, 0: other or outside
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz)
      return 0;
    const std::int32_t r = find(image[std::size_t(x) + sy * std::size_t(y) + sz * std::size_t(z)]);
    return r == small ? 1 : (r == big ? 2 : 0);
  };
  // Cells of the union holding voxels of both: their lowest corner is within one voxel below
  // small's box.
  std::int64_t pairs = 0, squares = 0, cubes = 0;
  for (int z = std::max(0, S.bounds[4] - 1); z <= S.bounds[5]; ++z)
    for (int y = std::max(0, S.bounds[2] - 1); y <= S.bounds[3]; ++y)
      for (int x = std::max(0, S.bounds[0] - 1); x <= S.bounds[1]; ++x)
      {
        int c[8]; // c[dx + 2 dy + 4 dz]
        for (int k = 0; k < 8; ++k)
          c[k] = cls(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1));
        auto mixed = [&](std::initializer_list<int> ks) {
          int seen = 0;
          for (int k : ks)
          {
            if (c[k] == 0)
              return false;
            seen |= c[k];
          }
          return seen == 3;
        };
        pairs += int(mixed({ 0, 1 })) + int(mixed({ 0, 2 })) + int(mixed({ 0, 4 }));
        squares += int(mixed({ 0, 1, 2, 3 })) + int(mixed({ 0, 1, 4, 5 })) + int(mixed({ 0, 2, 4, 6 }));
        cubes += int(mixed({ 0, 1, 2, 3, 4, 5, 6, 7 }));
      }
  RegionShape U;
  for (int k = 0; k < 3; ++k)
  {
    U.bounds[2 * k] = std::min(S.bounds[2 * k], B.bounds[2 * k]);
    U.bounds[2 * k + 1] = std::max(S.bounds[2 * k + 1], B.bounds[2 * k + 1]);
  }
  U.euler = S.euler + B.euler - pairs + squares - cubes;
  // The components of the union's complement next to small (26-connected), each flooded once:
  // bounded unless it holds a region touching the image border (the flood stops there).
  auto on_border = [&](const RegionShape& s) {
    return s.bounds[0] == 0 || s.bounds[2] == 0 || s.bounds[4] == 0 || s.bounds[1] == nx - 1 ||
      s.bounds[3] == ny - 1 || s.bounds[5] == nz - 1;
  };
  bool enclosed = !on_border(S); // K (small's component of big's complement) is a cavity of big
  std::int64_t bounded = 0;
  std::vector<std::size_t> touched, stack;
  std::vector<char> open; // per flood: 1 = reached the outside
  auto voxel_xyz = [&](std::size_t i, int& x, int& y, int& z) {
    x = int(i % sy);
    y = int((i / sy) % std::size_t(ny));
    z = int(i / sz);
  };
  for (int z = S.bounds[4]; z <= S.bounds[5]; ++z)
    for (int y = S.bounds[2]; y <= S.bounds[3]; ++y)
      for (int x = S.bounds[0]; x <= S.bounds[1]; ++x)
      {
        if (cls(x, y, z) != 1)
          continue;
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
            {
              const int X = x + dx, Y = y + dy, Z = z + dz;
              if (X < 0 || Y < 0 || Z < 0 || X >= nx || Y >= ny || Z >= nz)
                continue; // outside the image: small touches the border (known from its box)
              const std::size_t s0 = std::size_t(X) + sy * std::size_t(Y) + sz * std::size_t(Z);
              if (mark[s0] != 0 || cls(X, Y, Z) != 0)
                continue;
              // A new flood from s0.
              const std::int32_t id = std::int32_t(open.size()) + 1;
              open.push_back(0);
              bool reached = false;
              stack.assign(1, s0);
              mark[s0] = id;
              touched.push_back(s0);
              while (!stack.empty() && !reached)
              {
                const std::size_t v = stack.back();
                stack.pop_back();
                const std::int32_t q = find(image[v]);
                if (on_border(shapes[std::size_t(q)]))
                {
                  reached = true;
                  break;
                }
                int vx, vy, vz;
                voxel_xyz(v, vx, vy, vz);
                for (int ez = -1; ez <= 1 && !reached; ++ez)
                  for (int ey = -1; ey <= 1 && !reached; ++ey)
                    for (int ex = -1; ex <= 1 && !reached; ++ex)
                    {
                      const int X2 = vx + ex, Y2 = vy + ey, Z2 = vz + ez;
                      if (X2 < 0 || Y2 < 0 || Z2 < 0 || X2 >= nx || Y2 >= ny || Z2 >= nz)
                        continue;
                      const std::size_t w = std::size_t(X2) + sy * std::size_t(Y2) + sz * std::size_t(Z2);
                      const std::int32_t m = mark[w];
                      if (m == id)
                        continue;
                      if (m != 0)
                      {
                        // Met an earlier flood: only an open one can be left unfinished.
                        if (open[std::size_t(m) - 1])
                          reached = true;
                        continue;
                      }
                      if (cls(X2, Y2, Z2) != 0)
                        continue;
                      mark[w] = id;
                      touched.push_back(w);
                      stack.push_back(w);
                    }
              }
              open[std::size_t(id) - 1] = reached ? 1 : 0;
              if (reached)
                enclosed = false;
              else
                ++bounded;
            }
      }
  for (const std::size_t v : touched)
    mark[v] = 0;
  U.betti2 = B.betti2 - (enclosed ? 1 : 0) + bounded;
  U.betti1 = 1 + U.betti2 - U.euler;
  return U;
}

} // namespace voxx
