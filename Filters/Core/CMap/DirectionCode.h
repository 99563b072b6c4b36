// The direction code of a minimal map's edges (the Voxx 3 thesis, section 3.2.6, after Damiand,
// CVIU 2008): every edge of the map, the fictive ones included, as the chain of its linels'
// directions, 3 bits a linel. Plain C++17, no VTK.
//
// Why. The intervoxel matrix of an image (compute_intervoxel_matrix, intervoxel_matrix_of_labels)
// holds the faces, and the edges where three or four surfels meet; it cannot hold the fictive
// edges, which the build chooses (where they attach depends on the scan). The direction code
// keeps every edge the map has: with the image's face bits it gives back the map's own matrix
// (MinimalMap::matrix(), its edge bits with the fictive edges and its vertex bits) byte for byte,
// hence the same map dart for dart, without choosing fictive edges again. Stored beside a label
// image, it is the map in a few bits an edge linel.
//
// Layout. Symbols of 3 bits, packed least significant bit first: 0..5 a step along +x, -x, +y,
// -y, +z, -z; 7 ends the current edge; 6 is never written (a decoder refuses it). Edge k starts
// at pointel starts(k) (a vertex) and its steps follow until its 7; the edges come in the order
// MinimalMap::edge_chains gives (their start pointels ascending), and the starts are stored as
// differences from the previous start in LEB128 (7 bits a byte, high bit: more follow). A loop
// ends where it starts. The map's vertices are the ends of its edges (every vertex has one).
#ifndef voxx_DirectionCode_h
#define voxx_DirectionCode_h

#include "CMap/MinimalMap.h"

#include <cstdint>
#include <vector>

namespace voxx
{

struct DirectionCode
{
  int dims[3] = { 0, 0, 0 };          // the image's voxels
  std::uint64_t edges = 0;            // chains (map edges)
  std::uint64_t numberOfSymbols = 0;  // steps and ends: linels + edges
  std::uint64_t fictiveEdges = 0;     // of the edges, those inside one face (information only)
  std::vector<std::uint8_t> starts;   // LEB128 differences of the start pointels
  std::vector<std::uint8_t> symbols;  // ceil(3 * numberOfSymbols / 8) bytes
  std::size_t bytes() const { return starts.size() + symbols.size(); }
};

// Encodes the edges of `map` as built (before any merge: merges change the map, not its
// matrix, and are refused with a message).
MapStatus encode_directions(const MinimalMap& map, DirectionCode& code);

// Writes the code's edges into `matrix`: its face bits must be those of the image the map was
// built from ((nx+1)(ny+1)(nz+1) bytes); its edge and vertex bits are replaced by the code's.
// The code is checked as it is read, and refused with a message naming the problem (symbol and
// edge) when a step leaves the grid, a linel lies on fewer than two surfels, an edge is empty,
// the streams are short or too long, or a linel where three or more surfels meet (an edge of
// every map of this image) is missing. On failure `matrix` is left as it was.
MapStatus decode_directions(const DirectionCode& code, std::vector<std::uint8_t>& matrix);

} // namespace voxx

#endif
