// The minimal combinatorial map of a 3D partition (Damiand, CVIU 2008; the Voxx 3 thesis,
// chapter 3), its intervoxel matrix (thesis section 3.2.6), and the per-region topology
// (Euler characteristic, Betti numbers, inclusion tree). Plain C++17, no VTK.
//
// Geometry. An nx x ny x nz image has (nx+1)(ny+1)(nz+1) pointels (corners), index
// p = x + (nx+1)(y + (ny+1) z). The surfel (p, a) is the unit square with corner p normal to
// axis a, between the voxels p - e_a and p (a voxel is named by its minimum corner); the linel
// (p, a) is the unit segment from p to p + e_a. Voxels outside the image belong to region 0,
// the infinite region; image regions are numbered 1..N.
//
// Levels (darts counted at each, as the thesis reports them): level 0 is the map of all voxel
// cubes (24 darts a voxel); level 1 removes the faces between voxels of one region (8 darts per
// remaining surfel); level 2 removes the edges of degree 2 (faces merge), keeping "fictive"
// edges where removal would disconnect a face's boundary (the kept ones, each linel an edge);
// level 3 removes the vertices of degree 2 = the minimal map. Levels 0-2 are never built: their
// dart counts follow from the intervoxel matrix; level 3 is built directly from it, face by face
// (a union-find over surfels gives faces and the fictive edges in one scan), so no map larger
// than the minimal one exists in memory.
//
// Memory. From a label image the whole way needs no per-voxel array beside the input but the
// matrix (1 byte a pointel): intervoxel_matrix_of_labels reads the labels directly, and
// build_from_labels numbers the regions with a union-find over two planes of provisional ids and
// keeps the fictive edges and the final vertices in the matrix itself. While it runs it adds a
// face id per boundary surfel (4 bytes), a rank index (4 bytes per 64 pointels) and the darts'
// tables; the region image (4 bytes a voxel) exists only if the caller makes one (label_regions,
// region_planes, regions_from_matrix).
#ifndef voxx_MinimalMap_h
#define voxx_MinimalMap_h

#include "CMap/CombinatorialMap.h"
#include "CMap/IntervoxelGeometry.h"

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <unordered_map>
#include <vector>

namespace voxx
{

// The bits of one intervoxel-matrix entry (MatrixBits: kFaceX..kVertex) are defined in
// CMap/IntervoxelGeometry.h, with the per-pointel geometry that the CUDA twin shares.

struct MapStatus
{
  bool ok = true;
  bool aborted = false;
  std::string message;
  static MapStatus failure(std::string m) { return MapStatus{ false, false, std::move(m) }; }
};

struct MapOptions
{
  // Progress in [0, 1] on the calling thread; returning false aborts.
  std::function<bool(double)> progress;
  int numberOfThreads = 0; // 0: hardware concurrency
  // Refuse with a clear error when the minimal map would exceed this many darts or the image
  // this many voxels. The map keeps 29 bytes a dart (four betas, vertex, region, face, flags);
  // building it peaks near 130 bytes a dart (slot tables), so the default (2^25 darts) stays
  // under about 4.5 GB. A lower bound from the matrix is checked before any work, the exact
  // count before the darts are made.
  std::uint64_t maximumDarts = std::uint64_t(1) << 25;
  std::uint64_t maximumVoxels = std::uint64_t(1) << 31;
};

// 6-connected components of equal labels, numbered 1..N in order of first appearance in an
// x-fastest scan. `regions` is resized to the voxel count. Works for any integer label type.
template <class Label>
MapStatus label_regions(const Label* labels, const int dims[3], std::vector<std::int32_t>& regions,
  std::int32_t& numberOfRegions, const MapOptions& options = {});

// The intervoxel matrix of a region image (as label_regions makes it: 1..N, no 0 inside).
MapStatus compute_intervoxel_matrix(const std::int32_t* regions, const int dims[3],
  std::vector<std::uint8_t>& matrix, const MapOptions& options = {});

// The same matrix straight from a label image (the regions are the 6-connected components of
// equal labels; any value, 0 included, is a label), bit for bit the matrix of its region image,
// without making that image. Labels of 8 and 16 bits are compared as 32-bit values, of 32 bits
// as 64-bit ones; 64-bit labels need one value that no voxel has (the smallest minus one or the
// largest plus one), and an image holding both extremes of the type is refused with a message.
template <class Label>
MapStatus intervoxel_matrix_of_labels(const Label* labels, const int dims[3],
  std::vector<std::uint8_t>& matrix, const MapOptions& options = {});

// Back from the matrix to the partition: 6-connected voxel components not separated by a face
// bit, numbered like label_regions (so a round trip gives back the same region image).
MapStatus regions_from_matrix(const std::vector<std::uint8_t>& matrix, const int dims[3],
  std::vector<std::int32_t>& regions, std::int32_t& numberOfRegions);

struct LevelCounts
{
  std::uint64_t level0 = 0, level1 = 0, level2 = 0, level3 = 0; // darts
  std::uint64_t surfels = 0, keptLinels = 0, fictiveLinels = 0, vertices = 0;
};

struct RegionTopology
{
  std::int64_t voxels = 0, faceAdjacentPairs = 0, squares = 0, cubes = 0;
  std::int64_t euler = 0, betti0 = 0, betti1 = 0, betti2 = 0;
  std::int32_t parent = 0; // enclosing region in the inclusion tree (0: the infinite region)
  std::int32_t boundaryFaces = 0; // faces of the minimal map around the region
  std::int32_t volumes = 0;       // 3-cells (boundary surfaces) of the region in the map
  std::vector<std::int32_t> adjacent; // sorted adjacent region ids (0 = outside the image)
};

struct MapFace
{
  std::int32_t regionA = 0, regionB = 0; // regionA: the lower voxel of its first surfel
  std::uint32_t surfels = 0;
  Dart dartA = kNullDart, dartB = kNullDart; // one dart on each side
};

class MinimalMap
{
public:
  // Builds the minimal map of the label image `labels` (regions: 6-connected components of
  // equal labels, numbered as label_regions numbers them) whose intervoxel matrix is `matrix`
  // (intervoxel_matrix_of_labels, or compute_intervoxel_matrix of its region image, or the
  // matrix() of a map built from it before). Takes the matrix; reads the labels during the call
  // only and keeps no region image (regions() is empty; region_planes gives the ids).
  template <class Label>
  MapStatus build_from_labels(const Label* labels, const int dims[3], std::vector<std::uint8_t> matrix,
    const MapOptions& options = {});
  // Builds the minimal map of `regions` (from label_regions: 1..N in order of first appearance;
  // refused otherwise) whose intervoxel matrix is `matrix`. Keeps a copy of the regions and takes
  // the matrix.
  MapStatus build(const std::int32_t* regions, std::int32_t numberOfRegions, const int dims[3],
    std::vector<std::uint8_t> matrix, const MapOptions& options = {});
  // The same, taking over the region image (no copy).
  MapStatus build(std::vector<std::int32_t>&& regions, std::int32_t numberOfRegions,
    const int dims[3], std::vector<std::uint8_t> matrix, const MapOptions& options = {});

  const CombinatorialMap3& map() const { return map_; }
  CombinatorialMap3& map() { return map_; }
  // The intervoxel matrix of the map (thesis section 3.2.6): the image's face bits, an edge bit
  // on every map edge (fictive ones included: degree-2 linels with the bit set) and a vertex bit
  // on every map vertex. Building from it again gives the same map.
  const std::vector<std::uint8_t>& matrix() const { return matrix_; }
  // The region image the map was built with (build), empty after build_from_labels.
  const std::vector<std::int32_t>& regions() const { return regions_; }
  // Hands the region image back to the caller (moved out, no copy). The map then works as one
  // built from labels (region_topology and region_planes read the matrix instead).
  std::vector<std::int32_t> release_regions() { return std::move(regions_); }
  // The region ids of the map as built (before merges), voxel plane by voxel plane: f(z, ids)
  // with the nx * ny ids of plane z, x fastest, for z = 0 .. nz - 1, from the matrix's face
  // bits (a labelling over two planes of provisional ids, with the build's provisional-id table
  // when it kept one, else a first pass with unions to make it; no image is made). f returning
  // false stops the scan.
  void region_planes(const std::function<bool(int, const std::int32_t*)>& f) const;
  std::int32_t number_of_regions() const { return numberOfRegions_; }
  const std::vector<MapFace>& faces() const { return faces_; }
  const LevelCounts& counts() const { return counts_; }
  const int* dims() const { return dims_; }

  // Per-region topology for regions 1..N (index 0 describes the infinite region and is left
  // mostly empty). Euler characteristic by the (6,26) convention (voxels - face-adjacent pairs
  // + 2x2 squares - 2x2x2 blocks, counted in one scan); b0 = 1; b2 = enclosed cavities = the
  // region's boundary surfaces (3-cells of the map) that do not reach its outer one through a
  // shared vertex, minus one; b1 = b0 + b2 - chi; parent from the map's volumes (inclusion tree).
  std::vector<RegionTopology> region_topology();

  // ---- incremental region merging (the map is updated, not rebuilt) ----
  // Merges region `absorbed` into region `keep` (current ids, adjacent, both >= 1): removes
  // every face between them (their two volumes become one), then every edge left with two
  // different faces (the faces merge) or dangling inside one face, then every vertex left
  // with two edges, until none is left; an edge with one face on both sides that is not
  // dangling stays (fictive). Returns false, changing nothing, if the regions are not adjacent.
  // Darts keep their original region/face ids; find_region/find_face resolve them.
  bool merge_regions(std::int32_t keep, std::int32_t absorbed);
  std::int32_t find_region(std::int32_t r) const;
  // The current regions adjacent to region r through live faces (sorted, 0 = outside).
  std::vector<std::int32_t> neighbours(std::int32_t r);
  // An upper bound of the faces around region r (its face list, dead entries included).
  std::size_t face_list_size(std::int32_t r) const
  {
    return regionFaces_.empty() ? 0 : regionFaces_[std::size_t(find_region(r))].size();
  }
  std::int32_t find_face(std::int32_t f) const;
  bool face_alive(std::int32_t f) const { return faceAlive_.empty() || faceAlive_[std::size_t(f)]; }
  // is_valid() of the map with region and face ids resolved.
  std::string check_valid() const;
  // Darts removed by merges so far, by kind of cell removed.
  struct MergeCounts
  {
    std::uint64_t faces = 0, edges = 0, vertices = 0, darts = 0;
  };
  const MergeCounts& merge_counts() const { return mergeCounts_; }

  // Geometry for display (valid for the map as built, before any merge): the surfels of every
  // face (callback(face id, pointel, normal axis); the face ids are found again by the build's
  // union-find, 4 bytes a surfel while it runs), and the map edges as pointel chains (fictive:
  // inside one face).
  void for_each_surfel(const std::function<void(std::int32_t, std::uint32_t, int)>& f) const;
  struct EdgeChain
  {
    std::vector<std::uint32_t> pointels;
    bool fictive = false;
  };
  std::vector<EdgeChain> edge_chains() const;
  std::uint32_t pointel_index(int x, int y, int z) const
  {
    return std::uint32_t(x) + std::uint32_t(dims_[0] + 1) * (std::uint32_t(y) + std::uint32_t(dims_[1] + 1) * std::uint32_t(z));
  }
  std::array<int, 3> pointel_coords(std::uint32_t p) const;

private:
  CombinatorialMap3 map_;
  std::vector<std::uint8_t> matrix_;
  std::vector<std::int32_t> regions_;
  std::vector<MapFace> faces_;
  // Per region, the face through the -z surfel of its first voxel in scan order (its outer
  // boundary: region_topology's inclusion tree).
  std::vector<std::int32_t> outerFace_;
  // The region of each provisional id of the build's labelling (region_planes), when small.
  std::vector<std::int32_t> provisionalRegion_;
  std::int32_t numberOfRegions_ = 0;
  int dims_[3] = { 0, 0, 0 };
  LevelCounts counts_;

  // Merging state.
  mutable std::vector<std::int32_t> regionParent_, faceParent_;
  std::vector<std::uint8_t> faceAlive_;
  std::vector<std::vector<std::int32_t>> regionFaces_;
  std::vector<Dart> faceRep_;
  MergeCounts mergeCounts_;
  bool merged_ = false;
  // Live darts starting at each vertex pointel: a pointel where darts of another vertex orbit
  // remain (a pinch) keeps its vertex, so that volumes of one region touching there stay
  // recognisable as bounding one cavity.
  std::unordered_map<std::uint32_t, std::uint32_t> pointelDarts_;
  void erase_counted(Dart d);
  void init_merging();
  bool remove_edge_if_possible(Dart x, std::vector<Dart>& touched);
  bool remove_vertex_if_possible(Dart x);
  // The build: sameLabel(i, j) says whether voxels i and j (linear indices) have one label.
  MapStatus build_core(const std::function<bool(std::size_t, std::size_t)>& sameLabel, const int dims[3],
    std::vector<std::uint8_t> matrix, const MapOptions& options, std::int32_t expectedRegions);
};

// Tests whether two maps are isomorphic as combinatorial maps with their region partition
// (a bijection of darts commuting with beta1, beta2, beta3; region ids may be renamed
// consistently). Returns "" when isomorphic, else why not.
std::string map_isomorphism(const CombinatorialMap3& a, const CombinatorialMap3& b);

} // namespace voxx

#endif
