// RayCaster: VTK-free CPU ray casting of 1–4 channel volumes (maximum, mean and alpha blending),
// after the Voxx 3 thesis (ch. 2). Everything is expressed in the volume's index space: voxel
// (i, j, k) sits at the point (i, j, k); the volume occupies [0, n-1] on each axis.
//
// Rays: the caller (the VTK mapper, or a test) gives, for an image of W × H pixels, the points of
// each pixel centre on the near and far planes, both affine in the pixel coordinates:
//     near(x, y) = near0 + (x + 0.5) nearDx + (y + 0.5) nearDy      (far likewise)
// and the ray of pixel (x, y) is near + t (far − near), t in [0, 1]. This covers perspective and
// parallel projection, any volume matrix and anisotropic spacing alike.
//
// Sampling (thesis eq. 2.3–2.5): the sample distance is in world units. `indexToWorld` (the
// linear part of the index → world map: direction, spacing, volume matrix) gives the world
// length of a ray's index-space direction d as |indexToWorld · d|, so the step in t is
// sampleDistance / |indexToWorld · d| whatever the spacing. Samples lie at t = tEnter + k·step,
// k = 0, 1, ... while t <= tExit (the ray's entry and exit of the volume after cropping to the
// box, clipping planes and the depth limit).
#pragma once

#include "AverageRange.h"
#include "BlockMinMaxGrid.h"
#include "VolumeView.h"

#include <array>
#include <limits>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace voxx
{

// What ray_cast derives from the block grid and the transfer functions before it casts a ray
// (which blocks must be sampled, block maxima, the per-octant distance fields of the fast
// kernel), kept between frames: a caller that renders one volume again and again (the mapper,
// per volume) passes one in RayCastParams::cache and the next frame with the same grid (same
// build, see BlockMinMaxGrid::serial) and the same visible value ranges reuses them instead of
// computing them again. Only the camera-dependent work is then left per frame. The images are
// the same with or without a cache. One cache serves one ray_cast at a time.
class RayCastCache
{
public:
  RayCastCache();
  ~RayCastCache();
  RayCastCache(const RayCastCache&) = delete;
  RayCastCache& operator=(const RayCastCache&) = delete;
  void clear();
  // Frames that found their tables here / had to compute them (for tests and statistics).
  std::uint64_t hits() const;
  std::uint64_t misses() const;

  struct State; // defined in RayCaster.cxx
  State& state() { return *this->S; }

private:
  std::unique_ptr<State> S;
};

enum class BlendMode
{
  Composite, // front-to-back alpha compositing with opacity correction for the step
  Maximum,   // per channel, the maximum sample, then its colour and opacity
  Average    // per channel, the arithmetic mean of the samples inside the volume
};

enum class Interpolation
{
  Nearest,
  Linear // trilinear
};

// One channel's transfer function as a table over [rangeMin, rangeMax] (values outside clamp to
// the ends): rgb in [0,1] and opacity in [0,1] per unit distance `opacityUnitDistance` (world).
struct ChannelTransfer
{
  int component = 0; // which component of the volume
  double rangeMin = 0, rangeMax = 1;
  std::vector<float> rgb;     // 3 × N
  std::vector<float> opacity; // N
  double opacityUnitDistance = 1.0;
  double weight = 1.0; // 0: the channel is skipped and never sampled
};

struct RayCastParams
{
  int width = 0, height = 0;
  std::array<double, 3> near0{}, nearDx{}, nearDy{};
  std::array<double, 3> far0{}, farDx{}, farDy{};
  // Linear part of index → world, row-major 3 × 3.
  std::array<double, 9> indexToWorld{ 1, 0, 0, 0, 1, 0, 0, 0, 1 };
  double sampleDistance = 1.0; // world units, > 0
  BlendMode blend = BlendMode::Composite;
  Interpolation interpolation = Interpolation::Linear;
  std::vector<ChannelTransfer> channels; // 1–4, independent components
  // Composite: stop a ray once its opacity reaches this (1 = never stop early).
  double earlyTerminationOpacity = 0.99;
  // Average: only samples with averageRange[0] <= value <= averageRange[1] are averaged, per
  // channel (VTK's vtkVolumeMapper::AverageIPScalarRange); NaN samples never are. A ray whose
  // samples all fall outside gives nothing. The default averages every sample.
  std::array<double, 2> averageRange{ -std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::infinity() };
  // Skip empty space with the block grid (composite: blocks invisible under the transfer
  // functions; maximum: blocks whose maxima cannot raise the running maxima).
  bool emptySpaceSkipping = true;
  // Cropping (VTK semantics) in index space: planes x0,x1,y0,y1,z0,z1 and the 27 region flags
  // (bit r set: region r is visible; r = rx + 3 ry + 9 rz, rx = 0 below x0, 1 between, 2 above x1).
  bool cropping = false;
  std::array<double, 6> croppingPlanes{};
  int croppingRegionFlags = 0x0002000; // VTK_CROP_SUBVOLUME: only the centre region
  // Clipping half-spaces in index space: a·i + b·j + c·k + d >= 0 is kept.
  std::vector<std::array<double, 4>> clipPlanes;
  // Optional per-pixel limit of t (W × H), e.g. opaque geometry in front; null = none.
  const float* tLimit = nullptr;
  // Threads (the calling thread included); 0 = std::thread::hardware_concurrency().
  int threads = 0;
  // Use the AVX2 kernel where the CPU has it (one component, one channel, trilinear, no
  // cropping). It gives the same image as the portable kernel, bit for bit; false forces the
  // portable one (for tests and comparisons).
  bool simd = true;
  // With simd: the mean and the composite without skipping on AVX-512 where the CPU has it (two
  // rays a register; the same image bit for bit); false keeps them on AVX2 (for tests and
  // comparisons). The dense 512^3 composite: 284 against 328 ms a frame (median of 6, 2 threads,
  // a 2-core AMD EPYC Zen 5, voxx-bench-raycast-core --scene dense --blend composite, 2026-12-25).
  bool avx512 = true;
  // The maximum and the mean of a volume of several components: march each channel on its own
  // with the fast kernel, over a contiguous copy of its component (kept in `cache`), and add the
  // channels' colours. The image agrees with the general double-precision loop's within single
  // precision; false forces that loop (for tests and comparisons). Used where the fast kernel
  // can march the volume (trilinear, no cropping) and no channel weight passes 1.
  bool channelPasses = true;
  // How the AVX2 and AVX-512 kernels read voxels and table entries: the CPU's gather
  // instructions, or one plain load a lane put together in a register (the composite's table
  // entries one 16-byte load each). The values, and so the image, are the same either way; only
  // the speed differs. On a 2-core AMD EPYC (Zen 5; voxx-bench-raycast-core --gathers, 2 threads,
  // 2026-12-24) loads took the dense 512^3 uint16 composite from 363-365 to 253-256 ms a frame
  // and its maximum from 117 to 108, the sparse 256^3 composite from 27.2-27.4 to 25.3-25.8,
  // and left the rest within 3 %. Auto: loads on AMD CPUs, gathers elsewhere (Intel's are fast;
  // not measured here).
  enum class Gathers
  {
    Auto,
    Instructions,
    Loads
  };
  Gathers gathers = Gathers::Auto;
  // Tables kept between frames (see RayCastCache); null = computed afresh every frame.
  RayCastCache* cache = nullptr;
  // Optional: the image also as 8-bit RGBA (W × H × 4 bytes, each value 255 v rounded and
  // clamped to [0, 255]), written by the threads tile by tile as the tiles are cast.
  std::uint8_t* rgba8 = nullptr;
};

struct RayCastStats
{
  std::uint64_t rays = 0;          // rays that met the volume
  std::uint64_t samples = 0;       // samples taken (interpolated)
  std::uint64_t samplesSkipped = 0; // sample positions passed over by empty-space skipping
  std::uint64_t raysTerminatedEarly = 0;
  // Rays not cast at all: they meet no block that must be sampled (fast kernel, skipping on;
  // their samples count as skipped).
  std::uint64_t raysCulled = 0;
  int threads = 0;
  // The code that marched the rays: "avx512" (the mean without skipping), "avx2", "portable"
  // (the fast kernel's; with several components in the maximum and the mean, the last channel
  // pass's) or "general" (double precision: several channels in composite, cropping, nearest);
  // "+loads" after the first two where they read with plain loads (RayCastParams::gathers).
  const char* kernel = "";
};

// Whether the blend is the mean over a range narrower than every value (averageRange set).
inline bool averages_a_range(const RayCastParams& p)
{
  return p.blend == BlendMode::Average && restricts_average(p.averageRange[0], p.averageRange[1]);
}

// Renders into `rgba` (W × H × 4 floats, premultiplied, row y = 0 first). `grid` (may be null)
// must have been built from `volume` when given. Returns false with `error` on bad arguments
// (the image is then cleared).
bool ray_cast(const VolumeView& volume, const RayCastParams& params, const BlockMinMaxGrid* grid,
  float* rgba, RayCastStats* stats, std::string& error);

// Sets the near and far planes of `params` for a pinhole camera (params.width and height must be
// set): the eye at `eye` looking at `target` (index space), `up` giving the image's upward
// direction (it need not be orthogonal to the view), a vertical field of view of `fovY` degrees
// and square pixels, the near and far planes at those distances from the eye along the view.
// Pixel row 0 is at the bottom, column 0 on the left. False (params unchanged) when the image
// size is not positive, eye and target coincide, `up` is parallel to the view, fovY is outside
// (0, 180) or 0 < nearDistance < farDistance does not hold.
bool set_pinhole_camera(RayCastParams& params, const std::array<double, 3>& eye, const std::array<double, 3>& target,
  const std::array<double, 3>& up, double fovY, double nearDistance, double farDistance);

// Per channel, the value intervals where its opacity table is > 0 (for the block grid queries).
VisibleRanges visible_ranges(const std::vector<ChannelTransfer>& channels, int components);

} // namespace voxx
