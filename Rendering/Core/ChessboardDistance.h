// VTK-free (namespace voxx): the empty-space distance field of the block grid, shared by the CPU
// ray caster (RayCaster.cxx) and the CUDA backend (CUDA/RayCast.cu), which build it on the host
// the same way. Header-only so that the standalone CUDA build needs no library from here.
#ifndef voxx_ChessboardDistance_h
#define voxx_ChessboardDistance_h

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace voxx
{

// Per block, the chessboard (L∞) distance in blocks to the nearest non-empty block, capped at
// `cap` (0: the block is not empty). Blocks outside the grid count as empty. Exact, by three
// 1D passes: min over q of max(|dx|, |dy|, |dz|) is separable.
inline std::vector<std::uint8_t> chessboard_distance(const std::vector<std::uint8_t>& empty, int X, int Y, int Z, int cap)
{
  const std::size_t n = std::size_t(X) * Y * Z;
  std::vector<std::uint8_t> d(n);
  bool any = false;
  for (std::size_t i = 0; i < n; ++i)
  {
    d[i] = empty[i] ? std::uint8_t(cap) : 0;
    any = any || empty[i];
  }
  if (!any)
    return d;
  std::vector<std::uint8_t> line(std::size_t(std::max({ X, Y, Z })));
  const int dims[3] = { X, Y, Z };
  const std::size_t strides[3] = { 1, std::size_t(X), std::size_t(X) * Y };
  for (int axis = 0; axis < 3; ++axis)
  {
    const int L = dims[axis];
    const std::size_t st = strides[axis];
    const int u = axis == 0 ? 1 : 0, v = axis == 2 ? 1 : 2;
    for (int b = 0; b < dims[v]; ++b)
      for (int a = 0; a < dims[u]; ++a)
      {
        const std::size_t base = a * strides[u] + b * strides[v];
        for (int x = 0; x < L; ++x)
          line[x] = d[base + x * st];
        for (int x = 0; x < L; ++x)
        {
          int best = line[x];
          for (int s = 1; s < best; ++s)
          {
            if (x - s >= 0)
              best = std::min(best, std::max(s, int(line[x - s])));
            if (x + s < L)
              best = std::min(best, std::max(s, int(line[x + s])));
          }
          d[base + x * st] = std::uint8_t(best);
        }
      }
  }
  return d;
}

} // namespace voxx

#endif
