// The synthetic label volumes of the map benchmarks (voxx-bench-cmap, Testing/Benchmarks/BenchCMap.cxx,
// and the GPU matrix benchmark, CUDA/Benchmarks/BenchMatrix.cu): the same N^3 uint16 volumes from
// the same formulas in both. Plain C++17, header-only (the standalone CUDA build has no VTK).
//   scene_few      8 axis-aligned ellipsoids painted in order (later ones overwrite), three nested
//                  inside one another, the others overlapping them or each other; label 0 around;
//   scene_voronoi  Voronoi cells (voxel centres, Euclidean, ties to the lower seed) of `seeds` seeds
//                  on a jittered s x s x s grid (s = round(cbrt(seeds))), each seed uniform in the
//                  middle 70 % of its grid cell; a per-cell candidate list keeps it exact and fast;
//   scene_noise    an independent uniform label in 0..alphabet-1 per voxel (hashed).
#pragma once

#include "BenchUtil.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <thread>
#include <utility>
#include <vector>

namespace voxx_bench
{

// [0, 1) from a hash.
inline double unit(std::uint32_t h)
{
  return double(h) / 4294967296.0; // [0, 1)
}

// f(z) for every z in [0, nz) on all hardware threads (z interleaved).
template <class F>
inline void parallel_z(int nz, F f)
{
  const int threads = std::max(1, std::min(nz, int(std::thread::hardware_concurrency())));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([=, &f] {
      for (int z = t; z < nz; z += threads)
        f(z);
    });
  for (auto& th : pool)
    th.join();
}

// ---- scenes ----------------------------------------------------------------------------------
inline void scene_few(int n, std::vector<std::uint16_t>& L)
{
  // Centre and semi-axes in units of the volume's edge; painted in this order.
  struct E
  {
    double c[3], r[3];
  };
  const E es[8] = {
    { { 0.50, 0.50, 0.50 }, { 0.40, 0.36, 0.33 } }, // 1: the big one
    { { 0.45, 0.50, 0.50 }, { 0.20, 0.18, 0.16 } }, // 2: inside 1
    { { 0.45, 0.50, 0.50 }, { 0.08, 0.07, 0.06 } }, // 3: inside 2 (nested twice)
    { { 0.86, 0.22, 0.30 }, { 0.16, 0.14, 0.20 } }, // 4: overlaps 1, cut by the volume's faces
    { { 0.20, 0.80, 0.72 }, { 0.15, 0.20, 0.12 } }, // 5: overlaps 1
    { { 0.68, 0.62, 0.58 }, { 0.12, 0.10, 0.14 } }, // 6: inside 1, overlaps 2
    { { 0.30, 0.25, 0.80 }, { 0.10, 0.24, 0.12 } }, // 7: overlaps 1
    { { 0.80, 0.80, 0.16 }, { 0.14, 0.12, 0.10 } }, // 8: overlaps 1 and the volume's faces
  };
  parallel_z(n, [&](int z) {
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double u[3] = { (x + 0.5) / n, (y + 0.5) / n, (z + 0.5) / n };
        std::uint16_t l = 0;
        for (int e = 0; e < 8; ++e)
        {
          double s = 0;
          for (int a = 0; a < 3; ++a)
          {
            const double d = (u[a] - es[e].c[a]) / es[e].r[a];
            s += d * d;
          }
          if (s <= 1.0)
            l = std::uint16_t(e + 1);
        }
        L[std::size_t(x) + std::size_t(n) * (std::size_t(y) + std::size_t(n) * std::size_t(z))] = l;
      }
  });
}

inline void scene_voronoi(int n, int seeds, std::uint32_t seed, std::vector<std::uint16_t>& L, int& seedsUsed)
{
  const int s = std::max(1, int(std::lround(std::cbrt(double(seeds)))));
  seedsUsed = s * s * s;
  const double c = double(n) / s;
  std::vector<std::array<double, 3>> P(static_cast<std::size_t>(seedsUsed));
  for (int k = 0; k < s; ++k)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i)
      {
        const std::uint32_t id = std::uint32_t(i + s * (j + s * k));
        const int g[3] = { i, j, k };
        for (int a = 0; a < 3; ++a)
          P[id][std::size_t(a)] = (g[a] + 0.15 + 0.7 * unit(hash32(hash32(seed * 0x9e3779b9u + id) + std::uint32_t(a)))) * c;
      }
  // Candidates per grid cell: seeds within +-2 cells (the own seed is at most sqrt(3) c away from
  // any point of the cell, seeds 3 cells away at least 2 c) whose distance to the cell box can
  // be below the smallest farthest-point distance of any seed (U).
  std::vector<std::vector<std::uint16_t>> cand(static_cast<std::size_t>(seedsUsed));
  for (int k = 0; k < s; ++k)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i)
      {
        const int g[3] = { i, j, k };
        double lo[3], hi[3];
        for (int a = 0; a < 3; ++a)
        {
          lo[a] = g[a] * c;
          hi[a] = (g[a] + 1) * c;
        }
        std::vector<std::pair<int, double>> near; // seed, min distance^2 to the box
        double U = 1e300;
        for (int kk = std::max(0, k - 2); kk <= std::min(s - 1, k + 2); ++kk)
          for (int jj = std::max(0, j - 2); jj <= std::min(s - 1, j + 2); ++jj)
            for (int ii = std::max(0, i - 2); ii <= std::min(s - 1, i + 2); ++ii)
            {
              const int id = ii + s * (jj + s * kk);
              double dmin = 0, dmax = 0;
              for (int a = 0; a < 3; ++a)
              {
                const double p = P[std::size_t(id)][std::size_t(a)];
                const double e = p < lo[a] ? lo[a] - p : (p > hi[a] ? p - hi[a] : 0.0);
                const double f = std::max(std::abs(p - lo[a]), std::abs(p - hi[a]));
                dmin += e * e;
                dmax += f * f;
              }
              U = std::min(U, dmax);
              near.emplace_back(id, dmin);
            }
        std::vector<std::uint16_t>& C = cand[std::size_t(i + s * (j + s * k))];
        for (const auto& q : near)
          if (q.second <= U + 1e-9)
            C.push_back(std::uint16_t(q.first));
        std::sort(C.begin(), C.end());
      }
  parallel_z(n, [&](int z) {
    const int gz = std::min(s - 1, int((z + 0.5) / c));
    for (int y = 0; y < n; ++y)
    {
      const int gy = std::min(s - 1, int((y + 0.5) / c));
      for (int x = 0; x < n; ++x)
      {
        const int gx = std::min(s - 1, int((x + 0.5) / c));
        const std::vector<std::uint16_t>& C = cand[std::size_t(gx + s * (gy + s * gz))];
        double best = 1e300;
        int arg = 0;
        for (std::uint16_t id : C)
        {
          const auto& p = P[id];
          const double dx = x + 0.5 - p[0], dy = y + 0.5 - p[1], dz = z + 0.5 - p[2];
          const double d = dx * dx + dy * dy + dz * dz;
          if (d < best)
          {
            best = d;
            arg = id;
          }
        }
        L[std::size_t(x) + std::size_t(n) * (std::size_t(y) + std::size_t(n) * std::size_t(z))] =
          std::uint16_t(arg + 1);
      }
    }
  });
}

inline void scene_noise(int n, int alphabet, std::uint32_t seed, std::vector<std::uint16_t>& L)
{
  const std::uint32_t base = hash32(seed ^ 0x5bd1e995u);
  parallel_z(n, [&](int z) {
    std::size_t i = std::size_t(n) * std::size_t(n) * std::size_t(z);
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x, ++i)
        L[i] = std::uint16_t(hash32(std::uint32_t(i) * 0x9e3779b1u ^ base) % std::uint32_t(alphabet));
  });
}

} // namespace voxx_bench
