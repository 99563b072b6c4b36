#include "CMap/RegionSplitting.h"

#include "CMap/RegionStatistics.h"

#include <algorithm>
#include <array>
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

// Calls f(k) for each of the up to six face neighbours k of box voxel j (x fastest).
template <class F>
void for_each_face_neighbour(std::size_t j, const int box[3], F&& f)
{
  const int x = int(j % std::size_t(box[0])), y = int((j / std::size_t(box[0])) % std::size_t(box[1])),
            z = int(j / (std::size_t(box[0]) * box[1]));
  const int step[6][3] = { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 }, { 0, 0, 1 }, { 0, 0, -1 } };
  for (const auto& d : step)
  {
    const int X = x + d[0], Y = y + d[1], Z = z + d[2];
    if (X < 0 || Y < 0 || Z < 0 || X >= box[0] || Y >= box[1] || Z >= box[2])
      continue;
    f(std::size_t(X) + std::size_t(box[0]) * (std::size_t(Y) + std::size_t(box[1]) * Z));
  }
}

// A region's bounding box in the image (corner lo, size n) and its mask.
struct RegionBox
{
  int lo[3], n[3];
  std::size_t size() const { return std::size_t(n[0]) * n[1] * n[2]; }
  // f(box index, image index) for every voxel of the box, x fastest.
  template <class F>
  void for_each(const int dims[3], F&& f) const
  {
    std::size_t i = 0;
    for (int z = 0; z < n[2]; ++z)
      for (int y = 0; y < n[1]; ++y)
      {
        const std::size_t row =
          std::size_t(lo[0]) + std::size_t(dims[0]) * (std::size_t(y + lo[1]) + std::size_t(dims[1]) * std::size_t(z + lo[2]));
        for (int x = 0; x < n[0]; ++x, ++i)
          f(i, row + std::size_t(x));
      }
  }
};

// The box of region r (statistics s) and its mask: 1 where a box voxel belongs to r.
RegionBox region_mask(const std::vector<std::int32_t>& regions, const int dims[3], const RegionStats& s,
  std::int32_t r, std::vector<std::uint8_t>& mask)
{
  const RegionBox b{ { s.bounds[0], s.bounds[2], s.bounds[4] },
    { s.bounds[1] - s.bounds[0] + 1, s.bounds[3] - s.bounds[2] + 1, s.bounds[5] - s.bounds[4] + 1 } };
  mask.assign(b.size(), 0);
  b.for_each(dims, [&](std::size_t i, std::size_t g) { mask[i] = regions[g] == r; });
  return b;
}

// A region reaching two opposite faces of the image along two axes or more (or empty).
bool is_background(const RegionStats& s, const int dims[3])
{
  int spanned = 0;
  for (int a = 0; a < 3; ++a)
    spanned += s.bounds[2 * a] == 0 && s.bounds[2 * a + 1] == dims[a] - 1;
  return s.voxels <= 0 || spanned >= 2;
}

// ---- two-ellipsoid fit (the second cue: overlaps too deep for the distance transform) --------

struct Sym3
{
  double m[3][3];
};

// Mean and covariance (world units, each voxel a solid box: s^2 / 12 added per axis) of the
// points whose `sel` entry has a bit of `which` (all points when `sel` is null).
void moments(const std::vector<std::array<double, 3>>& pts, const std::vector<std::uint8_t>* sel, int which,
  const double spacing[3], double mean[3], Sym3& c, std::int64_t& n)
{
  n = 0;
  double s1[3] = { 0, 0, 0 }, s2[3][3] = { { 0, 0, 0 }, { 0, 0, 0 }, { 0, 0, 0 } };
  for (std::size_t i = 0; i < pts.size(); ++i)
  {
    if (sel && !((*sel)[i] & which))
      continue;
    ++n;
    for (int a = 0; a < 3; ++a)
    {
      s1[a] += pts[i][std::size_t(a)];
      for (int b = a; b < 3; ++b)
        s2[a][b] += pts[i][std::size_t(a)] * pts[i][std::size_t(b)];
    }
  }
  for (int a = 0; a < 3; ++a)
    mean[a] = n ? s1[a] / double(n) : 0.0;
  for (int a = 0; a < 3; ++a)
    for (int b = a; b < 3; ++b)
    {
      double v = n ? s2[a][b] / double(n) - mean[a] * mean[b] : 0.0;
      if (a == b)
        v += spacing[a] * spacing[a] / 12.0;
      c.m[a][b] = c.m[b][a] = v;
    }
}

// The solid ellipsoid with covariance c (variances a_i^2 / 5): x^T A x <= 1 inside, A = (5 c)^-1.
// False when c is singular.
bool ellipsoid_matrix(const Sym3& c, Sym3& A)
{
  const auto& m = c.m;
  const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
    m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  if (!(det > 0))
    return false;
  const double k = 1.0 / (5.0 * det);
  A.m[0][0] = (m[1][1] * m[2][2] - m[1][2] * m[1][2]) * k;
  A.m[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[0][2]) * k;
  A.m[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[0][1]) * k;
  A.m[0][1] = A.m[1][0] = (m[0][2] * m[1][2] - m[0][1] * m[2][2]) * k;
  A.m[0][2] = A.m[2][0] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * k;
  A.m[1][2] = A.m[2][1] = (m[0][1] * m[0][2] - m[0][0] * m[1][2]) * k;
  return true;
}

double radius2(const Sym3& A, const double c[3], const double p[3])
{
  const double d[3] = { p[0] - c[0], p[1] - c[1], p[2] - c[2] };
  double r = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      r += d[a] * A.m[a][b] * d[b];
  return r;
}

// Splits the region `mask` (box voxels, x fastest) in two when two solid ellipsoids fitted to it
// explain its shape much better than its one moment ellipsoid: a hard assignment of each voxel to
// the ellipsoid it lies deeper in (the smaller normalised radius), each ellipsoid refitted from
// its side and the overlap until nothing moves, from two starts (the better kept). Accepted when
// the voxels that the union of the two ellipsoids and the region disagree on (inside the image:
// imageLo..imageHi in box coordinates) are at most `ratio` times those of the one ellipsoid, and
// each side has at least `minimumPiece` voxels and is 6-connected. `piece` gets 1 or 2 per region
// voxel.
bool ellipsoid_pair(const std::vector<std::uint8_t>& mask, const int box[3], const int imageLo[3], const int imageHi[3], const double spacing[3],
  std::int64_t minimumPiece, double ratio, std::vector<std::uint8_t>& piece)
{
  std::vector<std::array<double, 3>> pts;
  std::vector<std::size_t> where;
  for (int z = 0; z < box[2]; ++z)
    for (int y = 0; y < box[1]; ++y)
      for (int x = 0; x < box[0]; ++x)
      {
        const std::size_t i = std::size_t(x) + std::size_t(box[0]) * (std::size_t(y) + std::size_t(box[1]) * z);
        if (mask[i])
        {
          pts.push_back({ x * spacing[0], y * spacing[1], z * spacing[2] });
          where.push_back(i);
        }
      }
  if (std::int64_t(pts.size()) < 2 * minimumPiece)
    return false;
  double m0[3];
  Sym3 c0, A0;
  std::int64_t n = 0;
  moments(pts, nullptr, 0, spacing, m0, c0, n);
  if (!ellipsoid_matrix(c0, A0))
    return false;
  // Disagreement of the region with ellipsoids, over the box grown by a quarter of its size on
  // each side (the ellipsoids may reach out of the region's box).
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = std::max(imageLo[a], -std::max(2, box[a] / 4));
    hi[a] = std::min(imageHi[a], box[a] + std::max(2, box[a] / 4));
  }
  const auto disagreement = [&](int count, const Sym3* A, const double (*m)[3]) {
    std::int64_t err = 0;
    for (int z = lo[2]; z < hi[2]; ++z)
      for (int y = lo[1]; y < hi[1]; ++y)
        for (int x = lo[0]; x < hi[0]; ++x)
        {
          const bool in = x >= 0 && y >= 0 && z >= 0 && x < box[0] && y < box[1] && z < box[2] &&
            mask[std::size_t(x) + std::size_t(box[0]) * (std::size_t(y) + std::size_t(box[1]) * z)];
          const double p[3] = { x * spacing[0], y * spacing[1], z * spacing[2] };
          bool e = false;
          for (int k = 0; k < count && !e; ++k)
            e = radius2(A[k], m[k], p) <= 1.0;
          err += in != e;
        }
    return err;
  };
  const double one[1][3] = { { m0[0], m0[1], m0[2] } };
  const std::int64_t err1 = disagreement(1, &A0, one);

  // The fit from a first assignment `side` (1 or 2 per voxel). Each ellipsoid is refitted from the
  // voxels on its side and the region's voxels inside it (the overlap belongs to both): the true
  // pair is then a fixed point, where fitting each side alone would shrink the ellipsoid that
  // loses the overlap. Returns the disagreement of the union, or -1.
  double mk[2][3];
  Sym3 Ak[2];
  const auto fit = [&](std::vector<std::uint8_t>& side) -> std::int64_t {
    std::vector<std::uint8_t> member(side);
    for (int it = 0; it < 60; ++it)
    {
      for (int k = 0; k < 2; ++k)
      {
        Sym3 ck;
        std::int64_t nk = 0;
        moments(pts, &member, k + 1, spacing, mk[k], ck, nk);
        if (nk < minimumPiece || !ellipsoid_matrix(ck, Ak[k]))
          return -1;
      }
      std::size_t moved = 0;
      for (std::size_t i = 0; i < pts.size(); ++i)
      {
        const double p[3] = { pts[i][0], pts[i][1], pts[i][2] };
        const double r0 = radius2(Ak[0], mk[0], p), r1 = radius2(Ak[1], mk[1], p);
        const std::uint8_t sd = r0 <= r1 ? 1 : 2;
        const std::uint8_t m = std::uint8_t(sd | (r0 <= 1 && r1 <= 1 ? 3 : 0));
        moved += sd != side[i] || m != member[i];
        side[i] = sd;
        member[i] = m;
      }
      if (moved == 0)
        break;
    }
    for (int k = 0; k < 2; ++k)
      if (std::count(side.begin(), side.end(), std::uint8_t(k + 1)) < minimumPiece)
        return -1;
    return disagreement(2, Ak, mk);
  };

  // Two starts: the halves across the principal axis (pairs of like size), and the ball inscribed
  // at the deepest voxel against the rest (a small object on a large one). The better fit is kept.
  double e[3] = { 1, 0.7, 0.3 };
  for (int it = 0; it < 50; ++it)
  {
    double f[3] = { 0, 0, 0 };
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        f[a] += c0.m[a][b] * e[b];
    const double norm = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    if (!(norm > 0))
      return false;
    for (int a = 0; a < 3; ++a)
      e[a] = f[a] / norm;
  }
  std::vector<std::uint8_t> side(pts.size()), other(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    side[i] = std::uint8_t(1 + ((pts[i][0] - m0[0]) * e[0] + (pts[i][1] - m0[1]) * e[1] + (pts[i][2] - m0[2]) * e[2] > 0));
  std::vector<double> depth;
  squared_distance_transform(mask, box, spacing, depth);
  std::size_t deepest = 0;
  for (std::size_t i = 1; i < pts.size(); ++i)
    if (depth[where[i]] > depth[where[deepest]])
      deepest = i;
  for (std::size_t i = 0; i < pts.size(); ++i)
  {
    double d2 = 0;
    for (int a = 0; a < 3; ++a)
      d2 += (pts[i][std::size_t(a)] - pts[deepest][std::size_t(a)]) * (pts[i][std::size_t(a)] - pts[deepest][std::size_t(a)]);
    other[i] = d2 <= depth[where[deepest]] ? 1 : 2;
  }
  std::int64_t err2 = fit(side);
  const std::int64_t err2b = fit(other);
  if (err2b >= 0 && (err2 < 0 || err2b < err2))
  {
    err2 = err2b;
    side.swap(other);
  }
  if (err2 < 0 || !(double(err2) <= ratio * double(err1)))
    return false;
  // Each side 6-connected (a flood from its first voxel must reach all of it).
  piece.assign(mask.size(), 0);
  for (std::size_t i = 0; i < pts.size(); ++i)
    piece[where[i]] = side[i];
  std::vector<std::uint8_t> reached(mask.size(), 0);
  std::vector<std::size_t> stack;
  for (int k = 1; k <= 2; ++k)
  {
    std::size_t start = 0, count = 0, total = 0;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (side[i] == k)
      {
        if (total++ == 0)
          start = where[i];
      }
    stack.assign(1, start);
    reached[start] = 1;
    while (!stack.empty())
    {
      const std::size_t j = stack.back();
      stack.pop_back();
      ++count;
      for_each_face_neighbour(j, box, [&](std::size_t q) {
        if (piece[q] == k && !reached[q])
        {
          reached[q] = 1;
          stack.push_back(q);
        }
      });
    }
    if (count != total)
      return false;
  }
  return true;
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
    if (!is_background(s, dims) && s.voxels >= 2 * settings.minimumPieceSize && ellipsoid_fill(s, settings.spacing) < settings.fillBelow)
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
    if (options.progress && !options.progress(0.8 * double(c) / double(candidates.size())))
      return MapStatus{ false, true, "aborted" };
    const std::int32_t r = candidates[c];
    const RegionStats& s = stats[std::size_t(r)];
    const RegionBox rb = region_mask(regions, dims, s, r, mask);
    const int* box = rb.n;
    const std::size_t bn = rb.size();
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
        for_each_face_neighbour(j, box, [&](std::size_t k) {
          if (mask[k] && !piece[k])
          {
            piece[k] = piece[j];
            front.push({ depth[k], k });
          }
        });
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
    rb.for_each(dims, [&](std::size_t i, std::size_t g) {
      if (mask[i] && piece[i] > 1)
        regions[g] = next + piece[i] - 1;
    });
    next += cores - 1;
    report.split += 1;
    report.piecesAdded += cores - 1;
  }
  // The second cue, for overlaps too deep for the distance transform (one maximum left): a region
  // (backgrounds apart) that two solid ellipsoids explain much better than one is split between
  // them (ellipsoid_pair); the pieces of a split are examined again in the next round (clusters
  // of three or more).
  for (int round = 0; round < settings.ellipsoidPairRounds && settings.ellipsoidPairRatio > 0; ++round)
  {
    region_statistics<float>(regions.data(), next, dims, nullptr, 1, 0, stats);
    const std::int32_t last = next;
    std::int32_t splitNow = 0;
    for (std::int32_t r = 1; r <= last; ++r)
    {
      if (options.progress && !options.progress(0.8 + 0.2 * (round + double(r) / double(last + 1)) /
                                  double(settings.ellipsoidPairRounds)))
        return MapStatus{ false, true, "aborted" };
      const RegionStats& s = stats[std::size_t(r)];
      if (is_background(s, dims) || s.voxels < 2 * settings.minimumPieceSize || s.voxels > settings.pairMaximumVoxels ||
        !(ellipsoid_fill(s, settings.spacing) < settings.pairFillBelow))
        continue;
      const RegionBox rb = region_mask(regions, dims, s, r, mask);
      std::vector<std::uint8_t> side;
      const int imageLo[3] = { -rb.lo[0], -rb.lo[1], -rb.lo[2] };
      const int imageHi[3] = { dims[0] - rb.lo[0], dims[1] - rb.lo[1], dims[2] - rb.lo[2] };
      if (!ellipsoid_pair(mask, rb.n, imageLo, imageHi, settings.spacing, settings.minimumPieceSize,
            settings.ellipsoidPairRatio, side))
        continue;
      ++next;
      rb.for_each(dims, [&](std::size_t i, std::size_t g) {
        if (side[i] == 2)
          regions[g] = next;
      });
      ++splitNow;
      report.pairSplits += 1;
      report.piecesAdded += 1;
    }
    if (splitNow == 0)
      break;
  }
  if (report.split == 0 && report.pairSplits == 0)
    return MapStatus{};
  // Renumbered as label_regions numbers (and each piece 6-connected).
  const std::vector<std::int32_t> labels = std::move(regions);
  MapOptions quiet;
  quiet.numberOfThreads = options.numberOfThreads;
  quiet.maximumVoxels = options.maximumVoxels;
  return label_regions(labels.data(), dims, regions, numberOfRegions, quiet);
}

} // namespace voxx
