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
// Every merge updates the map in place (MinimalMap::merge_regions: the faces between the two
// regions go, then the edges and vertices that became of degree 2), so later merges read the
// adjacency of the current partition from it. The result is a region image numbered as
// label_regions numbers (1..N, first appearance).
#ifndef voxx_RegionMerging_h
#define voxx_RegionMerging_h

#include "CMap/MinimalMap.h"

namespace voxx
{

struct MergeSettings
{
  double threshold = 1.0;            // > 0, in the image's value units
  std::int64_t minimumRegionSize = 1; // voxels; 1 = no size merging
  bool checkMap = false;               // run the map's invariant checker at the end (tests)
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
};

MapStatus segment_by_intensity(const float* values, const int dims[3], const MergeSettings& settings,
  const MapOptions& options, std::vector<std::int32_t>& regions, std::int32_t& numberOfRegions,
  MergeReport& report);

} // namespace voxx

#endif
