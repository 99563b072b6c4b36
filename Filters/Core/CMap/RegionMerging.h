// Segmentation of a grey image by region merging over the adjacency of its minimal map (after
// the Voxx 3 thesis, chapter 3). Plain C++17, no VTK.
//
//   1. Initial partition: 6-connected components of voxels whose values fall in the same bin of
//      width `threshold` (NaN voxels form their own bin).
//   2. The minimal map of that partition gives the region adjacency (its faces).
//   3. Merging, most similar pair first: two adjacent regions merge while their mean values differ
//      by at most `threshold` (means updated after each merge).
//   4. Regions smaller than `minimumRegionSize` voxels merge into the adjacent region of closest
//      mean, smallest first, whatever the threshold.
// The result is a region image numbered as label_regions numbers (1..N, first appearance); the
// caller builds its minimal map (the map of the merged partition is built once, after merging:
// updating the map in place after each merge is not implemented).
#ifndef voxx_RegionMerging_h
#define voxx_RegionMerging_h

#include "CMap/MinimalMap.h"

namespace voxx
{

struct MergeSettings
{
  double threshold = 1.0;            // > 0, in the image's value units
  std::int64_t minimumRegionSize = 1; // voxels; 1 = no size merging
};

struct MergeReport
{
  std::int32_t initialRegions = 0;
  std::int32_t finalRegions = 0;
  std::int64_t thresholdMerges = 0;
  std::int64_t sizeMerges = 0;
  std::uint64_t initialDarts = 0; // darts of the initial partition's minimal map
};

MapStatus segment_by_intensity(const float* values, const int dims[3], const MergeSettings& settings,
  const MapOptions& options, std::vector<std::int32_t>& regions, std::int32_t& numberOfRegions,
  MergeReport& report);

} // namespace voxx

#endif
