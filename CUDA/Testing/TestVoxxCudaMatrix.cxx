// The GPU intervoxel matrix (voxx::cuda::Context::intervoxel_matrix) against the CPU core
// (voxx::compute_intervoxel_matrix, Filters/Core/CMap), byte for byte, on hundreds of small random
// label volumes (1-voxel and flat ones included), random blobs, shapes whose edges close into
// loops without a vertex (a disc on the interface of two slabs, a torus across it), Voronoi cells
// and noise. A mismatch is reported at its first pointel (coordinates, both bytes) with the case.
//
// Without a GPU the device tests report Skipped, and these still run: the argument checks, and
// the host side of what the GPU computes, from the same shared functions
// (CMap/IntervoxelGeometry.h): the vertex test on a pointel's eight voxels alone
// (needs_vertex_local) against the CPU's on the whole matrix, with a check that the test asks
// about nothing but the pointel's own linels and surfels (and that it says no); and a host model
// of the GPU's passes (bits per pointel, then the loop pass as a union-find whose roots are vertices
// first, then the smallest index) against the CPU's matrix.
#include "CudaTestSupport.h"
#include "VoxxCuda.h"

#include "CMap/IntervoxelGeometry.h"
#include "CMap/MinimalMap.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace
{

namespace vc = voxx::cuda;
namespace iv = voxx::intervoxel;

constexpr std::uint8_t kEdges = voxx::kEdgeX | voxx::kEdgeY | voxx::kEdgeZ;

// A label volume (any labels; label_regions makes the region image) and what it is.
struct Case
{
  std::string name;
  int dims[3] = { 1, 1, 1 };
  std::vector<std::int32_t> labels;

  std::size_t voxels() const { return std::size_t(dims[0]) * dims[1] * dims[2]; }
  std::size_t pointels() const { return std::size_t(dims[0] + 1) * (dims[1] + 1) * (dims[2] + 1); }
  std::int32_t& at(int x, int y, int z)
  {
    return labels[std::size_t(x) + std::size_t(dims[0]) * (std::size_t(y) + std::size_t(dims[1]) * z)];
  }
};

Case make_case(std::string name, int nx, int ny, int nz, std::int32_t fill = 1)
{
  Case c;
  c.name = std::move(name);
  c.dims[0] = nx;
  c.dims[1] = ny;
  c.dims[2] = nz;
  c.labels.assign(c.voxels(), fill);
  return c;
}

std::vector<std::int32_t> regions_of(const Case& c)
{
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  const voxx::MapStatus s = voxx::label_regions(c.labels.data(), c.dims, regions, count);
  EXPECT_TRUE(s.ok) << c.name << ": label_regions: " << s.message;
  return regions;
}

std::vector<std::uint8_t> cpu_matrix(const std::vector<std::int32_t>& regions, const int dims[3])
{
  std::vector<std::uint8_t> m;
  const voxx::MapStatus s = voxx::compute_intervoxel_matrix(regions.data(), dims, m);
  EXPECT_TRUE(s.ok) << "compute_intervoxel_matrix: " << s.message;
  return m;
}

// "" when equal, else the first differing pointel.
std::string first_difference(const std::vector<std::uint8_t>& cpu, const std::vector<std::uint8_t>& other,
  const int dims[3], const char* otherName)
{
  if (cpu.size() != other.size())
    return "sizes differ: CPU " + std::to_string(cpu.size()) + ", " + otherName + " " + std::to_string(other.size());
  const std::size_t PX = std::size_t(dims[0]) + 1, PY = std::size_t(dims[1]) + 1;
  std::size_t count = 0, first = cpu.size();
  for (std::size_t i = 0; i < cpu.size(); ++i)
    if (cpu[i] != other[i])
    {
      if (first == cpu.size())
        first = i;
      ++count;
    }
  if (!count)
    return "";
  char buf[200];
  std::snprintf(buf, sizeof buf, "%zu pointels differ; first: pointel (%zu, %zu, %zu) index %zu: CPU 0x%02x, %s 0x%02x",
    count, first % PX, (first / PX) % PY, first / (PX * PY), first, cpu[first], otherName, other[first]);
  return buf;
}

// ---- the cases ----------------------------------------------------------------------------------
// Random labels 0..L-1 on a small volume; half of them coarse (2x2x2 blocks, then a few voxels
// flipped), which makes larger regions and longer edges than independent voxels do.
Case random_small(std::mt19937& rng, int index)
{
  std::uniform_int_distribution<int> side(1, 12), labelCount(1, 4), coin(0, 3);
  int d[3] = { side(rng), side(rng), side(rng) };
  const int shape = coin(rng);
  if (index % 10 == 0)
    d[0] = d[1] = d[2] = 1; // one voxel
  else if (shape == 0)
    d[index % 3] = 1; // flat
  const int L = labelCount(rng);
  const bool coarse = coin(rng) < 2;
  std::ostringstream name;
  name << "random #" << index << " " << d[0] << "x" << d[1] << "x" << d[2] << ", " << L << " labels"
       << (coarse ? ", coarse" : "");
  Case c = make_case(name.str(), d[0], d[1], d[2]);
  std::uniform_int_distribution<int> label(0, L - 1);
  std::vector<std::int32_t> block(std::size_t((d[0] + 1) / 2 + 1) * ((d[1] + 1) / 2 + 1) * ((d[2] + 1) / 2 + 1));
  for (auto& b : block)
    b = label(rng);
  const int bx = (d[0] + 1) / 2 + 1, by = (d[1] + 1) / 2 + 1;
  for (int z = 0; z < d[2]; ++z)
    for (int y = 0; y < d[1]; ++y)
      for (int x = 0; x < d[0]; ++x)
        c.at(x, y, z) = coarse && coin(rng) != 0 ? block[std::size_t(x / 2) + std::size_t(bx) * (y / 2 + std::size_t(by) * (z / 2))]
                                                 : label(rng);
  return c;
}

// A few random balls and boxes painted over one another in an n^3 background.
Case blobs(std::mt19937& rng, int n, int index)
{
  Case c = make_case("blobs #" + std::to_string(index) + " " + std::to_string(n) + "^3", n, n, n, 0);
  std::uniform_real_distribution<double> pos(0, n), rad(2, n / 3.0);
  std::uniform_int_distribution<int> label(1, 5), count(3, 7), kind(0, 1);
  const int shapes = count(rng);
  for (int s = 0; s < shapes; ++s)
  {
    const double cx = pos(rng), cy = pos(rng), cz = pos(rng), r = rad(rng);
    const bool ball = kind(rng) == 0;
    const std::int32_t l = label(rng);
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
        {
          const double dx = x + 0.5 - cx, dy = y + 0.5 - cy, dz = z + 0.5 - cz;
          const bool inside = ball ? dx * dx + dy * dy + dz * dz <= r * r
                                   : std::abs(dx) <= r && std::abs(dy) <= 0.6 * r && std::abs(dz) <= 0.8 * r;
          if (inside)
            c.at(x, y, z) = l;
        }
  }
  return c;
}

// Slab 1 below z = n/2, slab 2 above, and random balls of 3..5 across the interface: each ball's
// rim on the interface is a loop without a vertex unless another ball or the image's side meets it.
Case balls_on_slabs(std::mt19937& rng, int n, int index)
{
  Case c = make_case("balls on slabs #" + std::to_string(index) + " " + std::to_string(n) + "^3", n, n, n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        c.at(x, y, z) = z < n / 2 ? 1 : 2;
  std::uniform_real_distribution<double> pos(0, n), rad(1.5, n / 5.0), dz(-0.3, 0.3);
  std::uniform_int_distribution<int> label(3, 5), count(2, 9);
  const int balls = count(rng);
  for (int s = 0; s < balls; ++s)
  {
    const double cx = pos(rng), cy = pos(rng), r = rad(rng), cz = n / 2 + dz(rng) * r;
    const std::int32_t l = label(rng);
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
        {
          const double ex = x + 0.5 - cx, ey = y + 0.5 - cy, ez = z + 0.5 - cz;
          if (ex * ex + ey * ey + ez * ez <= r * r)
            c.at(x, y, z) = l;
        }
  }
  return c;
}

// Slab 1 below z = n/2, slab 2 above, and a disc of 3 in the first layer of slab 2: the disc's
// lower rim (where 1, 2 and 3 meet) and the slab interface's outline on the image's sides (1, 2 and
// the outside) are closed edges with no vertex on them.
Case disc_between_slabs(int n)
{
  Case c = make_case("disc between slabs " + std::to_string(n) + "^3", n, n, n);
  const double r = 0.3 * n, m = 0.5 * n;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double dx = x + 0.5 - m, dy = y + 0.5 - m;
        c.at(x, y, z) = z < n / 2 ? 1 : (z == n / 2 && dx * dx + dy * dy <= r * r ? 3 : 2);
      }
  return c;
}

// A torus (axis z) of 3 centred on the interface of slab 1 (below) and slab 2 (above): its inner and
// outer rims on the interface are loops.
Case torus_across_slabs(int n)
{
  Case c = make_case("torus across slabs " + std::to_string(n) + "^3", n, n, n);
  const double R = 0.3 * n, r = 0.12 * n, m = 0.5 * n;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double dx = x + 0.5 - m, dy = y + 0.5 - m, dz = z - m;
        const double q = std::sqrt(dx * dx + dy * dy) - R;
        c.at(x, y, z) = q * q + dz * dz <= r * r ? 3 : (z < n / 2 ? 1 : 2);
      }
  return c;
}

// One ball inside a background: two regions meet everywhere, so there is no edge at all.
Case single_ball(int n)
{
  Case c = make_case("single ball " + std::to_string(n) + "^3", n, n, n);
  const double r = 0.35 * n, m = 0.5 * n;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double dx = x + 0.5 - m, dy = y + 0.5 - m, dz = z + 0.5 - m;
        if (dx * dx + dy * dy + dz * dz <= r * r)
          c.at(x, y, z) = 2;
      }
  return c;
}

// Voronoi cells of `seeds` random points (nearest voxel centre, ties to the lower seed).
Case voronoi(std::mt19937& rng, int n, int seeds)
{
  Case c = make_case("voronoi " + std::to_string(seeds) + " cells " + std::to_string(n) + "^3", n, n, n);
  std::uniform_real_distribution<double> pos(0, n);
  std::vector<double> s(std::size_t(seeds) * 3);
  for (auto& v : s)
    v = pos(rng);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        double best = 1e300;
        int arg = 0;
        for (int k = 0; k < seeds; ++k)
        {
          const double dx = x + 0.5 - s[3 * k], dy = y + 0.5 - s[3 * k + 1], dz = z + 0.5 - s[3 * k + 2];
          const double dd = dx * dx + dy * dy + dz * dz;
          if (dd < best)
          {
            best = dd;
            arg = k;
          }
        }
        c.at(x, y, z) = arg + 1;
      }
  return c;
}

Case noise(std::mt19937& rng, int n, int alphabet)
{
  Case c = make_case("noise " + std::to_string(alphabet) + " labels " + std::to_string(n) + "^3", n, n, n);
  std::uniform_int_distribution<int> label(0, alphabet - 1);
  for (auto& v : c.labels)
    v = label(rng);
  return c;
}

constexpr std::uint32_t kSeed = 20261215u;

// Every case the comparisons run on, made from fixed seeds (printed with each failure).
std::vector<Case> all_cases(int smallCount)
{
  std::vector<Case> cases;
  std::mt19937 rng(kSeed);
  for (int i = 0; i < smallCount; ++i)
    cases.push_back(random_small(rng, i));
  cases.push_back(make_case("one voxel", 1, 1, 1));
  cases.push_back(make_case("flat 1x7x5", 1, 7, 5));
  cases.push_back(make_case("flat 9x1x4", 9, 1, 4));
  cases.push_back(make_case("flat 6x3x1", 6, 3, 1));
  cases.push_back(make_case("line 1x1x11", 1, 1, 11));
  for (int i = 0; i < 4; ++i)
    cases.push_back(blobs(rng, 40, i));
  for (int i = 0; i < 6; ++i)
    cases.push_back(balls_on_slabs(rng, 40, i));
  cases.push_back(disc_between_slabs(24));
  cases.push_back(disc_between_slabs(33));
  cases.push_back(torus_across_slabs(40));
  cases.push_back(single_ball(30));
  cases.push_back(voronoi(rng, 64, 100));
  cases.push_back(noise(rng, 48, 4));
  cases.push_back(noise(rng, 31, 2));
  return cases;
}

// ---- the host model of the GPU's passes -----------------------------------------------------------
struct Model
{
  std::vector<std::uint8_t> matrix;
  std::uint64_t degreeTwoTests = 0, loopsClosed = 0;
  std::uint64_t chainPointels = 0; // pointels of degree 2 (on edges, no vertex bit from kernel 1)
};

// What Matrix.cu computes, sequentially: per pointel pointel_bits (the `two` pointels counted,
// not tested: none needs a vertex, see MinimalMap.NoDegreeTwoPointelNeedsAVertexOnAnyPattern;
// check_local_geometry below checks it again on every pointel of its images); then the loop pass: unite the ends of every edge linel with a non-vertex end,
// each root hooked under the one that comes first (vertices first, then the smaller index); every
// non-vertex pointel with edges that is its own root gets the vertex bit.
Model host_model(const std::vector<std::int32_t>& R, const int dims[3])
{
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const std::size_t PX = std::size_t(nx) + 1, PY = std::size_t(ny) + 1, PZ = std::size_t(nz) + 1;
  const std::size_t P = PX * PY * PZ;
  Model out;
  out.matrix.assign(P, 0);
  std::vector<std::uint32_t> parent(P);
  auto voxel = [&](int x, int y, int z) -> std::int32_t {
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz)
      return 0;
    return R[std::size_t(x) + std::size_t(nx) * (std::size_t(y) + std::size_t(ny) * z)];
  };
  for (int z = 0; z <= nz; ++z)
    for (int y = 0; y <= ny; ++y)
      for (int x = 0; x <= nx; ++x)
      {
        const std::size_t p = std::size_t(x) + PX * (std::size_t(y) + PY * z);
        const std::int32_t a = voxel(x, y, z), a0 = voxel(x - 1, y, z), b = voxel(x, y - 1, z),
                           b0 = voxel(x - 1, y - 1, z), c = voxel(x, y, z - 1), c0 = voxel(x - 1, y, z - 1),
                           d = voxel(x, y - 1, z - 1), d0 = voxel(x - 1, y - 1, z - 1);
        std::int32_t two = 0, degree = 0;
        const std::uint8_t bits = iv::pointel_bits(a, a0, b, b0, c, c0, d, d0, two, degree);
        out.degreeTwoTests += std::uint64_t(two); // counted, not tested (as Matrix.cu)
        out.chainPointels += degree == 2;
        out.matrix[p] = bits;
        parent[p] = std::uint32_t(p);
      }
  std::vector<std::uint8_t>& M = out.matrix;
  auto precedes = [&](std::uint32_t u, std::uint32_t v) {
    const bool vu = M[u] & voxx::kVertex, vv = M[v] & voxx::kVertex;
    return vu != vv ? vu : u < v;
  };
  auto find = [&](std::uint32_t u) {
    while (parent[u] != u)
    {
      parent[u] = parent[parent[u]];
      u = parent[u];
    }
    return u;
  };
  const std::size_t stride[3] = { 1, PX, PX * PY };
  for (std::size_t p = 0; p < P; ++p)
    for (int a = 0; a < 3; ++a)
      if (M[p] & (voxx::kEdgeX << a))
      {
        const std::size_t q = p + stride[a];
        if (!(M[p] & voxx::kVertex) || !(M[q] & voxx::kVertex))
        {
          std::uint32_t u = find(std::uint32_t(p)), v = find(std::uint32_t(q));
          if (u != v)
          {
            if (precedes(v, u))
              std::swap(u, v);
            parent[v] = u;
          }
        }
      }
  for (std::size_t p = 0; p < P; ++p)
    if ((M[p] & kEdges) && !(M[p] & voxx::kVertex) && find(std::uint32_t(p)) == p)
    {
      M[p] = std::uint8_t(M[p] | voxx::kVertex);
      ++out.loopsClosed;
    }
  return out;
}

// Geo on the CPU's matrix, counting every question about a linel or surfel that does not contain
// the pointel v (which Neighbourhood could not answer).
struct CheckingGeo
{
  const iv::Geo* g;
  int v[3];
  mutable int strays = 0;

  bool remaining(const int p[3], int a) const
  {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    if (p[b] != v[b] || p[c] != v[c] || (p[a] != v[a] && p[a] != v[a] - 1))
      ++strays;
    return g->remaining(p, a);
  }
  bool surfel_present(const int q[3], int nrm) const
  {
    const int u = (nrm + 1) % 3, w = (nrm + 2) % 3;
    if (q[nrm] != v[nrm] || (q[u] != v[u] && q[u] != v[u] - 1) || (q[w] != v[w] && q[w] != v[w] - 1))
      ++strays;
    return g->surfel_present(q, nrm);
  }
};

// For every pointel of the region image: pointel_bits against the CPU matrix's face and edge bits,
// and for the `two` pointels needs_vertex_local against needs_vertex on the matrix (asking nothing
// outside the pointel). Returns "" or the first disagreement.
std::string check_local_geometry(const std::vector<std::int32_t>& R, const int dims[3],
  const std::vector<std::uint8_t>& M, std::uint64_t* tests = nullptr)
{
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const iv::Geo g{ { nx, ny, nz }, { nx + 1, ny + 1, nz + 1 }, M.data() };
  auto voxel = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz)
      return std::int32_t(0);
    return R[std::size_t(x) + std::size_t(nx) * (std::size_t(y) + std::size_t(ny) * std::size_t(z))];
  };
  std::uint64_t count = 0;
  for (int z = 0; z <= nz; ++z)
    for (int y = 0; y <= ny; ++y)
      for (int x = 0; x <= nx; ++x)
      {
        const int v[3] = { x, y, z };
        const std::uint8_t m = M[g.pidx(v)];
        const std::int32_t a = voxel(x, y, z), a0 = voxel(x - 1, y, z), b = voxel(x, y - 1, z),
                           b0 = voxel(x - 1, y - 1, z), c = voxel(x, y, z - 1), c0 = voxel(x - 1, y, z - 1),
                           d = voxel(x, y - 1, z - 1), d0 = voxel(x - 1, y - 1, z - 1);
        std::int32_t two = 0, degree = 0;
        const std::uint8_t bits = iv::pointel_bits(a, a0, b, b0, c, c0, d, d0, two, degree);
        std::ostringstream where;
        where << "pointel (" << x << ", " << y << ", " << z << "): ";
        if ((bits & 0x3f) != (m & 0x3f))
          return where.str() + "pointel_bits gives face/edge bits " + std::to_string(bits & 0x3f) +
            ", the CPU matrix " + std::to_string(m & 0x3f);
        if ((bits & voxx::kVertex) && !(m & voxx::kVertex))
          return where.str() + "pointel_bits sets the vertex bit, the CPU matrix has none";
        int deg = 0;
        for (int k = 0; k < 3; ++k)
        {
          int w[3] = { x, y, z };
          w[k] -= 1;
          deg += g.remaining(v, k) + (w[k] >= 0 && g.remaining(w, k));
        }
        if (deg != degree)
          return where.str() + "degree " + std::to_string(degree) + ", the matrix's " + std::to_string(deg);
        if (!two)
          continue;
        ++count;
        const bool onMatrix = iv::needs_vertex(g, v);
        const bool local = iv::needs_vertex_local(a, a0, b, b0, c, c0, d, d0);
        const CheckingGeo checking{ &g, { x, y, z } };
        const bool checked = iv::needs_vertex(checking, v);
        if (local != onMatrix || checked != onMatrix)
          return where.str() + "needs_vertex on the matrix " + std::to_string(onMatrix) + ", local " +
            std::to_string(local);
        if (onMatrix)
          return where.str() + "a degree-2 pointel that needs a vertex: the matrix passes skip that test";
        if (checking.strays)
          return where.str() + "needs_vertex asked about " + std::to_string(checking.strays) +
            " linels or surfels that do not contain the pointel";
      }
  if (tests)
    *tests = count;
  return "";
}

// ---- tests without a GPU ------------------------------------------------------------------------
TEST(CudaMatrixArguments, Errors)
{
  vc::Context ctx; // never initialised: every error below comes before any CUDA call
  const int dims[3] = { 2, 3, 4 };
  std::vector<std::int32_t> regions(24, 1);
  std::vector<std::uint8_t> matrix(3 * 4 * 5);
  auto expect_error = [&](const vc::Status& s, const char* word, const char* what) {
    EXPECT_FALSE(s.ok) << what;
    EXPECT_NE(s.message.find("intervoxel_matrix"), std::string::npos) << what << ": " << s.message;
    EXPECT_NE(s.message.find(word), std::string::npos) << what << ": " << s.message;
  };
  vc::MatrixStats st;
  st.loopsClosed = 7;
  expect_error(ctx.intervoxel_matrix(nullptr, dims, matrix.data(), &st), "regions", "null regions");
  EXPECT_EQ(st.loopsClosed, 0u) << "stats are reset on failure too";
  expect_error(ctx.intervoxel_matrix(regions.data(), dims, nullptr), "matrix", "null matrix");
  expect_error(ctx.intervoxel_matrix(regions.data(), nullptr, matrix.data()), "dims", "null dims");
  for (const auto& bad : { std::vector<int>{ 0, 3, 4 }, std::vector<int>{ 2, -1, 4 }, std::vector<int>{ 2, 3, 0 } })
    expect_error(ctx.intervoxel_matrix(regions.data(), bad.data(), matrix.data()), "empty",
      ("dims " + std::to_string(bad[0]) + "x" + std::to_string(bad[1]) + "x" + std::to_string(bad[2])).c_str());
  // (nx+1)(ny+1)(nz+1) >= 2^32, as the CPU refuses it (no buffer of that size is touched).
  const int huge[3] = { 65535, 65535, 1 };
  expect_error(ctx.intervoxel_matrix(regions.data(), huge, matrix.data()), "too large", "2^32 pointels");
  const int huge2[3] = { 2000000000, 2000000000, 2000000000 };
  expect_error(ctx.intervoxel_matrix(regions.data(), huge2, matrix.data()), "too large", "2^93 pointels");
  const std::uint16_t* noLabels = nullptr;
  expect_error(ctx.intervoxel_matrix_of_labels(noLabels, dims, matrix.data()), "labels", "null labels");
  const std::vector<std::uint16_t> labels16(regions.begin(), regions.end());
  expect_error(ctx.intervoxel_matrix_of_labels(labels16.data(), huge, matrix.data()), "too large", "labels, 2^32 pointels");
  EXPECT_FALSE(ctx.initialized()) << "argument errors must not touch the device";
}

// Valid arguments without a GPU: a clear error, never an abort.
TEST(CudaMatrixArguments, NoDeviceIsAClearError)
{
  std::string reason;
  if (vc::device_count(&reason) > 0)
    GTEST_SKIP() << "a CUDA device is present";
  vc::Context ctx;
  const int dims[3] = { 2, 2, 2 };
  std::vector<std::int32_t> regions(8, 1);
  std::vector<std::uint8_t> matrix(27);
  const vc::Status s = ctx.intervoxel_matrix(regions.data(), dims, matrix.data());
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("device"), std::string::npos) << s.message;
}

// The exact vertex test on a pointel's eight voxels (what the GPU runs) against the CPU's on the
// whole matrix: every partition of the eight voxels around the centre pointel of a 2x2x2 image
// (its other 26 pointels lie on the image's boundary), with and without a class labelled 0 like
// the outside, then every pointel of every comparison case.
TEST(IntervoxelGeometry, LocalVertexTestMatchesTheMatrix)
{
  // Restricted growth strings: the 4140 partitions of 8 elements.
  std::vector<std::int32_t> rgs(8, 0);
  std::uint64_t partitions = 0, tests = 0;
  std::function<void(int, int)> rec = [&](int i, int maxLabel) {
    if (i == 8)
    {
      ++partitions;
      for (int offset = 0; offset < 2; ++offset)
      {
        Case c = make_case("partition", 2, 2, 2);
        for (int k = 0; k < 8; ++k)
          c.labels[std::size_t(k)] = rgs[std::size_t(k)] + offset; // offset 0: class 0 is "outside"
        const std::vector<std::uint8_t> M = cpu_matrix(c.labels, c.dims);
        std::uint64_t t = 0;
        const std::string e = check_local_geometry(c.labels, c.dims, M, &t);
        tests += t;
        ASSERT_EQ(e, "") << "partition " << ::testing::PrintToString(rgs) << " + " << offset;
      }
      return;
    }
    for (int l = 0; l <= maxLabel + 1; ++l)
    {
      rgs[std::size_t(i)] = l;
      rec(i + 1, std::max(maxLabel, l));
      if (::testing::Test::HasFatalFailure())
        return;
    }
  };
  rec(0, -1);
  EXPECT_EQ(partitions, 4140u);
  std::printf("[ partitions ] %llu partitions of the 2x2x2 voxels, %llu exact tests compared\n",
    static_cast<unsigned long long>(partitions), static_cast<unsigned long long>(tests));
  std::uint64_t total = 0;
  for (const Case& c : all_cases(300))
  {
    const std::vector<std::int32_t> R = regions_of(c);
    const std::vector<std::uint8_t> M = cpu_matrix(R, c.dims);
    std::uint64_t t = 0;
    ASSERT_EQ(check_local_geometry(R, c.dims, M, &t), "") << c.name << " (seed " << kSeed << ")";
    total += t;
  }
  std::printf("[ cases      ] %llu exact tests compared on the comparison cases\n",
    static_cast<unsigned long long>(total));
  EXPECT_GT(total, 1000u);
}

// The host model of the GPU's passes gives the CPU's matrix, and closes loops where expected.
TEST(IntervoxelGeometry, HostModelOfTheGpuPassMatchesTheCpu)
{
  std::uint64_t loops = 0;
  for (const Case& c : all_cases(300))
  {
    const std::vector<std::int32_t> R = regions_of(c);
    const std::vector<std::uint8_t> cpu = cpu_matrix(R, c.dims);
    const Model model = host_model(R, c.dims);
    ASSERT_EQ(first_difference(cpu, model.matrix, c.dims, "model"), "") << c.name << " (seed " << kSeed << ")";
    loops += model.loopsClosed;
  }
  std::printf("[ loops      ] %llu vertexless loops closed over the comparison cases\n",
    static_cast<unsigned long long>(loops));
  EXPECT_GT(loops, 10u);
  {
    const Case c = disc_between_slabs(24);
    const Model m = host_model(regions_of(c), c.dims);
    EXPECT_EQ(m.loopsClosed, 2u) << "the disc's lower rim and the slab interface's outline";
  }
  {
    const Case c = single_ball(30);
    const Model m = host_model(regions_of(c), c.dims);
    EXPECT_EQ(m.loopsClosed, 0u);
  }
}

// ---- tests on the GPU ----------------------------------------------------------------------------
// Runs the GPU on c and compares with the CPU and the host model (bytes and counters).
void compare_on_gpu(vc::Context& ctx, const Case& c, vc::MatrixStats* statsOut = nullptr)
{
  SCOPED_TRACE(c.name + " (seed " + std::to_string(kSeed) + ")");
  const std::vector<std::int32_t> R = regions_of(c);
  const std::vector<std::uint8_t> cpu = cpu_matrix(R, c.dims);
  std::vector<std::uint8_t> gpu(c.pointels(), 0xff);
  vc::MatrixStats st;
  const vc::Status s = ctx.intervoxel_matrix(R.data(), c.dims, gpu.data(), &st);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(first_difference(cpu, gpu, c.dims, "GPU"), "");
  const Model model = host_model(R, c.dims);
  EXPECT_EQ(st.degreeTwoTests, model.degreeTwoTests);
  EXPECT_EQ(st.loopsClosed, model.loopsClosed);
  EXPECT_EQ(st.chainPointels, model.chainPointels);
  EXPECT_GE(st.deviceBytes, c.voxels() * 4 + c.pointels());
  EXPECT_GE(st.kernelMilliseconds, 0.0);
  EXPECT_GE(st.kernelMilliseconds, st.bitsMilliseconds);
  if (statsOut)
    *statsOut = st;
}

TEST(CudaMatrix, RandomSmallVolumes)
{
  VOXX_REQUIRE_GPU();
  vc::Context ctx; // one context: its buffers grow once and are reused across sizes
  std::mt19937 rng(kSeed);
  for (int i = 0; i < 400; ++i)
  {
    compare_on_gpu(ctx, random_small(rng, i));
    if (HasFatalFailure())
      return;
  }
  compare_on_gpu(ctx, make_case("one voxel", 1, 1, 1));
  compare_on_gpu(ctx, make_case("flat 1x7x5", 1, 7, 5));
  compare_on_gpu(ctx, make_case("flat 9x1x4", 9, 1, 4));
  compare_on_gpu(ctx, make_case("flat 6x3x1", 6, 3, 1));
  compare_on_gpu(ctx, make_case("line 1x1x11", 1, 1, 11));
  compare_on_gpu(ctx, make_case("row 300x1x1", 300, 1, 1));
}

// The loop pass on the chain list and on the whole matrix give the same matrix: each case with
// the list off (capacity 0), one entry short of its chain pointels (the list overflows: whole
// matrix), exactly as many (the list), and the default.
TEST(CudaMatrix, LoopPassOnTheChainListAndOnTheWholeMatrix)
{
  VOXX_REQUIRE_GPU();
  vc::Context ctx;
  std::mt19937 rng(kSeed + 7);
  std::vector<Case> cases;
  cases.push_back(disc_between_slabs(24));
  cases.push_back(torus_across_slabs(40));
  cases.push_back(balls_on_slabs(rng, 40, 3));
  cases.push_back(voronoi(rng, 48, 60));
  cases.push_back(noise(rng, 24, 3));
  std::uint64_t listed = 0, walked = 0;
  for (const Case& c : cases)
  {
    SCOPED_TRACE(c.name);
    const Model model = host_model(regions_of(c), c.dims);
    ASSERT_GT(model.chainPointels, 0u) << "every case has chains";
    const std::size_t n = static_cast<std::size_t>(model.chainPointels);
    const std::pair<std::size_t, bool> runs[] = { { 0, false }, { n - 1, false }, { n, true },
      { vc::Context::AutoChainListCapacity, model.chainPointels <= c.pointels() / 16 } };
    for (const auto& run : runs)
    {
      SCOPED_TRACE("capacity " + std::to_string(run.first));
      ctx.set_matrix_chain_list_capacity(run.first);
      vc::MatrixStats st;
      compare_on_gpu(ctx, c, &st);
      if (HasFatalFailure())
        return;
      EXPECT_EQ(st.chainsListed, run.second);
      (st.chainsListed ? listed : walked) += 1;
    }
  }
  EXPECT_GE(listed, cases.size());
  EXPECT_GE(walked, 2 * cases.size());
  std::printf("[ chains     ] %llu runs on the list, %llu on the whole matrix\n",
    static_cast<unsigned long long>(listed), static_cast<unsigned long long>(walked));
}

TEST(CudaMatrix, Blobs)
{
  VOXX_REQUIRE_GPU();
  vc::Context ctx;
  std::mt19937 rng(kSeed + 1);
  for (int i = 0; i < 12; ++i)
  {
    compare_on_gpu(ctx, blobs(rng, 40, i));
    if (HasFatalFailure())
      return;
  }
}

TEST(CudaMatrix, VertexlessLoops)
{
  VOXX_REQUIRE_GPU();
  vc::Context ctx;
  vc::MatrixStats st;
  compare_on_gpu(ctx, disc_between_slabs(24), &st);
  EXPECT_EQ(st.loopsClosed, 2u) << "the disc's lower rim and the slab interface's outline";
  compare_on_gpu(ctx, disc_between_slabs(33), &st);
  EXPECT_GT(st.loopsClosed, 0u);
  compare_on_gpu(ctx, torus_across_slabs(40), &st);
  EXPECT_GT(st.loopsClosed, 0u);
  compare_on_gpu(ctx, single_ball(30), &st);
  EXPECT_EQ(st.loopsClosed, 0u);
  EXPECT_EQ(st.degreeTwoTests, 0u) << "no edges, so no exact test";
  std::mt19937 rng(kSeed + 3);
  std::uint64_t loops = 0;
  for (int i = 0; i < 12; ++i)
  {
    compare_on_gpu(ctx, balls_on_slabs(rng, 40, i), &st);
    loops += st.loopsClosed;
  }
  EXPECT_GT(loops, 0u);
}

TEST(CudaMatrix, VoronoiAndNoise)
{
  VOXX_REQUIRE_GPU();
  vc::Context ctx;
  std::mt19937 rng(kSeed + 2);
  vc::MatrixStats st;
  compare_on_gpu(ctx, voronoi(rng, 64, 100), &st);
  std::printf("[ voronoi    ] 64^3: %llu exact tests, %llu loops closed, kernels %.3f ms\n",
    static_cast<unsigned long long>(st.degreeTwoTests), static_cast<unsigned long long>(st.loopsClosed),
    st.kernelMilliseconds);
  compare_on_gpu(ctx, noise(rng, 48, 4), &st);
  std::printf("[ noise      ] 48^3: %llu exact tests, %llu loops closed, kernels %.3f ms\n",
    static_cast<unsigned long long>(st.degreeTwoTests), static_cast<unsigned long long>(st.loopsClosed),
    st.kernelMilliseconds);
  compare_on_gpu(ctx, noise(rng, 65, 2));
  // Odd sizes that end warps, row tiles and z slabs mid-way.
  compare_on_gpu(ctx, voronoi(rng, 37, 30));
  Case odd = make_case("voronoi-like 70x9x45", 70, 9, 45);
  std::uniform_int_distribution<int> label(0, 5);
  for (int z = 0; z < 45; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 70; ++x)
        odd.at(x, y, z) = (x / 7 + y / 3 + z / 5) % 4 + (label(rng) == 0 ? 4 : 0);
  compare_on_gpu(ctx, odd);
}

// The matrix straight from 8- and 16-bit labels (no region image): byte for byte the CPU's
// intervoxel_matrix_of_labels, with 0 and the type's largest value among the labels, on random
// volumes, blobs of a few labels and odd sizes.
TEST(CudaMatrix, FromLabelsMatchesTheCpu)
{
  VOXX_REQUIRE_GPU();
  vc::Context ctx;
  std::mt19937 rng(kSeed + 4);
  auto check = [&](const auto& labels, const int dims[3], const std::string& what) {
    std::vector<std::uint8_t> cpu;
    const voxx::MapStatus cs = voxx::intervoxel_matrix_of_labels(labels.data(), dims, cpu);
    ASSERT_TRUE(cs.ok) << cs.message;
    std::vector<std::uint8_t> gpu(cpu.size(), 0xff);
    vc::MatrixStats st;
    const vc::Status s = ctx.intervoxel_matrix_of_labels(labels.data(), dims, gpu.data(), &st);
    ASSERT_TRUE(s.ok) << what << ": " << s.message;
    ASSERT_EQ(first_difference(cpu, gpu, dims, "GPU from labels"), "") << what;
    EXPECT_GE(st.deviceBytes, labels.size() * sizeof(labels[0]) + cpu.size());
  };
  for (int i = 0; i < 200; ++i)
  {
    const int dims[3] = { 1 + int(rng() % 40), 1 + int(rng() % 30), 1 + int(rng() % 20) };
    const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
    const int kind = i % 3;
    std::vector<std::uint16_t> l16(n);
    std::vector<std::uint8_t> l8(n);
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x)
        {
          const std::size_t k = std::size_t(x) + std::size_t(dims[0]) * (std::size_t(y) + std::size_t(dims[1]) * z);
          const unsigned r = unsigned(rng());
          const unsigned v = kind == 0 ? r % 3 : (kind == 1 ? unsigned((x / 5 + y / 4 + z / 3) % 3) : (r % 9 == 0 ? 2u : 0u));
          l16[k] = v == 2 ? 65535 : std::uint16_t(v); // 0, 1 and the largest value
          l8[k] = v == 2 ? 255 : std::uint8_t(v);
        }
    check(l16, dims, "uint16 case " + std::to_string(i));
    check(l8, dims, "uint8 case " + std::to_string(i));
    if (HasFatalFailure())
      return;
  }
}

} // namespace
