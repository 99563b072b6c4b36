#include "CMap/DirectionCode.h"

#include "CMap/IntervoxelGeometry.h"

#include <string>

namespace voxx
{

namespace
{

constexpr std::uint8_t kEndSymbol = 7;

void put_symbol(std::vector<std::uint8_t>& out, std::uint64_t& n, std::uint8_t s)
{
  const std::uint64_t bit = 3 * n;
  const std::size_t byte = std::size_t(bit / 8);
  const unsigned shift = unsigned(bit % 8);
  if (out.size() < byte + 2)
    out.resize(byte + 2, 0);
  out[byte] = std::uint8_t(out[byte] | (s << shift));
  if (shift > 5)
    out[byte + 1] = std::uint8_t(out[byte + 1] | (s >> (8 - shift)));
  ++n;
}

std::uint8_t get_symbol(const std::vector<std::uint8_t>& in, std::uint64_t n)
{
  const std::uint64_t bit = 3 * n;
  const std::size_t byte = std::size_t(bit / 8);
  const unsigned shift = unsigned(bit % 8);
  unsigned v = unsigned(in[byte]) >> shift;
  if (shift > 5)
    v |= unsigned(in[byte + 1]) << (8 - shift);
  return std::uint8_t(v & 7u);
}

void put_leb128(std::vector<std::uint8_t>& out, std::uint64_t v)
{
  do
  {
    std::uint8_t b = std::uint8_t(v & 0x7Fu);
    v >>= 7;
    if (v)
      b = std::uint8_t(b | 0x80u);
    out.push_back(b);
  } while (v);
}

std::string linel_name(const int p[3], int a)
{
  return "(" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " + std::to_string(p[2]) + ") along " +
    "xyz"[a];
}

} // namespace

MapStatus encode_directions(const MinimalMap& map, DirectionCode& code)
{
  code = DirectionCode{};
  if (map.merge_counts().darts > 0 || map.merge_counts().faces > 0)
    return MapStatus::failure("direction code: the map has been merged; encode it as built");
  const int* dims = map.dims();
  for (int a = 0; a < 3; ++a)
    code.dims[a] = dims[a];
  if (map.map().number_of_darts() == 0)
    return MapStatus::failure("direction code: the map is empty");
  const std::uint64_t PX = std::uint64_t(dims[0]) + 1, PY = std::uint64_t(dims[1]) + 1;
  std::uint64_t previous = 0;
  for (const MinimalMap::EdgeChain& chain : map.edge_chains())
  {
    if (chain.pointels.size() < 2)
      return MapStatus::failure("direction code: an edge of the map has no linel");
    const std::uint64_t start = chain.pointels.front();
    if (start < previous)
      return MapStatus::failure("direction code: edges out of order");
    put_leb128(code.starts, start - previous);
    previous = start;
    for (std::size_t i = 1; i < chain.pointels.size(); ++i)
    {
      const std::int64_t d = std::int64_t(chain.pointels[i]) - std::int64_t(chain.pointels[i - 1]);
      std::uint8_t s;
      if (d == 1)
        s = 0;
      else if (d == -1)
        s = 1;
      else if (d == std::int64_t(PX))
        s = 2;
      else if (d == -std::int64_t(PX))
        s = 3;
      else if (d == std::int64_t(PX * PY))
        s = 4;
      else if (d == -std::int64_t(PX * PY))
        s = 5;
      else
        return MapStatus::failure("direction code: two consecutive pointels of an edge are not neighbours");
      put_symbol(code.symbols, code.numberOfSymbols, s);
    }
    put_symbol(code.symbols, code.numberOfSymbols, kEndSymbol);
    ++code.edges;
    code.fictiveEdges += chain.fictive ? 1 : 0;
  }
  code.symbols.resize(std::size_t((3 * code.numberOfSymbols + 7) / 8));
  code.symbols.shrink_to_fit();
  return MapStatus{};
}

MapStatus decode_directions(const DirectionCode& code, std::vector<std::uint8_t>& matrix)
{
  const auto fail = [](const std::string& m) { return MapStatus::failure("direction code: " + m); };
  const int* n = code.dims;
  if (n[0] < 1 || n[1] < 1 || n[2] < 1)
    return fail("bad image dimensions");
  const int P[3] = { n[0] + 1, n[1] + 1, n[2] + 1 };
  const std::uint64_t pointels = std::uint64_t(P[0]) * std::uint64_t(P[1]) * std::uint64_t(P[2]);
  if (matrix.size() != pointels)
    return fail("the matrix has " + std::to_string(matrix.size()) + " entries, the code's image " +
      std::to_string(pointels) + " pointels");
  // Every edge has a linel and the grid has fewer than 3 linels a pointel: at most 6 symbols a
  // pointel (checked first, so that no count below can overflow).
  if (code.numberOfSymbols > 6 * pointels)
    return fail("more symbols than the grid has linels and edges");
  if (code.symbols.size() < (3 * code.numberOfSymbols + 7) / 8)
    return fail("the symbol stream is shorter than its count");
  if (code.edges == 0 || code.edges > code.numberOfSymbols / 2)
    return fail("no edges, or more edges than their symbols allow");

  std::vector<std::uint8_t> M(matrix);
  for (auto& m : M)
    m = std::uint8_t(m & (kFaceX | kFaceY | kFaceZ));
  // What the code has written, per pointel: bits 0-2 its linels, bit 3 the end of an edge, bit 4
  // an edge passing through. A linel written twice, or an edge passing a pointel where another
  // edge ends or passes, is refused.
  std::vector<std::uint8_t> seen(M.size(), 0);
  const intervoxel::Geo g{ { n[0], n[1], n[2] }, { P[0], P[1], P[2] }, M.data() };
  std::size_t startByte = 0;
  std::uint64_t start = 0, symbol = 0;
  for (std::uint64_t e = 0; e < code.edges; ++e)
  {
    std::uint64_t delta = 0;
    for (int shift = 0;; shift += 7)
    {
      if (startByte >= code.starts.size() || shift > 63)
        return fail("the start of edge " + std::to_string(e) + " is missing or malformed");
      const std::uint8_t b = code.starts[startByte++];
      delta |= std::uint64_t(b & 0x7Fu) << shift;
      if (!(b & 0x80u))
        break;
    }
    if (delta >= pointels - start)
      return fail("edge " + std::to_string(e) + " starts outside the grid");
    start += delta;
    int v[3];
    g.coords(std::size_t(start), v);
    if (seen[std::size_t(start)] & 16u)
      return fail("edge " + std::to_string(e) + " starts where another edge passes");
    seen[std::size_t(start)] = std::uint8_t(seen[std::size_t(start)] | 8u);
    std::uint64_t steps = 0;
    for (;; ++steps)
    {
      if (symbol >= code.numberOfSymbols)
        return fail("edge " + std::to_string(e) + " has no end symbol");
      const std::uint8_t s = get_symbol(code.symbols, symbol++);
      if (s == kEndSymbol)
        break;
      if (s > 5)
        return fail("symbol " + std::to_string(symbol - 1) + " (edge " + std::to_string(e) + ") is " +
          std::to_string(int(s)) + ", not a direction");
      if (steps > 0)
      {
        // The pointel the edge passes through: no other edge may end or pass there.
        const std::size_t i = g.pidx(v);
        if (seen[i] & (8u | 16u))
          return fail("edge " + std::to_string(e) + " passes a pointel where another edge ends or passes");
        seen[i] = std::uint8_t(seen[i] | 16u);
      }
      const int a = s / 2;
      int p[3] = { v[0], v[1], v[2] };
      if (s % 2)
        p[a] -= 1;
      if (!g.linel_ok(p, a))
        return fail("edge " + std::to_string(e) + " leaves the grid at symbol " + std::to_string(symbol - 1));
      const std::size_t li = g.pidx(p);
      if (g.linel_degree(p, a) < 2)
        return fail("the linel " + linel_name(p, a) + " of edge " + std::to_string(e) + " lies on no face");
      if (seen[li] & (1u << a))
        return fail("the linel " + linel_name(p, a) + " belongs to two edges");
      seen[li] = std::uint8_t(seen[li] | (1u << a));
      M[li] = std::uint8_t(M[li] | (kEdgeX << a));
      v[a] += s % 2 ? -1 : 1;
    }
    if (steps == 0)
      return fail("edge " + std::to_string(e) + " has no linel");
    const std::size_t end = g.pidx(v);
    if (seen[end] & 16u)
      return fail("edge " + std::to_string(e) + " ends where another edge passes");
    seen[end] = std::uint8_t(seen[end] | 8u);
  }
  if (symbol != code.numberOfSymbols)
    return fail("symbols are left after the last edge");
  if (startByte != code.starts.size())
    return fail("starts are left after the last edge");
  // Every linel where three or four surfels meet is an edge of any map of the image.
  std::size_t i = 0;
  int p[3];
  for (p[2] = 0; p[2] < P[2]; ++p[2])
    for (p[1] = 0; p[1] < P[1]; ++p[1])
      for (p[0] = 0; p[0] < P[0]; ++p[0], ++i)
      {
        if (seen[i] & 8u)
          M[i] = std::uint8_t(M[i] | kVertex);
        // A linel with no surfel on two of its four sides has fewer than three (most pointels).
        if (!(M[i] & (kFaceX | kFaceY | kFaceZ)))
        {
          bool lonely = true;
          for (int a = 0; a < 3 && lonely; ++a)
            lonely = p[a] == 0 || !(M[i - (a == 0 ? 1 : a == 1 ? std::size_t(P[0]) : std::size_t(P[0]) * P[1])] &
                                     (kFaceX | kFaceY | kFaceZ));
          if (lonely)
            continue;
        }
        for (int a = 0; a < 3; ++a)
          if (!(M[i] & (kEdgeX << a)) && g.linel_ok(p, a) && g.linel_degree(p, a) >= 3)
            return fail("the linel " + linel_name(p, a) + ", where " + std::to_string(g.linel_degree(p, a)) +
              " surfels meet, is no edge of the code (wrong image or incomplete code)");
      }
  matrix.swap(M);
  return MapStatus{};
}

} // namespace voxx
