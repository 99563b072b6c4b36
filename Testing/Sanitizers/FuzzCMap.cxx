// libFuzzer target for the combinatorial-map core (Filters/Core/CMap): each input is a small
// label volume and a merge script. Bytes 0-2 give the dimensions (1-8 each), byte 3 the number of
// label values (1-8), then one byte per voxel (its label, mod that number); what is left drives
// merges of adjacent regions. For each input: label_regions, the intervoxel matrix, its round trip
// to labels, the minimal map (invariants checked), region_topology (b0 = 1, b1 and b2 >= 0, and
// the parent of every region a region or 0), then the merges, with the map's invariants checked
// after every one and the merged regions' Euler characteristics checked against a direct count.
// Anything but a clean pass (a sanitizer report, a failed check, a crash, a hang) is a finding.
#include "CMap/DirectionCode.h"
#include "CMap/MinimalMap.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace
{
[[noreturn]] void fail(const char* what, const std::string& detail = "")
{
  std::fprintf(stderr, "voxx-fuzz-cmap: %s %s\n", what, detail.c_str());
  std::abort();
}

// chi of one region by the (6,26) convention, counted directly (voxels - pairs + squares -
// cubes), independently of region_topology's scan.
long long direct_chi(const std::vector<std::int32_t>& r, const int d[3], std::int32_t id)
{
  auto in = [&](int x, int y, int z) {
    return x >= 0 && y >= 0 && z >= 0 && x < d[0] && y < d[1] && z < d[2] &&
      r[std::size_t(x + d[0] * (y + d[1] * z))] == id;
  };
  long long v = 0, e = 0, f = 0, c = 0;
  for (int z = 0; z < d[2]; ++z)
    for (int y = 0; y < d[1]; ++y)
      for (int x = 0; x < d[0]; ++x)
      {
        if (!in(x, y, z))
          continue;
        ++v;
        e += in(x + 1, y, z) + in(x, y + 1, z) + in(x, y, z + 1);
        f += (in(x + 1, y, z) && in(x, y + 1, z) && in(x + 1, y + 1, z)) +
          (in(x + 1, y, z) && in(x, y, z + 1) && in(x + 1, y, z + 1)) +
          (in(x, y + 1, z) && in(x, y, z + 1) && in(x, y + 1, z + 1));
        bool all = true;
        for (int k = 0; k < 8; ++k)
          all = all && in(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1));
        c += all;
      }
  return v - e + f - c;
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  if (size < 4)
    return 0;
  const int dims[3] = { 1 + data[0] % 8, 1 + data[1] % 8, 1 + data[2] % 8 };
  const int values = 1 + data[3] % 8;
  const std::size_t n = std::size_t(dims[0]) * dims[1] * dims[2];
  std::vector<std::uint8_t> labels(n, 0);
  std::size_t pos = 4;
  for (std::size_t i = 0; i < n; ++i)
    labels[i] = pos < size ? std::uint8_t(data[pos++] % values) : 0;

  std::vector<std::int32_t> regions;
  std::int32_t count = 0;
  if (!voxx::label_regions(labels.data(), dims, regions, count).ok)
    fail("label_regions failed");
  std::vector<std::uint8_t> matrix;
  if (!voxx::compute_intervoxel_matrix(regions.data(), dims, matrix).ok)
    fail("matrix failed");
  std::vector<std::int32_t> back;
  std::int32_t backCount = 0;
  if (!voxx::regions_from_matrix(matrix, dims, back, backCount).ok || back != regions)
    fail("matrix round trip");
  voxx::MinimalMap map;
  const voxx::MapStatus st = map.build(regions.data(), count, dims, matrix);
  if (!st.ok)
    fail("build failed:", st.message);
  std::string v = map.check_valid();
  if (!v.empty())
    fail("invalid map:", v);
  {
    // The labels' way (no region image) gives the same matrix and map, and the map's own matrix
    // builds it again.
    std::vector<std::uint8_t> fromLabels;
    if (!voxx::intervoxel_matrix_of_labels(labels.data(), dims, fromLabels).ok || fromLabels != matrix)
      fail("matrix of the labels differs from the region image's");
    voxx::MinimalMap other, again;
    if (!other.build_from_labels(labels.data(), dims, fromLabels).ok)
      fail("build from labels failed");
    if (!again.build_from_labels(labels.data(), dims, other.matrix()).ok)
      fail("build from the map's matrix failed");
    for (const voxx::MinimalMap* m : { &other, &again })
    {
      if (m->map().capacity() != map.map().capacity() || m->matrix() != map.matrix() ||
        m->faces().size() != map.faces().size())
        fail("the labels' map differs from the region image's");
      for (voxx::Dart d = 0; d < map.map().capacity(); ++d)
        if (m->map().beta1(d) != map.map().beta1(d) || m->map().beta2(d) != map.map().beta2(d) ||
          m->map().beta3(d) != map.map().beta3(d) || m->map().region(d) != map.map().region(d))
          fail("the labels' map differs from the region image's at a dart");
    }
    // The direction code of the edges, decoded onto the image's matrix: the map's own matrix.
    voxx::DirectionCode code;
    std::vector<std::uint8_t> decoded = matrix;
    if (!voxx::encode_directions(map, code).ok || !voxx::decode_directions(code, decoded).ok ||
      decoded != map.matrix())
      fail("the direction code does not give back the map's matrix");
  }
  if (map.map().count_cells(2) != map.faces().size())
    fail("faces are not single 2-cells");
  {
    const auto t = map.region_topology();
    for (std::int32_t r = 1; r <= count; ++r)
      if (t[std::size_t(r)].betti0 != 1 || t[std::size_t(r)].betti1 < 0 || t[std::size_t(r)].betti2 < 0 ||
        t[std::size_t(r)].parent < 0 || t[std::size_t(r)].parent > count || t[std::size_t(r)].parent == r)
        fail("bad topology of region", std::to_string(r));
  }
  // Merges driven by the remaining bytes: pick a live face between two image regions.
  for (; pos < size; ++pos)
  {
    std::vector<std::pair<std::int32_t, std::int32_t>> pairs;
    for (std::size_t f = 0; f < map.faces().size(); ++f)
      if (map.face_alive(std::int32_t(f)) && map.find_face(std::int32_t(f)) == std::int32_t(f))
      {
        const std::int32_t a = map.find_region(map.faces()[f].regionA),
                           b = map.find_region(map.faces()[f].regionB);
        if (a > 0 && b > 0 && a != b)
          pairs.push_back({ a, b });
      }
    if (pairs.empty())
      break;
    const auto [a, b] = pairs[data[pos] % pairs.size()];
    if (!map.merge_regions(a, b))
      fail("merge of adjacent regions refused");
    v = map.check_valid();
    if (!v.empty())
      fail("invalid map after a merge:", v);
  }
  std::vector<std::int32_t> merged(n);
  for (std::size_t i = 0; i < n; ++i)
    merged[i] = map.find_region(regions[i]);
  const auto t = map.region_topology();
  for (std::int32_t r = 1; r <= count; ++r)
    if (map.find_region(r) == r && t[std::size_t(r)].voxels > 0 &&
      t[std::size_t(r)].euler != direct_chi(merged, dims, r))
      fail("Euler characteristic of merged region", std::to_string(r));
  return 0;
}
