// The local geometry of the intervoxel grid (pointels, linels, surfels) behind the intervoxel
// matrix and the minimal map (MinimalMap.h), header-only and VTK-free, shared by the CPU core
// (CMap/MinimalMap.cxx) and its CUDA twin (CUDA/Matrix.cu): one implementation of the matrix's
// per-pointel bits and of the exact vertex test, so that the two give the same bytes.
//
// Everything is VOXX_HOST_DEVICE (__host__ __device__ under nvcc, nothing otherwise) and uses no
// std:: function, so it compiles into device code as is. The functions have internal linkage
// (static): each file gets its own copy, which GCC inlines and specialises as it did when they
// were MinimalMap.cxx's file-local functions (as plain inline templates, with vague linkage,
// wedge_partner stayed out of line and the CPU's exact test ran about 18 % slower); rotate,
// linels_at and needs_vertex are not declared inline, as there. The geometry functions are
// templates on the geometry G they query, which must provide
//   bool remaining(const int p[3], int a) const      linel (p, a) is a map edge
//   bool surfel_present(const int q[3], int nrm) const  surfel (q, nrm) separates two regions
// Geo answers from a whole intervoxel matrix; Neighbourhood
// answers from the eight voxels around one pointel, which is all the vertex test of that pointel
// ever asks about (every linel and surfel it tests contains the pointel).
//
// Geometry (as MinimalMap.h): pointel p = x + (nx+1)(y + (ny+1) z); the surfel (p, a) is the unit
// square with corner p normal to axis a, between the voxels p - e_a and p; the linel (p, a) is the
// unit segment from p to p + e_a. Voxels outside the image belong to region 0.
#ifndef voxx_IntervoxelGeometry_h
#define voxx_IntervoxelGeometry_h

#include <cstddef>
#include <cstdint>

#include "VoxxHostDevice.h"

namespace voxx
{

// Bits of one intervoxel-matrix entry (one per pointel).
enum MatrixBits : std::uint8_t
{
  kFaceX = 1u << 0, // surfel (p, x) separates two regions
  kFaceY = 1u << 1,
  kFaceZ = 1u << 2,
  // Linel (p, x) is an edge of the minimal map. In the matrix of the image
  // (compute_intervoxel_matrix): the linels where three or four surfels meet. In the matrix of a
  // built map (MinimalMap::matrix()): every edge of the map, the fictive ones (two surfels of one
  // face meet there: a degree-2 linel with its edge bit set) included.
  kEdgeX = 1u << 3,
  kEdgeY = 1u << 4,
  kEdgeZ = 1u << 5,
  // Pointel p is a vertex: of the map without fictive edges in the image's matrix, of the map
  // itself in a built map's matrix.
  kVertex = 1u << 6
};

namespace intervoxel
{

// ---------------------------------------------------------------------------------------------
// The matrix entry of one pointel from the eight voxels around it (0 outside the image), named by
// their offset from the pointel (x, y, z): a (x, y, z), b (x, y - 1, z), c (x, y, z - 1),
// d (x, y - 1, z - 1), and a0, b0, c0, d0 the same at x - 1. Face bits, edge bits (a linel is an
// edge where at least three of the four voxel pairs around it differ) and the vertex bit where
// the pointel's edge degree over its six linels (three leaving along +x, +y, +z, three arriving)
// is neither 0 nor 2. `two` is set where that degree is 2 and the pointel is not inside a straight
// run of one edge (those pointels take the exact test, needs_vertex); `degree` is the degree.
// Where `dirs` is given it gets the pointel's edge linels: bits 0-2 those leaving along +x, +y,
// +z, bits 3-5 those arriving from -x, -y, -z.
// Every comparison is between two face-adjacent voxels, so the bits are the same whether the
// values are region ids or the labels the regions were made from (6-connected components of
// equal labels: two face-adjacent voxels have equal labels exactly when they share a region).
// Branch-free integer arithmetic: the CPU's row loop (MinimalMap.cxx, matrix_row) inlines it and
// the compiler vectorises that loop; the GPU calls it once per thread.
// T is any integer type the values are compared in (only == and != are used): int32 region ids,
// or labels widened so that the value standing for "outside" is none of theirs.
template <class T>
VOXX_HOST_DEVICE static inline std::uint8_t pointel_bits(T a, T a0, T b, T b0, T c, T c0, T d, T d0,
  std::int32_t& two, std::int32_t& degree, unsigned* dirs = nullptr)
{
  static_assert(kFaceX == 1 && kFaceY == 2 && kFaceZ == 4 && kEdgeX == 8 && kEdgeY == 16 &&
      kEdgeZ == 32 && kVertex == 64,
    "pointel_bits packs the bits in this order");
  const std::int32_t ab = a != b, bd = b != d, dc = d != c, ca = c != a;
  const std::int32_t cc = c != c0, c0a0 = c0 != a0, aa = a0 != a;
  const std::int32_t a0b0 = a0 != b0, bb = b0 != b, dd = d != d0;
  const std::int32_t b0d0 = b0 != d0, d0c0 = d0 != c0;
  const std::int32_t ex = ab + bd + dc + ca >= 3;
  const std::int32_t ey = ca + cc + c0a0 + aa >= 3;
  const std::int32_t ez = aa + a0b0 + bb + ab >= 3;
  const std::int32_t mx = a0b0 + b0d0 + d0c0 + c0a0 >= 3;
  const std::int32_t my = bd + dd + b0d0 + bb >= 3;
  const std::int32_t mz = cc + d0c0 + dd + dc >= 3;
  const std::int32_t deg = ex + ey + ez + mx + my + mz;
  const std::int32_t vertex = (deg != 0) & (deg != 2);
  // A straight run: the two edge linels on one axis with the same four voxels around each, so
  // every face through the pointel goes straight on and it needs no vertex; only the other
  // degree-2 pointels (corners, and faces that turn) get the exact test.
  const std::int32_t straight = (ex & mx & (a == a0) & (b == b0) & (c == c0) & (d == d0)) |
    (ey & my & (a == b) & (c == d) & (c0 == d0) & (a0 == b0)) |
    (ez & mz & (a == c) & (a0 == c0) & (b0 == d0) & (b == d));
  const std::uint8_t bits =
    std::uint8_t(aa | (ab << 1) | (ca << 2) | (ex << 3) | (ey << 4) | (ez << 5) | (vertex << 6));
  two = (deg == 2) & !straight;
  degree = deg;
  if (dirs)
  {
    *dirs = unsigned(ex | (ey << 1) | (ez << 2) | (mx << 3) | (my << 4) | (mz << 5));
  }
  return bits;
}

// ---------------------------------------------------------------------------------------------
// Intervoxel geometry over a whole image and its matrix (the CPU's matrix pass and map builder).
// The map edges are the matrix's edge bits: while the builder runs they include the candidate
// fictive edges it has marked, and in a built map's matrix the fictive edges it kept.
struct Geo
{
  int n[3];
  int P[3];
  const std::uint8_t* M; // matrix
  VOXX_HOST_DEVICE bool pointel_ok(const int p[3]) const
  {
    return p[0] >= 0 && p[1] >= 0 && p[2] >= 0 && p[0] < P[0] && p[1] < P[1] && p[2] < P[2];
  }
  VOXX_HOST_DEVICE void coords(std::size_t i, int v[3]) const
  {
    v[0] = int(i % std::size_t(P[0]));
    v[1] = int((i / std::size_t(P[0])) % std::size_t(P[1]));
    v[2] = int(i / (std::size_t(P[0]) * std::size_t(P[1])));
  }
  VOXX_HOST_DEVICE std::size_t pidx(const int p[3]) const
  {
    return std::size_t(p[0]) + std::size_t(P[0]) * (std::size_t(p[1]) + std::size_t(P[1]) * std::size_t(p[2]));
  }
  VOXX_HOST_DEVICE bool linel_ok(const int p[3], int a) const { return pointel_ok(p) && p[a] < n[a]; }
  // The surfels around linel (p, a) present in the matrix (0 to 4; see surfel_of).
  VOXX_HOST_DEVICE int linel_degree(const int p[3], int a) const
  {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const std::size_t i = pidx(p);
    const std::size_t sb = b == 0 ? 1 : (b == 1 ? std::size_t(P[0]) : std::size_t(P[0]) * std::size_t(P[1]));
    const std::size_t sc = c == 0 ? 1 : (c == 1 ? std::size_t(P[0]) : std::size_t(P[0]) * std::size_t(P[1]));
    return int((M[i] >> b) & 1u) + int((M[i] >> c) & 1u) + (p[b] > 0 ? int((M[i - sb] >> c) & 1u) : 0) +
      (p[c] > 0 ? int((M[i - sc] >> b) & 1u) : 0);
  }
  VOXX_HOST_DEVICE bool remaining(const int p[3], int a) const
  {
    return linel_ok(p, a) && (M[pidx(p)] & (kEdgeX << a));
  }
  // A map edge where only two surfels meet: fictive (they belong to one face).
  VOXX_HOST_DEVICE bool fictive(const int p[3], int a) const
  {
    return remaining(p, a) && linel_degree(p, a) == 2;
  }
  VOXX_HOST_DEVICE bool surfel_present(const int q[3], int nrm) const
  {
    return pointel_ok(q) && (M[pidx(q)] & (kFaceX << nrm));
  }
};

// ---------------------------------------------------------------------------------------------
// The twelve surfels and six linels that contain one pointel, from the eight voxels around it,
// in local coordinates: the pointel is (1, 1, 1), the voxels around it are (i, j, k) in {0, 1}^3
// (voxel (1, 1, 1) is the one whose minimum corner is the pointel). It answers exactly what Geo
// answers on the image's matrix (as compute_intervoxel_matrix makes it) for every surfel and linel containing the
// pointel, wherever the pointel lies (outside voxels are region 0 in both), and `false` for any
// other: the vertex test asks about no other (checked by the tests, which run both on every
// pointel of many images). The GPU builds one per pointel that takes the exact test, so the test
// needs no matrix in memory and runs in the same pass as the bits.
struct Neighbourhood
{
  // Bit 4 nrm + du + 2 dw: surfel (q, nrm) with q = (1, 1, 1) - du e_u - dw e_w, u = nrm + 1 and
  // w = nrm + 2 (mod 3).
  std::uint32_t faces;
  // Bit a: linel ((1, 1, 1), a) (leaving along +a); bit 3 + a: linel ((1, 1, 1) - e_a, a).
  std::uint32_t edges;

  VOXX_HOST_DEVICE bool surfel_present(const int q[3], int nrm) const
  {
    const int u = nrm == 2 ? 0 : nrm + 1, w = nrm == 0 ? 2 : nrm - 1;
    const int du = 1 - q[u], dw = 1 - q[w];
    if (q[nrm] != 1 || du < 0 || du > 1 || dw < 0 || dw > 1)
      return false; // does not contain the pointel
    return (faces >> (4 * nrm + du + 2 * dw)) & 1u;
  }
  VOXX_HOST_DEVICE bool remaining(const int p[3], int a) const
  {
    const int b = a == 2 ? 0 : a + 1, c = a == 0 ? 2 : a - 1;
    if (p[b] != 1 || p[c] != 1 || p[a] < 0 || p[a] > 1)
      return false; // does not contain the pointel
    return (edges >> (p[a] == 1 ? a : 3 + a)) & 1u;
  }
};

// The twelve surfels around the pointel whose eight voxels are named as in pointel_bits, as the
// bits of Neighbourhood::faces. Surfels normal to x: between x - 1 and x in the rows a (du = dw =
// 0), b (y - 1: du), c (z - 1: dw), d (both). Normal to y (u = z, w = x): a|b, c|d (z - 1),
// a0|b0 (x - 1), c0|d0. Normal to z (u = x, w = y): a|c, a0|c0 (x - 1), b|d (y - 1), b0|d0.
VOXX_HOST_DEVICE static inline std::uint32_t face_mask(std::int32_t a, std::int32_t a0, std::int32_t b,
  std::int32_t b0, std::int32_t c, std::int32_t c0, std::int32_t d, std::int32_t d0)
{
  const std::uint32_t f[12] = { a != a0, b != b0, c != c0, d != d0, a != b, c != d, a0 != b0,
    c0 != d0, a != c, a0 != c0, b != d, b0 != d0 };
  std::uint32_t m = 0;
  for (int i = 0; i < 12; ++i)
    m |= f[i] << i;
  return m;
}

// The neighbourhood of a pointel from its twelve surfels (face_mask): everything around the
// pointel is decided by which of them are present.
VOXX_HOST_DEVICE static inline Neighbourhood neighbourhood_of_faces(std::uint32_t faces)
{
  std::uint32_t f[12];
  for (int i = 0; i < 12; ++i)
    f[i] = (faces >> i) & 1u;
  Neighbourhood nb;
  nb.faces = faces;
  // Edges: at least three of the four pairs around the linel differ (as pointel_bits).
  const std::uint32_t ex = f[4] + f[10] + f[5] + f[8] >= 3;  // a|b, b|d, d|c, c|a
  const std::uint32_t ey = f[8] + f[2] + f[9] + f[0] >= 3;   // c|a, c|c0, c0|a0, a0|a
  const std::uint32_t ez = f[0] + f[6] + f[1] + f[4] >= 3;   // a0|a, a0|b0, b0|b, a|b
  const std::uint32_t mx = f[6] + f[11] + f[7] + f[9] >= 3;  // at x - 1
  const std::uint32_t my = f[10] + f[3] + f[11] + f[1] >= 3; // at y - 1
  const std::uint32_t mz = f[2] + f[7] + f[3] + f[5] >= 3;   // at z - 1
  nb.edges = ex | (ey << 1) | (ez << 2) | (mx << 3) | (my << 4) | (mz << 5);
  return nb;
}

// The neighbourhood of the pointel whose eight voxels are named as in pointel_bits.
VOXX_HOST_DEVICE static inline Neighbourhood neighbourhood(std::int32_t a, std::int32_t a0, std::int32_t b,
  std::int32_t b0, std::int32_t c, std::int32_t c0, std::int32_t d, std::int32_t d0)
{
  return neighbourhood_of_faces(face_mask(a, a0, b, b0, c, c0, d, d0));
}

// ---------------------------------------------------------------------------------------------
// A dart "slot": the linel (p, a), the surfel k around it (k = 0..3 counter-clockwise about +a)
// and the side (1: the quadrant after the surfel, traversed along +a; 0: the one before, -a).
struct Slot
{
  int p[3];
  int a, k, side;
};

VOXX_HOST_DEVICE static inline void quadrant(const int p[3], int a, int k, int out[3])
{
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  out[0] = p[0];
  out[1] = p[1];
  out[2] = p[2];
  if (k == 1 || k == 2)
    out[b] -= 1;
  if (k == 2 || k == 3)
    out[c] -= 1;
}

// Surfel k around linel (p, a): its corner pointel q and normal axis.
VOXX_HOST_DEVICE static inline void surfel_of(const int p[3], int a, int k, int q[3], int& nrm)
{
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  q[0] = p[0];
  q[1] = p[1];
  q[2] = p[2];
  switch (k)
  {
    case 0: nrm = b; break;
    case 1: q[b] -= 1; nrm = c; break;
    case 2: q[c] -= 1; nrm = b; break;
    default: nrm = c; break;
  }
}

// Direction from the linel into surfel k: axis and sign.
VOXX_HOST_DEVICE static inline void surfel_direction(int a, int k, int& axis, int& sign)
{
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  switch (k)
  {
    case 0: axis = c; sign = +1; break;
    case 1: axis = b; sign = -1; break;
    case 2: axis = c; sign = -1; break;
    default: axis = b; sign = +1; break;
  }
}

template <class G>
VOXX_HOST_DEVICE static inline bool present(const G& g, const int p[3], int a, int k)
{
  int q[3], nrm;
  surfel_of(p, a, k, q, nrm);
  return g.surfel_present(q, nrm);
}

VOXX_HOST_DEVICE static inline void slot_start(const Slot& s, int v[3])
{
  v[0] = s.p[0];
  v[1] = s.p[1];
  v[2] = s.p[2];
  if (s.side == 0)
    v[s.a] += 1;
}
VOXX_HOST_DEVICE static inline void slot_end(const Slot& s, int v[3])
{
  v[0] = s.p[0];
  v[1] = s.p[1];
  v[2] = s.p[2];
  if (s.side == 1)
    v[s.a] += 1;
}

// The next slot of the same region around the linel (the beta2 partner of a dart on it).
template <class G>
VOXX_HOST_DEVICE static inline Slot wedge_partner(const G& g, const Slot& s)
{
  Slot t = s;
  for (int j = 1; j < 4; ++j)
  {
    const int kk = s.side == 1 ? (s.k + j) & 3 : (s.k - j + 4) & 3;
    if (present(g, s.p, s.a, kk))
    {
      t.k = kk;
      t.side = 1 - s.side;
      return t;
    }
  }
  t.k = -1; // cannot happen around a linel with a present surfel (degree >= 2)
  return t;
}

// From a slot arriving at its end pointel v, turn around v inside the face (crossing linels
// that are not map edges) to the slot that leaves v along the face's boundary. ok = false on
// an inconsistent configuration (a bug; reported, never looped on).
template <class G>
VOXX_HOST_DEVICE static Slot rotate(const G& g, Slot s, bool& ok)
{
  ok = true;
  for (int guard = 0; guard < 64; ++guard)
  {
    int v[3], W[3], q[3], nrm, axis, sign;
    slot_end(s, v);
    quadrant(s.p, s.a, (s.k + s.side) & 3, W);
    surfel_of(s.p, s.a, s.k, q, nrm);
    surfel_direction(s.a, s.k, axis, sign);
    Slot t;
    t.p[0] = v[0];
    t.p[1] = v[1];
    t.p[2] = v[2];
    if (sign < 0)
      t.p[axis] -= 1;
    t.a = axis;
    {
      // The surfel spans axis s.a and this linel's axis; its normal is one of the linel's
      // two other axes b', c' (see surfel_of).
      const int b2 = (axis + 1) % 3, c2 = (axis + 2) % 3;
      if (nrm == b2)
        t.k = q[c2] == t.p[c2] ? 0 : 2;
      else if (nrm == c2)
        t.k = q[b2] == t.p[b2] ? 3 : 1;
      else
        break;
    }
    int Q[3];
    quadrant(t.p, t.a, t.k, Q);
    t.side = (Q[0] == W[0] && Q[1] == W[1] && Q[2] == W[2]) ? 0 : 1;
    if (g.remaining(t.p, t.a))
      return t;
    s = wedge_partner(g, t);
    if (s.k < 0)
      break;
  }
  ok = false;
  return s;
}

// Linels at pointel v that pass `test`: up to 6, as (linel corner, axis).
struct LinelRef
{
  int p[3];
  int a;
};
template <class G, class Test>
VOXX_HOST_DEVICE static int linels_at(const G& g, const int v[3], Test test, LinelRef out[6])
{
  int m = 0;
  for (int a = 0; a < 3; ++a)
  {
    if (test(v, a))
    {
      out[m] = LinelRef{ { v[0], v[1], v[2] }, a };
      ++m;
    }
    int w[3] = { v[0], v[1], v[2] };
    w[a] -= 1;
    if (w[a] >= 0 && test(w, a))
    {
      out[m] = LinelRef{ { w[0], w[1], w[2] }, a };
      ++m;
    }
  }
  (void)g;
  return m;
}

// The test of linels_at that keeps the map edges of g.
template <class G>
struct RemainingLinel
{
  const G* g;
  VOXX_HOST_DEVICE bool operator()(const int* p, int a) const { return g->remaining(p, a); }
};

// Whether pointel v must be a vertex given the current map edges: any number of edge linels but 2, or 2 linels not joined by every face passing through.
template <class G>
VOXX_HOST_DEVICE static bool needs_vertex(const G& g, const int v[3])
{
  LinelRef l[6];
  const int m = linels_at(g, v, RemainingLinel<G>{ &g }, l);
  if (m == 0)
    return false;
  if (m != 2)
    return true;
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 4; ++k)
    {
      if (!present(g, l[i].p, l[i].a, k))
        continue;
      for (int side = 0; side < 2; ++side)
      {
        Slot s{ { l[i].p[0], l[i].p[1], l[i].p[2] }, l[i].a, k, side };
        int e[3];
        slot_end(s, e);
        if (e[0] != v[0] || e[1] != v[1] || e[2] != v[2])
          continue;
        bool ok = true;
        const Slot t = rotate(g, s, ok);
        if (!ok || (t.a == l[i].a && t.p[0] == l[i].p[0] && t.p[1] == l[i].p[1] && t.p[2] == l[i].p[2]))
          return true;
      }
    }
  return false;
}

// needs_vertex of a pointel from its twelve surfels alone (face_mask): a function of 12 bits
// (MinimalMap.NoDegreeTwoPointelNeedsAVertexOnAnyPattern asks it on every pattern).
VOXX_HOST_DEVICE static inline bool needs_vertex_of_faces(std::uint32_t faces)
{
  const Neighbourhood nb = neighbourhood_of_faces(faces);
  const int v[3] = { 1, 1, 1 };
  return needs_vertex(nb, v);
}

// needs_vertex of a pointel from its eight voxels alone (named as in pointel_bits): the same
// answer as needs_vertex on the image's matrix (as compute_intervoxel_matrix makes it), see Neighbourhood.
VOXX_HOST_DEVICE static inline bool needs_vertex_local(std::int32_t a, std::int32_t a0, std::int32_t b,
  std::int32_t b0, std::int32_t c, std::int32_t c0, std::int32_t d, std::int32_t d0)
{
  return needs_vertex_of_faces(face_mask(a, a0, b, b0, c, c0, d, d0));
}

} // namespace intervoxel
} // namespace voxx

#endif
