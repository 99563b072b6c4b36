// Self-tests of the independent topology and segmentation oracle (TopologyOracle.h) that the
// combinatorial-map segmenter's tests compare against (issue 5): the named shapes against Betti
// numbers worked out by hand, hand-counted cells, the flood-and-count oracle against GF(2)
// homology ranks of the same cubical complex on random volumes, invariance under the 48 symmetries
// of the cube and under translation, the region partition on hand-made and random cases, and the
// metrics on hand-computed examples.
#include "TopologyOracle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using voxx_test::NamedShape;
using voxx_test::OracleTopology;

namespace
{

struct Vol
{
  int nx = 0, ny = 0, nz = 0;
  std::vector<std::uint8_t> m;
  std::uint8_t at(int x, int y, int z) const
  {
    return m[static_cast<std::size_t>(x + nx * (y + ny * z))];
  }
};

Vol random_mask(std::mt19937& rng, int nx, int ny, int nz, double density)
{
  Vol v{ nx, ny, nz, std::vector<std::uint8_t>(static_cast<std::size_t>(nx * ny * nz)) };
  std::bernoulli_distribution on(density);
  for (auto& b : v.m)
  {
    b = on(rng) ? 1 : 0;
  }
  return v;
}

// One of the 48 symmetries of the cube: new axis k is old axis perm[k], reversed if flip bit k.
Vol transform(const Vol& v, const std::array<int, 3>& perm, int flips)
{
  const int n[3] = { v.nx, v.ny, v.nz };
  Vol o;
  o.nx = n[perm[0]];
  o.ny = n[perm[1]];
  o.nz = n[perm[2]];
  o.m.assign(v.m.size(), 0);
  for (int z = 0; z < v.nz; ++z)
  {
    for (int y = 0; y < v.ny; ++y)
    {
      for (int x = 0; x < v.nx; ++x)
      {
        const int c[3] = { x, y, z };
        int d[3];
        for (std::size_t k = 0; k < 3; ++k)
        {
          const int a = perm[k];
          d[k] = ((flips >> k) & 1) ? n[a] - 1 - c[a] : c[a];
        }
        o.m[static_cast<std::size_t>(d[0] + o.nx * (d[1] + o.ny * d[2]))] = v.at(x, y, z);
      }
    }
  }
  return o;
}

Vol translate(const Vol& v, int ox, int oy, int oz, int extra)
{
  Vol o;
  o.nx = v.nx + ox + extra;
  o.ny = v.ny + oy + extra;
  o.nz = v.nz + oz + extra;
  o.m.assign(static_cast<std::size_t>(o.nx * o.ny * o.nz), 0);
  for (int z = 0; z < v.nz; ++z)
  {
    for (int y = 0; y < v.ny; ++y)
    {
      for (int x = 0; x < v.nx; ++x)
      {
        o.m[static_cast<std::size_t>((x + ox) + o.nx * ((y + oy) + o.ny * (z + oz)))] = v.at(x, y, z);
      }
    }
  }
  return o;
}

std::string describe(const OracleTopology& t)
{
  return "V " + std::to_string(t.voxels) + " E " + std::to_string(t.faceAdjacentPairs) + " F " +
    std::to_string(t.squares) + " C " + std::to_string(t.cubes) + " chi " + std::to_string(t.chi) +
    " b " + std::to_string(t.b0) + "," + std::to_string(t.b1) + "," + std::to_string(t.b2);
}

std::string describe(const Vol& v)
{
  std::string s = std::to_string(v.nx) + "x" + std::to_string(v.ny) + "x" + std::to_string(v.nz) + ":";
  for (auto b : v.m)
  {
    s += b ? '1' : '0';
  }
  return s;
}

const NamedShape& shape(const std::vector<NamedShape>& all, const std::string& name)
{
  for (const auto& s : all)
  {
    if (s.name == name)
    {
      return s;
    }
  }
  throw std::logic_error("no shape " + name);
}

void expect_analytic(const NamedShape& s, const OracleTopology& t)
{
  EXPECT_EQ(t.chi, s.chi) << s.name << ": " << describe(t);
  EXPECT_EQ(t.b0, s.b0) << s.name << ": " << describe(t);
  EXPECT_EQ(t.b1, s.b1) << s.name << ": " << describe(t);
  EXPECT_EQ(t.b2, s.b2) << s.name << ": " << describe(t);
  EXPECT_EQ(s.chi, s.b0 - s.b1 + s.b2) << s.name;
}

} // namespace

// ---------------------------------------------------------------------------------------------
// Topology oracle
// ---------------------------------------------------------------------------------------------

TEST(TopologyOracle, NamedShapesMatchHandBettiNumbers)
{
  const auto shapes = voxx_test::named_shapes();
  EXPECT_GE(shapes.size(), 20u);
  for (const auto& s : shapes)
  {
    ASSERT_EQ(s.mask.size(), static_cast<std::size_t>(s.nx * s.ny * s.nz)) << s.name;
    expect_analytic(s, voxx_test::oracle_topology(s.mask, s.nx, s.ny, s.nz));
  }
}

TEST(TopologyOracle, NamedShapesMatchGF2Homology)
{
  for (const auto& s : voxx_test::named_shapes())
  {
    long long b3 = -1;
    const auto h = voxx_test::oracle_homology_gf2(s.mask, s.nx, s.ny, s.nz, &b3);
    EXPECT_EQ(b3, 0) << s.name;
    expect_analytic(s, h);
    EXPECT_EQ(h, voxx_test::oracle_topology(s.mask, s.nx, s.ny, s.nz)) << s.name;
  }
}

TEST(TopologyOracle, HandCountedCells)
{
  const auto shapes = voxx_test::named_shapes();
  struct Want
  {
    const char* name;
    long long v, e, f, c;
  };
  const Want wants[] = {
    { "single voxel", 1, 0, 0, 0 },
    { "2x2x2 block", 8, 12, 6, 1 },
    { "2x2 plate", 4, 4, 1, 0 },
    // 5^3: edges 3*4*25, squares 3*16*5, cubes 4^3
    { "solid cube 5^3", 125, 300, 240, 64 },
    { "square ring 3x3 (solid torus)", 8, 8, 0, 0 },
    // 3^3 minus centre: 54 - 6 edges, 36 - 12 squares, no cube
    { "cube shell 3^3 (hollow)", 26, 48, 24, 0 },
    { "edge-adjacent voxel pair", 2, 0, 0, 0 },
    { "vertex-adjacent voxel pair", 2, 0, 0, 0 },
    { "diagonal diamond ring (edge contacts only)", 8, 0, 0, 0 },
    { "ring closed only through an edge contact", 7, 6, 0, 0 },
    { "path closed only through a vertex contact", 4, 3, 0, 0 },
    { "figure eight", 13, 14, 0, 0 },
    // shell minus a corner: one vertex, 3 edges, 3 squares fewer; minus an edge middle: 1, 4, 4
    { "shell leaking through a vertex", 25, 45, 21, 0 },
    { "shell leaking through an edge", 25, 44, 20, 0 },
  };
  for (const auto& w : wants)
  {
    const auto& s = shape(shapes, w.name);
    const auto t = voxx_test::oracle_topology(s.mask, s.nx, s.ny, s.nz);
    EXPECT_EQ(t.voxels, w.v) << w.name;
    EXPECT_EQ(t.faceAdjacentPairs, w.e) << w.name;
    EXPECT_EQ(t.squares, w.f) << w.name;
    EXPECT_EQ(t.cubes, w.c) << w.name;
    EXPECT_EQ(t.chi, w.v - w.e + w.f - w.c) << w.name;
  }
  // Voxel counts of the bigger boxes: 11*7*7 - 2 tunnels of 7 - 1; 7^3 - 3^3
  EXPECT_EQ(voxx_test::oracle_topology(shape(shapes, "two tunnels plus a cavity").mask, 13, 9, 9).voxels, 524);
  EXPECT_EQ(voxx_test::oracle_topology(shape(shapes, "cube shell 7^3, 2 thick (hollow)").mask, 9, 9, 9).voxels, 316);
}

TEST(TopologyOracle, LargeShapesMatchHandBettiNumbers)
{
  for (int n : { 32, 64 })
  {
    for (const auto& s : voxx_test::named_shapes_large(n))
    {
      ASSERT_EQ(s.nx, n);
      expect_analytic(s, voxx_test::oracle_topology(s.mask, s.nx, s.ny, s.nz));
    }
  }
  EXPECT_THROW(voxx_test::named_shapes_large(16), std::invalid_argument);
}

TEST(TopologyOracle, ShapesTouchingTheVolumeBorder)
{
  // Without a margin the outside of the volume is still background: a block filling the whole
  // volume is a ball; a shell filling it still has its cavity; a tunnel ending on the border is
  // a tunnel; a "cavity" on the border face is not enclosed.
  std::vector<std::uint8_t> full(27, 1);
  auto t = voxx_test::oracle_topology(full, 3, 3, 3);
  EXPECT_EQ(t.chi, 1);
  EXPECT_EQ(t.b2, 0);
  full[13] = 0; // centre
  t = voxx_test::oracle_topology(full, 3, 3, 3);
  EXPECT_EQ(t.b2, 1);
  EXPECT_EQ(t.chi, 2);
  full[13] = 1;
  full[4] = 0; // centre of the z = 0 face: touches the outside
  t = voxx_test::oracle_topology(full, 3, 3, 3);
  EXPECT_EQ(t.b2, 0);
  EXPECT_EQ(t.b1, 0);
  full[13] = 0;
  full[22] = 0; // a column through the middle, ends on two border faces
  t = voxx_test::oracle_topology(full, 3, 3, 3);
  EXPECT_EQ(t.b0, 1);
  EXPECT_EQ(t.b1, 1);
  EXPECT_EQ(t.b2, 0);
  EXPECT_EQ(t.chi, 0);
}

TEST(TopologyOracle, DegenerateInputs)
{
  EXPECT_EQ(voxx_test::oracle_topology({}, 0, 0, 0), OracleTopology{});
  EXPECT_EQ(voxx_test::oracle_topology({}, 0, 4, 4), OracleTopology{});
  EXPECT_EQ(voxx_test::oracle_topology(std::vector<std::uint8_t>(8, 0), 2, 2, 2), OracleTopology{});
  EXPECT_THROW(voxx_test::oracle_topology(std::vector<std::uint8_t>(7, 0), 2, 2, 2), std::invalid_argument);
  EXPECT_THROW(voxx_test::oracle_topology({}, -1, 0, 0), std::invalid_argument);
  // non-zero values other than 1 are object too
  const auto t = voxx_test::oracle_topology(std::vector<std::uint8_t>{ 0, 7, 255, 0 }, 4, 1, 1);
  EXPECT_EQ(t.voxels, 2);
  EXPECT_EQ(t.b0, 1);
}

TEST(TopologyOracle, RandomVolumesAgreeWithGF2Homology)
{
  std::mt19937 rng(20240505u);
  std::uniform_int_distribution<int> dim(1, 6);
  std::uniform_real_distribution<double> dens(0.15, 0.9);
  long long cavities = 0, tunnels = 0;
  for (int iter = 0; iter < 3000; ++iter)
  {
    const Vol v = random_mask(rng, dim(rng), dim(rng), dim(rng), dens(rng));
    const auto t = voxx_test::oracle_topology(v.m, v.nx, v.ny, v.nz);
    long long b3 = -1;
    const auto h = voxx_test::oracle_homology_gf2(v.m, v.nx, v.ny, v.nz, &b3);
    ASSERT_EQ(t, h) << describe(v) << "\n flood " << describe(t) << "\n GF(2) " << describe(h);
    ASSERT_EQ(b3, 0) << describe(v);
    ASSERT_GE(t.b1, 0) << describe(v);
    ASSERT_GE(t.b0, t.voxels > 0 ? 1 : 0) << describe(v);
    cavities += t.b2;
    tunnels += t.b1;
  }
  // full 6^3 volumes, the size the segmenter's tests use; dense ones for cavities (a background
  // voxel is only enclosed when its whole 26-neighbourhood is object or enclosed)
  std::uniform_real_distribution<double> dense(0.8, 0.97);
  for (int iter = 0; iter < 600; ++iter)
  {
    const Vol v = random_mask(rng, 6, 6, 6, iter % 2 ? dens(rng) : dense(rng));
    const auto t = voxx_test::oracle_topology(v.m, 6, 6, 6);
    ASSERT_EQ(t, voxx_test::oracle_homology_gf2(v.m, 6, 6, 6)) << describe(v);
    cavities += t.b2;
    tunnels += t.b1;
  }
  // the random set does exercise cavities and tunnels
  EXPECT_GT(cavities, 50);
  EXPECT_GT(tunnels, 500);
}

TEST(TopologyOracle, InvariantUnderCubeSymmetriesAndTranslation)
{
  std::mt19937 rng(77u);
  std::uniform_int_distribution<int> dim(2, 6);
  std::uniform_int_distribution<int> off(0, 3);
  std::uniform_real_distribution<double> dens(0.2, 0.85);
  std::array<int, 3> perm = { 0, 1, 2 };
  for (int iter = 0; iter < 150; ++iter)
  {
    const Vol v = random_mask(rng, dim(rng), dim(rng), dim(rng), dens(rng));
    const auto ref = voxx_test::oracle_topology(v.m, v.nx, v.ny, v.nz);
    std::sort(perm.begin(), perm.end());
    do
    {
      for (int flips = 0; flips < 8; ++flips)
      {
        const Vol w = transform(v, perm, flips);
        // every cell count is invariant too: the symmetries permute axes and planes
        ASSERT_EQ(voxx_test::oracle_topology(w.m, w.nx, w.ny, w.nz), ref)
          << describe(v) << " perm " << perm[0] << perm[1] << perm[2] << " flips " << flips;
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
    const Vol moved = translate(v, off(rng), off(rng), off(rng), off(rng));
    ASSERT_EQ(voxx_test::oracle_topology(moved.m, moved.nx, moved.ny, moved.nz), ref) << describe(v);
  }
}

TEST(TopologyOracle, RegionTopologyIsTheRegionMasksTopology)
{
  std::mt19937 rng(5u);
  std::uniform_int_distribution<int> dim(1, 7);
  for (int iter = 0; iter < 400; ++iter)
  {
    const int nx = dim(rng), ny = dim(rng), nz = dim(rng);
    std::uniform_int_distribution<int> lab(0, 1 + iter % 3);
    std::vector<std::int32_t> labels(static_cast<std::size_t>(nx * ny * nz));
    for (auto& l : labels)
    {
      l = lab(rng);
    }
    std::int32_t count = 0;
    const auto regions = voxx_test::oracle_regions(labels, nx, ny, nz, &count);
    long long total = 0;
    const std::vector<std::uint16_t> regions16(regions.begin(), regions.end());
    const auto all = voxx_test::oracle_all_region_topology(regions, nx, ny, nz);
    ASSERT_EQ(all.size(), static_cast<std::size_t>(count));
    const auto allLabels = voxx_test::oracle_all_region_topology(labels, nx, ny, nz);
    for (std::int32_t id = 1; id <= count; ++id)
    {
      std::vector<std::uint8_t> mask(regions.size());
      for (std::size_t i = 0; i < regions.size(); ++i)
      {
        mask[i] = regions[i] == id;
      }
      const auto whole = voxx_test::oracle_topology(mask, nx, ny, nz);
      const auto boxed = voxx_test::oracle_region_topology(regions, nx, ny, nz, id);
      ASSERT_EQ(boxed, whole) << "region " << id;
      ASSERT_EQ(voxx_test::oracle_region_topology(regions16, nx, ny, nz, id), whole);
      ASSERT_EQ(all.at(id), whole);
      ASSERT_EQ(whole.b0, 1) << "a region is one 6-connected component";
      total += whole.voxels;
    }
    ASSERT_EQ(total, static_cast<long long>(labels.size()));
    // per label value (not connected): the label's whole mask
    for (const auto& kv : allLabels)
    {
      std::vector<std::uint8_t> mask(labels.size());
      for (std::size_t i = 0; i < labels.size(); ++i)
      {
        mask[i] = labels[i] == kv.first;
      }
      ASSERT_EQ(kv.second, voxx_test::oracle_topology(mask, nx, ny, nz)) << "label " << kv.first;
    }
    EXPECT_EQ(voxx_test::oracle_region_topology(regions, nx, ny, nz, count + 1), OracleTopology{});
  }
}

TEST(TopologyOracle, RegionEnclosedByAnotherRegion)
{
  // label 1 a 3^3 shell around label 2 at the centre, inside label 0 all round: the shell's
  // region has a cavity (filled by the centre's region: other regions are complement), and so does
  // the 0-region, a one-voxel-thick 5^3 shell on the volume's border around the other two
  std::vector<std::int32_t> labels(5 * 5 * 5, 0);
  for (int z = 1; z <= 3; ++z)
    for (int y = 1; y <= 3; ++y)
      for (int x = 1; x <= 3; ++x)
        labels[static_cast<std::size_t>(x + 5 * (y + 5 * z))] = (x == 2 && y == 2 && z == 2) ? 2 : 1;
  std::int32_t count = 0;
  const auto regions = voxx_test::oracle_regions(labels, 5, 5, 5, &count);
  ASSERT_EQ(count, 3);
  EXPECT_EQ(regions[0], 1);                  // the surrounding 0s come first
  EXPECT_EQ(regions[1 + 5 * (1 + 5 * 1)], 2); // the shell
  EXPECT_EQ(regions[2 + 5 * (2 + 5 * 2)], 3); // the centre
  const auto outer = voxx_test::oracle_region_topology(regions, 5, 5, 5, 1);
  EXPECT_EQ(outer.b0, 1);
  EXPECT_EQ(outer.b1, 0);
  EXPECT_EQ(outer.b2, 1); // it touches the border, yet encloses regions 2 and 3
  EXPECT_EQ(outer.chi, 2);
  const auto shell = voxx_test::oracle_region_topology(regions, 5, 5, 5, 2);
  EXPECT_EQ(shell.b2, 1);
  EXPECT_EQ(shell.chi, 2);
  const auto centre = voxx_test::oracle_region_topology(regions, 5, 5, 5, 3);
  EXPECT_EQ(centre.chi, 1);
  EXPECT_EQ(centre.voxels, 1);
}

// ---------------------------------------------------------------------------------------------
// Region partition oracle
// ---------------------------------------------------------------------------------------------

TEST(OracleRegions, HandMadeCases)
{
  std::int32_t count = -1;
  // a row: 5 5 3 5 -> 1 1 2 3
  EXPECT_EQ(voxx_test::oracle_regions({ 5, 5, 3, 5 }, 4, 1, 1, &count),
    (std::vector<std::int32_t>{ 1, 1, 2, 3 }));
  EXPECT_EQ(count, 3);
  // same label touching only along an edge (2x2 diagonal): two regions, the 0s also two
  EXPECT_EQ(voxx_test::oracle_regions({ 4, 0, 0, 4 }, 2, 2, 1, &count),
    (std::vector<std::int32_t>{ 1, 2, 3, 4 }));
  EXPECT_EQ(count, 4);
  // only at a vertex (2x2x2): 4 at (0,0,0) and (1,1,1), 9 elsewhere, 9 is face-connected
  EXPECT_EQ(voxx_test::oracle_regions({ 4, 9, 9, 9, 9, 9, 9, 4 }, 2, 2, 2, &count),
    (std::vector<std::int32_t>{ 1, 2, 2, 2, 2, 2, 2, 3 }));
  EXPECT_EQ(count, 3);
  // across a face: one region
  EXPECT_EQ(voxx_test::oracle_regions({ 4, 4 }, 1, 1, 2, &count), (std::vector<std::int32_t>{ 1, 1 }));
  EXPECT_EQ(count, 1);
  // a U: the two arms join on the second row; numbering by first appearance in the scan
  EXPECT_EQ(voxx_test::oracle_regions({ 7, 0, 7, 7, 7, 7 }, 3, 2, 1, &count),
    (std::vector<std::int32_t>{ 1, 2, 1, 1, 1, 1 }));
  EXPECT_EQ(count, 2);
  // the same U in the xz plane (joined through z)
  EXPECT_EQ(voxx_test::oracle_regions({ 7, 0, 7, 7, 7, 7 }, 3, 1, 2, &count),
    (std::vector<std::int32_t>{ 1, 2, 1, 1, 1, 1 }));
  // index = x + nx*(y + ny*z): 2x2x2 with label = z; ids follow z
  EXPECT_EQ(voxx_test::oracle_regions({ 0, 0, 0, 0, 1, 1, 1, 1 }, 2, 2, 2, &count),
    (std::vector<std::int32_t>{ 1, 1, 1, 1, 2, 2, 2, 2 }));
  EXPECT_EQ(count, 2);
  // two blobs of one label whose only contacts are edges, and an S that is one region
  //   y=2: 1 1 0 0
  //   y=1: 0 0 1 1      the two 1-blobs meet at (1,2)-(2,1): an edge -> 2 regions
  //   y=0: 0 0 0 0
  const std::vector<std::int32_t> s = { 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 0, 0 };
  const auto rs = voxx_test::oracle_regions(s, 4, 3, 1, &count);
  EXPECT_EQ(rs, (std::vector<std::int32_t>{ 1, 1, 1, 1, 1, 1, 2, 2, 3, 3, 4, 4 }));
  EXPECT_EQ(count, 4);
  // background 0 is a label like any other: all zero is one region
  EXPECT_EQ(voxx_test::oracle_regions(std::vector<std::int32_t>(8, 0), 2, 2, 2, &count),
    std::vector<std::int32_t>(8, 1));
  EXPECT_EQ(count, 1);
  // count is optional
  EXPECT_EQ(voxx_test::oracle_regions({ 1, 2 }, 2, 1, 1).back(), 2);
}

TEST(OracleRegions, EmptyAndBadSizes)
{
  std::int32_t count = -1;
  EXPECT_TRUE(voxx_test::oracle_regions(std::vector<std::int32_t>{}, 0, 5, 5, &count).empty());
  EXPECT_EQ(count, 0);
  EXPECT_THROW(voxx_test::oracle_regions(std::vector<std::int32_t>(5), 2, 2, 1, &count), std::invalid_argument);
  EXPECT_THROW(voxx_test::oracle_regions(std::vector<std::uint8_t>(4), 2, 2, 2, &count), std::invalid_argument);
}

TEST(OracleRegions, RandomVolumesSatisfyTheDefinition)
{
  // The partition is fixed by: (a) face neighbours share a region iff they share a label,
  // (b) each region is 6-connected, (c) ids 1..N first appear in increasing order in the scan.
  std::mt19937 rng(99u);
  std::uniform_int_distribution<int> dim(1, 9);
  for (int iter = 0; iter < 500; ++iter)
  {
    const int nx = dim(rng), ny = dim(rng), nz = dim(rng);
    const std::size_t n = static_cast<std::size_t>(nx * ny * nz);
    std::uniform_int_distribution<int> lab(0, 1 + iter % 4);
    std::vector<std::int32_t> labels(n);
    for (auto& l : labels)
    {
      l = lab(rng) * 1000 - 1500; // negative labels too
    }
    std::int32_t count = 0;
    const auto r = voxx_test::oracle_regions(labels, nx, ny, nz, &count);
    ASSERT_EQ(r.size(), n);
    // (a)
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x)
        {
          const std::size_t i = static_cast<std::size_t>(x + nx * (y + ny * z));
          const std::size_t nb[3] = { i + 1, i + static_cast<std::size_t>(nx),
            i + static_cast<std::size_t>(nx * ny) };
          const bool ok[3] = { x + 1 < nx, y + 1 < ny, z + 1 < nz };
          for (int k = 0; k < 3; ++k)
          {
            if (ok[k])
            {
              ASSERT_EQ(labels[i] == labels[nb[k]], r[i] == r[nb[k]]);
            }
          }
        }
    // (c) and sizes
    std::int32_t seen = 0;
    std::vector<long long> size(static_cast<std::size_t>(count) + 1, 0);
    for (std::size_t i = 0; i < n; ++i)
    {
      ASSERT_GE(r[i], 1);
      ASSERT_LE(r[i], seen + 1);
      seen = std::max(seen, r[i]);
      ++size[static_cast<std::size_t>(r[i])];
    }
    ASSERT_EQ(seen, count);
    // (b): a depth-first walk inside each id from its first voxel reaches all of it
    std::vector<char> done(n, 0);
    for (std::size_t s0 = 0; s0 < n; ++s0)
    {
      if (done[s0])
      {
        continue;
      }
      long long reached = 0;
      std::vector<std::size_t> stack{ s0 };
      done[s0] = 1;
      while (!stack.empty())
      {
        const std::size_t i = stack.back();
        stack.pop_back();
        ++reached;
        const int x = static_cast<int>(i % static_cast<std::size_t>(nx));
        const int y = static_cast<int>((i / static_cast<std::size_t>(nx)) % static_cast<std::size_t>(ny));
        const int z = static_cast<int>(i / static_cast<std::size_t>(nx * ny));
        const int d[6][3] = { { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 }, { 0, -1, 0 }, { 0, 0, 1 }, { 0, 0, -1 } };
        for (const auto& e : d)
        {
          const int a = x + e[0], b = y + e[1], c = z + e[2];
          if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz)
            continue;
          const std::size_t j = static_cast<std::size_t>(a + nx * (b + ny * c));
          if (!done[j] && r[j] == r[s0])
          {
            done[j] = 1;
            stack.push_back(j);
          }
        }
      }
      ASSERT_EQ(reached, size[static_cast<std::size_t>(r[s0])]);
    }
    // other label types give the same partition
    const std::vector<std::int64_t> l64(labels.begin(), labels.end());
    std::vector<std::uint16_t> l16(n);
    for (std::size_t i = 0; i < n; ++i)
      l16[i] = static_cast<std::uint16_t>(labels[i] + 2000);
    std::int32_t c64 = 0, c16 = 0;
    ASSERT_EQ(voxx_test::oracle_regions(l64, nx, ny, nz, &c64), r);
    ASSERT_EQ(voxx_test::oracle_regions(l16, nx, ny, nz, &c16), r);
    ASSERT_EQ(c64, count);
    ASSERT_EQ(c16, count);
  }
}

// ---------------------------------------------------------------------------------------------
// Metrics
// ---------------------------------------------------------------------------------------------

TEST(OracleMetrics, IdenticalAndRelabelled)
{
  std::mt19937 rng(3u);
  std::uniform_int_distribution<int> lab(0, 6);
  std::vector<std::int32_t> a(500);
  for (auto& v : a)
    v = lab(rng);
  EXPECT_DOUBLE_EQ(voxx_test::adjusted_rand_index(a, a), 1.0);
  EXPECT_NEAR(voxx_test::variation_of_information(a, a), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(voxx_test::dice_foreground(a, a), 1.0);
  // a permutation of the label values (0 kept as 0) is the same partition
  const int perm[7] = { 0, 40, 3, 12, 5, 1, 2 };
  std::vector<std::uint16_t> b(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    b[i] = static_cast<std::uint16_t>(perm[a[i]]);
  EXPECT_NEAR(voxx_test::adjusted_rand_index(a, b), 1.0, 1e-12);
  EXPECT_NEAR(voxx_test::variation_of_information(a, b), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(voxx_test::dice_foreground(a, b), 1.0);
  const auto m = voxx_test::match_objects(a, b);
  EXPECT_EQ(m.truthObjects, 6);
  EXPECT_EQ(m.foundObjects, 6);
  EXPECT_EQ(m.matched, 6);
  EXPECT_DOUBLE_EQ(m.meanDice, 1.0);
  EXPECT_DOUBLE_EQ(m.countError, 0.0);
}

TEST(OracleMetrics, HandComputedContingencies)
{
  // contingency [[2,1],[0,3]]: sum C(nij,2) = 4, rows 3,3 -> 6, columns 2,4 -> 7, C(6,2) = 15;
  // expected 42/15 = 2.8, max 6.5: ARI = 1.2/3.7 = 12/37.
  // H(B|A) = 1/2 (ln 3 - 2/3 ln 2), H(A|B) = 2/3 (2 ln 2 - 3/4 ln 3): VI = ln 2.
  const std::vector<std::int32_t> a = { 1, 1, 1, 2, 2, 2 };
  const std::vector<std::int32_t> b = { 1, 1, 2, 2, 2, 2 };
  EXPECT_NEAR(voxx_test::adjusted_rand_index(a, b), 12.0 / 37.0, 1e-14);
  EXPECT_NEAR(voxx_test::adjusted_rand_index(b, a), 12.0 / 37.0, 1e-14);
  EXPECT_NEAR(voxx_test::variation_of_information(a, b), std::log(2.0), 1e-14);
  EXPECT_NEAR(voxx_test::variation_of_information(b, a), std::log(2.0), 1e-14);
  // [[1,1],[1,1]]: index 0, expected 2*2/6, max 2: ARI = -0.5; VI = 2 ln 4 - 2 ln 2 = 2 ln 2
  const std::vector<std::int32_t> c = { 1, 1, 2, 2 };
  const std::vector<std::int32_t> d = { 1, 2, 1, 2 };
  EXPECT_NEAR(voxx_test::adjusted_rand_index(c, d), -0.5, 1e-14);
  EXPECT_NEAR(voxx_test::variation_of_information(c, d), 2.0 * std::log(2.0), 1e-14);
  // scikit-learn's documented example: ARI([0,0,1,1], [0,0,1,2]) = 4/7
  EXPECT_NEAR(voxx_test::adjusted_rand_index(std::vector<int>{ 0, 0, 1, 1 }, std::vector<int>{ 0, 0, 1, 2 }),
    4.0 / 7.0, 1e-14);
  // degenerate: both one cluster, both all singletons -> 1; one cluster against singletons -> 0
  EXPECT_DOUBLE_EQ(voxx_test::adjusted_rand_index(std::vector<int>(5, 3), std::vector<int>(5, 8)), 1.0);
  const std::vector<int> singles = { 0, 1, 2, 3, 4 };
  EXPECT_DOUBLE_EQ(voxx_test::adjusted_rand_index(singles, std::vector<int>{ 9, 8, 7, 6, 5 }), 1.0);
  EXPECT_DOUBLE_EQ(voxx_test::adjusted_rand_index(singles, std::vector<int>(5, 1)), 0.0);
  // VI of one cluster against 5 singletons: H = ln 5
  EXPECT_NEAR(voxx_test::variation_of_information(singles, std::vector<int>(5, 1)), std::log(5.0), 1e-14);
  // empty and single voxel
  EXPECT_DOUBLE_EQ(voxx_test::adjusted_rand_index(std::vector<int>{}, std::vector<int>{}), 1.0);
  EXPECT_DOUBLE_EQ(voxx_test::adjusted_rand_index(std::vector<int>{ 1 }, std::vector<int>{ 2 }), 1.0);
  EXPECT_DOUBLE_EQ(voxx_test::variation_of_information(std::vector<int>{}, std::vector<int>{}), 0.0);
  EXPECT_THROW(voxx_test::adjusted_rand_index(std::vector<int>(3), std::vector<int>(4)), std::invalid_argument);
  EXPECT_THROW(voxx_test::variation_of_information(std::vector<int>(3), std::vector<int>(4)), std::invalid_argument);
  EXPECT_THROW(voxx_test::dice_foreground(std::vector<int>(3), std::vector<int>(4)), std::invalid_argument);
  EXPECT_THROW(voxx_test::match_objects(std::vector<int>(3), std::vector<int>(4)), std::invalid_argument);
}

TEST(OracleMetrics, ShufflingVoxelsChangesNothing)
{
  std::mt19937 rng(11u);
  std::uniform_int_distribution<int> la(0, 4), lb(0, 7);
  std::vector<int> a(3000), b(3000);
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    a[i] = la(rng);
    b[i] = (i % 3 == 0) ? lb(rng) : a[i] * 2; // correlated
  }
  const double ari = voxx_test::adjusted_rand_index(a, b);
  const double vi = voxx_test::variation_of_information(a, b);
  EXPECT_GT(ari, 0.3);
  EXPECT_LT(ari, 1.0);
  std::vector<std::size_t> order(a.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<int> sa(a.size()), sb(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    sa[i] = a[order[i]];
    sb[i] = b[order[i]];
  }
  EXPECT_NEAR(voxx_test::adjusted_rand_index(sa, sb), ari, 1e-12);
  EXPECT_NEAR(voxx_test::variation_of_information(sa, sb), vi, 1e-12);
  EXPECT_NEAR(voxx_test::variation_of_information(b, a), vi, 1e-12);
  EXPECT_NEAR(voxx_test::adjusted_rand_index(b, a), ari, 1e-12);
}

TEST(OracleMetrics, DiceForeground)
{
  // foregrounds {1,2,3} and {2,3,4}: 2*2/6
  EXPECT_NEAR(voxx_test::dice_foreground(std::vector<int>{ 0, 1, 1, 2, 0, 0 },
                std::vector<int>{ 0, 0, 3, 3, 3, 0 }),
    2.0 / 3.0, 1e-15);
  EXPECT_DOUBLE_EQ(voxx_test::dice_foreground(std::vector<int>(4, 0), std::vector<int>(4, 0)), 1.0);
  EXPECT_DOUBLE_EQ(voxx_test::dice_foreground(std::vector<int>(4, 0), std::vector<int>(4, 5)), 0.0);
  // label values do not matter, only != 0
  EXPECT_DOUBLE_EQ(voxx_test::dice_foreground(std::vector<int>{ 1, 2, 0 }, std::vector<std::uint8_t>{ 9, 9, 0 }), 1.0);
}

TEST(OracleMetrics, ObjectMatching)
{
  // truth 1 = voxels 0..3, truth 2 = 4..7; found 7 = truth 1 exactly, found 8 = voxels 4,5 (half
  // of truth 2: Dice 4/6), found 9 = voxel 9 (spurious). 2 of 2 matched, meanDice (1 + 2/3)/2,
  // count error |3 - 2|/2.
  {
    const std::vector<int> t = { 1, 1, 1, 1, 2, 2, 2, 2, 0, 0 };
    const std::vector<int> f = { 7, 7, 7, 7, 8, 8, 0, 0, 0, 9 };
    const auto m = voxx_test::match_objects(t, f);
    EXPECT_EQ(m.truthObjects, 2);
    EXPECT_EQ(m.foundObjects, 3);
    EXPECT_EQ(m.matched, 2);
    EXPECT_NEAR(m.meanDice, 5.0 / 6.0, 1e-15);
    EXPECT_DOUBLE_EQ(m.countError, 0.5);
  }
  // a split: truth of 10 voxels found as two halves (Dice 2/3 each, equal overlaps): one
  // matched (the smaller found label), count error 1
  {
    const std::vector<int> t(10, 4);
    const std::vector<int> f = { 6, 6, 6, 6, 6, 5, 5, 5, 5, 5 };
    const auto m = voxx_test::match_objects(t, f);
    EXPECT_EQ(m.truthObjects, 1);
    EXPECT_EQ(m.foundObjects, 2);
    EXPECT_EQ(m.matched, 1);
    EXPECT_NEAR(m.meanDice, 2.0 / 3.0, 1e-15);
    EXPECT_DOUBLE_EQ(m.countError, 1.0);
  }
  // a merge: two truths of 5 found as one object of 10: both Dice 2/3 with the same found object;
  // one-to-one, so one matched: meanDice (2/3)/2
  {
    const std::vector<int> t = { 1, 1, 1, 1, 1, 2, 2, 2, 2, 2 };
    const std::vector<int> f(10, 3);
    const auto m = voxx_test::match_objects(t, f);
    EXPECT_EQ(m.matched, 1);
    EXPECT_NEAR(m.meanDice, 1.0 / 3.0, 1e-15);
    EXPECT_DOUBLE_EQ(m.countError, 0.5);
  }
  // the Dice >= 0.5 threshold, exactly: truth of 6 with a found object of 2 inside it: 4/8 = 0.5
  // matched; a found object of 3 overlapping 2: 4/9 not matched
  {
    const std::vector<int> t = { 1, 1, 1, 1, 1, 1, 0, 0, 0, 0 };
    const auto at = voxx_test::match_objects(t, std::vector<int>{ 2, 2, 0, 0, 0, 0, 0, 0, 0, 0 });
    EXPECT_EQ(at.matched, 1);
    EXPECT_NEAR(at.meanDice, 0.5, 1e-15);
    const auto below = voxx_test::match_objects(t, std::vector<int>{ 2, 2, 0, 0, 0, 0, 2, 0, 0, 0 });
    EXPECT_EQ(below.matched, 0);
    EXPECT_DOUBLE_EQ(below.meanDice, 0.0);
  }
  // the largest-overlap rule: truth 1 (6 voxels) overlaps found 2 by 4 (found 2 is huge: Dice
  // 8/30) and found 3 by 2 (found 3 of 2 voxels: Dice 4/8). Matched to found 2, whose Dice is
  // below 0.5: unmatched, though found 3 alone would have passed.
  {
    std::vector<int> t(26, 0), f(26, 2);
    for (int i = 0; i < 6; ++i)
      t[static_cast<std::size_t>(i)] = 1;
    f[4] = f[5] = 3;
    const auto m = voxx_test::match_objects(t, f);
    EXPECT_EQ(m.truthObjects, 1);
    EXPECT_EQ(m.foundObjects, 2);
    EXPECT_EQ(m.matched, 0);
  }
  // no truth objects
  {
    const auto none = voxx_test::match_objects(std::vector<int>(4, 0), std::vector<int>(4, 0));
    EXPECT_EQ(none.truthObjects, 0);
    EXPECT_DOUBLE_EQ(none.meanDice, 1.0);
    EXPECT_DOUBLE_EQ(none.countError, 0.0);
    const auto spurious = voxx_test::match_objects(std::vector<int>(4, 0), std::vector<int>{ 0, 1, 0, 0 });
    EXPECT_DOUBLE_EQ(spurious.meanDice, 0.0);
    EXPECT_TRUE(std::isinf(spurious.countError));
  }
}
