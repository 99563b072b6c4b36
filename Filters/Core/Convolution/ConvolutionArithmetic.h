// The convolution's per-voxel rules that the CPU core (Convolution.cxx, Kernel.cxx) and its CUDA
// twin (CUDA/Convolution.cu) must apply identically: where an index outside the image reads
// from (the boundary policies), and how a filtered value becomes an integer; and the extent text
// of both sides' error messages. Header-only; the rules are host/device (plain C++17 without
// nvcc), so both compile the same lines.
#ifndef voxx_ConvolutionArithmetic_h
#define voxx_ConvolutionArithmetic_h

#include <cstdint>
#include <string>

#include "VoxxHostDevice.h"

namespace voxx
{
namespace conv
{

// Boundary policies in voxx::BoundaryMode's order.
enum Policy : int
{
  PolicyZero = 0,
  PolicyClamp = 1,
  PolicyMirror = 2,
  PolicyWrap = 3
};

// Index i (relative to the start of an axis of n voxels) mapped by the policy; -1: "zero".
VOXX_HOST_DEVICE inline std::int64_t boundary_map(std::int64_t i, std::int64_t n, int policy)
{
  if (i >= 0 && i < n)
  {
    return i;
  }
  switch (policy)
  {
    case PolicyClamp:
      return i < 0 ? 0 : n - 1;
    case PolicyMirror:
    {
      if (n == 1)
      {
        return 0;
      }
      const std::int64_t period = 2 * (n - 1);
      std::int64_t m = i % period;
      if (m < 0)
      {
        m += period;
      }
      return m < n ? m : period - m;
    }
    case PolicyWrap:
    {
      const std::int64_t m = i % n;
      return m < 0 ? m + n : m;
    }
    default:
      return -1;
  }
}

// The range of the integer types of at most 32 bits (as literals, usable in device code).
template <class T>
struct IntegerRange;
template <>
struct IntegerRange<std::int8_t>
{
  static constexpr std::int64_t lo = -128, hi = 127;
};
template <>
struct IntegerRange<std::uint8_t>
{
  static constexpr std::int64_t lo = 0, hi = 255;
};
template <>
struct IntegerRange<std::int16_t>
{
  static constexpr std::int64_t lo = -32768, hi = 32767;
};
template <>
struct IntegerRange<std::uint16_t>
{
  static constexpr std::int64_t lo = 0, hi = 65535;
};
template <>
struct IntegerRange<std::int32_t>
{
  static constexpr std::int64_t lo = -2147483647 - 1, hi = 2147483647;
};
template <>
struct IntegerRange<std::uint32_t>
{
  static constexpr std::int64_t lo = 0, hi = 4294967295LL;
};

// A filtered value (Acc: float or double) rounded to nearest and clamped to Out's range (at most
// 32 bits); NaN gives 0. The range is exact in Acc (float holds every 16-bit value, double every
// 32-bit one): clamp first, then floor(v + 0.5) through an integer conversion (no libm call).
template <class Out, class Acc>
VOXX_HOST_DEVICE inline Out round_to_integer(Acc v)
{
  const Acc lo = static_cast<Acc>(IntegerRange<Out>::lo);
  const Acc hi = static_cast<Acc>(IntegerRange<Out>::hi);
  if (!(v == v))
  {
    return Out(0);
  }
  const Acc c = v < lo ? lo : v;
  const Acc t = (hi < c ? hi : c) + Acc(0.5);
  std::int64_t i = static_cast<std::int64_t>(t); // truncates toward zero
  i -= static_cast<Acc>(i) > t;                  // floor for negative t
  return static_cast<Out>(i < IntegerRange<Out>::hi ? i : IntegerRange<Out>::hi);
}

// An inclusive extent {x0, x1, y0, y1, z0, z1} as "[x0 x1 y0 y1 z0 z1]", for error messages
// (host only).
inline std::string extent_text(const std::int64_t e[6])
{
  std::string s = "[";
  for (int i = 0; i < 6; ++i)
  {
    s += std::to_string(e[i]) + (i < 5 ? " " : "]");
  }
  return s;
}

} // namespace conv
} // namespace voxx

#endif
