// Bridge between the CPU ray caster's parameters (Rendering/Core/RayCaster.h) and the CUDA
// backend's (VoxxCuda.h): not part of voxx_cuda (which knows no other Voxx code), included by
// the code that has both, vtkVoxxRayCastMapper and the CUDA tests that compare the two.
#ifndef voxx_cuda_CpuParams_h
#define voxx_cuda_CpuParams_h

#include "RayCaster.h"
#include "VoxxCuda.h"

#include <algorithm>

namespace voxx
{
namespace cuda
{

// The CPU core's parameters as the CUDA backend's: the same fields in the same index space.
inline RayCastParams from_cpu_params(const voxx::RayCastParams& p, Filtering filtering)
{
  RayCastParams q;
  q.width = p.width;
  q.height = p.height;
  for (int a = 0; a < 3; ++a)
  {
    q.near0[a] = p.near0[a];
    q.nearDx[a] = p.nearDx[a];
    q.nearDy[a] = p.nearDy[a];
    q.far0[a] = p.far0[a];
    q.farDx[a] = p.farDx[a];
    q.farDy[a] = p.farDy[a];
  }
  std::copy(p.indexToWorld.begin(), p.indexToWorld.end(), q.indexToWorld);
  q.sampleDistance = p.sampleDistance;
  q.blend = p.blend == voxx::BlendMode::Composite
    ? BlendMode::Composite
    : (p.blend == voxx::BlendMode::Maximum ? BlendMode::Maximum : BlendMode::Average);
  q.interpolation =
    p.interpolation == voxx::Interpolation::Nearest ? Interpolation::Nearest : Interpolation::Linear;
  q.filtering = filtering;
  for (const voxx::ChannelTransfer& c : p.channels)
  {
    ChannelTransfer t;
    t.component = c.component;
    t.rangeMin = c.rangeMin;
    t.rangeMax = c.rangeMax;
    t.rgb = c.rgb;
    t.opacity = c.opacity;
    t.opacityUnitDistance = c.opacityUnitDistance;
    t.weight = c.weight;
    q.channels.push_back(std::move(t));
  }
  q.earlyTerminationOpacity = p.earlyTerminationOpacity;
  q.emptySpaceSkipping = p.emptySpaceSkipping;
  q.cropping = p.cropping;
  std::copy(p.croppingPlanes.begin(), p.croppingPlanes.end(), q.croppingPlanes);
  q.croppingRegionFlags = p.croppingRegionFlags;
  q.clipPlanes = p.clipPlanes;
  q.tLimit = p.tLimit;
  q.averageRange[0] = p.averageRange[0];
  q.averageRange[1] = p.averageRange[1];
  return q;
}

} // namespace cuda
} // namespace voxx

#endif
