// Independent brute-force references for the combinatorial-map segmenter's tests (issue 5).
//
// Written from the definitions only, without looking at Filters/Core/CMap, and on purpose by other
// methods (plain breadth-first floods, direct cell counting, GF(2) linear algebra), so that the
// segmenter and this oracle share no code and no algorithm. Standard library only, no VTK.
//
// Volumes are flat arrays with voxel index i = x + nx * (y + ny * z) (x fastest, then y, then z).
//
// Digital topology convention (issue 5): (6,26). An object (a region, or the non-zero voxels of a
// mask) is taken with 6-connectivity (face adjacency); its complement with 26-connectivity (face,
// edge or vertex adjacency). The volume is surrounded by background: everything outside it is
// complement, and it is one piece with the complement voxels that touch the volume's border.
// Equivalently, the object is the cubical complex whose vertices are the object voxels' centres,
// with an edge for each face-adjacent pair, a square for each 2x2 square of object voxels in any of
// the three axis planes and a solid cube for each 2x2x2 block of object voxels. Then
//   chi = voxels - face-adjacent pairs + 2x2 squares - 2x2x2 blocks
//   b0  = number of 6-connected components of the object
//   b2  = number of 26-connected components of the complement, padded by one background layer all
//         round, that do not contain the padding (enclosed cavities)
//   b1  = b0 + b2 - chi                (tunnels / handles)
// oracle_homology_gf2() computes b0, b1, b2 (and b3 = 0) of that complex by ranks of its boundary
// matrices over GF(2) instead, for small volumes: the self-test checks the two agree.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace voxx_test
{

// =================================================================================================
// Internals
// =================================================================================================
namespace oracle_detail
{

// nx*ny*nz, checked against the array's size; throws std::invalid_argument on a mismatch or a
// negative dimension. A zero dimension is an empty volume.
inline std::size_t checked_volume(int nx, int ny, int nz, std::size_t actual, const char* who)
{
  if (nx < 0 || ny < 0 || nz < 0)
  {
    throw std::invalid_argument(std::string(who) + ": negative dimension");
  }
  const std::size_t n =
    static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  if (n != actual)
  {
    throw std::invalid_argument(std::string(who) + ": array size " + std::to_string(actual) +
      " is not nx*ny*nz = " + std::to_string(n));
  }
  return n;
}

inline void checked_same_size(std::size_t a, std::size_t b, const char* who)
{
  if (a != b)
  {
    throw std::invalid_argument(std::string(who) + ": label images of different sizes (" +
      std::to_string(a) + " and " + std::to_string(b) + ")");
  }
}

// Dense renumbering of the distinct values of a label image: index[i] in 0..values.size()-1,
// values[k] the original label of index k (in order of first appearance).
struct Renumbered
{
  std::vector<std::uint32_t> index;
  std::vector<long long> values;
  std::vector<long long> sizes;
};

template <class T>
Renumbered renumber(const std::vector<T>& labels)
{
  Renumbered r;
  r.index.resize(labels.size());
  std::unordered_map<long long, std::uint32_t> seen;
  bool haveLast = false;
  long long last = 0;
  std::uint32_t lastIndex = 0;
  for (std::size_t i = 0; i < labels.size(); ++i)
  {
    const long long v = static_cast<long long>(labels[i]);
    if (!haveLast || v != last)
    {
      auto it = seen.find(v);
      if (it == seen.end())
      {
        it = seen.emplace(v, static_cast<std::uint32_t>(r.values.size())).first;
        r.values.push_back(v);
        r.sizes.push_back(0);
      }
      last = v;
      lastIndex = it->second;
      haveLast = true;
    }
    r.index[i] = lastIndex;
    ++r.sizes[lastIndex];
  }
  return r;
}

// The contingency table of two label images of equal size, as its non-zero cells.
struct Cell
{
  std::uint32_t a, b;
  long long count;
};

struct Contingency
{
  Renumbered a, b;
  std::vector<Cell> cells;
  long long n = 0;
};

template <class A, class B>
Contingency contingency(const std::vector<A>& la, const std::vector<B>& lb, const char* who)
{
  checked_same_size(la.size(), lb.size(), who);
  Contingency c;
  c.n = static_cast<long long>(la.size());
  c.a = renumber(la);
  c.b = renumber(lb);
  const std::size_t na = c.a.values.size();
  const std::size_t nb = c.b.values.size();
  if (na != 0 && nb != 0 && na <= (std::size_t(1) << 24) / nb)
  {
    std::vector<long long> table(na * nb, 0);
    for (std::size_t i = 0; i < la.size(); ++i)
    {
      ++table[static_cast<std::size_t>(c.a.index[i]) * nb + c.b.index[i]];
    }
    for (std::size_t k = 0; k < table.size(); ++k)
    {
      if (table[k] != 0)
      {
        c.cells.push_back({static_cast<std::uint32_t>(k / nb), static_cast<std::uint32_t>(k % nb),
          table[k]});
      }
    }
  }
  else
  {
    std::unordered_map<std::uint64_t, long long> table;
    for (std::size_t i = 0; i < la.size(); ++i)
    {
      ++table[(static_cast<std::uint64_t>(c.a.index[i]) << 32) | c.b.index[i]];
    }
    for (const auto& kv : table)
    {
      c.cells.push_back({static_cast<std::uint32_t>(kv.first >> 32),
        static_cast<std::uint32_t>(kv.first & 0xffffffffu), kv.second});
    }
    std::sort(c.cells.begin(), c.cells.end(),
      [](const Cell& x, const Cell& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  }
  return c;
}

inline long long pairs(long long k)
{
  return k * (k - 1) / 2;
}

// Rank over GF(2) of a matrix given as columns (lists of row indices, each row at most once).
inline long long gf2_rank(const std::vector<std::vector<std::size_t>>& columns, std::size_t rows)
{
  const std::size_t words = (rows + 63) / 64;
  std::vector<std::vector<std::uint64_t>> pivotColumn(rows); // reduced column whose top bit is row
  long long rank = 0;
  std::vector<std::uint64_t> col(words);
  for (const auto& entries : columns)
  {
    std::fill(col.begin(), col.end(), 0);
    for (std::size_t r : entries)
    {
      col[r / 64] ^= std::uint64_t(1) << (r % 64);
    }
    for (;;)
    {
      std::size_t w = words;
      while (w > 0 && col[w - 1] == 0)
      {
        --w;
      }
      if (w == 0)
      {
        break; // reduced to zero: dependent
      }
      std::size_t bit = 63;
      while (((col[w - 1] >> bit) & 1u) == 0)
      {
        --bit;
      }
      const std::size_t top = (w - 1) * 64 + bit;
      if (pivotColumn[top].empty())
      {
        pivotColumn[top] = col;
        ++rank;
        break;
      }
      const auto& p = pivotColumn[top];
      for (std::size_t k = 0; k < w; ++k)
      {
        col[k] ^= p[k];
      }
    }
  }
  return rank;
}

} // namespace oracle_detail

// =================================================================================================
// 1. Region partition oracle
// =================================================================================================

// The 6-connected (face-adjacent) components of equal labels, every label value included (0 is a
// label like any other here), numbered 1..N in order of first appearance in the x-fastest scan.
// *count (if not null) receives N. A plain breadth-first flood from each unvisited voxel in scan
// order. Throws std::invalid_argument when labels.size() != nx*ny*nz, std::overflow_error when
// there are more than INT32_MAX components.
template <class T>
std::vector<std::int32_t> oracle_regions(
  const std::vector<T>& labels, int nx, int ny, int nz, std::int32_t* count = nullptr)
{
  const std::size_t n = oracle_detail::checked_volume(nx, ny, nz, labels.size(), "oracle_regions");
  std::vector<std::int32_t> region(n, 0);
  const std::size_t sx = static_cast<std::size_t>(nx);
  const std::size_t sy = static_cast<std::size_t>(ny);
  const std::size_t sz = static_cast<std::size_t>(nz);
  const std::size_t sxy = sx * sy;
  std::vector<std::size_t> queue;
  std::int32_t next = 0;
  for (std::size_t seed = 0; seed < n; ++seed)
  {
    if (region[seed] != 0)
    {
      continue;
    }
    if (next == std::numeric_limits<std::int32_t>::max())
    {
      throw std::overflow_error("oracle_regions: more than INT32_MAX regions");
    }
    const std::int32_t id = ++next;
    const T value = labels[seed];
    region[seed] = id;
    queue.clear();
    queue.push_back(seed);
    for (std::size_t head = 0; head < queue.size(); ++head)
    {
      const std::size_t i = queue[head];
      const std::size_t x = i % sx;
      const std::size_t y = (i / sx) % sy;
      const std::size_t z = i / sxy;
      auto visit = [&](std::size_t j) {
        if (region[j] == 0 && labels[j] == value)
        {
          region[j] = id;
          queue.push_back(j);
        }
      };
      if (x > 0)
      {
        visit(i - 1);
      }
      if (x + 1 < sx)
      {
        visit(i + 1);
      }
      if (y > 0)
      {
        visit(i - sx);
      }
      if (y + 1 < sy)
      {
        visit(i + sx);
      }
      if (z > 0)
      {
        visit(i - sxy);
      }
      if (z + 1 < sz)
      {
        visit(i + sxy);
      }
    }
  }
  if (count != nullptr)
  {
    *count = next;
  }
  return region;
}

inline std::vector<std::int32_t> oracle_regions(
  const std::vector<std::int32_t>& labels, int nx, int ny, int nz, std::int32_t* count = nullptr)
{
  return oracle_regions<std::int32_t>(labels, nx, ny, nz, count);
}

// =================================================================================================
// 2. Topology oracle, (6,26) convention (see the top of this file)
// =================================================================================================

struct OracleTopology
{
  long long voxels = 0;            // object voxels (vertices)
  long long faceAdjacentPairs = 0; // face-adjacent object pairs (edges)
  long long squares = 0;           // 2x2 squares of object voxels, three axis planes (squares)
  long long cubes = 0;             // 2x2x2 blocks of object voxels (cubes)
  long long chi = 0;               // voxels - faceAdjacentPairs + squares - cubes
  long long b0 = 0;                // 6-connected components of the object
  long long b1 = 0;                // b0 + b2 - chi
  long long b2 = 0;                // enclosed 26-connected components of the complement
};

inline bool operator==(const OracleTopology& a, const OracleTopology& b)
{
  return a.voxels == b.voxels && a.faceAdjacentPairs == b.faceAdjacentPairs &&
    a.squares == b.squares && a.cubes == b.cubes && a.chi == b.chi && a.b0 == b.b0 &&
    a.b1 == b.b1 && a.b2 == b.b2;
}
inline bool operator!=(const OracleTopology& a, const OracleTopology& b)
{
  return !(a == b);
}

// Topology of the object {mask != 0}. Cost: a few passes over (nx+4)(ny+4)(nz+4) bytes.
inline OracleTopology oracle_topology(const std::vector<std::uint8_t>& mask, int nx, int ny, int nz)
{
  oracle_detail::checked_volume(nx, ny, nz, mask.size(), "oracle_topology");
  OracleTopology t;
  if (mask.empty())
  {
    return t;
  }
  // Work grid padded by two layers: layer 1 is the padding of background; layer 0 is a
  // sentinel (marked visited) so that no flood ever steps out of the array and no bounds checks
  // are needed. Object voxels sit at padded coordinates 2..n+1, so p + 1 + dy + dz stays inside.
  enum : std::uint8_t
  {
    kBackground = 0,
    kObject = 1,
    kBackgroundSeen = 2,
    kObjectSeen = 3
  };
  const std::size_t px = static_cast<std::size_t>(nx) + 4;
  const std::size_t py = static_cast<std::size_t>(ny) + 4;
  const std::size_t pz = static_cast<std::size_t>(nz) + 4;
  const std::size_t dy = px;
  const std::size_t dz = px * py;
  std::vector<std::uint8_t> g(px * py * pz, kBackground);
  for (int z = 0; z < nz; ++z)
  {
    for (int y = 0; y < ny; ++y)
    {
      const std::size_t src = static_cast<std::size_t>(nx) *
        (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * static_cast<std::size_t>(z));
      const std::size_t dst = 2 + dy * (static_cast<std::size_t>(y) + 2) +
        dz * (static_cast<std::size_t>(z) + 2);
      for (int x = 0; x < nx; ++x)
      {
        g[dst + static_cast<std::size_t>(x)] = mask[src + static_cast<std::size_t>(x)] ? kObject
                                                                                        : kBackground;
      }
    }
  }

  // --- cell counts (object is still kObject everywhere) ---
  for (std::size_t z = 2; z < pz - 2; ++z)
  {
    for (std::size_t y = 2; y < py - 2; ++y)
    {
      for (std::size_t x = 2; x < px - 2; ++x)
      {
        const std::size_t p = x + dy * y + dz * z;
        if (g[p] != kObject)
        {
          continue;
        }
        const bool ox = g[p + 1] == kObject;
        const bool oy = g[p + dy] == kObject;
        const bool oz = g[p + dz] == kObject;
        const bool oxy = g[p + 1 + dy] == kObject;
        const bool oxz = g[p + 1 + dz] == kObject;
        const bool oyz = g[p + dy + dz] == kObject;
        const bool oxyz = g[p + 1 + dy + dz] == kObject;
        ++t.voxels;
        t.faceAdjacentPairs += int(ox) + int(oy) + int(oz);
        t.squares += int(ox && oy && oxy) + int(ox && oz && oxz) + int(oy && oz && oyz);
        t.cubes += int(ox && oy && oz && oxy && oxz && oyz && oxyz);
      }
    }
  }
  t.chi = t.voxels - t.faceAdjacentPairs + t.squares - t.cubes;

  // --- sentinel layer 0 ---
  for (std::size_t z = 0; z < pz; ++z)
  {
    for (std::size_t y = 0; y < py; ++y)
    {
      for (std::size_t x = 0; x < px; ++x)
      {
        if (x == 0 || y == 0 || z == 0 || x == px - 1 || y == py - 1 || z == pz - 1)
        {
          g[x + dy * y + dz * z] = kBackgroundSeen;
        }
      }
    }
  }

  std::vector<std::size_t> queue;
  // 26-neighbourhood offsets (as signed steps in the padded grid).
  std::vector<std::ptrdiff_t> n26;
  for (int k = -1; k <= 1; ++k)
  {
    for (int j = -1; j <= 1; ++j)
    {
      for (int i = -1; i <= 1; ++i)
      {
        if (i != 0 || j != 0 || k != 0)
        {
          n26.push_back(static_cast<std::ptrdiff_t>(i) +
            static_cast<std::ptrdiff_t>(j) * static_cast<std::ptrdiff_t>(dy) +
            static_cast<std::ptrdiff_t>(k) * static_cast<std::ptrdiff_t>(dz));
        }
      }
    }
  }
  const std::ptrdiff_t n6[6] = { -1, 1, -static_cast<std::ptrdiff_t>(dy),
    static_cast<std::ptrdiff_t>(dy), -static_cast<std::ptrdiff_t>(dz),
    static_cast<std::ptrdiff_t>(dz) };

  auto flood = [&](std::size_t seed, std::uint8_t from, std::uint8_t to, const std::ptrdiff_t* off,
                 std::size_t noff) {
    g[seed] = to;
    queue.clear();
    queue.push_back(seed);
    for (std::size_t head = 0; head < queue.size(); ++head)
    {
      const std::ptrdiff_t p = static_cast<std::ptrdiff_t>(queue[head]);
      for (std::size_t k = 0; k < noff; ++k)
      {
        const std::size_t q = static_cast<std::size_t>(p + off[k]);
        if (g[q] == from)
        {
          g[q] = to;
          queue.push_back(q);
        }
      }
    }
  };

  // --- the outside: the padding layer 1 and everything 26-connected to it ---
  flood(1 + dy + dz, kBackground, kBackgroundSeen, n26.data(), n26.size());

  // --- cavities and object components, one scan ---
  for (std::size_t p = 0; p < g.size(); ++p)
  {
    if (g[p] == kBackground)
    {
      ++t.b2;
      flood(p, kBackground, kBackgroundSeen, n26.data(), n26.size());
    }
    else if (g[p] == kObject)
    {
      ++t.b0;
      flood(p, kObject, kObjectSeen, n6, 6);
    }
  }
  t.b1 = t.b0 + t.b2 - t.chi;
  return t;
}

// Topology of the voxels of one region id (regions == region), everything else being complement
// (other regions included; outside the volume too). Works on the region's bounding box: the
// complement beyond the box is all connected to the outside, so the answer is the same.
// A region id that does not occur gives all zeros.
template <class T>
OracleTopology oracle_region_topology(
  const std::vector<T>& regions, int nx, int ny, int nz, long long region)
{
  oracle_detail::checked_volume(nx, ny, nz, regions.size(), "oracle_region_topology");
  int lo[3] = { nx, ny, nz };
  int hi[3] = { -1, -1, -1 };
  std::size_t i = 0;
  for (int z = 0; z < nz; ++z)
  {
    for (int y = 0; y < ny; ++y)
    {
      for (int x = 0; x < nx; ++x, ++i)
      {
        if (static_cast<long long>(regions[i]) == region)
        {
          lo[0] = std::min(lo[0], x);
          hi[0] = std::max(hi[0], x);
          lo[1] = std::min(lo[1], y);
          hi[1] = std::max(hi[1], y);
          lo[2] = std::min(lo[2], z);
          hi[2] = std::max(hi[2], z);
        }
      }
    }
  }
  if (hi[0] < 0)
  {
    return OracleTopology{};
  }
  const int bx = hi[0] - lo[0] + 1;
  const int by = hi[1] - lo[1] + 1;
  const int bz = hi[2] - lo[2] + 1;
  std::vector<std::uint8_t> mask(
    static_cast<std::size_t>(bx) * static_cast<std::size_t>(by) * static_cast<std::size_t>(bz));
  std::size_t j = 0;
  for (int z = lo[2]; z <= hi[2]; ++z)
  {
    for (int y = lo[1]; y <= hi[1]; ++y)
    {
      const std::size_t row = static_cast<std::size_t>(nx) *
        (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * static_cast<std::size_t>(z));
      for (int x = lo[0]; x <= hi[0]; ++x, ++j)
      {
        mask[j] = static_cast<long long>(regions[row + static_cast<std::size_t>(x)]) == region;
      }
    }
  }
  return oracle_topology(mask, bx, by, bz);
}

inline OracleTopology oracle_region_topology(
  const std::vector<std::int32_t>& regions, int nx, int ny, int nz, std::int32_t region)
{
  return oracle_region_topology<std::int32_t>(regions, nx, ny, nz, static_cast<long long>(region));
}

// Every region at once: one pass for the bounding boxes, then each region in its box (total cost
// the sum of the boxes' volumes, not regions x volume). Keyed by region id, every id present
// (any value, 0 and negative included).
template <class T>
std::map<long long, OracleTopology> oracle_all_region_topology(
  const std::vector<T>& regions, int nx, int ny, int nz)
{
  oracle_detail::checked_volume(nx, ny, nz, regions.size(), "oracle_all_region_topology");
  struct Box
  {
    int lo[3], hi[3];
  };
  std::unordered_map<long long, Box> boxes;
  std::size_t i = 0;
  for (int z = 0; z < nz; ++z)
  {
    for (int y = 0; y < ny; ++y)
    {
      for (int x = 0; x < nx; ++x, ++i)
      {
        const long long id = static_cast<long long>(regions[i]);
        auto it = boxes.find(id);
        if (it == boxes.end())
        {
          boxes.emplace(id, Box{ { x, y, z }, { x, y, z } });
          continue;
        }
        Box& b = it->second;
        b.lo[0] = std::min(b.lo[0], x);
        b.hi[0] = std::max(b.hi[0], x);
        b.lo[1] = std::min(b.lo[1], y);
        b.hi[1] = std::max(b.hi[1], y);
        b.lo[2] = std::min(b.lo[2], z);
        b.hi[2] = std::max(b.hi[2], z);
      }
    }
  }
  std::map<long long, OracleTopology> out;
  std::vector<std::uint8_t> mask;
  for (const auto& kv : boxes)
  {
    const Box& b = kv.second;
    const int bx = b.hi[0] - b.lo[0] + 1;
    const int by = b.hi[1] - b.lo[1] + 1;
    const int bz = b.hi[2] - b.lo[2] + 1;
    mask.assign(
      static_cast<std::size_t>(bx) * static_cast<std::size_t>(by) * static_cast<std::size_t>(bz), 0);
    std::size_t j = 0;
    for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    {
      for (int y = b.lo[1]; y <= b.hi[1]; ++y)
      {
        const std::size_t row = static_cast<std::size_t>(nx) *
          (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * static_cast<std::size_t>(z));
        for (int x = b.lo[0]; x <= b.hi[0]; ++x, ++j)
        {
          mask[j] = static_cast<long long>(regions[row + static_cast<std::size_t>(x)]) == kv.first;
        }
      }
    }
    out.emplace(kv.first, oracle_topology(mask, bx, by, bz));
  }
  return out;
}

// A second, slow, cross-check: the Betti numbers of the same cubical complex (object voxel centres,
// face-adjacent pairs, 2x2 squares, 2x2x2 cubes) from the ranks of its boundary matrices over GF(2):
// b0 = V - r1, b1 = E - r1 - r2, b2 = F - r2 - r3, b3 = C - r3 (always 0 for a complex in R^3; *b3
// receives it). Homology of a subcomplex of R^3 has no torsion, so GF(2) ranks give the true Betti
// numbers. Cost grows like F^2 * E / 64: meant for volumes up to about 10^3.
inline OracleTopology oracle_homology_gf2(
  const std::vector<std::uint8_t>& mask, int nx, int ny, int nz, long long* b3 = nullptr)
{
  const std::size_t n = oracle_detail::checked_volume(nx, ny, nz, mask.size(), "oracle_homology_gf2");
  const std::size_t sx = static_cast<std::size_t>(nx);
  const std::size_t sy = static_cast<std::size_t>(ny);
  const std::size_t sz = static_cast<std::size_t>(nz);
  const std::size_t npos = static_cast<std::size_t>(-1);
  auto in = [&](std::size_t x, std::size_t y, std::size_t z) {
    return x < sx && y < sy && z < sz && mask[x + sx * (y + sy * z)] != 0;
  };
  // Cell numbering: vertex[i], edge[3*i + axis], square[3*i + plane] (plane 0 = xy, 1 = xz,
  // 2 = yz), cube[i]; i the cell's minimum corner voxel. npos where the cell is not in the complex.
  std::vector<std::size_t> vid(n, npos), eid(3 * n, npos), sid(3 * n, npos), cid(n, npos);
  std::size_t nv = 0, ne = 0, ns = 0, nc = 0;
  std::vector<std::vector<std::size_t>> d1, d2, d3;
  const std::size_t step[3] = { 1, sx, sx * sy };
  for (std::size_t z = 0; z < sz; ++z)
  {
    for (std::size_t y = 0; y < sy; ++y)
    {
      for (std::size_t x = 0; x < sx; ++x)
      {
        if (in(x, y, z))
        {
          vid[x + sx * (y + sy * z)] = nv++;
        }
      }
    }
  }
  for (std::size_t z = 0; z < sz; ++z)
  {
    for (std::size_t y = 0; y < sy; ++y)
    {
      for (std::size_t x = 0; x < sx; ++x)
      {
        const std::size_t i = x + sx * (y + sy * z);
        if (!in(x, y, z))
        {
          continue;
        }
        const bool nb[3] = { in(x + 1, y, z), in(x, y + 1, z), in(x, y, z + 1) };
        for (int a = 0; a < 3; ++a)
        {
          if (nb[a])
          {
            eid[3 * i + static_cast<std::size_t>(a)] = ne++;
            d1.push_back({ vid[i], vid[i + step[a]] });
          }
        }
      }
    }
  }
  // planes: (a, b) axis pairs
  const int planeAxes[3][2] = { { 0, 1 }, { 0, 2 }, { 1, 2 } };
  for (std::size_t z = 0; z < sz; ++z)
  {
    for (std::size_t y = 0; y < sy; ++y)
    {
      for (std::size_t x = 0; x < sx; ++x)
      {
        const std::size_t i = x + sx * (y + sy * z);
        for (int pl = 0; pl < 3; ++pl)
        {
          const std::size_t a = static_cast<std::size_t>(planeAxes[pl][0]);
          const std::size_t b = static_cast<std::size_t>(planeAxes[pl][1]);
          const std::size_t c[3] = { x, y, z };
          std::size_t ca[3] = { c[0], c[1], c[2] };
          std::size_t cb[3] = { c[0], c[1], c[2] };
          std::size_t cab[3] = { c[0], c[1], c[2] };
          ++ca[a];
          ++cb[b];
          ++cab[a];
          ++cab[b];
          if (in(x, y, z) && in(ca[0], ca[1], ca[2]) && in(cb[0], cb[1], cb[2]) &&
            in(cab[0], cab[1], cab[2]))
          {
            sid[3 * i + static_cast<std::size_t>(pl)] = ns++;
            d2.push_back({ eid[3 * i + a], eid[3 * (i + step[b]) + a], eid[3 * i + b],
              eid[3 * (i + step[a]) + b] });
          }
        }
      }
    }
  }
  for (std::size_t z = 0; z < sz; ++z)
  {
    for (std::size_t y = 0; y < sy; ++y)
    {
      for (std::size_t x = 0; x < sx; ++x)
      {
        const std::size_t i = x + sx * (y + sy * z);
        bool all = true;
        for (std::size_t k = 0; k < 8 && all; ++k)
        {
          all = in(x + (k & 1u), y + ((k >> 1) & 1u), z + ((k >> 2) & 1u));
        }
        if (all)
        {
          cid[i] = nc++;
          d3.push_back({ sid[3 * i + 0], sid[3 * (i + step[2]) + 0], sid[3 * i + 1],
            sid[3 * (i + step[1]) + 1], sid[3 * i + 2], sid[3 * (i + step[0]) + 2] });
        }
      }
    }
  }
  for (const auto* d : { &d1, &d2, &d3 })
  {
    for (const auto& col : *d)
    {
      for (std::size_t r : col)
      {
        if (r == npos)
        {
          throw std::logic_error("oracle_homology_gf2: a face of a cell is missing");
        }
      }
    }
  }
  const long long r1 = oracle_detail::gf2_rank(d1, nv);
  const long long r2 = oracle_detail::gf2_rank(d2, ne);
  const long long r3 = oracle_detail::gf2_rank(d3, ns);
  OracleTopology t;
  t.voxels = static_cast<long long>(nv);
  t.faceAdjacentPairs = static_cast<long long>(ne);
  t.squares = static_cast<long long>(ns);
  t.cubes = static_cast<long long>(nc);
  t.chi = t.voxels - t.faceAdjacentPairs + t.squares - t.cubes;
  t.b0 = t.voxels - r1;
  t.b1 = t.faceAdjacentPairs - r1 - r2;
  t.b2 = t.squares - r2 - r3;
  if (b3 != nullptr)
  {
    *b3 = t.cubes - r3;
  }
  return t;
}

// =================================================================================================
// 3. Named shapes with Betti numbers known by hand
// =================================================================================================

struct NamedShape
{
  std::string name;
  int nx, ny, nz;
  std::vector<std::uint8_t> mask;
  long long chi, b0, b1, b2;
};

namespace oracle_detail
{

// A shape under construction, with a margin of background all round.
struct ShapeBuilder
{
  int nx, ny, nz, margin;
  std::vector<std::uint8_t> mask;

  ShapeBuilder(int sx, int sy, int sz, int m = 1)
    : nx(sx + 2 * m)
    , ny(sy + 2 * m)
    , nz(sz + 2 * m)
    , margin(m)
    , mask(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz), 0)
  {
  }
  // Shape coordinates (0-based, inside the margin).
  void set(int x, int y, int z, bool on = true)
  {
    x += margin;
    y += margin;
    z += margin;
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz)
    {
      throw std::logic_error("ShapeBuilder::set outside the volume");
    }
    mask[static_cast<std::size_t>(x) +
      static_cast<std::size_t>(nx) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * static_cast<std::size_t>(z))] =
      on ? 1 : 0;
  }
  // Inclusive box.
  void box(int x0, int y0, int z0, int x1, int y1, int z1, bool on = true)
  {
    for (int z = z0; z <= z1; ++z)
    {
      for (int y = y0; y <= y1; ++y)
      {
        for (int x = x0; x <= x1; ++x)
        {
          set(x, y, z, on);
        }
      }
    }
  }
  NamedShape done(std::string name, long long b0, long long b1, long long b2) const
  {
    return NamedShape{ std::move(name), nx, ny, nz, mask, b0 - b1 + b2, b0, b1, b2 };
  }
};

} // namespace oracle_detail

// Small shapes (each under 16^3), Betti numbers from their topology, chi = b0 - b1 + b2.
inline std::vector<NamedShape> named_shapes()
{
  using oracle_detail::ShapeBuilder;
  std::vector<NamedShape> out;

  { // one voxel: a point
    ShapeBuilder s(1, 1, 1);
    s.set(0, 0, 0);
    out.push_back(s.done("single voxel", 1, 0, 0));
  }
  { // 2x2x2 block: V 8, E 12, F 6, C 1 -> a ball, chi 1 (checks the cube term)
    ShapeBuilder s(2, 2, 2);
    s.box(0, 0, 0, 1, 1, 1);
    out.push_back(s.done("2x2x2 block", 1, 0, 0));
  }
  { // 2x2 plate: V 4, E 4, F 1: a filled square, not a loop (checks the square term)
    ShapeBuilder s(2, 2, 1);
    s.box(0, 0, 0, 1, 1, 0);
    out.push_back(s.done("2x2 plate", 1, 0, 0));
  }
  { // solid cube: a ball
    ShapeBuilder s(5, 5, 5);
    s.box(0, 0, 0, 4, 4, 4);
    out.push_back(s.done("solid cube 5^3", 1, 0, 0));
  }
  { // square ring, one voxel thick: 3x3x1 minus the centre. V 8, E 8, no square: a circle
    ShapeBuilder s(3, 3, 1);
    s.box(0, 0, 0, 2, 2, 0);
    s.set(1, 1, 0, false);
    out.push_back(s.done("square ring 3x3 (solid torus)", 1, 1, 0));
  }
  { // ring two voxels thick and two high: 6x6x2 minus a 2x2x2 hole: a solid torus
    ShapeBuilder s(6, 6, 2);
    s.box(0, 0, 0, 5, 5, 1);
    s.box(2, 2, 0, 3, 3, 1, false);
    out.push_back(s.done("2-voxel-thick ring 6x6x2 (solid torus)", 1, 1, 0));
  }
  { // thick solid torus: 7x7x3 block with a 3x3 column removed through it
    ShapeBuilder s(7, 7, 3);
    s.box(0, 0, 0, 6, 6, 2);
    s.box(2, 2, 0, 4, 4, 2, false);
    out.push_back(s.done("thick ring 7x7x3 (solid torus)", 1, 1, 0));
  }
  { // 3^3 shell: the centre voxel is enclosed (all its 26 neighbours are object): a sphere
    // V 26, E 48, F 24, C 0
    ShapeBuilder s(3, 3, 3);
    s.box(0, 0, 0, 2, 2, 2);
    s.set(1, 1, 1, false);
    out.push_back(s.done("cube shell 3^3 (hollow)", 1, 0, 1));
  }
  { // 7^3 shell two voxels thick, 3^3 cavity
    ShapeBuilder s(7, 7, 7);
    s.box(0, 0, 0, 6, 6, 6);
    s.box(2, 2, 2, 4, 4, 4, false);
    out.push_back(s.done("cube shell 7^3, 2 thick (hollow)", 1, 0, 1));
  }
  { // hollow digital sphere: 3.5 <= |p - c| <= 6. The shell is 2.5 thick, more than the longest
    // 26-step (sqrt 3), so no background path crosses it; a thick spherical shell, S^2 x I.
    const int n = 13;
    ShapeBuilder s(n, n, n);
    const double c = 6.0;
    for (int z = 0; z < n; ++z)
    {
      for (int y = 0; y < n; ++y)
      {
        for (int x = 0; x < n; ++x)
        {
          const double d2 = (x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c);
          if (d2 >= 3.5 * 3.5 && d2 <= 6.0 * 6.0)
          {
            s.set(x, y, z);
          }
        }
      }
    }
    out.push_back(s.done("hollow sphere r 3.5..6", 1, 0, 1));
  }
  { // block with two tunnels through it (along z) and one enclosed cavity between them:
    // chi = 1 - 2 + 1 = 0
    ShapeBuilder s(11, 7, 7);
    s.box(0, 0, 0, 10, 6, 6);
    s.box(2, 3, 0, 2, 3, 6, false); // tunnel 1
    s.box(8, 3, 0, 8, 3, 6, false); // tunnel 2
    s.set(5, 3, 3, false);          // cavity, 3 voxels from each tunnel
    out.push_back(s.done("two tunnels plus a cavity", 1, 2, 1));
  }
  { // two voxels sharing only an edge: not 6-adjacent, two components, chi 2
    ShapeBuilder s(2, 2, 1);
    s.set(0, 0, 0);
    s.set(1, 1, 0);
    out.push_back(s.done("edge-adjacent voxel pair", 2, 0, 0));
  }
  { // two voxels sharing only a vertex
    ShapeBuilder s(2, 2, 2);
    s.set(0, 0, 0);
    s.set(1, 1, 1);
    out.push_back(s.done("vertex-adjacent voxel pair", 2, 0, 0));
  }
  { // a diamond ring |dx| + |dy| = 2 in one plane: 8 voxels, every step diagonal (edge contacts
    // only). Closed for 26-connectivity, but in 6-connectivity 8 separate points, no loop.
    ShapeBuilder s(5, 5, 1);
    for (int y = 0; y < 5; ++y)
    {
      for (int x = 0; x < 5; ++x)
      {
        if (std::abs(x - 2) + std::abs(y - 2) == 2)
        {
          s.set(x, y, 0);
        }
      }
    }
    out.push_back(s.done("diagonal diamond ring (edge contacts only)", 8, 0, 0));
  }
  { // a 3x3 square ring with one corner removed: the two ends touch only along an edge, so in
    // 6-connectivity it is an open path (V 7, E 6), not a loop
    ShapeBuilder s(3, 3, 1);
    s.box(0, 0, 0, 2, 2, 0);
    s.set(1, 1, 0, false);
    s.set(0, 0, 0, false);
    out.push_back(s.done("ring closed only through an edge contact", 1, 0, 0));
  }
  { // a ring in 3D closed only through a vertex contact: an L-shaped path whose ends are
    // vertex-adjacent (0,0,0) ... (1,1,1): open path in 6-connectivity
    ShapeBuilder s(2, 2, 2);
    s.set(0, 0, 0);
    s.set(1, 0, 0);
    s.set(1, 1, 0);
    s.set(1, 1, 1);
    out.push_back(s.done("path closed only through a vertex contact", 1, 0, 0));
  }
  { // figure eight: 5x3 plate with holes at (1,1) and (3,1). V 13, E 14, F 0: chi -1
    ShapeBuilder s(5, 3, 1);
    s.box(0, 0, 0, 4, 2, 0);
    s.set(1, 1, 0, false);
    s.set(3, 1, 0, false);
    out.push_back(s.done("figure eight", 1, 2, 0));
  }
  { // thick figure eight: 9x5x2 block with two 1x1 tunnels along z
    ShapeBuilder s(9, 5, 2);
    s.box(0, 0, 0, 8, 4, 1);
    s.box(2, 2, 0, 2, 2, 1, false);
    s.box(6, 2, 0, 6, 2, 1, false);
    out.push_back(s.done("thick figure eight", 1, 2, 0));
  }
  { // 3^3 shell with a corner removed: the centre touches the removed corner at a vertex, so
    // with 26-connected background it is not enclosed: a disc, chi 1 (a sphere minus a point)
    ShapeBuilder s(3, 3, 3);
    s.box(0, 0, 0, 2, 2, 2);
    s.set(1, 1, 1, false);
    s.set(0, 0, 0, false);
    out.push_back(s.done("shell leaking through a vertex", 1, 0, 0));
  }
  { // the same with an edge-middle voxel removed: the centre touches it along an edge
    ShapeBuilder s(3, 3, 3);
    s.box(0, 0, 0, 2, 2, 2);
    s.set(1, 1, 1, false);
    s.set(1, 0, 0, false);
    out.push_back(s.done("shell leaking through an edge", 1, 0, 0));
  }
  { // two background voxels inside a block, touching each other only along an edge: one
    // 26-connected cavity (two in (26,6) topology)
    ShapeBuilder s(4, 4, 3);
    s.box(0, 0, 0, 3, 3, 2);
    s.set(1, 1, 1, false);
    s.set(2, 2, 1, false);
    out.push_back(s.done("cavity of two edge-adjacent voxels", 1, 0, 1));
  }
  { // the same touching only at a vertex: one cavity
    ShapeBuilder s(4, 4, 4);
    s.box(0, 0, 0, 3, 3, 3);
    s.set(1, 1, 1, false);
    s.set(2, 2, 2, false);
    out.push_back(s.done("cavity of two vertex-adjacent voxels", 1, 0, 1));
  }
  { // two cavities two voxels apart (not 26-adjacent)
    ShapeBuilder s(5, 3, 3);
    s.box(0, 0, 0, 4, 2, 2);
    s.set(1, 1, 1, false);
    s.set(3, 1, 1, false);
    out.push_back(s.done("two separate cavities", 1, 0, 2));
  }
  { // a tunnel whose background is connected only through a vertex contact: (1,1,0)-(1,1,1)
    // face, (1,1,1)-(2,2,2) vertex, (2,2,2)-(2,2,3) face, from the bottom face to the top face of
    // a 4^3 block. With 26-connected background it is a tunnel: b1 1
    ShapeBuilder s(4, 4, 4);
    s.box(0, 0, 0, 3, 3, 3);
    s.set(1, 1, 0, false);
    s.set(1, 1, 1, false);
    s.set(2, 2, 2, false);
    s.set(2, 2, 3, false);
    out.push_back(s.done("tunnel through a vertex contact", 1, 1, 0));
  }
  { // a one-voxel island inside a 5^3 shell's 3^3 cavity: two components, the cavity around the
    // island is one enclosed complement piece
    ShapeBuilder s(5, 5, 5);
    s.box(0, 0, 0, 4, 4, 4);
    s.box(1, 1, 1, 3, 3, 3, false);
    s.set(2, 2, 2);
    out.push_back(s.done("shell with an island in its cavity", 2, 0, 1));
  }
  { // two linked square rings (a Hopf link), not 6-adjacent anywhere: ring A in the plane z = 2
    // around [0,4]^2, ring B in the plane y = 2 around x in [2,6], z in [0,4], through A's hole
    ShapeBuilder s(7, 5, 5);
    for (int i = 0; i <= 4; ++i)
    {
      s.set(i, 0, 2);
      s.set(i, 4, 2);
      s.set(0, i, 2);
      s.set(4, i, 2);
      s.set(2 + i, 2, 0);
      s.set(2 + i, 2, 4);
      s.set(2, 2, i);
      s.set(6, 2, i);
    }
    out.push_back(s.done("Hopf link of two rings", 2, 2, 0));
  }
  return out;
}

// Larger shapes in an n^3 volume (n >= 32; default 64), for timing-scale tests. Thick walls so
// that their digitisations have the topology of the continuous shape.
inline std::vector<NamedShape> named_shapes_large(int n = 64)
{
  if (n < 32)
  {
    throw std::invalid_argument("named_shapes_large: n must be at least 32");
  }
  using oracle_detail::ShapeBuilder;
  std::vector<NamedShape> out;
  const int m = n - 2; // shape extent inside a one-voxel margin
  const double c = (m - 1) / 2.0;
  auto each = [&](ShapeBuilder& s, auto inside) {
    for (int z = 0; z < m; ++z)
    {
      for (int y = 0; y < m; ++y)
      {
        for (int x = 0; x < m; ++x)
        {
          if (inside(x - c, y - c, z - c))
          {
            s.set(x, y, z);
          }
        }
      }
    }
  };
  const double R = c - 1.0; // outer radius
  {
    ShapeBuilder s(m, m, m);
    each(s, [&](double x, double y, double z) { return x * x + y * y + z * z <= R * R; });
    out.push_back(s.done("large solid ball", 1, 0, 0));
  }
  {
    const double r = R * 0.6; // wall about 0.4 R >= 4 voxels
    ShapeBuilder s(m, m, m);
    each(s, [&](double x, double y, double z) {
      const double d2 = x * x + y * y + z * z;
      return d2 <= R * R && d2 >= r * r;
    });
    out.push_back(s.done("large hollow sphere", 1, 0, 1));
  }
  {
    const double big = R * 0.6, small = R * 0.3; // hole radius 0.3 R, tube radius 0.3 R
    ShapeBuilder s(m, m, m);
    each(s, [&](double x, double y, double z) {
      const double q = std::sqrt(x * x + y * y) - big;
      return q * q + z * z <= small * small;
    });
    out.push_back(s.done("large solid torus", 1, 1, 0));
  }
  {
    const double big = R * 0.6, tube = R * 0.3, bore = R * 0.12;
    ShapeBuilder s(m, m, m);
    each(s, [&](double x, double y, double z) {
      const double q = std::sqrt(x * x + y * y) - big;
      const double d2 = q * q + z * z;
      return d2 <= tube * tube && d2 >= bore * bore;
    });
    out.push_back(s.done("large hollow torus", 1, 2, 1)); // a torus surface thickened: T^2 x I
  }
  {
    // block with two square tunnels along z and a cubic cavity between them
    ShapeBuilder s(m, m, m);
    s.box(0, 0, 0, m - 1, m - 1, m - 1);
    const int w = std::max(2, m / 8);
    const int y0 = m / 2 - w / 2;
    s.box(m / 6, y0, 0, m / 6 + w - 1, y0 + w - 1, m - 1, false);
    s.box(m - m / 6 - w, y0, 0, m - m / 6 - 1, y0 + w - 1, m - 1, false);
    s.box(m / 2 - w / 2, y0, m / 2 - w / 2, m / 2 - w / 2 + w - 1, y0 + w - 1, m / 2 - w / 2 + w - 1,
      false);
    out.push_back(s.done("large block with two tunnels and a cavity", 1, 2, 1));
  }
  return out;
}

// =================================================================================================
// 4. Segmentation metrics (label images of equal size; 0 is background where it matters)
// =================================================================================================

// Dice of the foregrounds {a != 0} and {b != 0}: 2|A & B| / (|A| + |B|); 1 when both are empty.
template <class A, class B>
double dice_foreground(const std::vector<A>& a, const std::vector<B>& b)
{
  oracle_detail::checked_same_size(a.size(), b.size(), "dice_foreground");
  long long na = 0, nb = 0, both = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    const bool fa = a[i] != A(0);
    const bool fb = b[i] != B(0);
    na += fa;
    nb += fb;
    both += fa && fb;
  }
  if (na + nb == 0)
  {
    return 1.0;
  }
  return 2.0 * static_cast<double>(both) / static_cast<double>(na + nb);
}

// Adjusted Rand index (Hubert & Arabie 1985) of the two partitions of all voxels (background is a
// label like any other). From the contingency table n_ij with row sums a_i, column sums b_j:
//   index = sum C(n_ij, 2), expected = sum C(a_i, 2) sum C(b_j, 2) / C(n, 2),
//   max = (sum C(a_i, 2) + sum C(b_j, 2)) / 2,  ARI = (index - expected) / (max - expected).
// max == expected only when both are one cluster or both all singletons, i.e. identical: 1.
// Fewer than 2 voxels: 1.
template <class A, class B>
double adjusted_rand_index(const std::vector<A>& a, const std::vector<B>& b)
{
  const auto c = oracle_detail::contingency(a, b, "adjusted_rand_index");
  if (c.n < 2)
  {
    return 1.0;
  }
  long long index = 0, sa = 0, sb = 0;
  for (const auto& cell : c.cells)
  {
    index += oracle_detail::pairs(cell.count);
  }
  for (long long s : c.a.sizes)
  {
    sa += oracle_detail::pairs(s);
  }
  for (long long s : c.b.sizes)
  {
    sb += oracle_detail::pairs(s);
  }
  const long long total = oracle_detail::pairs(c.n);
  if (sa == sb && (sa == 0 || sa == total))
  {
    return 1.0;
  }
  const long double expected =
    static_cast<long double>(sa) * static_cast<long double>(sb) / static_cast<long double>(total);
  const long double maxIndex = 0.5L * (static_cast<long double>(sa) + static_cast<long double>(sb));
  return static_cast<double>((static_cast<long double>(index) - expected) / (maxIndex - expected));
}

// Variation of information (Meila 2003), natural log: H(A|B) + H(B|A) = 2 H(A,B) - H(A) - H(B),
// over all voxels (background a label like any other). 0 for identical partitions; 0 for empty.
template <class A, class B>
double variation_of_information(const std::vector<A>& a, const std::vector<B>& b)
{
  const auto c = oracle_detail::contingency(a, b, "variation_of_information");
  if (c.n == 0)
  {
    return 0.0;
  }
  auto xlogx = [](long long k) {
    return k > 0 ? static_cast<long double>(k) * std::log(static_cast<long double>(k)) : 0.0L;
  };
  // n H = n ln n - sum k ln k for each distribution; the n ln n terms cancel in 2H(AB)-H(A)-H(B).
  long double sab = 0, sa = 0, sb = 0;
  for (const auto& cell : c.cells)
  {
    sab += xlogx(cell.count);
  }
  for (long long s : c.a.sizes)
  {
    sa += xlogx(s);
  }
  for (long long s : c.b.sizes)
  {
    sb += xlogx(s);
  }
  const long double vi = (sa + sb - 2.0L * sab) / static_cast<long double>(c.n);
  return vi > 0 ? static_cast<double>(vi) : 0.0;
}

// Object matching of a found labelling against a ground truth. Objects are the distinct non-zero
// label values (not connected components). Each ground-truth object t is paired with the found
// object f of largest overlap |t & f| (ties: the higher Dice, then the smaller found label); the
// pair is a candidate if Dice(t, f) = 2|t & f| / (|t| + |f|) >= 0.5 (tested exactly, in integers:
// 4|t & f| >= |t| + |f|). Candidates are taken greedily in decreasing Dice (ties: smaller truth
// label first), one-to-one: a candidate whose found object is already taken stays unmatched (no
// fallback to its second-best).
//   meanDice   = sum of the matched pairs' Dice / truthObjects (unmatched truth objects count 0);
//                with no truth object: 1 if nothing was found either, else 0
//   countError = |foundObjects - truthObjects| / truthObjects; with no truth object: 0 if nothing
//                was found, else +infinity
struct ObjectMatch
{
  int truthObjects = 0;
  int foundObjects = 0;
  int matched = 0;
  double meanDice = 0.0;
  double countError = 0.0;
};

template <class A, class B>
ObjectMatch match_objects(const std::vector<A>& truth, const std::vector<B>& found)
{
  const auto c = oracle_detail::contingency(truth, found, "match_objects");
  ObjectMatch m;
  for (long long v : c.a.values)
  {
    m.truthObjects += v != 0;
  }
  for (long long v : c.b.values)
  {
    m.foundObjects += v != 0;
  }
  struct Candidate
  {
    std::uint32_t t, f;
    long long overlap, st, sf;
    double dice;
  };
  const std::size_t nt = c.a.values.size();
  std::vector<Candidate> best(nt, Candidate{ 0, 0, 0, 0, 0, 0.0 });
  for (const auto& cell : c.cells) // cells with overlap > 0 only
  {
    if (c.a.values[cell.a] == 0 || c.b.values[cell.b] == 0)
    {
      continue;
    }
    const long long st = c.a.sizes[cell.a];
    const long long sf = c.b.sizes[cell.b];
    const Candidate cand{ cell.a, cell.b, cell.count, st, sf,
      2.0 * static_cast<double>(cell.count) / static_cast<double>(st + sf) };
    Candidate& b = best[cell.a];
    const bool better = cand.overlap > b.overlap ||
      (cand.overlap == b.overlap &&
        (cand.sf < b.sf || (cand.sf == b.sf && c.b.values[cand.f] < c.b.values[b.f])));
    if (b.overlap == 0 || better)
    {
      b = cand;
    }
  }
  std::vector<Candidate> candidates;
  for (const auto& b : best)
  {
    if (b.overlap > 0 && 4 * b.overlap >= b.st + b.sf)
    {
      candidates.push_back(b);
    }
  }
  std::sort(candidates.begin(), candidates.end(), [&](const Candidate& x, const Candidate& y) {
    // compare Dice exactly: 2ox/(sx) vs 2oy/(sy) -> ox*sy vs oy*sx (sizes < 2^31.5 each)
    const long double lx = static_cast<long double>(x.overlap) * static_cast<long double>(y.st + y.sf);
    const long double ly = static_cast<long double>(y.overlap) * static_cast<long double>(x.st + x.sf);
    if (lx != ly)
    {
      return lx > ly;
    }
    return c.a.values[x.t] < c.a.values[y.t];
  });
  std::vector<char> taken(c.b.values.size(), 0);
  double sumDice = 0.0;
  for (const auto& cand : candidates)
  {
    if (!taken[cand.f])
    {
      taken[cand.f] = 1;
      ++m.matched;
      sumDice += cand.dice;
    }
  }
  if (m.truthObjects > 0)
  {
    m.meanDice = sumDice / m.truthObjects;
    m.countError = std::abs(static_cast<double>(m.foundObjects - m.truthObjects)) / m.truthObjects;
  }
  else
  {
    m.meanDice = m.foundObjects == 0 ? 1.0 : 0.0;
    m.countError = m.foundObjects == 0 ? 0.0 : std::numeric_limits<double>::infinity();
  }
  return m;
}

} // namespace voxx_test
