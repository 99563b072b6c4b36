// Splitting regions that are objects in contact, merged (plain C++17, no VTK).
//
// Merging by mean intensity cannot part two nuclei that touch: nothing dimmer lies between
// them. Such a merged region is no ellipsoid (RegionStatistics.h, ellipsoid_fill: two equal
// touching balls fill 0.82 of their moment ellipsoid, a lone ellipsoid 1), and its distance
// transform has one core per object: deep inside each ball, shallow at the neck between them.
//
// For every region that is not a background (one reaching two opposite faces of the image along
// two axes or more; objects cut by the image's border are examined) of at least
// `minimumPieceSize` voxels per expected piece whose fill is below `fillBelow`:
//   1. the exact Euclidean distance transform of the region (to its complement, in world units:
//      anisotropic spacing), by separable lower envelopes of parabolas (Felzenszwalb and
//      Huttenlocher, "Distance transforms of sampled functions", Theory of Computing 8, 2012);
//   2. cores: the maxima of the depth whose dynamic (how far the depth falls on the way from
//      the maximum to a deeper one) is at least `dynamicFraction` of the maximum's depth and at
//      least `minimumDynamicVoxels` times the smallest voxel spacing; a small object overlapping a large one keeps its core as long as
//      the neck between them is shallower than (1 - dynamicFraction) of its own depth;
//   3. with two or more cores, each voxel of the region goes to the core it is reached from
//      first by flooding the distance transform from the top down (a watershed of -distance
//      seeded at the cores, 6-connected);
//   4. a piece smaller than `minimumPieceSize` voxels gives up its core (the smallest first) and
//      the flood is run again; the split stands if two pieces or more are left;
//   5. then, for overlaps too deep to leave a second maximum: every region but backgrounds (the
//      pieces of step 4 included) whose fill is below `pairFillBelow` is fitted
//      with two solid ellipsoids (each voxel to the one it lies deeper in, by normalised radius;
//      each ellipsoid refitted from the moments of its side, from the halves across the principal
//      axis, until no voxel moves) and split between them when the voxels on which their union
//      and the region disagree are at most `ellipsoidPairRatio` of those of its one moment
//      ellipsoid, both sides have `minimumPieceSize` voxels and are 6-connected; the pieces are
//      examined again, `ellipsoidPairRounds` rounds at most.
// The pieces get new ids; the result is renumbered as label_regions numbers (1..N, first
// appearance, each region 6-connected).
#ifndef voxx_RegionSplitting_h
#define voxx_RegionSplitting_h

#include "CMap/MinimalMap.h"

namespace voxx
{

struct SplitSettings
{
  // Examine regions filling less of their moment ellipsoid. Two overlapping nuclei can fill 0.96
  // of theirs, so only near-perfect ellipsoids are passed over; the dynamics decide.
  double fillBelow = 0.98;
  double dynamicFraction = 0.05;     // cores: maxima whose dynamic is this fraction of their depth
  double minimumDynamicVoxels = 1.0; // and at least this many voxels (of the smallest spacing)
  std::int64_t minimumPieceSize = 64; // voxels
  // The second cue (backgrounds apart): split a region between two fitted
  // solid ellipsoids when the voxels their union and the region disagree on are at most this
  // fraction of those of its one moment ellipsoid (0: off), for up to this many rounds.
  // 0.6: on the touching-nuclei phantoms at SNR 5 (five seeds) 0.8 over-splits (45 objects for
  // 40 nuclei on one seed) and 0.7 once; 0.6 never did, and no separate nucleus is split.
  double ellipsoidPairRatio = 0.6;
  int ellipsoidPairRounds = 3;
  // Regions filling less of their moment ellipsoid are fitted (a small nucleus deep in a large
  // one can leave 0.98; lone phantom nuclei fill 0.985-0.995 and the ratio keeps them whole).
  double pairFillBelow = 0.99;
  // Larger regions (far beyond any nucleus) are not fitted: the fit costs tens of passes over
  // the region.
  std::int64_t pairMaximumVoxels = std::int64_t(1) << 22;
  double spacing[3] = { 1, 1, 1 };
};

struct SplitReport
{
  std::int32_t examined = 0; // regions below fillBelow, backgrounds apart
  std::int32_t split = 0;    // of those, split
  std::int32_t piecesAdded = 0;
  std::int32_t pairSplits = 0; // splits by the two-ellipsoid fit
};

// The settings the segmenter uses: pieces of at least max(minimumRegionSize, 64) voxels, the
// image's spacing, the other defaults.
SplitSettings split_settings_for(std::int64_t minimumRegionSize, const double spacing[3]);

// `regions` (1..numberOfRegions, as label_regions numbers them) is changed in place and
// renumbered; numberOfRegions updated.
MapStatus split_touching_regions(std::vector<std::int32_t>& regions, std::int32_t& numberOfRegions,
  const int dims[3], const SplitSettings& settings, const MapOptions& options, SplitReport& report);

// The exact squared Euclidean distance from every voxel of `mask` (non-zero) to the nearest
// voxel outside it, in world units squared (`spacing`); voxels beyond the box count as outside.
// 0 outside the mask.
void squared_distance_transform(const std::vector<std::uint8_t>& mask, const int dims[3],
  const double spacing[3], std::vector<double>& distance);

} // namespace voxx

#endif
