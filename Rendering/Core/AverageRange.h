// The mean's value range (VTK's AverageIPScalarRange), header-only and VTK-free: shared by the
// CPU core (RayCaster.h/.cxx) and the CUDA backend (CUDA/RayCast.cu), so that both restrict the
// mean alike.
#pragma once

#include <cmath>
#include <limits>

namespace voxx
{

// Whether [lo, hi] leaves some value out (the default, (-inf, inf), admits every one).
inline bool restricts_average(double lo, double hi)
{
  return lo > -std::numeric_limits<double>::infinity() || hi < std::numeric_limits<double>::infinity();
}

// The float bounds that admit exactly the float samples inside the double range [lo, hi]: the
// smallest float >= lo and the largest float <= hi (NaN bounds stay NaN and admit none).
inline void float_average_bounds(double lo, double hi, float& flo, float& fhi)
{
  flo = float(lo);
  fhi = float(hi);
  if (double(flo) < lo)
    flo = std::nextafter(flo, std::numeric_limits<float>::infinity());
  if (double(fhi) > hi)
    fhi = std::nextafter(fhi, -std::numeric_limits<float>::infinity());
}

} // namespace voxx
