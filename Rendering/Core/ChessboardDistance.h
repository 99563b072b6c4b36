// VTK-free (namespace voxx): empty-space distance fields of the block grid. The chessboard
// distance serves the CUDA backend (CUDA/RayCast.cu, built on the host); the CPU ray caster
// (RayCaster.cxx) uses the directed corner-cube field below. Header-only so that the standalone
// CUDA build needs no library from here.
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

// Per block, for one octant of ray directions (bit a of `octant` set: the cube grows towards -a
// on axis a, else towards +a), the edge in blocks of the largest cube of empty blocks that has
// the block as the corner a ray of that octant enters first: the cube spans b .. b + e - 1 on
// the axes it grows up, b - e + 1 .. b on the others. Capped at `cap` (<= 255); 0 for a block
// that is not empty. Blocks outside the grid count as empty. A ray leaving a block near a
// non-empty one it has passed can jump far ahead, where the centred chessboard distance is
// bounded by the block behind it.
//
// Exact by dynamic programming: the cube of edge e at b is b and the cubes of edge e - 1 at its
// seven forward neighbours, so e(b) = 1 + the smallest e of those neighbours.
inline std::vector<std::uint8_t> corner_cube_distance(const std::vector<std::uint8_t>& empty, int X, int Y, int Z, int octant, int cap)
{
  const std::size_t n = std::size_t(X) * Y * Z;
  std::vector<std::uint8_t> d(n, 0);
  if (std::find(empty.begin(), empty.begin() + std::ptrdiff_t(n), std::uint8_t(1)) == empty.begin() + std::ptrdiff_t(n))
    return d;
  cap = std::min(std::max(cap, 1), 255);
  // A padded copy (one layer of outside blocks on the forward side of each axis, at the cap),
  // walked backwards along every axis of the octant's direction.
  const int PX = X + 1, PY = Y + 1, PZ = Z + 1;
  std::vector<std::uint8_t> e(std::size_t(PX) * PY * PZ, std::uint8_t(cap));
  const int sx = octant & 1 ? -1 : 1, sy = octant & 2 ? -1 : 1, sz = octant & 4 ? -1 : 1;
  // Padded coordinates: along an axis walked up (s = +1) block x sits at x, the pad at X; walked
  // down, block x sits at x + 1, the pad at 0. A forward step is +s either way.
  const int ox = sx > 0 ? 0 : 1, oy = sy > 0 ? 0 : 1, oz = sz > 0 ? 0 : 1;
  const std::ptrdiff_t fx = sx, fy = std::ptrdiff_t(sy) * PX, fz = std::ptrdiff_t(sz) * PX * PY;
  for (int zi = 0; zi < Z; ++zi)
  {
    const int z = sz > 0 ? Z - 1 - zi : zi;
    for (int yi = 0; yi < Y; ++yi)
    {
      const int y = sy > 0 ? Y - 1 - yi : yi;
      const std::uint8_t* er = &empty[(std::size_t(z) * Y + y) * X];
      std::uint8_t* dr = &d[(std::size_t(z) * Y + y) * X];
      std::uint8_t* prow = &e[(std::size_t(z + oz) * PY + (y + oy)) * PX + ox];
      for (int xi = 0; xi < X; ++xi)
      {
        const int x = sx > 0 ? X - 1 - xi : xi;
        std::uint8_t* q = prow + x;
        if (!er[x])
        {
          *q = 0;
          continue;
        }
        int m = std::min({ q[fx], q[fy], q[fz], q[fx + fy], q[fx + fz], q[fy + fz], q[fx + fy + fz] });
        m = std::min(m + 1, cap);
        *q = std::uint8_t(m);
        dr[x] = std::uint8_t(m);
      }
    }
  }
  return d;
}

} // namespace voxx

#endif
