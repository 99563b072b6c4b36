// The combinatorial-map core (Filters/Core/CMap) against independent references: the brute-force
// topology oracle (TopologyOracle.h, written separately: BFS components, direct cell counts,
// GF(2) homology), dart counts worked out by hand, and the map's own invariants after every
// build on thousands of random volumes.
#include "CMap/DirectionCode.h"
#include "CMap/IntervoxelGeometry.h"
#include "CMap/MinimalMap.h"
#include "CMap/RegionMerging.h"
#include "Convolution/Convolution.h"
#include "Phantom/NucleiPhantom.h"
#include "TopologyOracle.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <limits>
#include <random>
#include <set>
#include <iostream>
#include <functional>

using namespace voxx;

namespace
{

struct Built
{
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  std::vector<std::uint8_t> matrix;
  MinimalMap map;
  MapStatus status;
};

template <class T>
void build(const std::vector<T>& labels, int nx, int ny, int nz, Built& b, MapOptions o = {})
{
  const int dims[3] = { nx, ny, nz };
  b.status = label_regions(labels.data(), dims, b.regions, b.count, o);
  if (!b.status.ok)
    return;
  b.status = compute_intervoxel_matrix(b.regions.data(), dims, b.matrix, o);
  if (!b.status.ok)
    return;
  b.status = b.map.build(b.regions.data(), b.count, dims, b.matrix, o);
}

std::vector<int> random_labels(std::mt19937& rng, int n, int labels)
{
  std::vector<int> v(static_cast<std::size_t>(n));
  for (auto& x : v)
    x = int(rng() % unsigned(labels));
  return v;
}

} // namespace

// Dart and cell counts of small scenes, worked out by hand.
TEST(MinimalMap, HandCountedScenes)
{
  {
    // One voxel: one face (a sphere) against the infinite region, which needs one fictive edge
    // (two vertices); two sides x two darts.
    Built b;
    build(std::vector<int>{ 7 }, 1, 1, 1, b);
    ASSERT_TRUE(b.status.ok) << b.status.message;
    EXPECT_EQ(b.map.map().is_valid(), "");
    EXPECT_EQ(b.map.map().number_of_darts(), 4u);
    EXPECT_EQ(b.map.map().count_cells(0), 2u);
    EXPECT_EQ(b.map.map().count_cells(1), 1u);
    EXPECT_EQ(b.map.map().count_cells(2), 1u);
    EXPECT_EQ(b.map.map().count_cells(3), 2u);
    EXPECT_EQ(b.map.counts().level0, 24u);
    EXPECT_EQ(b.map.counts().level1, 48u); // 6 surfels
  }
  {
    // Two voxels of different labels: three faces (1|out, 2|out, 1|2), one loop edge of degree
    // 3 around the shared square with one vertex: 6 darts.
    Built b;
    build(std::vector<int>{ 1, 2 }, 2, 1, 1, b);
    ASSERT_TRUE(b.status.ok);
    EXPECT_EQ(b.map.map().is_valid(), "");
    EXPECT_EQ(b.map.map().number_of_darts(), 6u);
    EXPECT_EQ(b.map.map().count_cells(0), 1u);
    EXPECT_EQ(b.map.map().count_cells(1), 1u);
    EXPECT_EQ(b.map.map().count_cells(2), 3u);
    EXPECT_EQ(b.map.counts().fictiveLinels, 0u);
  }
  {
    // Two voxels of one label: the same as one region of any shape without handles: 4 darts.
    Built b;
    build(std::vector<int>{ 3, 3 }, 2, 1, 1, b);
    ASSERT_TRUE(b.status.ok);
    EXPECT_EQ(b.map.map().number_of_darts(), 4u);
    EXPECT_EQ(b.map.counts().level1, 80u); // 10 surfels
  }
  {
    // A 3x3x3 block with a different centre voxel: two spheres (outer, cavity), each a face
    // with one fictive edge: 8 darts; the centre's parent is the block.
    std::vector<int> l(27, 1);
    l[13] = 2;
    Built b;
    build(l, 3, 3, 3, b);
    ASSERT_TRUE(b.status.ok);
    EXPECT_EQ(b.map.map().number_of_darts(), 8u);
    const auto t = b.map.region_topology();
    EXPECT_EQ(t[1].betti2, 1);
    EXPECT_EQ(t[2].parent, 1);
    EXPECT_EQ(t[1].parent, 0);
    EXPECT_EQ(t[1].volumes, 2);
  }
}

// Thousands of random volumes: invariants, partition, matrix round trip, topology vs oracle.
TEST(MinimalMap, RandomVolumesAgainstOracle)
{
  std::mt19937 rng(20261214);
  int cavities = 0, tunnels = 0;
  for (int trial = 0; trial < 3000; ++trial)
  {
    const int nx = 1 + int(rng() % 6), ny = 1 + int(rng() % 6), nz = 1 + int(rng() % 6);
    const int L = 1 + int(rng() % 4);
    auto labels = random_labels(rng, nx * ny * nz, L);
    if (trial % 2)
      // Dense scenes (mostly label 1) make cavities, which uniform noise almost never does.
      for (auto& v : labels)
        v = (rng() % 100) < 85 ? 1 : int(rng() % 3);
    Built b;
    build(labels, nx, ny, nz, b);
    ASSERT_TRUE(b.status.ok) << b.status.message;
    SCOPED_TRACE("trial " + std::to_string(trial));
    // Partition = the oracle's BFS components, numbered the same way.
    std::int32_t oracleCount = 0;
    ASSERT_EQ(b.regions, voxx_test::oracle_regions(labels, nx, ny, nz, &oracleCount));
    ASSERT_EQ(b.count, oracleCount);
    ASSERT_EQ(b.map.map().is_valid(), "");
    // Every face of the map is one face of the partition seen from two sides (a disc each).
    ASSERT_EQ(b.map.map().count_cells(2), b.map.faces().size());
    // Matrix -> labels gives the partition back.
    std::vector<std::int32_t> back;
    std::int32_t backCount = 0;
    const int dims[3] = { nx, ny, nz };
    ASSERT_TRUE(regions_from_matrix(b.matrix, dims, back, backCount).ok);
    ASSERT_EQ(back, b.regions);
    // Per-region topology.
    const auto topo = b.map.region_topology();
    const auto oracle = voxx_test::oracle_all_region_topology(b.regions, nx, ny, nz);
    for (const auto& [r, o] : oracle)
    {
      const RegionTopology& t = topo[std::size_t(r)];
      ASSERT_EQ(t.voxels, o.voxels) << "region " << r;
      ASSERT_EQ(t.euler, o.chi) << "region " << r;
      ASSERT_EQ(t.betti0, o.b0) << "region " << r;
      ASSERT_EQ(t.betti1, o.b1) << "region " << r;
      ASSERT_EQ(t.betti2, o.b2) << "region " << r;
      cavities += int(o.b2 > 0);
      tunnels += int(o.b1 > 0);
    }
  }
  // The random set must actually exercise cavities and tunnels.
  EXPECT_GT(cavities, 20);
  EXPECT_GT(tunnels, 100);
}

namespace
{

// Every dart and face of two maps the same (the same build from two sources).
std::string same_maps(const MinimalMap& a, const MinimalMap& b)
{
  const CombinatorialMap3& x = a.map();
  const CombinatorialMap3& y = b.map();
  if (x.capacity() != y.capacity())
    return "dart counts " + std::to_string(x.capacity()) + " and " + std::to_string(y.capacity());
  for (Dart d = 0; d < x.capacity(); ++d)
    if (x.beta1(d) != y.beta1(d) || x.beta2(d) != y.beta2(d) || x.beta3(d) != y.beta3(d) ||
      x.vertex(d) != y.vertex(d) || x.region(d) != y.region(d) || x.face(d) != y.face(d))
      return "dart " + std::to_string(d) + " differs";
  if (a.faces().size() != b.faces().size())
    return "face counts differ";
  for (std::size_t f = 0; f < a.faces().size(); ++f)
  {
    const MapFace &p = a.faces()[f], &q = b.faces()[f];
    if (p.regionA != q.regionA || p.regionB != q.regionB || p.surfels != q.surfels || p.dartA != q.dartA ||
      p.dartB != q.dartB)
      return "face " + std::to_string(f) + " differs";
  }
  if (a.number_of_regions() != b.number_of_regions())
    return "region counts differ";
  if (a.matrix() != b.matrix())
    return "the maps' matrices differ";
  return "";
}

bool same_topology(const std::vector<RegionTopology>& a, const std::vector<RegionTopology>& b)
{
  if (a.size() != b.size())
    return false;
  for (std::size_t r = 1; r < a.size(); ++r)
    if (a[r].voxels != b[r].voxels || a[r].faceAdjacentPairs != b[r].faceAdjacentPairs || a[r].squares != b[r].squares ||
      a[r].cubes != b[r].cubes || a[r].euler != b[r].euler || a[r].betti1 != b[r].betti1 ||
      a[r].betti2 != b[r].betti2 || a[r].parent != b[r].parent || a[r].boundaryFaces != b[r].boundaryFaces ||
      a[r].volumes != b[r].volumes || a[r].adjacent != b[r].adjacent)
      return false;
  return true;
}

// Labels of type T drawn from `values` (extremes of the type among them, and 0).
template <class T>
void check_label_path(std::mt19937& rng, const std::vector<T>& values, int trials)
{
  for (int trial = 0; trial < trials; ++trial)
  {
    const int nx = 1 + int(rng() % 7), ny = 1 + int(rng() % 7), nz = 1 + int(rng() % 7);
    std::vector<T> labels(std::size_t(nx * ny * nz));
    const bool dense = trial % 2;
    for (auto& v : labels)
      v = dense && rng() % 100 < 80 ? values[0] : values[rng() % values.size()];
    SCOPED_TRACE("type of " + std::to_string(sizeof(T)) + " bytes, trial " + std::to_string(trial));
    const int dims[3] = { nx, ny, nz };
    // The region image's way.
    std::vector<std::int32_t> regions;
    std::int32_t count = 0;
    ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
    std::vector<std::uint8_t> byRegions;
    ASSERT_TRUE(compute_intervoxel_matrix(regions.data(), dims, byRegions).ok);
    MinimalMap a;
    ASSERT_TRUE(a.build(regions.data(), count, dims, byRegions).ok);
    // The labels' way: the same matrix bit for bit, the same map dart for dart.
    std::vector<std::uint8_t> byLabels;
    ASSERT_TRUE(intervoxel_matrix_of_labels(labels.data(), dims, byLabels).ok);
    ASSERT_EQ(byLabels, byRegions);
    MinimalMap b;
    const MapStatus s = b.build_from_labels(labels.data(), dims, byLabels);
    ASSERT_TRUE(s.ok) << s.message;
    ASSERT_TRUE(b.regions().empty());
    ASSERT_EQ(same_maps(a, b), "");
    ASSERT_EQ(b.map().is_valid(), "");
    // The region ids streamed from the matrix are label_regions' image.
    std::vector<std::int32_t> streamed;
    int planes = 0;
    b.region_planes([&](int z, const std::int32_t* ids) {
      EXPECT_EQ(z, planes++);
      streamed.insert(streamed.end(), ids, ids + std::size_t(nx) * std::size_t(ny));
      return true;
    });
    ASSERT_EQ(streamed, regions);
    // Topology without the image (from the matrix) = with it = the oracle's.
    const auto ta = a.region_topology();
    const auto tb = b.region_topology();
    ASSERT_TRUE(same_topology(ta, tb));
    const auto oracle = voxx_test::oracle_all_region_topology(regions, nx, ny, nz);
    for (const auto& [r, o] : oracle)
    {
      ASSERT_EQ(tb[std::size_t(r)].euler, o.chi) << "region " << r;
      ASSERT_EQ(tb[std::size_t(r)].betti1, o.b1) << "region " << r;
      ASSERT_EQ(tb[std::size_t(r)].betti2, o.b2) << "region " << r;
    }
    // Map -> matrix -> map (thesis 3.2.6): the built map's matrix, with its fictive edges and
    // final vertices, builds the same map again.
    MinimalMap c;
    ASSERT_TRUE(c.build_from_labels(labels.data(), dims, b.matrix()).ok);
    ASSERT_EQ(same_maps(b, c), "");
    // After a merge the two ways still agree (the matrix path resolves merged ids).
    if (count >= 2)
    {
      const std::vector<std::int32_t> nb = a.neighbours(1);
      for (std::int32_t r : nb)
        if (r > 0)
        {
          ASSERT_TRUE(a.merge_regions(1, r));
          ASSERT_TRUE(b.merge_regions(1, r));
          ASSERT_TRUE(same_topology(a.region_topology(), b.region_topology()));
          break;
        }
    }
  }
}

} // namespace

// The label image's way (intervoxel_matrix_of_labels, build_from_labels: no region image) gives
// the region image's matrix and map exactly, for every label type, with 0 and the extremes of
// each type among the labels.
TEST(MinimalMap, LabelPathEqualsRegionPath)
{
  std::mt19937 rng(99);
  check_label_path<std::uint8_t>(rng, { 0, 255, 1, 7 }, 150);
  check_label_path<std::int8_t>(rng, { -128, 127, 0, -1 }, 100);
  check_label_path<std::int16_t>(rng, { std::numeric_limits<std::int16_t>::lowest(), 0, 1, 32767 }, 100);
  check_label_path<std::uint16_t>(rng, { 0, 65535, 3, 40000 }, 150);
  check_label_path<std::int32_t>(rng, { 0, std::numeric_limits<std::int32_t>::lowest(), -1,
    std::numeric_limits<std::int32_t>::max() }, 150);
  check_label_path<std::uint32_t>(rng, { 0, 0xFFFFFFFFu, 5, 0x80000000u }, 100);
  check_label_path<std::int64_t>(rng, { 0, std::numeric_limits<std::int64_t>::lowest(), -1, 1 }, 100);
  check_label_path<std::uint64_t>(rng, { 1, ~std::uint64_t(0), 9, std::uint64_t(1) << 63 }, 100);

  {
    // Noise labels: more provisional ids than the build keeps for region_planes, which then
    // labels the matrix twice (with unions, then without).
    const int n = 24, dims[3] = { n, n, n };
    std::vector<std::uint8_t> labels(std::size_t(n * n * n));
    for (auto& v : labels)
      v = std::uint8_t(rng() % 4);
    std::vector<std::int32_t> regions;
    std::int32_t count = 0;
    ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
    std::vector<std::uint8_t> m;
    ASSERT_TRUE(intervoxel_matrix_of_labels(labels.data(), dims, m).ok);
    MinimalMap a, b;
    ASSERT_TRUE(a.build(regions.data(), count, dims, m).ok);
    ASSERT_TRUE(b.build_from_labels(labels.data(), dims, m).ok);
    std::vector<std::int32_t> streamed;
    b.region_planes([&](int, const std::int32_t* ids) {
      streamed.insert(streamed.end(), ids, ids + std::size_t(n * n));
      return true;
    });
    ASSERT_EQ(streamed, regions);
    ASSERT_TRUE(same_topology(a.region_topology(), b.region_topology()));
  }
  // 64-bit labels holding both extremes leave no value for "outside": refused, with a reason.
  const int dims[3] = { 2, 1, 1 };
  const std::int64_t both[2] = { std::numeric_limits<std::int64_t>::lowest(), std::numeric_limits<std::int64_t>::max() };
  std::vector<std::uint8_t> m;
  const MapStatus s = intervoxel_matrix_of_labels(both, dims, m);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("outside"), std::string::npos) << s.message;
  // A region image not numbered as label_regions numbers it is refused by build.
  const int d3[3] = { 3, 1, 1 };
  const std::int32_t shuffled[3] = { 2, 1, 2 };
  std::vector<std::uint8_t> mm;
  ASSERT_TRUE(compute_intervoxel_matrix(shuffled, d3, mm).ok);
  MinimalMap map;
  const MapStatus r = map.build(shuffled, 2, d3, mm);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("numbered"), std::string::npos) << r.message;
  // Bad sizes: a matrix that does not fit the dimensions.
  std::vector<std::uint8_t> small(5, 0);
  const std::uint16_t two[2] = { 1, 2 };
  EXPECT_FALSE(map.build_from_labels(two, dims, small).ok);
  // Progress is monotone and ends at 1; a callback returning false aborts the labels' way too,
  // leaving no map behind.
  {
    const int d[3] = { 32, 32, 32 };
    std::vector<std::uint16_t> labels(32 * 32 * 32);
    for (auto& v : labels)
      v = std::uint16_t(rng() % 3);
    std::vector<std::uint8_t> m2;
    ASSERT_TRUE(intervoxel_matrix_of_labels(labels.data(), d, m2).ok);
    std::vector<double> seen;
    MapOptions watch;
    watch.progress = [&](double f) {
      seen.push_back(f);
      return true;
    };
    MinimalMap ok;
    ASSERT_TRUE(ok.build_from_labels(labels.data(), d, m2, watch).ok);
    ASSERT_FALSE(seen.empty());
    EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
    EXPECT_DOUBLE_EQ(seen.back(), 1.0);
    for (int stopAt : { 1, 3, 6 })
    {
      int calls = 0;
      MapOptions stop;
      stop.progress = [&](double) { return ++calls < stopAt; };
      MinimalMap aborted;
      const MapStatus st = aborted.build_from_labels(labels.data(), d, m2, stop);
      EXPECT_FALSE(st.ok);
      EXPECT_TRUE(st.aborted) << st.message;
      EXPECT_EQ(aborted.map().number_of_darts(), 0u);
      EXPECT_TRUE(aborted.faces().empty());
    }
    // The matrix pass reports from its first thread, which may be given no plane at all when the
    // others are quicker (under load), and once more at the end: a stop at the first call is
    // always heard (a stop at the second was not, when that thread did no plane: a flaky test).
    MapOptions stop;
    stop.progress = [](double) { return false; };
    std::vector<std::uint8_t> m3;
    const MapStatus sm = intervoxel_matrix_of_labels(labels.data(), d, m3, stop);
    EXPECT_FALSE(sm.ok);
    EXPECT_TRUE(sm.aborted);
  }
}

// The map rebuilt from the matrix alone (partition recovered from the face bits) is isomorphic
// to the map built from the labels.
TEST(MinimalMap, MatrixRoundTripIsIsomorphic)
{
  std::mt19937 rng(7);
  for (int trial = 0; trial < 300; ++trial)
  {
    const int nx = 2 + int(rng() % 5), ny = 2 + int(rng() % 5), nz = 2 + int(rng() % 5);
    const auto labels = random_labels(rng, nx * ny * nz, 2 + int(rng() % 3));
    Built a;
    build(labels, nx, ny, nz, a);
    ASSERT_TRUE(a.status.ok);
    const int dims[3] = { nx, ny, nz };
    std::vector<std::int32_t> regions;
    std::int32_t count = 0;
    ASSERT_TRUE(regions_from_matrix(a.matrix, dims, regions, count).ok);
    MinimalMap b;
    ASSERT_TRUE(b.build(regions.data(), count, dims, a.matrix).ok);
    ASSERT_EQ(map_isomorphism(a.map.map(), b.map()), "") << "trial " << trial;
  }
  // And the check can fail: maps of different partitions are not isomorphic.
  Built x, y;
  build(std::vector<int>{ 1, 2, 1 }, 3, 1, 1, x);
  build(std::vector<int>{ 1, 1, 2 }, 3, 1, 1, y);
  EXPECT_NE(map_isomorphism(x.map.map(), y.map.map()), "");
}

// The direction code (3 bits a linel of every map edge, fictive ones included) gives back the
// map's own matrix from the image's face bits, and so the same map dart for dart.
TEST(DirectionCode, RoundTripGivesTheSameMap)
{
  {
    // One voxel: one fictive edge of one linel between two vertices (HandCountedScenes): one
    // start, one step and one end.
    const std::vector<std::uint8_t> one{ 5 };
    const int dims[3] = { 1, 1, 1 };
    std::vector<std::uint8_t> m;
    ASSERT_TRUE(intervoxel_matrix_of_labels(one.data(), dims, m).ok);
    MinimalMap map;
    ASSERT_TRUE(map.build_from_labels(one.data(), dims, m).ok);
    DirectionCode code;
    ASSERT_TRUE(encode_directions(map, code).ok);
    EXPECT_EQ(code.edges, 1u);
    EXPECT_EQ(code.fictiveEdges, 1u);
    EXPECT_EQ(code.numberOfSymbols, 2u);
    EXPECT_EQ(code.bytes(), 2u);
  }
  std::mt19937 rng(2024);
  std::uint64_t fictive = 0, edges = 0, maps = 0, changed = 0;
  for (int trial = 0; trial < 1500; ++trial)
  {
    const int nx = 1 + int(rng() % 7), ny = 1 + int(rng() % 7), nz = 1 + int(rng() % 7);
    const int dims[3] = { nx, ny, nz };
    std::vector<std::uint16_t> labels(std::size_t(nx * ny * nz));
    const unsigned values = 2 + rng() % 4;
    for (auto& v : labels)
      v = std::uint16_t(trial % 3 == 0 && rng() % 100 < 85 ? 0 : rng() % values);
    SCOPED_TRACE("trial " + std::to_string(trial));
    std::vector<std::uint8_t> image;
    ASSERT_TRUE(intervoxel_matrix_of_labels(labels.data(), dims, image).ok);
    MinimalMap a;
    ASSERT_TRUE(a.build_from_labels(labels.data(), dims, image).ok);
    DirectionCode code;
    MapStatus s = encode_directions(a, code);
    ASSERT_TRUE(s.ok) << s.message;
    // Independent counts: one chain per edge cell of the map, one linel per step.
    ASSERT_EQ(code.edges, a.map().count_cells(1));
    // Decoded onto the image's matrix (face bits, real edges and vertices without the fictive
    // edges): the map's matrix byte for byte.
    std::vector<std::uint8_t> decoded;
    ASSERT_TRUE(intervoxel_matrix_of_labels(labels.data(), dims, decoded).ok);
    changed += decoded != a.matrix();
    s = decode_directions(code, decoded);
    ASSERT_TRUE(s.ok) << s.message;
    ASSERT_EQ(decoded, a.matrix());
    // The vertex bits are the pointels the darts start at (a pinch, where two vertex orbits
    // share a pointel, is one bit).
    std::set<std::uint32_t> starts, bits;
    for (Dart d = 0; d < a.map().capacity(); ++d)
      if (a.map().is_alive(d))
        starts.insert(a.map().vertex(d));
    for (std::size_t i = 0; i < decoded.size(); ++i)
      if (decoded[i] & kVertex)
        bits.insert(std::uint32_t(i));
    ASSERT_EQ(bits, starts);
    MinimalMap b;
    ASSERT_TRUE(b.build_from_labels(labels.data(), dims, decoded).ok);
    ASSERT_EQ(same_maps(a, b), "");
    fictive += code.fictiveEdges;
    edges += code.edges;
    ++maps;
  }
  // The code carried fictive edges the image's matrix lacks, in most of the maps.
  EXPECT_GT(fictive, 500u);
  EXPECT_GT(changed, maps / 2);
  std::cout << maps << " maps, " << edges << " edges (" << fictive << " fictive) through the direction code, "
            << changed << " of them with a matrix the image's alone does not give\n";
}

// Damaged codes are refused with a message naming the problem; any code that decodes builds a
// valid map (or is refused by the build), never a crash.
TEST(DirectionCode, DamagedCodesAreRefused)
{
  std::mt19937 rng(77);
  const int dims[3] = { 6, 5, 4 };
  std::vector<std::uint8_t> labels(6 * 5 * 4);
  for (auto& v : labels)
    v = std::uint8_t(rng() % 3);
  std::vector<std::uint8_t> image;
  ASSERT_TRUE(intervoxel_matrix_of_labels(labels.data(), dims, image).ok);
  MinimalMap map;
  ASSERT_TRUE(map.build_from_labels(labels.data(), dims, image).ok);
  DirectionCode code;
  ASSERT_TRUE(encode_directions(map, code).ok);
  const auto refused = [&](DirectionCode c, const std::string& what) {
    std::vector<std::uint8_t> m = image;
    const MapStatus s = decode_directions(c, m);
    EXPECT_FALSE(s.ok) << what;
    EXPECT_NE(s.message.find(what), std::string::npos) << s.message;
    EXPECT_EQ(m, image) << "the matrix was changed by a refused decode";
  };
  {
    DirectionCode c = code;
    c.symbols[0] = std::uint8_t((c.symbols[0] & ~7u) | 6u); // first symbol: 6
    refused(c, "not a direction");
  }
  {
    DirectionCode c = code;
    c.symbols.resize(c.symbols.size() / 2);
    refused(c, "shorter than its count");
  }
  {
    DirectionCode c = code;
    c.starts.assign({ 0xFF, 0xFF, 0x7F }); // a start far beyond the grid, then nothing
    refused(c, "outside the grid");
    // A start difference near 2^64 (the sum would wrap round to a pointel of the grid).
    c = code;
    c.starts.assign({ 0x81, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01 });
    c.edges = 1;
    c.numberOfSymbols = 2;
    refused(c, "outside the grid");
  }
  {
    // Counts that would overflow the size checks.
    DirectionCode c = code;
    c.numberOfSymbols = std::uint64_t(1) << 62;
    refused(c, "more symbols");
    c = code;
    c.edges = ~std::uint64_t(0);
    refused(c, "more edges");
  }
  {
    DirectionCode c = code;
    c.dims[0] = 7;
    refused(c, "entries");
  }
  {
    // The code of another image: a linel of this image's real edges is missing, or a step
    // leaves its faces.
    std::vector<std::uint8_t> other(labels.size());
    for (auto& v : other)
      v = std::uint8_t(rng() % 3);
    std::vector<std::uint8_t> om;
    ASSERT_TRUE(intervoxel_matrix_of_labels(other.data(), dims, om).ok);
    MinimalMap omap;
    ASSERT_TRUE(omap.build_from_labels(other.data(), dims, om).ok);
    DirectionCode c;
    ASSERT_TRUE(encode_directions(omap, c).ok);
    std::vector<std::uint8_t> m = image;
    EXPECT_FALSE(decode_directions(c, m).ok);
    EXPECT_EQ(m, image);
  }
  {
    // A merged map is not encoded.
    MinimalMap merged;
    ASSERT_TRUE(merged.build_from_labels(labels.data(), dims, image).ok);
    const auto nb = merged.neighbours(1);
    ASSERT_FALSE(nb.empty());
    ASSERT_TRUE(merged.merge_regions(1, nb.back() > 0 ? nb.back() : nb.front()));
    DirectionCode c;
    const MapStatus s = encode_directions(merged, c);
    EXPECT_FALSE(s.ok);
    EXPECT_NE(s.message.find("merged"), std::string::npos);
  }
  // Random damage: refused, or a matrix that builds a valid map.
  int decodedCount = 0;
  for (int trial = 0; trial < 3000; ++trial)
  {
    DirectionCode c = code;
    const int flips = 1 + int(rng() % 3);
    for (int f = 0; f < flips; ++f)
    {
      if (rng() % 4 == 0 && !c.starts.empty())
        c.starts[rng() % c.starts.size()] ^= std::uint8_t(1u << (rng() % 8));
      else
        c.symbols[rng() % c.symbols.size()] ^= std::uint8_t(1u << (rng() % 8));
    }
    std::vector<std::uint8_t> m = image;
    const MapStatus s = decode_directions(c, m);
    if (!s.ok)
    {
      ASSERT_FALSE(s.message.empty());
      ASSERT_EQ(m, image);
      continue;
    }
    ++decodedCount;
    MinimalMap b;
    const MapStatus bs = b.build_from_labels(labels.data(), dims, m);
    if (bs.ok)
      ASSERT_EQ(b.check_valid(), "") << "trial " << trial;
  }
  std::cout << decodedCount << " of 3000 damaged codes decoded (each built a valid map or was refused)\n";
}

// Named shapes with analytic Betti numbers (object label 1 in background 0; a shape of b0
// components is b0 regions whose numbers add up).
TEST(MinimalMap, NamedShapes)
{
  auto shapes = voxx_test::named_shapes();
  for (auto& s : voxx_test::named_shapes_large(32))
    shapes.push_back(std::move(s));
  for (const auto& s : shapes)
  {
    SCOPED_TRACE(s.name);
    Built b;
    build(s.mask, s.nx, s.ny, s.nz, b);
    ASSERT_TRUE(b.status.ok) << b.status.message;
    ASSERT_EQ(b.map.map().is_valid(), "");
    const auto topo = b.map.region_topology();
    long long chi = 0, b0 = 0, b1 = 0, b2 = 0;
    for (std::int32_t r = 1; r <= b.count; ++r)
    {
      // The region's label: any voxel of it.
      std::size_t i = 0;
      while (b.regions[i] != r)
        ++i;
      if (!s.mask[i])
        continue;
      chi += topo[std::size_t(r)].euler;
      b0 += topo[std::size_t(r)].betti0;
      b1 += topo[std::size_t(r)].betti1;
      b2 += topo[std::size_t(r)].betti2;
    }
    EXPECT_EQ(chi, s.chi);
    EXPECT_EQ(b0, s.b0);
    EXPECT_EQ(b1, s.b1);
    EXPECT_EQ(b2, s.b2);
  }
}

// The map does not depend on how the scene is turned: cell counts and each region's topology
// survive a 90-degree rotation.
TEST(MinimalMap, InvariantUnderRotation)
{
  std::mt19937 rng(99);
  for (int trial = 0; trial < 200; ++trial)
  {
    const int n = 2 + int(rng() % 4);
    const auto labels = random_labels(rng, n * n * n, 3);
    // Rotate 90 degrees about z: (x, y, z) -> (n-1-y, x, z).
    std::vector<int> rot(labels.size());
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
          rot[std::size_t((n - 1 - y) + n * (x + n * z))] = labels[std::size_t(x + n * (y + n * z))];
    Built a, r;
    build(labels, n, n, n, a);
    build(rot, n, n, n, r);
    ASSERT_TRUE(a.status.ok && r.status.ok);
    // Faces, volumes and the non-fictive edges are unique; where fictive edges attach (and so
    // the dart count) depends on the scan order, as in Damiand's extraction.
    for (int i = 2; i < 4; ++i)
      EXPECT_EQ(a.map.map().count_cells(i), r.map.map().count_cells(i));
    EXPECT_EQ(a.map.counts().keptLinels, r.map.counts().keptLinels);
    EXPECT_EQ(a.map.counts().surfels, r.map.counts().surfels);
    EXPECT_EQ(a.map.counts().fictiveLinels > 0, r.map.counts().fictiveLinels > 0);
    EXPECT_EQ(a.count, r.count);
    auto summary = [](MinimalMap& m) {
      std::vector<std::array<long long, 5>> v;
      for (const auto& t : m.region_topology())
        v.push_back({ t.voxels, t.euler, t.betti1, t.betti2, t.boundaryFaces });
      std::sort(v.begin(), v.end());
      return v;
    };
    EXPECT_EQ(summary(a.map), summary(r.map));
  }
}

TEST(MinimalMap, BadInputAndLimits)
{
  Built b;
  build(std::vector<int>{}, 0, 1, 1, b);
  EXPECT_FALSE(b.status.ok);
  EXPECT_NE(b.status.message.find("empty"), std::string::npos);

  // A dart limit: noise labels make a large map; the build refuses it before allocating darts.
  std::mt19937 rng(3);
  const auto noise = random_labels(rng, 16 * 16 * 16, 1000);
  MapOptions o;
  o.maximumDarts = 1000;
  Built c;
  build(noise, 16, 16, 16, c, o);
  EXPECT_FALSE(c.status.ok);
  EXPECT_NE(c.status.message.find("darts"), std::string::npos) << c.status.message;

  // Abort through the progress callback; progress is monotone and ends at 1.
  MapOptions stop;
  int calls = 0;
  stop.progress = [&](double) { return ++calls < 3; };
  Built d;
  build(noise, 16, 16, 16, d, stop);
  EXPECT_FALSE(d.status.ok);
  EXPECT_TRUE(d.status.aborted);
  std::vector<double> seen;
  MapOptions watch;
  watch.progress = [&](double f) {
    seen.push_back(f);
    return true;
  };
  const int dims[3] = { 16, 16, 16 };
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  ASSERT_TRUE(label_regions(noise.data(), dims, regions, count).ok);
  std::vector<std::uint8_t> matrix;
  ASSERT_TRUE(compute_intervoxel_matrix(regions.data(), dims, matrix).ok);
  MinimalMap m;
  ASSERT_TRUE(m.build(regions.data(), count, dims, matrix, watch).ok);
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
}

// Thread count does not change the matrix.
TEST(MinimalMap, MatrixIndependentOfThreads)
{
  std::mt19937 rng(5);
  const int dims[3] = { 23, 17, 19 };
  const auto labels = random_labels(rng, 23 * 17 * 19, 3);
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
  std::vector<std::uint8_t> one, many;
  MapOptions o1, o4;
  o1.numberOfThreads = 1;
  o4.numberOfThreads = 4;
  ASSERT_TRUE(compute_intervoxel_matrix(regions.data(), dims, one, o1).ok);
  ASSERT_TRUE(compute_intervoxel_matrix(regions.data(), dims, many, o4).ok);
  EXPECT_EQ(one, many);
}

// The vertexless-loop pass walks slabs of pointel planes in parallel and follows the chains
// that cross from one slab into another afterwards: the matrix must be the one scan's, bit for
// bit, for any number of threads. The scenes put loops across the slab boundaries: discs and
// tori on a vertical interface (their rims are loops in a yz plane, crossing every z boundary
// they span), the same on a horizontal interface (loops within one plane), many small discs,
// and noise and blocky labels (many short chains, some crossing).
TEST(MinimalMap, LoopPassIndependentOfThreads)
{
  struct Scene
  {
    std::string name;
    int dims[3];
    std::function<int(int, int, int)> label;
  };
  std::mt19937 rng(11);
  std::vector<int> noise(40 * 30 * 36);
  for (int& v : noise)
    v = int(rng() % 4);
  const std::vector<Scene> scenes = {
    { "disc on a vertical interface", { 31, 33, 35 }, [](int x, int y, int z) {
       const double dy = y + 0.5 - 16.5, dz = z + 0.5 - 17.5;
       return x < 15 ? 1 : (x == 15 && dy * dy + dz * dz <= 11.0 * 11.0 ? 3 : 2);
     } },
    { "torus on a vertical interface", { 36, 40, 44 }, [](int x, int y, int z) {
       const double dy = y + 0.5 - 20, dz = z + 0.5 - 22, dx = x - 18;
       const double q = std::sqrt(dy * dy + dz * dz) - 12.0;
       return q * q + dx * dx <= 4.5 * 4.5 ? 3 : (x < 18 ? 1 : 2);
     } },
    { "disc on a horizontal interface", { 30, 30, 29 }, [](int x, int y, int z) {
       const double dx = x + 0.5 - 15, dy = y + 0.5 - 15;
       return z < 14 ? 1 : (z == 14 && dx * dx + dy * dy <= 81 ? 3 : 2);
     } },
    { "small discs on vertical interfaces", { 48, 37, 50 }, [](int x, int y, int z) {
       const int cell = x / 12;
       const int px = cell * 12 + 6;
       const double dy = (y % 12) + 0.5 - 6, dz = (z % 10) + 0.5 - 5;
       if (x == px && dy * dy + dz * dz <= 12.0)
         return 100 + cell * 37 + (y / 12) * 7 + z / 10;
       return 2 * cell + (x > px ? 1 : 0);
     } },
    { "noise labels", { 40, 30, 36 }, [&](int x, int y, int z) { return noise[std::size_t(x + 40 * (y + 30 * z))]; } },
    { "blocky labels", { 45, 23, 64 }, [](int x, int y, int z) { return (x / 7 + y / 3 + z / 5) % 4; } },
  };
  for (const Scene& sc : scenes)
  {
    SCOPED_TRACE(sc.name);
    const int* d = sc.dims;
    std::vector<int> labels(std::size_t(d[0]) * d[1] * d[2]);
    for (int z = 0; z < d[2]; ++z)
      for (int y = 0; y < d[1]; ++y)
        for (int x = 0; x < d[0]; ++x)
          labels[std::size_t(x) + std::size_t(d[0]) * (y + std::size_t(d[1]) * z)] = sc.label(x, y, z);
    std::vector<std::int32_t> regions;
    std::int32_t count = 0;
    ASSERT_TRUE(label_regions(labels.data(), d, regions, count).ok);
    std::vector<std::uint8_t> one;
    MapOptions o1;
    o1.numberOfThreads = 1;
    ASSERT_TRUE(compute_intervoxel_matrix(regions.data(), d, one, o1).ok);
    for (int threads : { 2, 3, 4, 5, 8 })
    {
      std::vector<std::uint8_t> many;
      MapOptions o;
      o.numberOfThreads = threads;
      ASSERT_TRUE(compute_intervoxel_matrix(regions.data(), d, many, o).ok);
      ASSERT_EQ(one.size(), many.size());
      std::size_t differ = 0, first = 0;
      for (std::size_t i = 0; i < one.size(); ++i)
        if (one[i] != many[i] && differ++ == 0)
          first = i;
      EXPECT_EQ(differ, 0u) << threads << " threads: " << differ << " pointels differ, the first at index " << first;
    }
    // The map built on the matrix is the oracle's (the matrix of one scan is tested elsewhere
    // against the oracle; here the scenes' maps are checked once more).
    MinimalMap m;
    ASSERT_TRUE(m.build(regions.data(), count, d, one).ok);
    EXPECT_EQ(m.map().is_valid(), "");
  }
}

// The matrix pass gives degree-2 pointels no exact vertex test: needs_vertex (on the matrix,
// fictive edges excluded) depends on the twelve surfels around the pointel alone, i.e. on which
// of its eight voxels are equal, and for none of the ways they can be does it make a degree-2
// pointel a vertex. Checked here on every way: the 4140 partitions of 8 voxels (restricted growth
// strings), each as a 2x2x2 image whose centre pointel has those eight voxels. Where the centre
// is a degree-2 pointel off a straight run, needs_vertex on the matrix the pass made (reading its
// face and edge bits) and needs_vertex_of_faces on the centre's face_mask must agree and say no.
// Were one to say yes, the matrix pass would have to test such pointels again.
TEST(MinimalMap, NoDegreeTwoPointelNeedsAVertexOnAnyPattern)
{
  namespace iv = voxx::intervoxel;
  int patterns = 0, degreeTwo = 0, vertices = 0;
  std::int32_t rgs[8] = { 0, 0, 0, 0, 0, 0, 0, 0 };
  // Enumerate restricted growth strings: rgs[0] = 0, rgs[i] <= 1 + max(rgs[0..i-1]).
  std::function<void(int, int)> walk = [&](int i, int mx) {
    if (i == 8)
    {
      ++patterns;
      const int dims[3] = { 2, 2, 2 };
      std::vector<std::int32_t> regions(rgs, rgs + 8); // voxel x + 2 y + 4 z, labels 0 .. 7
      std::vector<std::uint8_t> matrix;
      ASSERT_TRUE(compute_intervoxel_matrix(regions.data(), dims, matrix).ok);
      const iv::Geo g{ { 2, 2, 2 }, { 3, 3, 3 }, matrix.data() };
      auto r = [&](int x, int y, int z) { return regions[std::size_t(x + 2 * y + 4 * z)]; };
      std::int32_t two = 0, degree = 0;
      iv::pointel_bits(r(1, 1, 1), r(0, 1, 1), r(1, 0, 1), r(0, 0, 1), r(1, 1, 0), r(0, 1, 0), r(1, 0, 0), r(0, 0, 0),
        two, degree);
      if (!two)
        return;
      ++degreeTwo;
      const int v[3] = { 1, 1, 1 };
      const bool geometric = iv::needs_vertex(g, v);
      const bool table = iv::needs_vertex_of_faces(iv::face_mask(r(1, 1, 1), r(0, 1, 1), r(1, 0, 1), r(0, 0, 1),
        r(1, 1, 0), r(0, 1, 0), r(1, 0, 0), r(0, 0, 0)));
      vertices += geometric;
      std::string labels;
      for (int k = 0; k < 8; ++k)
        labels += std::to_string(rgs[k]);
      EXPECT_EQ(table, geometric) << "labels " << labels;
      EXPECT_FALSE(geometric) << "labels " << labels << ": a degree-2 pointel that needs a vertex";
      return;
    }
    for (int v = 0; v <= mx + 1; ++v)
    {
      rgs[i] = v;
      walk(i + 1, std::max(mx, v));
    }
  };
  walk(1, 0);
  EXPECT_EQ(patterns, 4140); // Bell number B8
  EXPECT_GT(degreeTwo, 100);
  EXPECT_EQ(vertices, 0);
  std::cout << "[ patterns ] " << patterns << " partitions, " << degreeTwo << " with a degree-2 centre off a straight run, "
            << vertices << " of those need a vertex\n";
}

// Merging regions updates the map in place: after every merge the map's invariants hold; at
// the end each merged region's topology matches the oracle on the merged partition, and the
// updated map has the faces and volumes of a map built from scratch on that partition.
TEST(MinimalMap, IncrementalMergesStayValidAndExact)
{
  std::mt19937 rng(11);
  std::uint64_t merges = 0, removedEdges = 0, removedVertices = 0;
  for (int trial = 0; trial < 400; ++trial)
  {
    SCOPED_TRACE("trial " + std::to_string(trial));
    const int nx = 2 + int(rng() % 6), ny = 2 + int(rng() % 6), nz = 2 + int(rng() % 6);
    auto labels = random_labels(rng, nx * ny * nz, 2 + int(rng() % 4));
    if (trial % 2)
      for (auto& v : labels)
        v = (rng() % 100) < 80 ? 1 : int(rng() % 4);
    Built b;
    build(labels, nx, ny, nz, b);
    ASSERT_TRUE(b.status.ok);
    MinimalMap& m = b.map;
    const int steps = 1 + int(rng() % 8);
    for (int s = 0; s < steps; ++s)
    {
      // A random live face gives an adjacent pair of image regions.
      std::vector<std::pair<std::int32_t, std::int32_t>> pairs;
      for (std::size_t f = 0; f < m.faces().size(); ++f)
      {
        if (!m.face_alive(std::int32_t(f)) || m.find_face(std::int32_t(f)) != std::int32_t(f))
          continue;
        const std::int32_t a = m.find_region(m.faces()[f].regionA), c = m.find_region(m.faces()[f].regionB);
        if (a > 0 && c > 0)
          pairs.push_back({ a, c });
      }
      if (pairs.empty())
        break;
      const auto [a, c] = pairs[rng() % pairs.size()];
      ASSERT_TRUE(m.merge_regions(a, c));
      ++merges;
      ASSERT_EQ(m.check_valid(), "") << "after merging " << c << " into " << a;
    }
    EXPECT_FALSE(m.merge_regions(1, 1));
    // The merged partition.
    std::vector<std::int32_t> merged(b.regions.size());
    for (std::size_t i = 0; i < merged.size(); ++i)
      merged[i] = m.find_region(b.regions[i]);
    const auto topo = m.region_topology();
    const auto oracle = voxx_test::oracle_all_region_topology(merged, nx, ny, nz);
    for (const auto& [r, o] : oracle)
    {
      const RegionTopology& t = topo[std::size_t(r)];
      ASSERT_EQ(t.voxels, o.voxels) << "region " << r;
      ASSERT_EQ(t.euler, o.chi) << "region " << r;
      ASSERT_EQ(t.betti1, o.b1) << "region " << r;
      ASSERT_EQ(t.betti2, o.b2) << "region " << r;
    }
    // The same cells as the map of the merged partition built from scratch.
    Built fresh;
    build(merged, nx, ny, nz, fresh);
    ASSERT_TRUE(fresh.status.ok);
    EXPECT_EQ(m.map().count_cells(2), fresh.map.map().count_cells(2));
    EXPECT_EQ(m.map().count_cells(3), fresh.map.map().count_cells(3));
    removedEdges += m.merge_counts().edges;
    removedVertices += m.merge_counts().vertices;
  }
  EXPECT_GT(merges, 1000u);
  EXPECT_GT(removedEdges, 100u);   // merges do simplify edges ...
  EXPECT_GT(removedVertices, 100u); // ... and vertices
}

// Grey-image segmentation: merges run on the map in place; the map stays valid, and a noisy
// three-level scene comes out as its three regions.
// union_topology against the oracle: on random volumes, the Euler characteristic and Betti
// numbers of the union of every face-adjacent pair of regions, from the two regions' own and a
// scan around the smaller, equal the oracle's count on the merged image.
TEST(RegionMerging, UnionTopologyAgainstOracle)
{
  std::mt19937 rng(31);
  int pairsChecked = 0, b2Changes = 0, b1Changes = 0;
  for (int trial = 0; trial < 400; ++trial)
  {
    const int nx = 2 + int(rng() % 7), ny = 2 + int(rng() % 7), nz = 2 + int(rng() % 7);
    const int dims[3] = { nx, ny, nz };
    const std::size_t n = std::size_t(nx * ny * nz);
    std::vector<int> labels(n);
    const bool dense = trial % 2;
    for (auto& v : labels)
      v = dense ? ((rng() % 100) < 70 ? 1 : int(rng() % 4)) : int(rng() % 3);
    std::vector<std::int32_t> regions;
    std::int32_t count = 0;
    ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
    std::vector<RegionShape> shapes(std::size_t(count) + 1);
    for (auto& sh : shapes)
    {
      sh.bounds[0] = sh.bounds[2] = sh.bounds[4] = 1 << 30;
      sh.bounds[1] = sh.bounds[3] = sh.bounds[5] = -1;
    }
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x)
        {
          int* bb = shapes[std::size_t(regions[std::size_t(x + nx * (y + ny * z))])].bounds;
          bb[0] = std::min(bb[0], x);
          bb[1] = std::max(bb[1], x);
          bb[2] = std::min(bb[2], y);
          bb[3] = std::max(bb[3], y);
          bb[4] = std::min(bb[4], z);
          bb[5] = std::max(bb[5], z);
        }
    for (std::int32_t r = 1; r <= count; ++r)
    {
      const auto o = voxx_test::oracle_region_topology(regions, nx, ny, nz, r);
      shapes[std::size_t(r)].euler = o.chi;
      shapes[std::size_t(r)].betti1 = o.b1;
      shapes[std::size_t(r)].betti2 = o.b2;
    }
    std::set<std::pair<std::int32_t, std::int32_t>> adjacent;
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x)
        {
          const std::int32_t r = regions[std::size_t(x + nx * (y + ny * z))];
          const int nb[3][3] = { { x + 1, y, z }, { x, y + 1, z }, { x, y, z + 1 } };
          for (const auto& q : nb)
            if (q[0] < nx && q[1] < ny && q[2] < nz)
            {
              const std::int32_t t = regions[std::size_t(q[0] + nx * (q[1] + ny * q[2]))];
              if (t != r)
                adjacent.insert({ std::min(r, t), std::max(r, t) });
            }
        }
    std::vector<std::int32_t> mark(n, 0);
    const std::function<std::int32_t(std::int32_t)> identity = [](std::int32_t r) { return r; };
    for (const auto& [a, b] : adjacent)
    {
      const RegionShape u = union_topology(regions.data(), dims, identity, a, b, shapes, mark);
      ASSERT_TRUE(std::all_of(mark.begin(), mark.end(), [](std::int32_t m) { return m == 0; }));
      std::vector<std::int32_t> merged = regions;
      for (auto& v : merged)
        if (v == b)
          v = a;
      const auto o = voxx_test::oracle_region_topology(merged, nx, ny, nz, a);
      ASSERT_EQ(o.b0, 1);
      ASSERT_EQ(u.euler, o.chi) << "trial " << trial << " regions " << a << ", " << b;
      ASSERT_EQ(u.betti2, o.b2) << "trial " << trial << " regions " << a << ", " << b;
      ASSERT_EQ(u.betti1, o.b1) << "trial " << trial << " regions " << a << ", " << b;
      ++pairsChecked;
      b2Changes += u.betti2 != shapes[std::size_t(a)].betti2 || u.betti2 != shapes[std::size_t(b)].betti2;
      b1Changes += u.betti1 != shapes[std::size_t(a)].betti1 || u.betti1 != shapes[std::size_t(b)].betti1;
    }
  }
  // The random set must make merges that change the topology, both ways.
  EXPECT_GT(pairsChecked, 2000);
  EXPECT_GT(b2Changes, 50);
  EXPECT_GT(b1Changes, 50);
}

// PreserveTopology: a dim ball inside a slightly brighter shell (means within the threshold).
// Merging them would fill the shell's cavity: refused with PreserveTopology, made without.
// Two touching bright blocks of one level (no topology at stake) merge either way.
TEST(RegionMerging, PreserveTopologyKeepsCavities)
{
  const int n = 24, dims[3] = { n, n, n };
  std::vector<float> values(std::size_t(n * n * n), 0.0f);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double r = std::sqrt((x - 8.5) * (x - 8.5) + (y - 11.5) * (y - 11.5) + (z - 11.5) * (z - 11.5));
        float v = 0.0f;
        if (r < 3.5)
          v = 90.0f; // the ball (bin 1 of width 50)
        else if (r < 7.0)
          v = 110.0f; // the shell around it (bin 2)
        if (x >= 18 && x < 22 && y >= 4 && y < 20 && z >= 4 && z < 20)
          v = x < 20 ? 290.0f : 310.0f; // two slabs (bins 5 and 6), merged by threshold
        values[std::size_t(x + n * (y + n * z))] = v;
      }
  MergeSettings s;
  s.threshold = 50;
  s.checkMap = true;
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  MergeReport report;
  ASSERT_TRUE(segment_by_intensity(values.data(), dims, s, {}, regions, count, report).ok);
  EXPECT_EQ(count, 3); // background, shell + ball, the slabs
  EXPECT_EQ(report.topologyRefusals, 0);
  s.preserveTopology = true;
  ASSERT_TRUE(segment_by_intensity(values.data(), dims, s, {}, regions, count, report).ok);
  EXPECT_EQ(report.mapCheck, "");
  EXPECT_EQ(count, 4); // background, shell, ball, the slabs
  EXPECT_GE(report.topologyRefusals, 1);
  // The shell keeps its cavity.
  const std::int32_t shell = regions[std::size_t(8 + n * (11 + n * 6))];
  const auto t = voxx_test::oracle_region_topology(regions, n, n, n, shell);
  EXPECT_EQ(t.b2, 1);
  // Size merging obeys it too: with a minimum size above the ball's, the ball stays.
  s.minimumRegionSize = 1000;
  ASSERT_TRUE(segment_by_intensity(values.data(), dims, s, {}, regions, count, report).ok);
  EXPECT_EQ(count, 4);
}

TEST(RegionMerging, ThreeLevelsWithNoise)
{
  const int n = 20;
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 6.0);
  std::vector<float> values(std::size_t(n * n * n));
  std::vector<int> truth(values.size());
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const std::size_t i = std::size_t(x + n * (y + n * z));
        const int level = (x >= 3 && x < 9 && y >= 3 && y < 17 && z >= 3 && z < 17) ? 1
          : (x >= 11 && x < 17 && y >= 3 && y < 17 && z >= 3 && z < 17)             ? 2
                                                                                      : 0;
        truth[i] = level;
        values[i] = float(30 + 100 * level + noise(rng));
      }
  const int dims[3] = { n, n, n };
  MergeSettings s;
  s.threshold = 40;
  s.minimumRegionSize = 10;
  s.checkMap = true;
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  MergeReport report;
  ASSERT_TRUE(segment_by_intensity(values.data(), dims, s, {}, regions, count, report).ok);
  EXPECT_EQ(report.mapCheck, "");
  EXPECT_EQ(count, 3);
  EXPECT_GT(report.initialRegions, 3);
  EXPECT_GT(report.thresholdMerges + report.sizeMerges, 0);
  EXPECT_LT(report.finalDarts, report.initialDarts);
  std::vector<int> found(regions.begin(), regions.end());
  EXPECT_GT(voxx_test::adjusted_rand_index(truth, found), 0.99);
  // NaN voxels form their own bin and never merge by threshold; bad thresholds are refused.
  values[0] = std::nanf("");
  ASSERT_TRUE(segment_by_intensity(values.data(), dims, s, {}, regions, count, report).ok);
  s.threshold = 0;
  EXPECT_FALSE(segment_by_intensity(values.data(), dims, s, {}, regions, count, report).ok);
}

namespace
{
// A 1-channel nuclei phantom at SNR about 5 (peak sd 200 grey levels for a contrast of 1000),
// Gaussian-smoothed (sigma 1 voxel), segmented by intensity; metrics by the oracle.
struct PhantomResult
{
  int truthObjects = 0, foundObjects = 0;
  double dice = 0, ari = 0, vi = 0;
};
PhantomResult segment_phantom(bool touching, std::uint64_t seed, double gap = 1.0)
{
  voxx::NucleiPhantomParams p;
  p.dims[0] = 112;
  p.dims[1] = 112;
  p.dims[2] = 40;
  p.numberOfNuclei = 10;
  p.numberOfChannels = 1;
  p.peakPhotons = 25; // sd at the peak about 200: SNR 5
  p.allowTouching = touching;
  p.minimumGap = touching ? 0.0 : gap; // um between nucleus surfaces
  p.seed = seed;
  voxx::NucleiPhantom ph;
  std::string error;
  EXPECT_TRUE(voxx::generate_nuclei_phantom(p, ph, error)) << error;
  const std::int64_t nx = ph.dims[0], ny = ph.dims[1], nz = ph.dims[2];
  std::vector<float> smooth(ph.intensities.size());
  voxx::ConvolutionSettings s;
  s.standardDeviation = { ph.spacing[0], ph.spacing[1], ph.spacing[2] };
  s.spacing = { ph.spacing[0], ph.spacing[1], ph.spacing[2] };
  s.boundary = voxx::BoundaryMode::Mirror;
  const voxx::Extent6 whole{ 0, nx - 1, 0, ny - 1, 0, nz - 1 };
  voxx::ImageSpan<const std::uint16_t> in{ ph.intensities.data(), whole, 1 };
  voxx::ImageSpan<float> out{ smooth.data(), whole, 1 };
  EXPECT_TRUE((voxx::convolve<std::uint16_t, float>(s, in, whole, out).ok));
  MergeSettings ms;
  ms.threshold = 400;
  ms.minimumRegionSize = 100;
  ms.checkMap = true;
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  MergeReport report;
  const int dims[3] = { int(nx), int(ny), int(nz) };
  EXPECT_TRUE(segment_by_intensity(smooth.data(), dims, ms, {}, regions, count, report).ok);
  EXPECT_EQ(report.mapCheck, "");
  // Foreground: regions brighter than halfway between background and peak; others are 0.
  std::vector<double> sum(std::size_t(count) + 1, 0.0);
  std::vector<double> n(std::size_t(count) + 1, 0.0);
  for (std::size_t i = 0; i < regions.size(); ++i)
  {
    sum[std::size_t(regions[i])] += smooth[i];
    n[std::size_t(regions[i])] += 1;
  }
  std::vector<std::int32_t> found(regions.size());
  for (std::size_t i = 0; i < regions.size(); ++i)
  {
    const std::int32_t r = regions[i];
    found[i] = sum[std::size_t(r)] / n[std::size_t(r)] > p.background + 0.5 * p.peakIntensity ? r : 0;
  }
  PhantomResult res;
  const voxx_test::ObjectMatch m = voxx_test::match_objects(ph.labels, found);
  res.truthObjects = m.truthObjects;
  res.foundObjects = m.foundObjects;
  res.dice = voxx_test::dice_foreground(ph.labels, found);
  res.ari = voxx_test::adjusted_rand_index(ph.labels, found);
  res.vi = voxx_test::variation_of_information(ph.labels, found);
  return res;
}
} // namespace

// The good side: separate nuclei at SNR 5 are found one for one, with Dice >= 0.95.
TEST(RegionMerging, SeparateNucleiAtSnr5)
{
  for (std::uint64_t seed : { 3u, 4u })
  {
    const PhantomResult r = segment_phantom(false, seed);
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_GE(r.truthObjects, 8);
    EXPECT_EQ(r.foundObjects, r.truthObjects);
    EXPECT_GE(r.dice, 0.95);
    EXPECT_GE(r.ari, 0.9);
    EXPECT_LE(r.vi, 0.3);
  }
}

// Where it fails: nuclei in contact with no darker gap merge (a mean-intensity criterion cannot
// split them), so fewer objects are found than there are nuclei, while the foreground stays
// right. This pins the documented limit.
TEST(RegionMerging, TouchingNucleiMerge)
{
  int truth = 0, found = 0;
  for (std::uint64_t seed : { 5u, 6u, 7u })
  {
    const PhantomResult r = segment_phantom(true, seed);
    EXPECT_GE(r.dice, 0.9);
    truth += r.truthObjects;
    found += r.foundObjects;
  }
  EXPECT_LT(found, truth);
}

// The stability boundary in the gap between nuclei (SNR 5, sigma 1 voxel, threshold 400):
// measured over 8 phantoms, 0.8 um and more separates every nucleus, 0.6 um loses 2 of 80, 0.4 um
// 8 of 80 (pairs merge through the blurred gap). Pinned on both sides.
TEST(RegionMerging, GapBoundary)
{
  auto objects = [](double gap, int& truth, int& found) {
    truth = found = 0;
    for (std::uint64_t seed = 3; seed < 9; ++seed)
    {
      const PhantomResult r = segment_phantom(false, seed, gap);
      truth += r.truthObjects;
      found += r.foundObjects;
    }
  };
  int truth = 0, found = 0;
  objects(0.8, truth, found);
  EXPECT_EQ(found, truth);
  objects(0.4, truth, found);
  EXPECT_LT(found, truth);
}

// EllipsoidFill against shapes whose moments are known in closed form: a digitised ball and
// an ellipsoid (anisotropic spacing) fill their moment ellipsoid; two equal touching balls fill
// 2 / 6^(1/2) = 0.816 of theirs (variances r^2/5 across, r^2/5 + r^2 along the pair); a
// rectangular box (variances L^2/12) fills 12^(3/2) / (4/3 pi 5^(3/2)) = 0.888 of its.
#include "CMap/RegionStatistics.h"

TEST(RegionStatistics, EllipsoidFillOfKnownShapes)
{
  auto fill = [](const std::vector<std::int32_t>& regions, const int dims[3], const double sp[3]) {
    std::vector<RegionStats> stats;
    region_statistics<float>(regions.data(), 1, dims, nullptr, 1, 0, stats);
    return ellipsoid_fill(stats[1], sp);
  };
  const int dims[3] = { 64, 48, 40 };
  const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
  auto at = [&](int x, int y, int z) { return std::size_t(x) + dims[0] * (std::size_t(y) + dims[1] * std::size_t(z)); };
  const double unit[3] = { 1, 1, 1 }, aniso[3] = { 0.2, 0.2, 0.5 };

  std::vector<std::int32_t> ball(n, 0), ellipsoid(n, 0), pair(n, 0), box(n, 0);
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
      {
        const double dx = x - 31.5, dy = y - 23.5, dz = z - 19.5;
        ball[at(x, y, z)] = dx * dx + dy * dy + dz * dz <= 12.0 * 12.0;
        // World semi-axes 4, 3, 6 with spacing 0.2, 0.2, 0.5: 20, 15, 12 voxels.
        ellipsoid[at(x, y, z)] = (dx / 20) * (dx / 20) + (dy / 15) * (dy / 15) + (dz / 12) * (dz / 12) <= 1.0;
        const double ax = x - 19.5, bx = x - 39.5; // centres 20 apart, radius 10: touching
        pair[at(x, y, z)] = ax * ax + dy * dy + dz * dz <= 100.0 || bx * bx + dy * dy + dz * dz <= 100.0;
        box[at(x, y, z)] = x >= 10 && x < 50 && y >= 10 && y < 30 && z >= 5 && z < 35;
      }
  EXPECT_NEAR(fill(ball, dims, unit), 1.0, 0.01);
  EXPECT_NEAR(fill(ellipsoid, dims, aniso), 1.0, 0.01);
  EXPECT_NEAR(fill(pair, dims, unit), 2.0 / std::sqrt(6.0), 0.02);
  // A box of sides a, b, c: variances a^2/12 (the voxel correction makes the discrete ones
  // exact): fill = abc / (4/3 pi 5^1.5 abc / 12^1.5) = 12^1.5 / (4/3 pi 5^1.5).
  EXPECT_NEAR(fill(box, dims, unit), std::pow(12.0, 1.5) / (4.0 / 3.0 * M_PI * std::pow(5.0, 1.5)), 1e-9);
  EXPECT_TRUE(std::isnan(ellipsoid_fill(RegionStats{}, unit)));
}

// The distance transform against brute force (every voxel against every outside voxel,
// anisotropic spacing) on random masks; splitting against the shapes' own truth.
#include "CMap/RegionSplitting.h"

TEST(RegionSplitting, DistanceTransformEqualsBruteForce)
{
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial)
  {
    const int dims[3] = { 3 + int(rng() % 6), 3 + int(rng() % 6), 2 + int(rng() % 5) };
    const double sp[3] = { 0.5 + (rng() % 4) * 0.25, 1.0, 0.3 + (rng() % 5) * 0.3 };
    const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
    std::vector<std::uint8_t> mask(n);
    for (auto& m : mask)
      m = (rng() % 10) < 8;
    std::vector<double> d;
    squared_distance_transform(mask, dims, sp, d);
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x)
        {
          const std::size_t i = std::size_t(x) + dims[0] * (std::size_t(y) + dims[1] * std::size_t(z));
          double best = std::numeric_limits<double>::infinity();
          if (mask[i])
            for (int Z = -1; Z <= dims[2]; ++Z)
              for (int Y = -1; Y <= dims[1]; ++Y)
                for (int X = -1; X <= dims[0]; ++X)
                {
                  const bool out = X < 0 || Y < 0 || Z < 0 || X >= dims[0] || Y >= dims[1] || Z >= dims[2] ||
                    !mask[std::size_t(X) + dims[0] * (std::size_t(Y) + dims[1] * std::size_t(Z))];
                  if (out)
                  {
                    const double dx = (X - x) * sp[0], dy = (Y - y) * sp[1], dz = (Z - z) * sp[2];
                    best = std::min(best, dx * dx + dy * dy + dz * dz);
                  }
                }
          else
            best = 0;
          ASSERT_NEAR(d[i], best, 1e-9) << "trial " << trial << " voxel " << x << " " << y << " " << z;
        }
  }
}

namespace
{
// The Dice coefficient of object `ball` of `truth` with the region of `regions` that overlaps it
// most (regions 1..count).
// Two balls on the line y = cy, z = cz (centres x1 and x2, squared radii q1 and q2) as one label
// (1 in 0), and the truth: voxels of ball 1 only are 1, of ball 2 only 2, the overlap as
// `firstInOverlap(a, b)` says from the two squared distances.
template <class Rule>
void two_balls(const int dims[3], double cy, double cz, double x1, double q1, double x2, double q2,
  Rule firstInOverlap, std::vector<std::int32_t>& labels, std::vector<std::int32_t>& truth)
{
  const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
  labels.assign(n, 0);
  truth.assign(n, 0);
  std::size_t i = 0;
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x, ++i)
      {
        const double dy = y - cy, dz = z - cz;
        const double a = (x - x1) * (x - x1) + dy * dy + dz * dz, b = (x - x2) * (x - x2) + dy * dy + dz * dz;
        if (a <= q1 || b <= q2)
        {
          labels[i] = 1;
          truth[i] = a <= q1 && (b > q2 || firstInOverlap(a, b)) ? 1 : 2;
        }
      }
}

double best_piece_dice(const std::vector<std::int32_t>& truth, const std::vector<std::int32_t>& regions,
  std::int32_t count, int ball)
{
  std::vector<std::int64_t> overlap(std::size_t(count) + 1, 0);
  std::int64_t size = 0;
  for (std::size_t i = 0; i < truth.size(); ++i)
    if (truth[i] == ball)
    {
      ++size;
      ++overlap[std::size_t(regions[i])];
    }
  const auto best = std::max_element(overlap.begin() + 1, overlap.end()) - overlap.begin();
  std::int64_t pieceSize = 0;
  for (const std::int32_t r : regions)
    pieceSize += r == best;
  return 2.0 * double(overlap[std::size_t(best)]) / double(size + pieceSize);
}

} // namespace

// Overlapping balls of radius 16 and 9, centres 20 apart: the small ball's depth (9) is little
// more than the neck's (about 7), below 0.6 of the large one's (16), so the former rule (cores
// deeper than 0.6 of the deepest) found one core; its dynamic (about 2 voxels, 0.2 of its depth)
// separates them. A single
// elongated ellipsoid and a ball with a ragged surface, examined whatever their fill, stay whole.
TEST(RegionSplitting, OverlappingUnequalBallsSplitByDynamics)
{
  const int dims[3] = { 64, 40, 40 };
  const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
  auto at = [&](int x, int y, int z) { return std::size_t(x) + dims[0] * (std::size_t(y) + dims[1] * std::size_t(z)); };
  std::vector<std::int32_t> labels, truth;
  // The overlap goes to the large ball.
  two_balls(dims, 19.5, 19.5, 19, 256, 39, 81, [](double, double) { return true; }, labels, truth);
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
  ASSERT_EQ(count, 2);
  SplitSettings settings;
  SplitReport report;
  ASSERT_TRUE(split_touching_regions(regions, count, dims, settings, MapOptions{}, report).ok);
  ASSERT_EQ(report.split, 1);
  ASSERT_EQ(count, 3);
  for (int ball = 1; ball <= 2; ++ball)
    EXPECT_GT(best_piece_dice(truth, regions, count, ball), 0.9) << "ball " << ball;
  // A single ellipsoid (3:1:1) and a ragged ball (surface voxels added and removed at random),
  // examined whatever their fill: one maximum each that matters, no split.
  settings.fillBelow = 2.0;
  settings.pairFillBelow = 2.0;
  std::mt19937 rng(4);
  for (int shape = 0; shape < 2; ++shape)
  {
    std::vector<std::int32_t> one(n, 0);
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x)
        {
          double r;
          if (shape == 0)
          {
            const double ex = (x - 31.5) / 27.0, ey = (y - 19.5) / 9.0, ez = (z - 19.5) / 9.0;
            r = std::sqrt(ex * ex + ey * ey + ez * ez) * 9.0;
          }
          else
            r = std::sqrt((x - 31.5) * (x - 31.5) + (y - 19.5) * (y - 19.5) + (z - 19.5) * (z - 19.5));
          const double edge = shape == 1 ? (double(rng() % 1000) / 1000.0 - 0.5) * 2.0 : 0.0;
          one[at(x, y, z)] = r + edge <= (shape == 0 ? 9.0 : 14.0);
        }
    ASSERT_TRUE(label_regions(one.data(), dims, regions, count).ok);
    const std::int32_t before = count;
    ASSERT_TRUE(split_touching_regions(regions, count, dims, settings, MapOptions{}, report).ok);
    EXPECT_GE(report.examined, 1) << "shape " << shape;
    EXPECT_EQ(report.split, 0) << "shape " << shape;
    EXPECT_EQ(count, before) << "shape " << shape;
  }
}

// Objects cut by the image's border are split too (the former rule passed over every region
// touching the border, and in the touching-nuclei phantoms most of the merged clusters did);
// the background, which reaches opposite faces along every axis, is never examined, nor is a
// ball cut by the border (one distance maximum).
TEST(RegionSplitting, PairsCutByTheBorderAreSplitTheBackgroundIsNot)
{
  const int dims[3] = { 60, 40, 30 };
  const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
  std::vector<std::int32_t> labels, truth;
  // Two balls of radius 9 and 8 in contact, centred on the plane z = 3: cut by the z = 0 face.
  two_balls(dims, 19.5, 3, 18, 81, 33, 64, [](double, double) { return true; }, labels, truth);
  // A lone ball of radius 7 cut by the x = 59 face.
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
      {
        const std::size_t i = std::size_t(x) + dims[0] * (std::size_t(y) + dims[1] * std::size_t(z));
        if (!labels[i] && (x - 57) * (x - 57) + (y - 20) * (y - 20) + (z - 20) * (z - 20) <= 49)
          labels[i] = 2;
      }
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
  ASSERT_EQ(count, 3); // background, the pair, the lone ball
  SplitReport report;
  ASSERT_TRUE(split_touching_regions(regions, count, dims, SplitSettings{}, MapOptions{}, report).ok);
  EXPECT_EQ(report.examined, 2); // the pair and the cut ball (a cut ball is no ellipsoid: fill < 0.98)
  EXPECT_EQ(report.split, 1);
  ASSERT_EQ(count, 4);
  for (int ball = 1; ball <= 2; ++ball)
    EXPECT_GT(best_piece_dice(truth, regions, count, ball), 0.95) << "ball " << ball;
  // The background keeps one id: it is region 1 (first voxel) and no voxel of 0 changed.
  for (std::size_t i = 0; i < n; ++i)
    if (labels[i] == 0)
      ASSERT_EQ(regions[i], 1);
}

// Overlaps too deep for the distance transform: a ball of radius 8 whose centre lies inside a
// ball of radius 12 (centres 10 apart) leaves one maximum (the small ball's centre is 2 deep in
// the large one), so the cores find nothing; two fitted ellipsoids do, and split it. The same
// fit leaves one ellipsoid (3:2:1, tilted), a ragged ball, a cube and a ball cut by the border
// whole (the border: what lies beyond it is not counted against either fit).
TEST(RegionSplitting, DeepOverlapSplitByTwoEllipsoids)
{
  const int dims[3] = { 64, 44, 40 };
  const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
  auto at = [&](int x, int y, int z) { return std::size_t(x) + dims[0] * (std::size_t(y) + dims[1] * std::size_t(z)); };
  std::vector<std::int32_t> labels, truth;
  // The overlap goes to the ball it lies deeper in.
  two_balls(dims, 21.5, 19.5, 22, 144, 32, 64, [](double a, double b) { return a / 144 <= b / 64; }, labels, truth);
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  SplitSettings settings;
  SplitReport report;
  // The distance cores alone: no split.
  settings.ellipsoidPairRatio = 0;
  ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
  ASSERT_TRUE(split_touching_regions(regions, count, dims, settings, MapOptions{}, report).ok);
  EXPECT_EQ(report.examined, 1);
  EXPECT_EQ(report.split, 0);
  EXPECT_EQ(count, 2);
  // With the two-ellipsoid fit: split, each ball nearly one piece.
  settings = SplitSettings{};
  ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
  ASSERT_TRUE(split_touching_regions(regions, count, dims, settings, MapOptions{}, report).ok);
  EXPECT_EQ(report.pairSplits, 1);
  ASSERT_EQ(count, 3);
  // The fit settles with the small ellipsoid a little too large (its piece 2252 voxels where the
  // truth has 1608), hence the lower bound for the small ball.
  const double d1 = best_piece_dice(truth, regions, count, 1), d2 = best_piece_dice(truth, regions, count, 2);
  std::cout << "deep overlap split by two ellipsoids: Dice " << d1 << " (large ball), " << d2 << " (small)\n";
  EXPECT_GT(d1, 0.9);
  EXPECT_GT(d2, 0.8);

  // Progress rises from 0 to 1 over both cues, and returning false aborts.
  {
    std::vector<double> seen;
    MapOptions watch;
    watch.progress = [&](double f) {
      seen.push_back(f);
      return true;
    };
    ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
    ASSERT_TRUE(split_touching_regions(regions, count, dims, SplitSettings{}, watch, report).ok);
    ASSERT_FALSE(seen.empty());
    EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
    EXPECT_GE(seen.front(), 0.0);
    EXPECT_LE(seen.back(), 1.0);
    EXPECT_GT(seen.back(), 0.8); // the second cue's rounds report too
    MapOptions stop;
    stop.progress = [](double f) { return f < 0.8; }; // stop in the second cue
    ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
    const MapStatus st = split_touching_regions(regions, count, dims, SplitSettings{}, stop, report);
    EXPECT_FALSE(st.ok);
    EXPECT_TRUE(st.aborted);
  }

  // Single objects, examined whatever their fill: never split.
  settings.fillBelow = 2.0;
  settings.pairFillBelow = 2.0;
  std::mt19937 rng(11);
  const double c = std::cos(0.5), s = std::sin(0.5);
  for (int shape = 0; shape < 4; ++shape)
  {
    std::vector<std::int32_t> one(n, 0);
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x)
        {
          const double X = x - 31.5, Y = y - 21.5, Z = z - 19.5;
          bool in = false;
          if (shape == 0)
          {
            const double u = c * X + s * Y, v = -s * X + c * Y;
            in = (u / 24) * (u / 24) + (v / 14) * (v / 14) + (Z / 8) * (Z / 8) <= 1;
          }
          else if (shape == 1)
            in = std::sqrt(X * X + Y * Y + Z * Z) + (double(rng() % 1000) / 1000.0 - 0.5) * 2.0 <= 13;
          else if (shape == 2)
            in = std::fabs(X) <= 10 && std::fabs(Y) <= 10 && std::fabs(Z) <= 10;
          else
            in = (x - 4) * (x - 4) + Y * Y + Z * Z <= 144; // cut by the x = 0 face
          one[at(x, y, z)] = in;
        }
    ASSERT_TRUE(label_regions(one.data(), dims, regions, count).ok);
    const std::int32_t before = count;
    ASSERT_TRUE(split_touching_regions(regions, count, dims, settings, MapOptions{}, report).ok);
    EXPECT_EQ(report.pairSplits, 0) << "shape " << shape;
    EXPECT_EQ(count, before) << "shape " << shape;
  }
}

TEST(RegionSplitting, TouchingBallsSplitAnEllipsoidDoesNot)
{
  const int dims[3] = { 70, 40, 40 };
  const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
  std::vector<std::int32_t> labels, truth;
  // Two balls of radius 10 and 8 in contact (centres 17 apart): one label, as merging by
  // intensity leaves them.
  two_balls(dims, 19.5, 19.5, 20, 100, 37, 64, [](double, double) { return true; }, labels, truth);
  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
  ASSERT_EQ(count, 2); // background + the pair
  SplitSettings settings;
  SplitReport report;
  ASSERT_TRUE(split_touching_regions(regions, count, dims, settings, MapOptions{}, report).ok);
  EXPECT_EQ(report.examined, 1);
  EXPECT_EQ(report.split, 1);
  ASSERT_EQ(count, 3);
  // Each ball is (nearly) one piece: Dice of the best matching piece.
  for (int ball = 1; ball <= 2; ++ball)
    EXPECT_GT(best_piece_dice(truth, regions, count, ball), 0.95) << "ball " << ball;

  // An elongated ellipsoid (fill 1) is left alone, and so is the pair when its pieces would be
  // smaller than the minimum.
  std::vector<std::int32_t> ell(n, 0);
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
      {
        const double ex = (x - 35) / 24.0, ey = (y - 19.5) / 8.0, ez = (z - 19.5) / 8.0;
        ell[std::size_t(x) + dims[0] * (std::size_t(y) + dims[1] * std::size_t(z))] = ex * ex + ey * ey + ez * ez <= 1;
      }
  ASSERT_TRUE(label_regions(ell.data(), dims, regions, count).ok);
  ASSERT_TRUE(split_touching_regions(regions, count, dims, settings, MapOptions{}, report).ok);
  EXPECT_EQ(report.examined, 0);
  EXPECT_EQ(count, 2);
  ASSERT_TRUE(label_regions(labels.data(), dims, regions, count).ok);
  settings.minimumPieceSize = 3000; // the smaller ball has about 2100 voxels
  ASSERT_TRUE(split_touching_regions(regions, count, dims, settings, MapOptions{}, report).ok);
  EXPECT_EQ(report.split, 0);
  EXPECT_EQ(count, 2);
}
