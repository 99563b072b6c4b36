// Helpers shared by the benchmark programs (here and in CUDA/Benchmarks): process memory from
// /proc and getrusage, JSON string escaping, the median, and the integer hash behind their
// deterministic synthetic data.
#pragma once

#include <sys/resource.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace voxx_bench
{

// A field of /proc/self/status in KiB (VmRSS, VmHWM, RssAnon, RssFile, ...); -1 when absent.
inline long status_kib(const char* field)
{
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(field);
  while (std::getline(in, line))
  {
    if (line.compare(0, n, field) == 0 && line.size() > n && line[n] == ':')
      return std::strtol(line.c_str() + n + 1, nullptr, 10);
  }
  return -1;
}

// Resets the process's peak resident size (VmHWM) to its current size (Linux clear_refs 5).
inline bool reset_peak_rss()
{
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  return static_cast<bool>(f);
}

// Peak resident size of the process so far, KiB (Linux).
inline long maxrss_kib()
{
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

// A string as the inside of a JSON string: quotes and backslashes escaped, newlines as \n,
// other control characters dropped.
inline std::string json_escape(const std::string& s)
{
  std::string o;
  for (char ch : s)
  {
    if (ch == '\n')
    {
      o += "\\n";
      continue;
    }
    if (static_cast<unsigned char>(ch) < 0x20)
      continue;
    if (ch == '"' || ch == '\\')
      o += '\\';
    o += ch;
  }
  return o;
}

// The median of some timings (the upper one of an even count; 0 for none).
inline double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// A 32-bit integer hash (the same bytes on every machine).
inline std::uint32_t hash32(std::uint32_t x)
{
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

} // namespace voxx_bench
