// Segmentation of a grey image by region merging over the adjacency of its minimal map (after
// the Voxx 3 thesis, chapter 3). Plain C++17, no VTK.
//
//   1. Initial partition: 6-connected components of voxels whose values fall in the same bin of
//      width `threshold` (NaN voxels form their own bin).
//   2. The minimal map of that partition; region adjacency is read from its live faces.
//   3. Merging, most similar pair first: two adjacent regions merge while their mean values differ
//      by at most `threshold` (means updated after each merge).
//   4. Regions smaller than `minimumRegionSize` voxels merge into the adjacent region of closest
//      mean, smallest first, whatever the threshold.
// With `preserveTopology`, a merge (of either kind) is made only if the union has the Betti
// numbers of both regions (b0 = 1, b1, b2 by the (6,26) convention of MinimalMap.h): no merge
// fills a cavity, closes a tunnel or encloses a new one. Each candidate is checked exactly by
// union_topology below before the map is touched.
// Every merge updates the map in place (MinimalMap::merge_regions: the faces between the two
// regions go, then the edges and vertices that became of degree 2), so later merges read the
// adjacency of the current partition from it. The result is a region image numbered as
// label_regions numbers (1..N, first appearance).
#ifndef voxx_RegionMerging_h
#define voxx_RegionMerging_h

#include "CMap/MinimalMap.h"

#include <functional>

namespace voxx
{

struct MergeSettings
{
  double threshold = 1.0;            // > 0, in the image's value units
  std::int64_t minimumRegionSize = 1; // voxels; 1 = no size merging
  bool checkMap = false;               // run the map's invariant checker at the end (tests)
  bool preserveTopology = false;       // refuse merges that change either region's Betti numbers
};

struct MergeReport
{
  std::int32_t initialRegions = 0;
  std::int32_t finalRegions = 0;
  std::int64_t thresholdMerges = 0;
  std::int64_t sizeMerges = 0;
  std::uint64_t initialDarts = 0; // darts of the initial partition's minimal map
  std::uint64_t finalDarts = 0;   // darts of that map after all the in-place merges
  std::string mapCheck;           // is_valid() of the merged map when checkMap is set ("" = valid)
  std::int64_t topologyRefusals = 0; // merges refused by preserveTopology
};

// What union_topology needs of a region: its bounding box (x0, x1, y0, y1, z0, z1, inclusive),
// Euler characteristic and Betti numbers (b0 = 1).
struct RegionShape
{
  int bounds[6] = { 0, -1, 0, -1, 0, -1 };
  std::int64_t euler = 0, betti1 = 0, betti2 = 0;
};

// The shape of the union of two face-adjacent regions a and b of `image` (region ids, current
// region of a voxel = find(image[voxel]); no voxel of id 0), from theirs, without scanning the
// union: chi(a u b) = chi(a) + chi(b) - the cells (face-adjacent pairs, 2x2 squares, 2x2x2
// blocks inside the union) that hold voxels of both, counted around the region with the smaller
// box; b2(a u b) = b2(big) - [the component K of big's complement holding small is a cavity] +
// the bounded components of K without small, found by a 26-connected flood from small's
// surroundings that stops in any region touching the image border (those components reach the
// outside); b1 = 1 + b2 - chi. `shapes` is indexed by current region id (the bounding boxes of
// the others tell which touch the border); `mark` is scratch of one int32 per voxel, zero on
// entry and on exit.
RegionShape union_topology(const std::int32_t* image, const int dims[3],
  const std::function<std::int32_t(std::int32_t)>& find, std::int32_t a, std::int32_t b,
  const std::vector<RegionShape>& shapes, std::vector<std::int32_t>& mark);

MapStatus segment_by_intensity(const float* values, const int dims[3], const MergeSettings& settings,
  const MapOptions& options, std::vector<std::int32_t>& regions, std::int32_t& numberOfRegions,
  MergeReport& report);

} // namespace voxx

#endif
