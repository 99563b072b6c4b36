// The ray-cast benchmarks' sparse and dense scenes, VTK-free, shared by voxx-bench-raycast (VTK
// mappers side by side) and voxx-bench-raycast-core (the Rendering core alone).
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

// n³ uint16 (x fastest): separable smooth structure a(x, y) + b(y, z) + c(z, x) around 32000
// plus noise of ±2048, values 8000-56000, visible everywhere under the benchmarks' transfer
// functions. Deterministic.
inline std::vector<std::uint16_t> dense_phantom(int n = 512)
{
  std::vector<std::uint16_t> p(std::size_t(n) * n * n);
  std::vector<float> a(std::size_t(n) * n), b(std::size_t(n) * n), c(std::size_t(n) * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
    {
      a[std::size_t(i) * n + j] = float(8000 * std::sin(i * 0.031) * std::cos(j * 0.023));
      b[std::size_t(i) * n + j] = float(7000 * std::sin(i * 0.017 + j * 0.027));
      c[std::size_t(i) * n + j] = float(6000 * std::cos(i * 0.041 - j * 0.013));
    }
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
    {
      std::uint16_t* row = p.data() + (std::size_t(z) * n + y) * n;
      const float byz = b[std::size_t(y) * n + z];
      for (int x = 0; x < n; ++x)
      {
        const std::uint32_t h = hash32(std::uint32_t((z * n + y) * n + x));
        const float noise = float(h & 0xFFF) - 2048.0f; // ±2048
        const float val = 32000 + a[std::size_t(x) * n + y] + byz + c[std::size_t(z) * n + x] + noise;
        row[x] = std::uint16_t(std::clamp(val, 0.0f, 65535.0f));
      }
    }
  return p;
}

} // namespace voxx_bench
