#include "CMap/MinimalMap.h"

#include <algorithm>
#include <array>
#include <memory>
#include <cstdlib>
#include <cstring>
#include <atomic>
#include <numeric>
#include <thread>
#include <limits>
#include <type_traits>
#include <unordered_map>

namespace voxx
{
namespace
{

int thread_count(int requested)
{
  if (requested > 0)
    return requested;
  const unsigned h = std::thread::hardware_concurrency();
  return h == 0 ? 1 : int(h);
}

// Union-find over int32 indices whose root is always the smallest index of its set, so a scan
// in index order meets each root before the rest of its set.
struct MinRootUnionFind
{
  std::int32_t* parent;
  std::int32_t find(std::int32_t i) const
  {
    while (parent[i] != i)
    {
      parent[i] = parent[parent[i]];
      i = parent[i];
    }
    return i;
  }
  void unite(std::int32_t a, std::int32_t b) const
  {
    a = find(a);
    b = find(b);
    if (a < b)
      parent[b] = a;
    else if (b < a)
      parent[a] = b;
  }
};

// 6-connected components where joined(i, j, axis) says whether voxel i and its lower neighbour
// j along that axis belong together. Numbers them 1..N by first appearance.
template <class Joined>
MapStatus components(const int dims[3], std::vector<std::int32_t>& out, std::int32_t& count,
  const MapOptions& options, Joined joined)
{
  const std::int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  const std::int64_t n = nx * ny * nz;
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    return MapStatus::failure("the image is empty (dimensions " + std::to_string(dims[0]) + " x " +
      std::to_string(dims[1]) + " x " + std::to_string(dims[2]) + ")");
  if (std::uint64_t(n) > options.maximumVoxels || n >= (std::int64_t(1) << 31) - 1)
    return MapStatus::failure("the image has " + std::to_string(n) +
      " voxels, more than the segmenter's limit of " + std::to_string(options.maximumVoxels));
  out.assign(std::size_t(n), 0);
  std::iota(out.begin(), out.end(), 0);
  MinRootUnionFind uf{ out.data() };
  for (std::int64_t z = 0; z < nz; ++z)
  {
    if (options.progress && !options.progress(0.5 * double(z) / double(nz)))
      return MapStatus{ false, true, "aborted" };
    for (std::int64_t y = 0; y < ny; ++y)
    {
      const std::int64_t row = nx * (y + ny * z);
      // Along a run, a union with the row (plane) below is already known when the voxel before
      // was joined to its own lower neighbour and the two lower neighbours are joined too:
      // i ~ i-1 ~ (i-1 below) ~ (i below). Only run starts and changes cost a find.
      bool prevY = false, prevZ = false;
      for (std::int64_t x = 0; x < nx; ++x)
      {
        const std::int64_t i = row + x;
        const bool jx = x > 0 && joined(i, i - 1, 0);
        if (jx)
          uf.unite(std::int32_t(i), std::int32_t(i - 1));
        const bool jy = y > 0 && joined(i, i - nx, 1);
        if (jy && !(jx && prevY && joined(i - nx, i - nx - 1, 0)))
          uf.unite(std::int32_t(i), std::int32_t(i - nx));
        const bool jz = z > 0 && joined(i, i - nx * ny, 2);
        if (jz && !(jx && prevZ && joined(i - nx * ny, i - nx * ny - 1, 0)))
          uf.unite(std::int32_t(i), std::int32_t(i - nx * ny));
        prevY = jy;
        prevZ = jz;
      }
    }
  }
  // Roots come first in their set; relabel in scan order, storing -(label) once done.
  std::int32_t next = 0;
  for (std::int64_t i = 0; i < n; ++i)
  {
    const std::int32_t p = out[std::size_t(i)];
    if (p == i)
      out[std::size_t(i)] = -(++next);
    else
    {
      std::int32_t r = p;
      while (out[std::size_t(r)] >= 0)
        r = out[std::size_t(r)];
      out[std::size_t(i)] = out[std::size_t(r)];
    }
  }
  for (auto& v : out)
    v = -v;
  count = next;
  return {};
}

// ---------------------------------------------------------------------------------------------
// Intervoxel geometry shared by the matrix pass and the builder: CMap/IntervoxelGeometry.h, also
// compiled into the CUDA twin of the matrix pass (CUDA/Matrix.cu).
using intervoxel::Geo;
using intervoxel::LinelRef;
using intervoxel::Slot;
using intervoxel::linels_at;
using intervoxel::needs_vertex;
using intervoxel::pointel_bits;
using intervoxel::present;
using intervoxel::quadrant;
using intervoxel::rotate;
using intervoxel::slot_end;
using intervoxel::slot_start;
using intervoxel::surfel_direction;
using intervoxel::surfel_of;
using intervoxel::wedge_partner;

inline std::uint64_t slot_key(const Geo& g, const Slot& s)
{
  return ((std::uint64_t(g.pidx(s.p)) * 3u + std::uint64_t(s.a)) << 3) | (std::uint64_t(s.k) << 1) |
    std::uint64_t(s.side);
}

// The slot of a key (slot_key's inverse). Flipping the side of a key is key ^ 1.
inline Slot slot_of_key(const Geo& g, std::uint64_t key)
{
  Slot s;
  s.side = int(key & 1u);
  s.k = int((key >> 1) & 3u);
  const std::uint64_t linel = key >> 3;
  s.a = int(linel % 3u);
  g.coords(std::size_t(linel / 3u), s.p);
  return s;
}

// The other endpoint of linel (p, a) seen from v.
inline void other_end(const LinelRef& l, const int v[3], int w[3])
{
  w[0] = l.p[0];
  w[1] = l.p[1];
  w[2] = l.p[2];
  if (v[0] == l.p[0] && v[1] == l.p[1] && v[2] == l.p[2])
    w[l.a] += 1;
}

// Gives every closed chain of edge linels without a vertex (bit `vertexBit` of vflags) one, at
// its smallest pointel (the corner of its first linel in scan order). A pointel off the vertices
// has exactly two remaining linels (the matrix's edge bits, fictive ones included; any other
// number makes a vertex), so the chains through such pointels are disjoint paths or loops: the
// scan starts a walk at each pointel not yet walked that is the lower corner of a remaining
// linel, and the walk follows the chain until a vertex, a pointel already walked, or its start
// (a loop: the first walk on a loop starts at its smallest pointel, as no other walk enters it).
// The next linel at a pointel is the first remaining one other than the linel it came by, in
// linels_at's order (+x, -x, +y, ...). Works on linear indices. Bit `markBit` of `marks` (zero
// on entry) marks walked pointels and is cleared at the end: one bit a pointel, no list.
//
// With several threads, each walks the chains of its own slab of pointel planes and gives up on
// a chain when it would step out of the slab (no vertex is placed: a loop that stays in the slab
// is found from its smallest pointel exactly as by one scan). A chain that crosses from one slab
// into the next goes along a z linel from a slab's top plane; afterwards one thread follows each
// such chain once, from end to end or round, flagging the crossings it passes, and gives a loop
// a vertex at its smallest pointel. The result is the one scan's, bit for bit. While the slabs
// are walked a thread touches only its own slab's bytes: the z linels that come up into its
// bottom plane are read from a copy of the plane below, made before.
void close_vertexless_loops(const Geo& g, std::uint8_t* vflags, std::uint8_t vertexBit,
  std::uint8_t* marks, std::uint8_t markBit, int threads)
{
  const std::size_t stride[3] = { 1, std::size_t(g.P[0]), std::size_t(g.P[0]) * std::size_t(g.P[1]) };
  const std::size_t P = stride[2] * std::size_t(g.P[2]);
  // Linel (q, a) remains (Geo::remaining on a linear index; its start's coordinate along a is c).
  auto remains = [&](std::size_t q, int a, int c) {
    return c < g.n[a] && (g.M[q] & (kEdgeX << a));
  };
  auto vertex = [&](std::size_t q) { return (vflags[q] & vertexBit) != 0; };
  auto walked = [&](std::size_t q) { return (marks[q] & markBit) != 0; };
  // The linel at v, coordinates vc, other than (lp, la): its lower corner np and axis na (-1:
  // none); the pointel at its other end is returned. A z linel from below `lo` is read from
  // `zBelow` (the z-linel bits of the plane below lo, indexed from lo - plane) when given.
  auto next_linel = [&](std::size_t v, const int vc[3], std::size_t lp, int la, std::size_t& np, int& na,
                      std::size_t lo, const std::uint8_t* zBelow) {
    na = -1;
    for (int b = 0; b < 3 && na < 0; ++b)
    {
      if (remains(v, b, vc[b]) && !(v == lp && b == la))
      {
        np = v;
        na = b;
      }
      else if (vc[b] > 0 && !(v - stride[b] == lp && b == la))
      {
        const std::size_t q = v - stride[b];
        const bool r = b == 2 && zBelow && q < lo ? zBelow[q + stride[2] - lo] != 0 : remains(q, b, vc[b] - 1);
        if (r)
        {
          np = q;
          na = b;
        }
      }
    }
    return na < 0 ? v : (np == v ? v + stride[na] : np);
  };
  constexpr std::uint64_t ones = 0x0101010101010101ull;
  constexpr std::uint64_t edgeBytes = ones * (kEdgeX | kEdgeY | kEdgeZ);
  // The matrix pass keeps vertex bits (bit 6) and marks (bit 7) in the matrix itself: then eight
  // bytes are passed over at once when none of them starts a walk (no edge bit, or a vertex, or
  // already walked; most pointels of few regions have no edge, most of noise labels are vertices).
  const bool wordScan = vflags == g.M && marks == g.M && vertexBit == kVertex && markBit == 0x80u;
  // Walks the chains that start in [lo, hi) and stay there.
  auto walk_slab = [&](std::size_t lo, std::size_t hi, const std::uint8_t* zBelow) {
    for (std::size_t i = lo; i < hi; ++i) // scan order, x fastest
    {
      if (wordScan && (i & 7) == 0 && i + 8 <= hi)
      {
        std::uint64_t w;
        std::memcpy(&w, g.M + i, 8);
        // Bit 7 of each byte: it has an edge bit (bits 3-5, carried up by adding 0x78), it is
        // a vertex (bit 6 moved up), it is walked (bit 7).
        const std::uint64_t edge = ((w & edgeBytes) + ones * 0x78u) & (ones * 0x80u);
        const std::uint64_t vert = (w << 1) & (ones * 0x80u);
        const std::uint64_t done = w & (ones * 0x80u);
        if (!(edge & ~vert & ~done))
        {
          i += 7;
          continue;
        }
      }
      if (!(g.M[i] & (kEdgeX | kEdgeY | kEdgeZ)) || vertex(i) || walked(i))
        continue;
      int c0[3];
      g.coords(i, c0);
      int a = 0;
      while (a < 3 && !remains(i, a, c0[a]))
        ++a;
      if (a == 3)
        continue; // its linels all end here (it is their upper corner)
      marks[i] = std::uint8_t(marks[i] | markBit);
      std::size_t v = i + stride[a];
      if (v >= hi || vertex(v) || walked(v))
        continue; // (out of the slab: a crossing chain, followed afterwards)
      int vc[3] = { c0[0], c0[1], c0[2] };
      vc[a] += 1;
      marks[v] = std::uint8_t(marks[v] | markBit);
      std::size_t lp = i; // the linel walked in by: (lp, la)
      int la = a;
      bool loop = false;
      for (;;)
      {
        std::size_t np = 0;
        int na = -1;
        const std::size_t w = next_linel(v, vc, lp, la, np, na, lo, zBelow);
        if (na < 0)
          break;
        if (w == i)
        {
          loop = true;
          break;
        }
        if (w < lo || w >= hi || vertex(w) || walked(w))
          break;
        marks[w] = std::uint8_t(marks[w] | markBit);
        vc[na] += np == v ? 1 : -1;
        lp = np;
        la = na;
        v = w;
      }
      if (loop)
        vflags[i] = std::uint8_t(vflags[i] | vertexBit);
    }
    // The marks go (no other walk reads them: the chains across slabs are followed unmarked).
    const std::uint8_t keep = std::uint8_t(~markBit);
    for (std::size_t k = lo; k < hi; ++k)
      marks[k] &= keep;
  };
  const int planes = g.P[2];
  const int T = std::max(1, std::min(threads, planes / 4)); // slabs of at least four planes
  if (T == 1)
    walk_slab(0, P, nullptr);
  else
  {
    std::vector<int> z0(std::size_t(T) + 1);
    for (int t = 0; t <= T; ++t)
      z0[std::size_t(t)] = int(std::int64_t(planes) * t / T);
    // Per slab but the first, which z linels of the plane below its bottom remain.
    std::vector<std::vector<std::uint8_t>> zBelow;
    zBelow.resize(std::size_t(T));
    for (int t = 1; t < T; ++t)
    {
      zBelow[std::size_t(t)].resize(stride[2]);
      const std::size_t base = std::size_t(z0[t] - 1) * stride[2];
      for (std::size_t k = 0; k < stride[2]; ++k)
        zBelow[std::size_t(t)][k] = remains(base + k, 2, z0[t] - 1) ? 1 : 0;
    }
    {
      std::vector<std::thread> pool;
      for (int t = 1; t < T; ++t)
        pool.emplace_back([&, t] {
          walk_slab(std::size_t(z0[t]) * stride[2], std::size_t(z0[t + 1]) * stride[2], zBelow[std::size_t(t)].data());
        });
      walk_slab(0, std::size_t(z0[1]) * stride[2], nullptr);
      for (auto& th : pool)
        th.join();
    }
    // The chains across slab boundaries: each goes along a z linel from the top plane of a slab
    // (both ends off the vertices; zBelow[t] says which z linels there remain). crossed[t - 1]
    // flags the linels met below plane z0[t].
    std::vector<std::vector<std::uint8_t>> crossed(std::size_t(T) - 1, std::vector<std::uint8_t>(stride[2], 0));
    auto flag_crossing = [&](std::size_t lowerCorner, int axis) {
      if (axis != 2)
        return;
      const int z = int(lowerCorner / stride[2]) + 1;
      const auto it = std::lower_bound(z0.begin() + 1, z0.end() - 1, z);
      if (it != z0.end() - 1 && *it == z)
        crossed[std::size_t(it - z0.begin()) - 1][lowerCorner % stride[2]] = 1;
    };
    // Follows the chain from v (coordinates vc), entered by linel (lp, la), until a vertex or
    // `stop`; the smallest pointel met goes into `smallest`. True when it came round to `stop`.
    auto follow = [&](std::size_t v, int vc[3], std::size_t lp, int la, std::size_t stop, std::size_t& smallest) {
      for (;;)
      {
        smallest = std::min(smallest, v);
        std::size_t np = 0;
        int na = -1;
        const std::size_t w = next_linel(v, vc, lp, la, np, na, 0, nullptr);
        if (na < 0)
          return false;
        flag_crossing(np, na);
        if (w == stop)
          return true;
        if (vertex(w))
          return false;
        vc[na] += np == v ? 1 : -1;
        lp = np;
        la = na;
        v = w;
      }
    };
    for (int t = 1; t < T; ++t)
    {
      const std::size_t base = std::size_t(z0[t] - 1) * stride[2];
      for (std::size_t k = 0; k < stride[2]; ++k)
      {
        const std::size_t p = base + k;
        if (crossed[std::size_t(t) - 1][k] || !zBelow[std::size_t(t)][k] || vertex(p) || vertex(p + stride[2]))
          continue;
        int pc[3];
        g.coords(p, pc);
        crossed[std::size_t(t) - 1][k] = 1;
        std::size_t smallest = p;
        int up[3] = { pc[0], pc[1], pc[2] + 1 };
        if (follow(p + stride[2], up, p, 2, p, smallest))
          vflags[smallest] = std::uint8_t(vflags[smallest] | vertexBit); // a loop
        else
        {
          // A path: its other side, so that its crossings there are not followed again.
          int here[3] = { pc[0], pc[1], pc[2] };
          follow(p, here, p, 2, std::size_t(-1), smallest);
        }
      }
    }
  }
}

} // namespace

// ---------------------------------------------------------------------------------------------
template <class Label>
MapStatus label_regions(const Label* labels, const int dims[3], std::vector<std::int32_t>& regions,
  std::int32_t& numberOfRegions, const MapOptions& options)
{
  return components(dims, regions, numberOfRegions, options,
    [labels](std::int64_t i, std::int64_t j, int) { return labels[i] == labels[j]; });
}

// The label types of the templates below (label_regions, intervoxel_matrix_of_labels,
// MinimalMap::build_from_labels), each instantiated once per type.
#define VOXX_FOR_EACH_LABEL_TYPE(X)                                                                \
  X(std::int8_t)                                                                                   \
  X(std::uint8_t)                                                                                  \
  X(std::int16_t)                                                                                  \
  X(std::uint16_t)                                                                                 \
  X(std::int32_t)                                                                                  \
  X(std::uint32_t)                                                                                 \
  X(std::int64_t)                                                                                  \
  X(std::uint64_t)                                                                                 \
  X(char)                                                                                          \
  X(long long)                                                                                     \
  X(unsigned long long)

#define VOXX_INSTANTIATE(T)                                                                        \
  template MapStatus label_regions<T>(const T*, const int[3], std::vector<std::int32_t>&,          \
    std::int32_t&, const MapOptions&);
VOXX_FOR_EACH_LABEL_TYPE(VOXX_INSTANTIATE)
#undef VOXX_INSTANTIATE

namespace
{
// Bit 7 of a matrix byte while the matrix pass runs: the loop walk's mark (cleared by the pass;
// the finished matrix uses bits 0-6 only).
constexpr std::uint8_t kWalked = 0x80u;

// One pointel row of the intervoxel matrix: intervoxel::pointel_bits (face bits, edge bits, the
// vertex bit where the local edge degree is neither 0 nor 2) for every pointel x of the row. The function
// is inlined and branch-free, so the compiler vectorises this loop (checked: the matrix pass is
// as fast as with the arithmetic written out here); the GPU twin calls the same function.
// A, B, C, D: voxel rows (y, z), (y - 1, z), (y, z - 1), (y - 1, z - 1), each padded with the
// outside value before (x = -1) and after (x = nx); pointel x reads their entries x and x + 1.
template <class W>
void matrix_row(const W* __restrict A, const W* __restrict B, const W* __restrict C,
  const W* __restrict D, std::uint8_t* __restrict out, int PX)
{
  for (int x = 0; x < PX; ++x)
  {
    const W a = A[x + 1], a0 = A[x], b = B[x + 1], b0 = B[x];
    const W c = C[x + 1], c0 = C[x], d = D[x + 1], d0 = D[x];
    std::int32_t t, degree;
    out[x] = std::uint8_t(pointel_bits(a, a0, b, b0, c, c0, d, d0, t, degree));
  }
}

// The matrix of the image whose voxel values (type T) are compared as W, `outside` standing for
// the voxels around the image (a value no voxel has).
template <class T, class W>
MapStatus matrix_pass(const T* values, W outside, const int dims[3], std::vector<std::uint8_t>& matrix,
  const MapOptions& options)
{
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    return MapStatus::failure("the image is empty");
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const int PX = nx + 1, PY = ny + 1, PZ = nz + 1;
  const std::size_t P = std::size_t(PX) * PY * PZ;
  if (P >= (std::size_t(1) << 32))
    return MapStatus::failure("the image is too large for 32-bit pointel indices");
  matrix.assign(P, 0);
  std::uint8_t* M = matrix.data();
  // Pass 1 (threads over pointel planes): face and edge bits, and the vertex bit wherever the
  // local edge degree decides it (!= 2).
  const int threads = std::max(1, std::min(thread_count(options.numberOfThreads), PZ));
  std::atomic<int> nextPlane{ 0 };
  std::atomic<int> planesDone{ 0 };
  std::atomic<bool> abort{ false };
  auto worker = [&](int t) {
    // Voxel rows padded with the outside value before (x = -1) and after (x = nx): pointel x
    // reads voxels x - 1 and x of each of the four rows around its pointel row. Rows (y, z) and
    // (y, z - 1) of one pointel row are rows (y - 1, .) of the next: each voxel row is widened
    // once per plane, and the two buffers swap.
    std::vector<W> padded[4];
    for (auto& r : padded)
      r.assign(std::size_t(nx) + 2, outside);
    const std::vector<W> outsideBuffer(std::size_t(nx) + 2, outside);
    const W* outsideRow = outsideBuffer.data();
    auto fill = [&](std::vector<W>& buffer, int vy, int vz) -> const W* {
      if (vz < 0 || vz >= nz || vy < 0 || vy >= ny)
        return outsideRow;
      const T* src = values + std::size_t(nx) * (std::size_t(vy) + std::size_t(ny) * std::size_t(vz));
      W* dst = buffer.data() + 1;
      for (int x = 0; x < nx; ++x)
        dst[x] = W(src[x]);
      return buffer.data();
    };
    for (;;)
    {
      const int z = nextPlane.fetch_add(1);
      if (z >= PZ || abort.load(std::memory_order_relaxed))
        return;
      // A: voxel row (y, z); B: (y - 1, z); C: (y, z - 1); D: (y - 1, z - 1); outside around.
      const W* B = outsideRow;
      const W* D = outsideRow;
      int slot = 0; // padded[slot], padded[slot + 1] take this row's A and C
      for (int y = 0; y < PY; ++y)
      {
        const W* A = fill(padded[slot], y, z);
        const W* C = fill(padded[slot + 1], y, z - 1);
        std::uint8_t* __restrict out = M + std::size_t(PX) * (std::size_t(y) + std::size_t(PY) * std::size_t(z));
        matrix_row(A, B, C, D, out, PX);
        B = A;
        D = C;
        slot = 2 - slot;
      }
      const int done = ++planesDone;
      if (t == 0 && options.progress && !options.progress(0.8 * double(done) / double(PZ)))
        abort = true;
    }
  };
  {
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t)
      pool.emplace_back(worker, t);
    worker(0);
    for (auto& th : pool)
      th.join();
  }
  if (abort)
    return MapStatus{ false, true, "aborted" };
  // No test of degree-2 pointels: needs_vertex (on the matrix, fictive edges excluded) depends
  // on the twelve surfels around the pointel alone (intervoxel::Neighbourhood), i.e. on which of
  // its eight voxels are equal, and over all 4140 ways they can be (checked exhaustively by the
  // test MinimalMap.NoDegreeTwoPointelNeedsAVertexOnAnyPattern) it never makes a degree-2
  // pointel a vertex: both edge linels there bound the same faces. The only degree-2 vertices are
  // those that close vertexless loops: every closed chain of edges without a vertex gets one at
  // its first pointel in scan order.
  Geo g{ { nx, ny, nz }, { PX, PY, PZ }, M };
  // Loops: bit 7 marks the walked pointels.
  close_vertexless_loops(g, M, kVertex, M, kWalked, threads);
  // The last report is a chance to abort too: thread 0 may have reported no plane but its first
  // (the others can take the rest), so a caller stopping at its second call must still be heard.
  if (options.progress && !options.progress(1.0))
    return MapStatus{ false, true, "aborted" };
  return {};
}

// How labels of type L are compared in the matrix pass: widened to a type with room for a value
// no label has (8 and 16 bits: int32, 32 bits: int64), or kept (64 bits) with the outside value
// found in the image.
template <class L, bool Wide = (sizeof(L) < 8)>
struct LabelCompare
{
  using type = typename std::conditional<(sizeof(L) < 4), std::int32_t, std::int64_t>::type;
  static MapStatus outside(const L*, std::size_t, type& v)
  {
    v = std::numeric_limits<type>::min(); // below every label widened
    return {};
  }
};
template <class L>
struct LabelCompare<L, false>
{
  using type = L;
  static MapStatus outside(const L* labels, std::size_t n, type& v)
  {
    L lo = std::numeric_limits<L>::max(), hi = std::numeric_limits<L>::lowest();
    for (std::size_t i = 0; i < n; ++i)
    {
      lo = std::min(lo, labels[i]);
      hi = std::max(hi, labels[i]);
    }
    if (lo > std::numeric_limits<L>::lowest())
      v = L(lo - 1);
    else if (hi < std::numeric_limits<L>::max())
      v = L(hi + 1);
    else
      return MapStatus::failure("the 64-bit labels take both the smallest and the largest value of "
        "their type, which leaves no value to stand for outside the image: relabel the image "
        "(label_regions) and use compute_intervoxel_matrix");
    return {};
  }
};
} // namespace

MapStatus compute_intervoxel_matrix(const std::int32_t* regions, const int dims[3],
  std::vector<std::uint8_t>& matrix, const MapOptions& options)
{
  return matrix_pass(regions, std::int32_t(0), dims, matrix, options);
}

template <class Label>
MapStatus intervoxel_matrix_of_labels(const Label* labels, const int dims[3],
  std::vector<std::uint8_t>& matrix, const MapOptions& options)
{
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    return MapStatus::failure("the image is empty");
  using C = LabelCompare<Label>;
  typename C::type outside;
  const MapStatus s =
    C::outside(labels, std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]), outside);
  if (!s.ok)
    return s;
  return matrix_pass(labels, outside, dims, matrix, options);
}

MapStatus regions_from_matrix(const std::vector<std::uint8_t>& matrix, const int dims[3],
  std::vector<std::int32_t>& regions, std::int32_t& numberOfRegions)
{
  const std::size_t PX = std::size_t(dims[0]) + 1, PY = std::size_t(dims[1]) + 1;
  if (matrix.size() != PX * PY * (std::size_t(dims[2]) + 1))
    return MapStatus::failure("the matrix does not match the dimensions");
  const std::int64_t nx = dims[0], ny = dims[1];
  return components(dims, regions, numberOfRegions, MapOptions{},
    [&](std::int64_t i, std::int64_t, int axis) {
      const std::int64_t x = i % nx, y = (i / nx) % ny, z = i / (nx * ny);
      const std::size_t p = std::size_t(x) + PX * (std::size_t(y) + PY * std::size_t(z));
      return !(matrix[p] & (kFaceX << axis));
    });
}

std::array<int, 3> MinimalMap::pointel_coords(std::uint32_t p) const
{
  const std::uint32_t PX = std::uint32_t(dims_[0] + 1), PY = std::uint32_t(dims_[1] + 1);
  return { int(p % PX), int((p / PX) % PY), int(p / (PX * PY)) };
}

// ---------------------------------------------------------------------------------------------
// Open-addressing hash index of the darts by slot key (linear probing, power-of-two capacity at
// least twice the size): one or two cache misses a lookup where a binary search over millions
// of sorted keys takes twenty. It stores dart ids only (4 bytes an entry) and reads the keys
// from `keys`, the darts' key array, which must outlive it and stay unchanged.
class SlotTable
{
public:
  explicit SlotTable(const std::vector<std::uint64_t>& keys)
    : keys_(keys)
  {
    std::size_t cap = 16;
    while (cap < 2 * keys.size())
      cap <<= 1;
    darts_.assign(cap, kNullDart);
    mask_ = cap - 1;
    for (std::size_t d = 0; d < keys.size(); ++d)
    {
      std::size_t i = hash(keys[d]) & mask_;
      while (darts_[i] != kNullDart)
        i = (i + 1) & mask_;
      darts_[i] = Dart(d);
    }
  }
  Dart find(std::uint64_t key) const
  {
    std::size_t i = hash(key) & mask_;
    while (darts_[i] != kNullDart)
    {
      if (keys_[darts_[i]] == key)
        return darts_[i];
      i = (i + 1) & mask_;
    }
    return kNullDart;
  }

private:
  static std::size_t hash(std::uint64_t k)
  {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdull;
    k ^= k >> 33;
    return std::size_t(k);
  }
  const std::vector<std::uint64_t>& keys_;
  std::vector<Dart> darts_;
  std::size_t mask_ = 0;
};

namespace
{
constexpr std::uint8_t kPopcount3[8] = { 0, 1, 1, 2, 1, 2, 2, 3 };

// The face bits (bits 0-2 of each byte) set in the eight matrix bytes packed in w: per-byte sums
// of the three bits, then the bytes added by one multiplication (no popcount instruction needed;
// the x86-64 baseline has none, and __builtin_popcountll would call libgcc).
inline std::uint32_t face_bits_of_word(std::uint64_t w)
{
  constexpr std::uint64_t kOnes = 0x0101010101010101ull;
  const std::uint64_t perByte = (w & kOnes) + ((w >> 1) & kOnes) + ((w >> 2) & kOnes);
  return std::uint32_t((perByte * kOnes) >> 56);
}

// Face bits (bits 0-2) of the `count` matrix bytes from `m` on, counted eight at a time.
inline std::uint32_t face_bits_in(const std::uint8_t* m, std::size_t count)
{
  std::uint32_t c = 0;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  for (; count >= 8; count -= 8, m += 8)
  {
    std::uint64_t w;
    std::memcpy(&w, m, 8);
    c += face_bits_of_word(w);
  }
  if (count)
  {
    std::uint64_t w = 0;
    std::memcpy(&w, m, count); // only the bytes asked for are read
    c += face_bits_of_word(w);
  }
#else
  for (std::size_t k = 0; k < count; ++k)
    c += kPopcount3[m[k] & 7u];
#endif
  return c;
}

// Surfels are numbered in scan order (pointel, then normal). A rank index over the matrix's face
// bits names the surfel of any pointel: the surfels before each block of 64 pointels (4 bytes per
// 64 pointels), the rest of the block counted with popcounts.
struct SurfelRank
{
  static constexpr std::size_t kBlock = 64;
  const std::uint8_t* M = nullptr;
  std::size_t P = 0;
  std::vector<std::uint32_t> base;
  std::uint64_t total = 0;

  // False when there are 2^31 surfels or more.
  bool build(const std::uint8_t* matrix, std::size_t pointels)
  {
    M = matrix;
    P = pointels;
    base.assign((P + kBlock - 1) / kBlock, 0);
    total = 0;
    for (std::size_t b = 0; b < base.size(); ++b)
    {
      if (total >= 0x7FFFFFFFull)
        return false;
      base[b] = std::uint32_t(total);
      const std::size_t start = b * kBlock;
      total += face_bits_in(M + start, std::min(kBlock, P - start));
    }
    return total < 0x7FFFFFFFull;
  }
  // The index of present surfel (pointel i, normal nrm).
  std::uint32_t id(std::size_t i, int nrm) const
  {
    const std::size_t start = i & ~(kBlock - 1);
    return base[i / kBlock] + face_bits_in(M + start, i - start) + kPopcount3[M[i] & ((1u << nrm) - 1u) & 7u];
  }
};

// The faces of the map: a union-find over the surfels (numbered in scan order) across the linels
// that are no map edge (no edge bit) where exactly two surfels meet. The parent array is
// `face` itself: a parent always has the smaller index, so the face ids (numbered by first
// surfel) are written over it in one ascending pass at the end. Returns the number of faces.
// With `mark` (the matrix itself) the matrix is given the edge bit of every linel whose union finds both surfels
// already joined: the candidate fictive edges (a closed loop of joins around a hole of a face,
// or on a closed surface). Without it (the matrix of a built map, whose fictive edges have
// their bits) the same faces come out with the same ids: a union that finds both joined changes
// no set.
std::size_t face_union_find(const std::uint8_t* M, std::uint8_t* mark, const int dims[3],
  std::vector<std::int32_t>& face, std::uint64_t surfels, const std::function<bool(double)>& progress,
  bool& aborted)
{
  const int PX = dims[0] + 1, PY = dims[1] + 1, PZ = dims[2] + 1;
  const std::size_t stride[3] = { 1, std::size_t(PX), std::size_t(PX) * std::size_t(PY) };
  face.resize(std::size_t(surfels));
  std::iota(face.begin(), face.end(), 0);
  std::int32_t* parent = face.data();
  auto find = [&](std::uint32_t i) {
    while (std::uint32_t(parent[i]) != i)
    {
      parent[i] = parent[parent[i]];
      i = std::uint32_t(parent[i]);
    }
    return i;
  };
  // The scan numbers the surfels as it goes (`run`: surfels before the current pointel, the rank
  // index's numbering); the first surfel id of each pointel of this plane and the one before is
  // kept, so that the surfels of p - e_x, p - e_y and p - e_z are named without the rank index.
  // Only pointels with a face bit are ever looked up, and none of those is passed over.
  const std::size_t planeN = std::size_t(PX) * std::size_t(PY);
  std::vector<std::uint32_t> planeBase(2 * planeN);
  std::uint32_t run = 0;
  aborted = false;
  for (int z = 0; z < PZ; ++z)
  {
    if ((z & 15) == 0 && progress && !progress(double(z) / double(PZ)))
    {
      aborted = true;
      return 0;
    }
    std::uint32_t* cur = planeBase.data() + std::size_t(z & 1) * planeN;
    const std::uint32_t* prev = planeBase.data() + std::size_t((z + 1) & 1) * planeN;
    for (int y = 0; y < PY; ++y)
    {
      const std::size_t row = std::size_t(y) + std::size_t(PY) * std::size_t(z);
      for (int x = 0; x < PX; ++x)
      {
        const int p[3] = { x, y, z };
        const std::size_t pi = row * std::size_t(PX) + std::size_t(x);
        const std::uint8_t mp = M[pi];
        // The surfels around the linels at p are face bits of p, p - e_x, p - e_y and p - e_z:
        // most pointels (inside regions) have none, and are passed over at once.
        const std::uint8_t around = std::uint8_t(mp | (x > 0 ? M[pi - 1] : 0) |
          (y > 0 ? M[pi - stride[1]] : 0) | (z > 0 ? M[pi - stride[2]] : 0));
        if (!(around & (kFaceX | kFaceY | kFaceZ)))
          continue; // no face bit here either: `run` does not move
        const std::size_t li = std::size_t(x) + std::size_t(PX) * std::size_t(y);
        cur[li] = run;
        // The first surfel of pointel pi - stride[d] (a neighbour with a face bit).
        auto base_below = [&](int d) { return d == 0 ? cur[li - 1] : (d == 1 ? cur[li - std::size_t(PX)] : prev[li]); };
        auto id = [](std::uint32_t base, std::uint8_t m, int nrm) {
          return base + kPopcount3[m & ((1u << nrm) - 1u) & 7u];
        };
        std::uint8_t marks = 0;
        for (int a = 0; a < 3; ++a)
        {
          if (p[a] >= dims[a] || (mp & (kEdgeX << a)))
            continue;
          // The four surfels around linel (p, a) (see surfel_of): s0 = (p, b), s1 = (p - e_b, c),
          // s2 = (p - e_c, b), s3 = (p, c); a present one is named by its pointel, row, normal.
          const int b = (a + 1) % 3, c = (a + 2) % 3;
          const bool has1 = p[b] > 0 && ((M[pi - stride[b]] >> c) & 1u);
          const bool has2 = p[c] > 0 && ((M[pi - stride[c]] >> b) & 1u);
          const bool has0 = (mp >> b) & 1u, has3 = (mp >> c) & 1u;
          if (int(has0) + int(has1) + int(has2) + int(has3) < 2)
            continue;
          std::uint32_t sid[2];
          int cnt = 0;
          if (has0)
            sid[cnt++] = id(run, mp, b);
          if (has1)
            sid[cnt++] = id(base_below(b), M[pi - stride[b]], c);
          if (has2 && cnt < 2)
            sid[cnt++] = id(base_below(c), M[pi - stride[c]], b);
          if (has3 && cnt < 2)
            sid[cnt++] = id(run, mp, c);
          const std::uint32_t r0 = find(sid[0]), r1 = find(sid[1]);
          if (r0 == r1)
            marks = std::uint8_t(marks | (kEdgeX << a));
          else if (r0 < r1)
            parent[r1] = std::int32_t(r0);
          else
            parent[r0] = std::int32_t(r1);
        }
        if (mark && marks)
          mark[pi] = std::uint8_t(mp | marks);
        run += kPopcount3[mp & 7u];
      }
    }
  }
  // Compact face ids in surfel order. Ascending: a root (its own parent) opens a face; any other
  // surfel takes the face id already written over its parent, which has a smaller index and the
  // same root.
  std::size_t faces = 0;
  for (std::uint64_t s = 0; s < surfels; ++s)
  {
    const std::int32_t up = parent[s];
    parent[s] = std::uint64_t(up) == s ? std::int32_t(faces++) : parent[up];
  }
  return faces;
}

// 6-connected components of the voxels from the matrix's face bits (two face-adjacent voxels
// belong together where no face bit separates them), one voxel plane after the other: the ids of
// two planes, a union-find over provisional ids (a new one wherever a voxel joins none of its
// three earlier neighbours; the root of a set is its smallest id, made by the set's first voxel
// in scan order), 8 bytes per provisional id. resolve() numbers the sets 1..N by first voxel, as
// label_regions numbers its regions. A voxel keeps the id of its first joined neighbour (x, then
// y, then z) whatever the unions, so a second pass without unions gives every voxel the same id.
class PlaneLabeller
{
public:
  PlaneLabeller(const std::uint8_t* M, const int dims[3])
    : M_(M)
    , nx_(dims[0])
    , ny_(dims[1])
    , nz_(dims[2])
    , PX_(std::size_t(dims[0]) + 1)
    , PXY_(std::size_t(dims[0] + 1) * std::size_t(dims[1] + 1))
  {
    cur_.assign(std::size_t(nx_) * std::size_t(ny_), 0);
    prev_.assign(std::size_t(nx_) * std::size_t(ny_), 0);
    parent_.push_back(0); // id 0: outside the image
    firstVoxel_.push_back(0);
  }
  // Labels voxel plane z (z = 0, 1, ... in order). With `unite`, joins the ids that meet.
  void label(int z, bool unite)
  {
    cur_.swap(prev_);
    z_ = z;
    const std::size_t nx = std::size_t(nx_);
    for (int y = 0; y < ny_; ++y)
    {
      const std::uint8_t* m = M_ + PX_ * std::size_t(y) + PXY_ * std::size_t(z);
      std::int32_t* c = cur_.data() + nx * std::size_t(y);
      const std::int32_t* up = y > 0 ? c - nx : nullptr;
      const std::int32_t* below = prev_.data() + nx * std::size_t(y);
      for (int x = 0; x < nx_; ++x)
      {
        const std::uint8_t b = m[x];
        std::int32_t l = 0;
        if (x > 0 && !(b & kFaceX))
          l = c[x - 1];
        if (up && !(b & kFaceY))
        {
          if (!l)
            l = up[x];
          else if (unite && up[x] != l)
            join(l, up[x]);
        }
        if (z > 0 && !(b & kFaceZ))
        {
          if (!l)
            l = below[x];
          else if (unite && below[x] != l)
            join(l, below[x]);
        }
        if (!l)
        {
          l = std::int32_t(parent_.size());
          parent_.push_back(l);
          firstVoxel_.push_back(std::uint32_t(std::size_t(x) + nx * (std::size_t(y) + std::size_t(ny_) * std::size_t(z))));
        }
        c[x] = l;
      }
    }
  }
  // The provisional id of voxel (x, y, zz) for zz = z or z - 1 of the last label(z), 0 outside.
  std::int32_t id(int x, int y, int zz) const
  {
    if (x < 0 || y < 0 || zz < 0 || x >= nx_ || y >= ny_ || zz >= nz_)
      return 0;
    const std::vector<std::int32_t>& p = zz == z_ ? cur_ : prev_;
    return p[std::size_t(x) + std::size_t(nx_) * std::size_t(y)];
  }
  const std::int32_t* plane() const { return cur_.data(); }
  // Numbers the sets 1..N (the first voxel's order) and gives, per region, its first voxel.
  std::int32_t resolve(std::vector<std::uint32_t>* firstVoxelOfRegion)
  {
    std::int32_t n = 0;
    if (firstVoxelOfRegion)
      firstVoxelOfRegion->assign(1, 0);
    for (std::size_t k = 1; k < parent_.size(); ++k)
    {
      const std::int32_t p = parent_[k];
      if (std::size_t(p) == k)
      {
        parent_[k] = -(++n);
        if (firstVoxelOfRegion)
          firstVoxelOfRegion->push_back(firstVoxel_[k]);
      }
      else
        parent_[k] = parent_[std::size_t(p)]; // p < k: already its set's final, negated
    }
    std::vector<std::uint32_t>().swap(firstVoxel_);
    return n;
  }
  // After resolve(): the region of a provisional id.
  std::int32_t final_id(std::int32_t provisional) const { return -parent_[std::size_t(provisional)]; }
  // After resolve(): the region of every provisional id (the labeller is spent).
  std::vector<std::int32_t> take_regions()
  {
    for (auto& v : parent_)
      v = -v;
    return std::move(parent_);
  }
  std::size_t provisional_ids() const { return parent_.size(); }

private:
  std::int32_t find(std::int32_t i)
  {
    while (parent_[std::size_t(i)] != i)
    {
      parent_[std::size_t(i)] = parent_[std::size_t(parent_[std::size_t(i)])];
      i = parent_[std::size_t(i)];
    }
    return i;
  }
  void join(std::int32_t a, std::int32_t b)
  {
    a = find(a);
    b = find(b);
    if (a < b)
      parent_[std::size_t(b)] = a;
    else if (b < a)
      parent_[std::size_t(a)] = b;
  }
  const std::uint8_t* M_;
  int nx_, ny_, nz_;
  std::size_t PX_, PXY_;
  int z_ = -1;
  std::vector<std::int32_t> cur_, prev_, parent_;
  std::vector<std::uint32_t> firstVoxel_;
};

} // namespace

template <class Label>
MapStatus MinimalMap::build_from_labels(const Label* labels, const int dims[3], std::vector<std::uint8_t> matrix,
  const MapOptions& options)
{
  regions_.clear();
  regions_.shrink_to_fit();
  return build_core([labels](std::size_t i, std::size_t j) { return labels[i] == labels[j]; }, dims,
    std::move(matrix), options, -1);
}

#define VOXX_INSTANTIATE(T)                                                                        \
  template MapStatus intervoxel_matrix_of_labels<T>(const T*, const int[3], std::vector<std::uint8_t>&, \
    const MapOptions&);                                                                            \
  template MapStatus MinimalMap::build_from_labels<T>(const T*, const int[3], std::vector<std::uint8_t>, \
    const MapOptions&);
VOXX_FOR_EACH_LABEL_TYPE(VOXX_INSTANTIATE)
#undef VOXX_INSTANTIATE
#undef VOXX_FOR_EACH_LABEL_TYPE

MapStatus MinimalMap::build(const std::int32_t* regions, std::int32_t numberOfRegions,
  const int dims[3], std::vector<std::uint8_t> matrix, const MapOptions& options)
{
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    return MapStatus::failure("the image is empty");
  const std::size_t n = std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]);
  return build(std::vector<std::int32_t>(regions, regions + n), numberOfRegions, dims,
    std::move(matrix), options);
}

MapStatus MinimalMap::build(std::vector<std::int32_t>&& regions, std::int32_t numberOfRegions,
  const int dims[3], std::vector<std::uint8_t> matrix, const MapOptions& options)
{
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    return MapStatus::failure("the image is empty");
  if (regions.size() != std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]))
    return MapStatus::failure("the region image does not match the dimensions");
  regions_ = std::move(regions);
  const std::int32_t* R = regions_.data();
  MapStatus s = build_core([R](std::size_t i, std::size_t j) { return R[i] == R[j]; }, dims, std::move(matrix),
    options, numberOfRegions);
  if (!s.ok)
    regions_.clear();
  return s;
}

MapStatus MinimalMap::build_core(const std::function<bool(std::size_t, std::size_t)>& sameLabel,
  const int dims[3], std::vector<std::uint8_t> matrix, const MapOptions& options, std::int32_t expectedRegions)
{
  map_.clear();
  faces_.clear();
  outerFace_.clear();
  provisionalRegion_.clear();
  counts_ = LevelCounts{};
  numberOfRegions_ = 0;
  merged_ = false;
  regionParent_.clear();
  faceParent_.clear();
  faceAlive_.clear();
  regionFaces_.clear();
  faceRep_.clear();
  pointelDarts_.clear();
  mergeCounts_ = MergeCounts{};
  for (int i = 0; i < 3; ++i)
    dims_[i] = dims[i];
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0)
    return MapStatus::failure("the image is empty");
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const int PX = nx + 1, PY = ny + 1, PZ = nz + 1;
  const std::size_t n = std::size_t(nx) * ny * nz;
  const std::size_t P = std::size_t(PX) * PY * PZ;
  if (n > options.maximumVoxels || n >= (std::size_t(1) << 31) - 1)
    return MapStatus::failure("the image has " + std::to_string(n) +
      " voxels, more than the segmenter's limit of " + std::to_string(std::min<std::uint64_t>(options.maximumVoxels, (std::uint64_t(1) << 31) - 2)));
  if (matrix.size() != P)
    return MapStatus::failure("the intervoxel matrix does not match the image dimensions");
  if (PX > 21000)
    return MapStatus::failure("rows longer than 21000 voxels are not supported");
  matrix_ = std::move(matrix);
  std::uint8_t* M = matrix_.data();
  const Geo g{ { nx, ny, nz }, { PX, PY, PZ }, M };
  const std::size_t stride[3] = { 1, std::size_t(PX), std::size_t(PX) * std::size_t(PY) };
  auto fail = [&](const std::string& m) {
    map_.clear();
    faces_.clear();
    return MapStatus::failure(m);
  };
  auto progress = [&](double f) { return !options.progress || options.progress(f); };
  auto aborted = [&]() {
    map_.clear();
    faces_.clear();
    return MapStatus{ false, true, "aborted" };
  };
  {
    // A lower bound of the darts from the matrix alone (each edge linel's slots at its matrix
    // vertices), so that a map far too large is refused before any work. Bit 7 (the loop
    // pass's mark) is cleared on the way.
    std::uint64_t bound = 0;
    for (std::size_t i = 0; i < P; ++i)
    {
      M[i] &= 0x7Fu;
      if (!(M[i] & kVertex))
        continue;
      int v[3];
      g.coords(i, v);
      LinelRef l[6];
      const int m = linels_at(g, v, [&](const int* p, int a) { return g.remaining(p, a); }, l);
      for (int j = 0; j < m; ++j)
        for (int k = 0; k < 4; ++k)
          bound += present(g, l[j].p, l[j].a, k) ? 1u : 0u;
    }
    if (bound > options.maximumDarts)
      return fail("the minimal map would have at least " + std::to_string(bound) +
        " darts, more than the limit of " + std::to_string(options.maximumDarts) +
        " (raise MaximumDarts, or segment a smaller or smoother image)");
  }

  // ---- surfel numbering ----
  SurfelRank rank;
  if (!rank.build(M, P))
    return fail("too many boundary surfels for this build");
  const std::uint64_t surfels = rank.total;
  counts_.surfels = surfels;
  counts_.level0 = 24ull * n;
  counts_.level1 = 8ull * surfels;
  if (!progress(0.05))
    return aborted();

  // ---- faces, and the candidate fictive edges marked in the matrix ----
  std::vector<std::int32_t> surfelFace;
  bool stop = false;
  const std::size_t F = face_union_find(M, M, dims, surfelFace, surfels,
    [&](double f) { return progress(0.05 + 0.2 * f); }, stop);
  if (stop)
    return aborted();
  faces_.resize(F);
  for (std::int32_t f : surfelFace)
    faces_[std::size_t(f)].surfels++;
  // A candidate is an edge bit where two surfels meet (a kept edge has three or four).
  auto candidate = [&](std::size_t i, const int p[3], int a) {
    return (M[i] & (kEdgeX << a)) && g.linel_degree(p, a) == 2;
  };

  // ---- regions: the matrix's components, plane by plane; each face's two regions from its
  // first surfel, each region's outer face from its first voxel ----
  // The lower voxel of each face's first surfel (0xFFFFFFFF: outside), for the darts' regions.
  constexpr std::uint32_t kOutside = 0xFFFFFFFFu;
  std::vector<std::uint32_t> faceLow(F, kOutside);
  {
    PlaneLabeller L(M, dims);
    std::vector<std::uint8_t> faceSeen(F, 0);
    std::uint32_t run = 0;
    for (int z = 0; z < PZ; ++z)
    {
      if ((z & 15) == 0 && !progress(0.25 + 0.1 * double(z) / double(PZ)))
        return aborted();
      if (z < nz)
        L.label(z, true);
      for (int y = 0; y < PY; ++y)
        for (int x = 0; x < PX; ++x)
        {
          const std::uint8_t m = M[std::size_t(x) + stride[1] * std::size_t(y) + stride[2] * std::size_t(z)] & 7u;
          if (!m)
            continue;
          for (int nrm = 0; nrm < 3; ++nrm)
            if (m & (1u << nrm))
            {
              const std::size_t f = std::size_t(surfelFace[run++]);
              if (faceSeen[f])
                continue;
              faceSeen[f] = 1;
              int lo[3] = { x, y, z };
              lo[nrm] -= 1;
              MapFace& face = faces_[f];
              face.regionA = L.id(lo[0], lo[1], lo[2]);
              face.regionB = L.id(x, y, z);
              if (face.regionA != 0)
                faceLow[f] = std::uint32_t(std::size_t(lo[0]) + std::size_t(nx) * (std::size_t(lo[1]) + std::size_t(ny) * std::size_t(lo[2])));
            }
        }
    }
    std::vector<std::uint32_t> firstVoxel;
    numberOfRegions_ = L.resolve(&firstVoxel);
    if (expectedRegions >= 0)
    {
      // The region image must be numbered as label_regions numbers it (and as the map is).
      bool same = numberOfRegions_ == expectedRegions;
      for (std::int32_t r = 1; same && r <= numberOfRegions_; ++r)
        same = regions_[firstVoxel[std::size_t(r)]] == r;
      if (!same)
        return fail("the region image is not numbered 1..N in order of first appearance in an "
          "x-fastest scan, or does not match the matrix (make it with label_regions)");
    }
    for (MapFace& face : faces_)
    {
      face.regionA = L.final_id(face.regionA);
      face.regionB = L.final_id(face.regionB);
    }
    // Kept for region_planes (which then labels once, without unions) when it is small beside
    // the image: few provisional ids on smooth partitions, up to about half the voxels on noise.
    if (L.provisional_ids() <= n / 16 + 1024)
      provisionalRegion_ = L.take_regions();
    outerFace_.assign(std::size_t(numberOfRegions_) + 1, -1);
    for (std::int32_t r = 1; r <= numberOfRegions_; ++r)
    {
      const std::size_t v = firstVoxel[std::size_t(r)];
      const int q[3] = { int(v % std::size_t(nx)), int((v / std::size_t(nx)) % std::size_t(ny)),
        int(v / (std::size_t(nx) * std::size_t(ny))) };
      // The -z surfel of a region's first voxel is present: the voxel below is outside or in a
      // region met earlier.
      outerFace_[std::size_t(r)] = surfelFace[rank.id(g.pidx(q), 2)];
    }
  }
  if (!progress(0.35))
    return aborted();

  // ---- fictive edges: prune dangling candidates (keeping one edge on a face without any) ----
  auto candidate_face = [&](std::size_t li, int a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    if ((M[li] >> b) & 1u)
      return surfelFace[rank.id(li, b)];
    if ((M[li] >> c) & 1u)
      return surfelFace[rank.id(li, c)];
    // Neither surfel at the corner: both others are present (degree 2).
    return surfelFace[rank.id(li - stride[b], c)];
  };
  std::vector<std::uint32_t> candidates(F, 0);
  std::vector<std::uint8_t> bounded(F, 0);
  for (int z = 0; z < PZ; ++z)
    for (int y = 0; y < PY; ++y)
      for (int x = 0; x < PX; ++x)
      {
        const int p[3] = { x, y, z };
        const std::size_t i = g.pidx(p);
        if (!(M[i] & (kEdgeX | kEdgeY | kEdgeZ)))
          continue;
        for (int a = 0; a < 3; ++a)
          if ((M[i] & (kEdgeX << a)) && g.linel_degree(p, a) > 2)
            for (int k = 0; k < 4; ++k)
            {
              int q[3], nrm;
              surfel_of(p, a, k, q, nrm);
              if (g.surfel_present(q, nrm))
                bounded[std::size_t(surfelFace[rank.id(g.pidx(q), nrm)])] = 1;
            }
      }
  // Candidates per face, needed only on faces without a kept edge (closed surfaces: the count
  // keeps their last candidate); about one per surfel on flat faces, so counted from the marks
  // rather than listed, and only when such a face exists.
  const bool anyUnbounded = std::find(bounded.begin(), bounded.end(), std::uint8_t(0)) != bounded.end();
  if (anyUnbounded)
    for (std::size_t i = 0; i < P; ++i)
      if (M[i] & (kEdgeX | kEdgeY | kEdgeZ))
      {
        int p[3];
        g.coords(i, p);
        for (int a = 0; a < 3; ++a)
          if (candidate(i, p, a))
          {
            const std::int32_t f = candidate_face(i, a);
            if (!bounded[std::size_t(f)])
              candidates[std::size_t(f)]++;
          }
      }
  {
    // Peel degree-1 ends: the scan meets every candidate; from each end of degree 1 the chain
    // of candidates it leaves dangling is followed and removed (each removal leaves at most one
    // new end of degree 1, the next on the chain), so no list of ends is kept.
    auto degree = [&](std::size_t i, const int v[3]) {
      int d = kPopcount3[(M[i] >> 3) & 7u];
      for (int a = 0; a < 3; ++a)
        if (v[a] > 0 && (M[i - stride[a]] & (kEdgeX << a)))
          ++d;
      return d;
    };
    auto peel_from = [&](std::size_t vi) {
      int v[3];
      g.coords(vi, v);
      while (degree(vi, v) == 1)
      {
        // The one edge linel at vi: leaving it (bits of vi) or arriving (bits of vi - e_a).
        std::size_t li = P;
        int la = -1;
        for (int a = 0; a < 3 && la < 0; ++a)
        {
          if (M[vi] & (kEdgeX << a))
          {
            li = vi;
            la = a;
          }
          else if (v[a] > 0 && (M[vi - stride[a]] & (kEdgeX << a)))
          {
            li = vi - stride[a];
            la = a;
          }
        }
        int lp[3] = { v[0], v[1], v[2] };
        if (li != vi)
          lp[la] -= 1;
        if (!candidate(li, lp, la))
          return; // a kept edge ends here
        // Only a face without a kept edge keeps a candidate (its last): when every face has one,
        // no face need be looked up.
        const std::int32_t f = anyUnbounded ? candidate_face(li, la) : -1;
        if (f >= 0 && !bounded[std::size_t(f)] && candidates[std::size_t(f)] <= 1)
          return; // the last edge of a face without a boundary (a closed surface) stays
        M[li] = std::uint8_t(M[li] & ~(kEdgeX << la));
        if (f >= 0 && !bounded[std::size_t(f)])
          candidates[std::size_t(f)]--;
        // On to the linel's other end.
        if (li == vi)
        {
          vi += stride[la];
          v[la] += 1;
        }
        else
        {
          vi = li;
          v[la] -= 1;
        }
      }
    };
    for (std::size_t i = 0; i < P; ++i)
    {
      if (!(M[i] & (kEdgeX | kEdgeY | kEdgeZ)))
        continue;
      int p[3];
      g.coords(i, p);
      for (int a = 0; a < 3; ++a)
        if (candidate(i, p, a))
        {
          peel_from(i);
          if (M[i] & (kEdgeX << a))
            peel_from(i + stride[a]);
        }
    }
  }
  std::vector<std::uint32_t>().swap(candidates);
  std::vector<std::uint8_t>().swap(bounded);
  if (!progress(0.45))
    return aborted();

  // ---- final vertices: the matrix's, decided again where fictive edges end, plus those that
  // close vertexless loops ----
  std::uint64_t level2 = 0;
  for (std::size_t i = 0; i < P; ++i)
  {
    if (!(M[i] & (kEdgeX | kEdgeY | kEdgeZ)))
      continue;
    int v[3];
    g.coords(i, v);
    for (int a = 0; a < 3; ++a)
      if (M[i] & (kEdgeX << a))
      {
        const int deg = g.linel_degree(v, a);
        if (deg == 2)
          counts_.fictiveLinels++;
        else
          counts_.keptLinels++;
        level2 += 2u * std::uint64_t(deg);
      }
  }
  counts_.level2 = level2;
  for (std::size_t i = 0; i < P; ++i)
  {
    const std::uint8_t bits = M[i];
    if (!(bits & (kEdgeX | kEdgeY | kEdgeZ | kVertex)))
      continue;
    int p[3];
    g.coords(i, p);
    std::uint8_t fict = 0;
    for (int a = 0; a < 3; ++a)
      if (candidate(i, p, a))
        fict = std::uint8_t(fict | (1u << a));
    if (!fict && !(bits & kVertex))
      continue;
    // Endpoints of fictive linels may need a vertex; a matrix vertex may have become
    // unnecessary (a loop's representative that a fictive edge replaces;
    // close_vertexless_loops restores one where a loop is left without any). needs_vertex reads
    // edge and face bits only, so the order of the decisions does not matter.
    auto decide = [&](const int v[3]) {
      const std::size_t j = g.pidx(v);
      if (needs_vertex(g, v))
        M[j] = std::uint8_t(M[j] | kVertex);
      else
        M[j] = std::uint8_t(M[j] & ~kVertex);
    };
    decide(p);
    for (int a = 0; a < 3; ++a)
      if (fict & (1u << a))
      {
        int w[3] = { p[0], p[1], p[2] };
        w[a] += 1;
        decide(w);
      }
  }
  close_vertexless_loops(g, M, kVertex, M, kWalked, thread_count(options.numberOfThreads));
  if (!progress(0.55))
    return aborted();

  // ---- darts: one per slot leaving a vertex ----
  // Darts as slot keys (8 bytes each; slot_of_key gives the slot back), and each one's face.
  std::vector<std::uint64_t> departing;
  std::uint64_t dartCount = 0;
  for (int pass = 0; pass < 2; ++pass)
  {
    for (std::size_t i = 0; i < P; ++i)
    {
      if (!(M[i] & kVertex))
        continue;
      int v[3];
      g.coords(i, v);
      counts_.vertices += pass == 0 ? 1 : 0;
      LinelRef l[6];
      const int mm = linels_at(g, v, [&](const int* p, int a) { return g.remaining(p, a); }, l);
      for (int j = 0; j < mm; ++j)
        for (int k = 0; k < 4; ++k)
        {
          if (!present(g, l[j].p, l[j].a, k))
            continue;
          // The side whose traversal starts at v: side 1 runs +a from the corner p.
          const bool atCorner = l[j].p[0] == v[0] && l[j].p[1] == v[1] && l[j].p[2] == v[2];
          const int side = atCorner ? 1 : 0;
          if (pass == 0)
            ++dartCount;
          else
            departing.push_back(slot_key(g, Slot{ { l[j].p[0], l[j].p[1], l[j].p[2] }, l[j].a, k, side }));
        }
    }
    if (pass == 0)
    {
      if (dartCount > options.maximumDarts || dartCount >= 0xFFFFFFF0ull)
        return fail("the minimal map would have " + std::to_string(dartCount) +
          " darts, more than the limit of " + std::to_string(options.maximumDarts) +
          " (raise MaximumDarts, or segment a smaller or smoother image)");
      departing.reserve(dartCount);
    }
  }
  const std::size_t D = departing.size();
  counts_.level3 = D;
  std::vector<std::int32_t> dartFace(D);
  for (std::size_t d = 0; d < D; ++d)
  {
    const Slot s = slot_of_key(g, departing[d]);
    int q[3], nrm;
    surfel_of(s.p, s.a, s.k, q, nrm);
    dartFace[d] = surfelFace[rank.id(g.pidx(q), nrm)];
  }
  // The surfels' faces and the rank index are not needed any more.
  std::vector<std::int32_t>().swap(surfelFace);
  std::vector<std::uint32_t>().swap(rank.base);
  const SlotTable depKeys(departing);
  // Trace each dart along its edge to the next vertex. The dart of the same edge and face in
  // the other volume runs the same path backwards, so it is filled in without tracing.
  constexpr std::uint64_t kUntraced = ~std::uint64_t(0);
  std::vector<std::uint64_t> arriving(D, kUntraced);
  for (std::size_t d = 0; d < D; ++d)
  {
    if ((d & 0xFFFF) == 0 && !progress(0.55 + 0.3 * double(d) / double(D)))
      return aborted();
    if (arriving[d] != kUntraced)
      continue;
    Slot s = slot_of_key(g, departing[d]);
    for (std::size_t guard = 0;; ++guard)
    {
      int e[3];
      slot_end(s, e);
      if (M[g.pidx(e)] & kVertex)
        break;
      bool ok = true;
      s = rotate(g, s, ok);
      if (!ok || guard > 4 * P)
        return fail("internal error: inconsistent boundary while tracing a dart");
    }
    arriving[d] = slot_key(g, s);
    const Dart twin = depKeys.find(arriving[d] ^ 1u); // the same slot, other side
    if (twin == kNullDart)
      return fail("internal error: a dart has no twin in the other volume");
    arriving[twin] = departing[d] ^ 1u;
  }
  const SlotTable arrKeys(arriving);
  map_.reserve(D);
  for (std::size_t d = 0; d < D; ++d)
    map_.create_dart();
  for (std::size_t d = 0; d < D; ++d)
  {
    const Slot s = slot_of_key(g, departing[d]);
    bool ok = true;
    const Slot next = rotate(g, slot_of_key(g, arriving[d]), ok);
    const Slot partner = wedge_partner(g, s);
    const Dart d1 = ok ? depKeys.find(slot_key(g, next)) : kNullDart;
    const Dart d3 = arrKeys.find(departing[d] ^ 1u); // the same slot, other side
    const Dart d2 = partner.k >= 0 ? arrKeys.find(slot_key(g, partner)) : kNullDart;
    if (d1 == kNullDart || d2 == kNullDart || d3 == kNullDart)
      return fail("internal error: a dart has no beta1/beta2/beta3 partner");
    map_.link_beta1(Dart(d), d1);
    map_.link_beta(2, Dart(d), d2);
    map_.link_beta(3, Dart(d), d3);
    int v[3], W[3];
    slot_start(s, v);
    quadrant(s.p, s.a, (s.k + s.side) & 3, W);
    map_.set_vertex(Dart(d), std::uint32_t(g.pidx(v)));
    const std::int32_t f = dartFace[d];
    MapFace& face = faces_[std::size_t(f)];
    // The dart's voxel W is on one side of its face: outside (region 0), or the side whose label
    // is that of the lower voxel of the face's first surfel (regionA), or the other.
    std::int32_t region = 0;
    if (W[0] >= 0 && W[1] >= 0 && W[2] >= 0 && W[0] < nx && W[1] < ny && W[2] < nz)
    {
      const std::size_t w = std::size_t(W[0]) + std::size_t(nx) * (std::size_t(W[1]) + std::size_t(ny) * std::size_t(W[2]));
      const std::uint32_t low = faceLow[std::size_t(f)];
      region = low != kOutside && sameLabel(w, low) ? face.regionA : face.regionB;
    }
    map_.set_region(Dart(d), region);
    map_.set_face(Dart(d), f);
    if (region == face.regionA && face.dartA == kNullDart)
      face.dartA = Dart(d);
    else if (region == face.regionB && face.dartB == kNullDart)
      face.dartB = Dart(d);
  }
  if (!progress(1.0))
    return aborted();
  return {};
}

// ---------------------------------------------------------------------------------------------
void MinimalMap::region_planes(const std::function<bool(int, const std::int32_t*)>& f) const
{
  if (matrix_.empty())
    return;
  const int nz = dims_[2];
  // The regions of the provisional ids: the build's, or a first pass with unions.
  std::vector<std::int32_t> table;
  const std::vector<std::int32_t>* region = &provisionalRegion_;
  if (provisionalRegion_.empty())
  {
    PlaneLabeller L(matrix_.data(), dims_);
    for (int z = 0; z < nz; ++z)
      L.label(z, true);
    L.resolve(nullptr);
    table = L.take_regions();
    region = &table;
  }
  // This pass gives every voxel the provisional id of the first (see PlaneLabeller).
  PlaneLabeller again(matrix_.data(), dims_);
  const std::size_t plane = std::size_t(dims_[0]) * std::size_t(dims_[1]);
  std::vector<std::int32_t> ids(plane);
  for (int z = 0; z < nz; ++z)
  {
    again.label(z, false);
    const std::int32_t* p = again.plane();
    for (std::size_t k = 0; k < plane; ++k)
      ids[k] = (*region)[std::size_t(p[k])];
    if (!f(z, ids.data()))
      return;
  }
}

std::vector<RegionTopology> MinimalMap::region_topology()
{
  const std::int32_t N = numberOfRegions_;
  std::vector<RegionTopology> t(std::size_t(N) + 1);
  if (merged_)
    for (auto& r : regions_)
      r = find_region(r);
  auto R = [this](Dart d) { return find_region(map_.region(d)); };
  const int nx = dims_[0], ny = dims_[1], nz = dims_[2];
  const std::size_t sy = std::size_t(nx), plane = std::size_t(nx) * std::size_t(ny);
  // Local cell counts of the (6,26) cubical complex (voxels as vertices), two voxel planes at a
  // time: from the region image when the map keeps one, else from the matrix (region_planes).
  auto count_plane = [&](const std::int32_t* lo, const std::int32_t* hi) {
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
      {
        const std::size_t i = std::size_t(x) + sy * std::size_t(y);
        const std::int32_t r = lo[i];
        RegionTopology& T = t[std::size_t(r)];
        T.voxels++;
        const bool X = x + 1 < nx, Y = y + 1 < ny;
        const bool ex = X && lo[i + 1] == r, ey = Y && lo[i + sy] == r, ez = hi && hi[i] == r;
        T.faceAdjacentPairs += int(ex) + int(ey) + int(ez);
        const bool exy = ex && ey && lo[i + 1 + sy] == r;
        const bool exz = ex && ez && hi[i + 1] == r;
        const bool eyz = ey && ez && hi[i + sy] == r;
        T.squares += int(exy) + int(exz) + int(eyz);
        if (exy && exz && eyz && hi[i + 1 + sy] == r)
          T.cubes++;
      }
  };
  if (!regions_.empty())
    for (int z = 0; z < nz; ++z)
      count_plane(regions_.data() + plane * std::size_t(z), z + 1 < nz ? regions_.data() + plane * std::size_t(z + 1) : nullptr);
  else
  {
    std::vector<std::int32_t> below(plane), current(plane); // two planes, reused
    region_planes([&](int z, const std::int32_t* ids) {
      std::copy(ids, ids + plane, current.begin());
      if (merged_)
        for (auto& r : current)
          r = find_region(r);
      if (z > 0)
        count_plane(below.data(), current.data());
      below.swap(current);
      return true;
    });
    count_plane(below.data(), nullptr);
  }

  // Volumes (3-cells) of the map, their regions, and groups of volumes of one region sharing a
  // vertex (they bound one 26-connected component of the region's complement).
  const std::size_t D = map_.capacity();
  std::vector<std::uint32_t> volume(D, 0xFFFFFFFFu);
  std::vector<std::int32_t> volumeRegion;
  std::vector<Dart> st;
  for (Dart d = 0; d < D; ++d)
  {
    if (!map_.is_alive(d) || volume[d] != 0xFFFFFFFFu)
      continue;
    const std::uint32_t id = std::uint32_t(volumeRegion.size());
    volumeRegion.push_back(R(d));
    volume[d] = id;
    st.push_back(d);
    while (!st.empty())
    {
      const Dart e = st.back();
      st.pop_back();
      for (Dart f : { map_.beta0(e), map_.beta1(e), map_.beta2(e) })
        if (volume[f] == 0xFFFFFFFFu)
        {
          volume[f] = id;
          st.push_back(f);
        }
    }
  }
  const std::size_t V = volumeRegion.size();
  std::vector<std::uint32_t> group(V);
  std::iota(group.begin(), group.end(), 0u);
  auto gfind = [&](std::uint32_t i) {
    while (group[i] != i)
    {
      group[i] = group[group[i]];
      i = group[i];
    }
    return i;
  };
  {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
    keyed.reserve(map_.number_of_darts());
    for (Dart d = 0; d < D; ++d)
      if (map_.is_alive(d))
        keyed.push_back({ (std::uint64_t(std::uint32_t(R(d))) << 32) | map_.vertex(d), volume[d] });
    std::sort(keyed.begin(), keyed.end());
    for (std::size_t i = 1; i < keyed.size(); ++i)
      if (keyed[i].first == keyed[i - 1].first)
      {
        const std::uint32_t a = gfind(keyed[i].second), b = gfind(keyed[i - 1].second);
        if (a != b)
          group[std::max(a, b)] = std::min(a, b);
      }
  }
  std::vector<std::int32_t> groupsOf(std::size_t(N) + 1, 0);
  for (std::uint32_t v = 0; v < V; ++v)
  {
    t[std::size_t(volumeRegion[v])].volumes++;
    if (gfind(v) == v)
      groupsOf[std::size_t(volumeRegion[v])]++;
  }
  // Faces: boundary face counts and adjacency.
  // One dart on each side of every live face (merges erase the ones faces_ recorded).
  std::vector<std::array<Dart, 2>> rep(faces_.size(), { kNullDart, kNullDart });
  for (Dart d = 0; d < D; ++d)
  {
    if (!map_.is_alive(d))
      continue;
    const std::int32_t f = find_face(map_.face(d));
    const int side = R(d) == find_region(faces_[std::size_t(f)].regionA) ? 0 : 1;
    if (rep[std::size_t(f)][std::size_t(side)] == kNullDart)
      rep[std::size_t(f)][std::size_t(side)] = d;
  }
  for (std::size_t fi = 0; fi < faces_.size(); ++fi)
  {
    if (!face_alive(std::int32_t(fi)) || find_face(std::int32_t(fi)) != std::int32_t(fi))
      continue;
    const std::int32_t a = find_region(faces_[fi].regionA), b = find_region(faces_[fi].regionB);
    t[std::size_t(a)].boundaryFaces++;
    t[std::size_t(b)].boundaryFaces++;
    t[std::size_t(a)].adjacent.push_back(b);
    t[std::size_t(b)].adjacent.push_back(a);
  }
  for (auto& T : t)
  {
    std::sort(T.adjacent.begin(), T.adjacent.end());
    T.adjacent.erase(std::unique(T.adjacent.begin(), T.adjacent.end()), T.adjacent.end());
  }
  // The outer boundary of region r is the surface through the -z surfel of its first voxel in
  // scan order (a ray from it along -z meets no voxel of r). The region below that surfel is
  // either r's enclosing region (surfel on a cavity of it) or a sibling (on its outer surface).
  std::vector<std::uint32_t> outerGroup(std::size_t(N) + 1, 0xFFFFFFFFu);
  // A region's first voxel is its first original region's (ids follow first voxels), so its
  // outer face is that one's.
  std::vector<std::int32_t> outer(std::size_t(N) + 1, -1);
  for (std::int32_t o = 1; o <= N; ++o)
  {
    const std::int32_t r = find_region(o);
    if (outer[std::size_t(r)] < 0)
      outer[std::size_t(r)] = outerFace_[std::size_t(o)];
  }
  for (std::int32_t r = 1; r <= N; ++r)
  {
    RegionTopology& T = t[std::size_t(r)];
    if (find_region(r) != r || outer[std::size_t(r)] < 0)
      continue; // merged into another
    const std::int32_t fid = find_face(outer[std::size_t(r)]);
    const MapFace& f = faces_[std::size_t(fid)];
    const bool rIsB = find_region(f.regionB) == r;
    const Dart mine = rep[std::size_t(fid)][rIsB ? 1 : 0];
    const Dart below = rep[std::size_t(fid)][rIsB ? 0 : 1];
    const std::int32_t s = rIsB ? find_region(f.regionA) : find_region(f.regionB);
    outerGroup[std::size_t(r)] = mine == kNullDart ? 0xFFFFFFFFu : gfind(volume[mine]);
    if (s == 0 || below == kNullDart)
      T.parent = 0;
    else if (gfind(volume[below]) == outerGroup[std::size_t(s)])
      T.parent = t[std::size_t(s)].parent;
    else
      T.parent = s;
    T.euler = T.voxels - T.faceAdjacentPairs + T.squares - T.cubes;
    T.betti0 = 1;
    T.betti2 = std::max(0, groupsOf[std::size_t(r)] - 1);
    T.betti1 = T.betti0 + T.betti2 - T.euler;
  }
  return t;
}

void MinimalMap::for_each_surfel(const std::function<void(std::int32_t, std::uint32_t, int)>& f) const
{
  // The faces again from the map's matrix (its fictive edges have their bits; see
  // face_union_find): the build's face ids, 4 bytes a surfel while this runs.
  const std::size_t P = matrix_.size();
  const std::uint64_t surfels = face_bits_in(matrix_.data(), P);
  std::vector<std::int32_t> face;
  bool stop = false;
  face_union_find(matrix_.data(), nullptr, dims_, face, surfels, {}, stop);
  std::uint64_t s = 0;
  for (std::size_t i = 0; i < P; ++i)
    for (int nrm = 0; nrm < 3; ++nrm)
      if (matrix_[i] & (kFaceX << nrm))
        f(face[s++], std::uint32_t(i), nrm);
}

std::vector<MinimalMap::EdgeChain> MinimalMap::edge_chains() const
{
  std::vector<EdgeChain> out;
  const int PX = dims_[0] + 1, PY = dims_[1] + 1, PZ = dims_[2] + 1;
  const Geo g{ { dims_[0], dims_[1], dims_[2] }, { PX, PY, PZ }, matrix_.data() };
  std::vector<std::uint8_t> seen(matrix_.size(), 0);
  for (int z = 0; z < PZ; ++z)
    for (int y = 0; y < PY; ++y)
      for (int x = 0; x < PX; ++x)
      {
        const int v0[3] = { x, y, z };
        if (!(matrix_[g.pidx(v0)] & kVertex))
          continue;
        LinelRef ls[6];
        const int m = linels_at(g, v0, [&](const int* p, int a) { return g.remaining(p, a); }, ls);
        for (int j = 0; j < m; ++j)
        {
          LinelRef l = ls[j];
          if (seen[g.pidx(l.p)] & (1u << l.a))
            continue;
          EdgeChain chain;
          chain.fictive = g.fictive(l.p, l.a);
          int v[3] = { x, y, z };
          chain.pointels.push_back(std::uint32_t(g.pidx(v)));
          for (;;)
          {
            seen[g.pidx(l.p)] = std::uint8_t(seen[g.pidx(l.p)] | (1u << l.a));
            int w[3];
            other_end(l, v, w);
            chain.pointels.push_back(std::uint32_t(g.pidx(w)));
            if (matrix_[g.pidx(w)] & kVertex)
              break;
            LinelRef nx6[6];
            const int mm = linels_at(g, w, [&](const int* p, int a) { return g.remaining(p, a); }, nx6);
            bool moved = false;
            for (int i = 0; i < mm; ++i)
              if (!(seen[g.pidx(nx6[i].p)] & (1u << nx6[i].a)))
              {
                l = nx6[i];
                moved = true;
                break;
              }
            if (!moved)
              break;
            v[0] = w[0];
            v[1] = w[1];
            v[2] = w[2];
          }
          out.push_back(std::move(chain));
        }
      }
  return out;
}

// ---------------------------------------------------------------------------------------------
std::string map_isomorphism(const CombinatorialMap3& a, const CombinatorialMap3& b)
{
  if (a.number_of_darts() != b.number_of_darts())
    return "different numbers of darts (" + std::to_string(a.number_of_darts()) + " and " +
      std::to_string(b.number_of_darts()) + ")";
  const std::size_t DA = a.capacity(), DB = b.capacity();
  std::vector<Dart> toB(DA, kNullDart), toA(DB, kNullDart);
  // Tries to extend a mapping from da -> db over the connected component; undoes on failure.
  auto attempt = [&](Dart da, Dart db) {
    std::vector<std::pair<Dart, Dart>> st{ { da, db } }, done;
    toB[da] = db;
    toA[db] = da;
    done.push_back({ da, db });
    bool ok = a.region(da) == b.region(db);
    while (ok && !st.empty())
    {
      const auto [x, y] = st.back();
      st.pop_back();
      for (int i = 0; i < 4 && ok; ++i)
      {
        const Dart xa = a.beta(i, x), yb = b.beta(i, y);
        if ((xa == kNullDart) != (yb == kNullDart))
        {
          ok = false;
          break;
        }
        if (xa == kNullDart)
          continue;
        if (toB[xa] == kNullDart && toA[yb] == kNullDart)
        {
          if (a.region(xa) != b.region(yb))
          {
            ok = false;
            break;
          }
          toB[xa] = yb;
          toA[yb] = xa;
          done.push_back({ xa, yb });
          st.push_back({ xa, yb });
        }
        else if (toB[xa] != yb || toA[yb] != xa)
          ok = false;
      }
    }
    if (!ok)
      for (const auto& [x, y] : done)
      {
        toB[x] = kNullDart;
        toA[y] = kNullDart;
      }
    return ok;
  };
  for (Dart da = 0; da < DA; ++da)
  {
    if (!a.is_alive(da) || toB[da] != kNullDart)
      continue;
    bool found = false;
    for (Dart db = 0; db < DB && !found; ++db)
      if (b.is_alive(db) && toA[db] == kNullDart)
        found = attempt(da, db);
    if (!found)
      return "no image in the second map for the connected component of dart " + std::to_string(da);
  }
  return "";
}

} // namespace voxx

// ---------------------------------------------------------------------------------------------
// Incremental merging.
namespace voxx
{

std::int32_t MinimalMap::find_region(std::int32_t r) const
{
  if (regionParent_.empty())
    return r;
  while (regionParent_[std::size_t(r)] != r)
  {
    regionParent_[std::size_t(r)] = regionParent_[std::size_t(regionParent_[std::size_t(r)])];
    r = regionParent_[std::size_t(r)];
  }
  return r;
}

std::int32_t MinimalMap::find_face(std::int32_t f) const
{
  if (faceParent_.empty() || f < 0)
    return f;
  while (faceParent_[std::size_t(f)] != f)
  {
    faceParent_[std::size_t(f)] = faceParent_[std::size_t(faceParent_[std::size_t(f)])];
    f = faceParent_[std::size_t(f)];
  }
  return f;
}

std::vector<std::int32_t> MinimalMap::neighbours(std::int32_t r)
{
  init_merging();
  r = find_region(r);
  auto& list = regionFaces_[std::size_t(r)];
  std::vector<std::int32_t> out;
  std::size_t live = 0;
  for (std::int32_t& f : list)
  {
    f = find_face(f);
    if (!faceAlive_[std::size_t(f)])
      continue;
    list[live++] = f;
    const std::int32_t a = find_region(faces_[std::size_t(f)].regionA),
                       b = find_region(faces_[std::size_t(f)].regionB);
    out.push_back(a == r ? b : a);
  }
  list.resize(live); // dead faces dropped from the list as a side effect
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::string MinimalMap::check_valid() const
{
  return map_.is_valid([this](std::int32_t r) { return find_region(r); },
    [this](std::int32_t f) { return find_face(f); });
}

void MinimalMap::erase_counted(Dart d)
{
  auto it = pointelDarts_.find(map_.vertex(d));
  if (it != pointelDarts_.end() && it->second > 0)
    it->second--;
  map_.erase_dart(d);
}

void MinimalMap::init_merging()
{
  if (merged_)
    return;
  merged_ = true;
  for (Dart d = 0; d < map_.capacity(); ++d)
    if (map_.is_alive(d))
      pointelDarts_[map_.vertex(d)]++;
  regionParent_.resize(std::size_t(numberOfRegions_) + 1);
  std::iota(regionParent_.begin(), regionParent_.end(), 0);
  faceParent_.resize(faces_.size());
  std::iota(faceParent_.begin(), faceParent_.end(), 0);
  faceAlive_.assign(faces_.size(), 1);
  regionFaces_.assign(std::size_t(numberOfRegions_) + 1, {});
  faceRep_.assign(faces_.size(), kNullDart);
  for (std::size_t f = 0; f < faces_.size(); ++f)
  {
    regionFaces_[std::size_t(faces_[f].regionA)].push_back(std::int32_t(f));
    regionFaces_[std::size_t(faces_[f].regionB)].push_back(std::int32_t(f));
    faceRep_[f] = faces_[f].dartA != kNullDart ? faces_[f].dartA : faces_[f].dartB;
  }
}

// Removes the edge of dart x when it has degree 2 and either its two faces differ (they merge)
// or it dangles inside one face. Survivors whose vertices may now have degree 2 (or 1) are
// appended to `touched`.
bool MinimalMap::remove_edge_if_possible(Dart x, std::vector<Dart>& touched)
{
  if (!map_.is_alive(x))
    return false;
  const Dart e = map_.beta2(x), x3 = map_.beta3(x), e3 = map_.beta3(e);
  // Degree 2: the edge has exactly the four darts x, e, beta3(x), beta3(e).
  if (map_.beta2(x3) != e3 || map_.beta3(e3) != e)
    return false;
  const std::int32_t g = find_face(map_.face(x)), h = find_face(map_.face(e));
  const bool dangling = map_.beta1(x) == e || map_.beta1(e) == x;
  if (g == h && !dangling)
    return false; // a fictive edge the face still needs
  if (dangling)
  {
    // The dangling end's pointel keeps its darts if other vertex orbits meet there.
    const Dart endStart = map_.beta1(x) == e ? e : x; // the dart leaving the dangling end
    const auto it = pointelDarts_.find(map_.vertex(endStart));
    if (it != pointelDarts_.end() && it->second > 2)
      return false;
  }
  // Each side pair (d, f = beta2(d)) of one volume: the face cycles around d and f lose them.
  // Refused when a face would be left without darts (its only edge is this one).
  auto removable = [&](Dart d, Dart f) {
    const Dart nd = map_.beta1(d), nf = map_.beta1(f);
    if (nd == d && nf == f)
      return false;
    if (nd == f && nf == d)
      return false;
    return true;
  };
  if (g != h && map_.beta1(x) == x && map_.beta1(e) == e && map_.beta1(x3) == x3 &&
    map_.beta1(e3) == e3)
  {
    // Two faces of one dart each on their only (loop) edge: they merge into one closed face
    // whose boundary is that edge folded onto itself (a dangling fictive edge, as the map of a
    // closed surface is built), keeping the darts.
    map_.link_beta1(x, e);
    map_.link_beta1(e, x);
    map_.link_beta1(x3, e3);
    map_.link_beta1(e3, x3);
    const std::int32_t root = std::min(g, h), other = std::max(g, h);
    faceParent_[std::size_t(other)] = root;
    faceAlive_[std::size_t(other)] = 0;
    faceRep_[std::size_t(root)] = x;
    return false; // no dart removed; nothing further to simplify here
  }
  if (!removable(x, e) || !removable(x3, e3))
    return false;
  auto unlink_pair = [&](Dart d, Dart f) {
    const Dart pd = map_.beta0(d), nd = map_.beta1(d), pf = map_.beta0(f), nf = map_.beta1(f);
    auto link = [&](Dart a, Dart b) {
      map_.link_beta1(a, b);
      touched.push_back(a);
      touched.push_back(b);
    };
    if (nd == d)
      link(pf, nf); // d was a face of one dart: the merged face is f's without f
    else if (nf == f)
      link(pd, nd);
    else if (nd == f)
      link(pd, nf); // dangling: the face turned back from d to f
    else if (nf == d)
      link(pf, nd);
    else
    {
      link(pd, nf);
      link(pf, nd);
    }
  };
  unlink_pair(x, e);
  unlink_pair(x3, e3);
  // The faces merge (or one face loses a dangling edge).
  Dart survivor = kNullDart;
  for (Dart t : touched)
    if (t != x && t != e && t != x3 && t != e3)
    {
      survivor = t;
      break;
    }
  if (g != h)
  {
    const std::int32_t root = std::min(g, h), other = std::max(g, h);
    faceParent_[std::size_t(other)] = root;
    faceAlive_[std::size_t(other)] = 0;
    faceRep_[std::size_t(root)] = survivor;
  }
  else
    faceRep_[std::size_t(g)] = survivor;
  for (Dart d : { x, e, x3, e3 })
    erase_counted(d);
  mergeCounts_.edges++;
  mergeCounts_.darts += 4;
  return true;
}

// Removes the vertex at the origin of dart x when exactly two distinct edges meet there and
// every face through it runs from one to the other.
bool MinimalMap::remove_vertex_if_possible(Dart x)
{
  if (!map_.is_alive(x))
    return false;
  const int m = map_.reserve_mark();
  if (m < 0)
    return false;
  std::vector<Dart> V;
  map_.for_each_dart_of_cell(0, x, m, [&](Dart d) { V.push_back(d); });
  // Edge ids of the darts at v: label each dart's edge by its smallest dart.
  // beta2 beta3 runs through the darts of an edge with d's orientation; beta3 of them are the
  // others. The smallest dart names the edge (no allocation, no mark).
  auto edge_id = [&](Dart d) {
    Dart lo = d, t = d;
    std::size_t guard = 0;
    do
    {
      lo = std::min(lo, std::min(t, map_.beta3(t)));
      t = map_.beta2(map_.beta3(t));
    } while (t != d && ++guard < 4096);
    return lo;
  };
  std::vector<Dart> edges;
  for (Dart d : V)
    edges.push_back(edge_id(d));
  map_.free_mark(m);
  {
    const auto it = pointelDarts_.find(map_.vertex(x));
    if (it != pointelDarts_.end() && it->second > V.size())
      return false; // another vertex orbit at this pointel (a pinch): keep the vertex
  }
  std::vector<Dart> distinct = edges;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  if (distinct.size() != 2)
    return false;
  for (std::size_t i = 0; i < V.size(); ++i)
  {
    const Dart p = map_.beta0(V[i]);
    if (std::find(V.begin(), V.end(), p) != V.end())
      return false; // a loop edge from v to v
    const Dart pe = edge_id(p);
    if (pe == edges[i])
      return false; // the face turns back at v (a dangling end), not a pass-through
  }
  struct Relink
  {
    Dart p, n, b2, b3;
    std::int32_t face;
  };
  std::vector<Relink> relinks;
  for (Dart d : V)
    relinks.push_back({ map_.beta0(d), map_.beta1(d), map_.beta2(d), map_.beta3(d), map_.face(d) });
  for (Dart d : V)
    erase_counted(d);
  for (const Relink& r : relinks)
  {
    map_.link_beta1(r.p, r.n);
    map_.link_beta(2, r.p, r.b2);
    map_.link_beta(3, r.p, r.b3);
    const std::int32_t f = find_face(r.face);
    faceRep_[std::size_t(f)] = r.p;
  }
  mergeCounts_.vertices++;
  mergeCounts_.darts += V.size();
  return true;
}

bool MinimalMap::merge_regions(std::int32_t keep, std::int32_t absorbed)
{
  init_merging();
  keep = find_region(keep);
  absorbed = find_region(absorbed);
  if (keep == absorbed || keep <= 0 || absorbed <= 0)
    return false;
  // The faces between them.
  std::vector<std::int32_t> between;
  const auto& small = regionFaces_[std::size_t(absorbed)].size() < regionFaces_[std::size_t(keep)].size()
    ? regionFaces_[std::size_t(absorbed)]
    : regionFaces_[std::size_t(keep)];
  for (std::int32_t f0 : small)
  {
    const std::int32_t f = find_face(f0);
    if (!faceAlive_[std::size_t(f)])
      continue;
    const std::int32_t a = find_region(faces_[std::size_t(f)].regionA),
                       b = find_region(faces_[std::size_t(f)].regionB);
    if ((a == keep && b == absorbed) || (a == absorbed && b == keep))
      between.push_back(f);
  }
  std::sort(between.begin(), between.end());
  between.erase(std::unique(between.begin(), between.end()), between.end());
  if (between.empty())
    return false;
  // Their darts (both sides), marked.
  const int m = map_.reserve_mark();
  std::vector<Dart> F;
  for (std::int32_t f : between)
  {
    const Dart rep = faceRep_[std::size_t(f)];
    std::vector<Dart> part;
    const int t = map_.reserve_mark();
    map_.for_each_dart_of_cell(2, rep, t, [&](Dart d) { part.push_back(d); });
    map_.free_mark(t);
    for (Dart d : part)
    {
      map_.mark(d, m);
      F.push_back(d);
    }
    faceAlive_[std::size_t(f)] = 0;
  }
  // Reconnect beta2 around each edge of the removed faces, skipping removed darts.
  std::vector<Dart> touched;
  for (Dart d : F)
  {
    const Dart x = map_.beta2(d);
    if (map_.is_marked(x, m))
      continue;
    Dart y = map_.beta2(map_.beta3(d));
    for (std::size_t guard = 0; map_.is_marked(y, m) && guard <= F.size(); ++guard)
      y = map_.beta2(map_.beta3(y));
    map_.link_beta(2, x, y);
    touched.push_back(x);
  }
  map_.free_mark(m);
  for (Dart d : F)
    erase_counted(d);
  mergeCounts_.faces += between.size();
  mergeCounts_.darts += F.size();
  // The regions merge.
  regionParent_[std::size_t(absorbed)] = keep;
  auto& lk = regionFaces_[std::size_t(keep)];
  auto& la = regionFaces_[std::size_t(absorbed)];
  lk.insert(lk.end(), la.begin(), la.end());
  la.clear();
  la.shrink_to_fit();
  if (lk.size() > 64)
  {
    // Drop dead and duplicate face ids now and then.
    for (auto& f : lk)
      f = find_face(f);
    std::sort(lk.begin(), lk.end());
    lk.erase(std::unique(lk.begin(), lk.end()), lk.end());
    lk.erase(std::remove_if(lk.begin(), lk.end(), [&](std::int32_t f) { return !faceAlive_[std::size_t(f)]; }),
      lk.end());
  }
  // Simplify: edges first (each removal may enable more), then vertices.
  std::vector<Dart> work = touched;
  std::vector<Dart> vertexWork;
  // Removes the edge of d if it may go; its survivors are checked again (edges and vertices).
  auto try_edge = [&](Dart d) {
    std::vector<Dart> more;
    if (!remove_edge_if_possible(d, more))
      return false;
    work.insert(work.end(), more.begin(), more.end());
    vertexWork.insert(vertexWork.end(), more.begin(), more.end());
    return true;
  };
  while (!work.empty())
  {
    const Dart x = work.back();
    work.pop_back();
    if (!map_.is_alive(x))
      continue;
    if (!try_edge(x))
      vertexWork.push_back(x);
    // The next edge of x's face may have become a dangling fictive edge.
    if (map_.is_alive(x) && map_.beta1(x) != x)
      try_edge(map_.beta1(x));
  }
  std::sort(vertexWork.begin(), vertexWork.end());
  vertexWork.erase(std::unique(vertexWork.begin(), vertexWork.end()), vertexWork.end());
  for (Dart x : vertexWork)
  {
    if (!map_.is_alive(x))
      continue;
    remove_vertex_if_possible(x);
    if (map_.is_alive(x))
      remove_vertex_if_possible(map_.beta1(x));
  }
  return true;
}

} // namespace voxx
