// The ray-cast benchmarks' sparse scene, VTK-free, shared by voxx-bench-raycast (VTK mappers side
// by side) and voxx-bench-raycast-core (the Rendering core alone).
#pragma once

#include "BenchUtil.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace voxx_bench
{

// n³ uint8 (x fastest): ~120 Gaussian "nuclei" (radius 3-9 voxels, peak 120-255) over a dim
// noisy background of 2-14 that the benchmarks' transfer functions hide (threshold 30).
// Deterministic: the same bytes on every machine.
inline std::vector<std::uint8_t> sparse_nuclei(int n = 256)
{
  std::vector<float> v(std::size_t(n) * n * n, 0.0f);
  std::uint32_t s = 4242;
  auto urand = [&s]() {
    s = hash32(s + 0x9e3779b9U);
    return double(s) / 4294967296.0;
  };
  for (int b = 0; b < 120; ++b)
  {
    const double cx = 20 + urand() * (n - 40), cy = 20 + urand() * (n - 40), cz = 20 + urand() * (n - 40);
    const double r = 3 + 6 * urand(), a = 120 + 135 * urand();
    const int e = int(std::ceil(3 * r));
    const double inv = 1.0 / (2 * r * r);
    for (int z = std::max(0, int(cz) - e); z <= std::min(n - 1, int(cz) + e); ++z)
      for (int y = std::max(0, int(cy) - e); y <= std::min(n - 1, int(cy) + e); ++y)
        for (int x = std::max(0, int(cx) - e); x <= std::min(n - 1, int(cx) + e); ++x)
        {
          const double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz);
          v[(std::size_t(z) * n + y) * n + x] += float(a * std::exp(-d2 * inv));
        }
  }
  std::vector<std::uint8_t> p(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
  {
    // background 8 ± 6 (dark current + noise)
    const double noise = double(hash32(std::uint32_t(i) * 2654435761U) & 0xFF) / 255.0;
    p[i] = std::uint8_t(std::clamp(std::lround(v[i] + 2 + 12 * noise), 0L, 255L));
  }
  return p;
}

} // namespace voxx_bench
