#include "RayCaster.h"

#define VOXX_RAYCAST_KERNEL_IMPL
#include "ChessboardDistance.h"
#include "RayCasterKernel.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <thread>

namespace voxx
{

namespace
{
using V3 = std::array<double, 3>;

inline V3 add(const V3& a, const V3& b)
{
  return { a[0] + b[0], a[1] + b[1], a[2] + b[2] };
}
inline V3 scaled(const V3& a, double s)
{
  return { a[0] * s, a[1] * s, a[2] * s };
}
inline V3 sub(const V3& a, const V3& b)
{
  return { a[0] - b[0], a[1] - b[1], a[2] - b[2] };
}

// A channel ready for sampling: its component, table lookup and the opacity used by the blend.
struct PreparedChannel
{
  int component;
  double lo, scale; // table index = (v - lo) * scale
  int entries;
  const float* rgb;
  std::vector<float> opacity; // composite: corrected for the step; otherwise as given
  float weight;
};

inline int table_index(const PreparedChannel& c, double v)
{
  double x = (v - c.lo) * c.scale + 0.5;
  if (!(x > 0)) // also catches -inf
    return 0;
  if (x >= c.entries - 1)
    return c.entries - 1;
  return int(x);
}

template <typename T>
struct Sampler
{
  const T* data;
  int nx, ny, nz, nc;
  std::size_t sy, sz; // strides in values

  double nearest(const V3& p, int comp) const
  {
    // Clamped to >= 0 first, so the cast rounds down (std::floor is a libm call on x86-64's
    // baseline instruction set).
    const int i = std::min(int(std::max(p[0], 0.0) + 0.5), nx - 1);
    const int j = std::min(int(std::max(p[1], 0.0) + 0.5), ny - 1);
    const int k = std::min(int(std::max(p[2], 0.0) + 0.5), nz - 1);
    return double(data[std::size_t(i) * nc + std::size_t(j) * sy + std::size_t(k) * sz + comp]);
  }

  double linear(const V3& p, int comp) const
  {
    // Cell corner and weights; on the last voxel of an axis the cell is degenerate.
    double fx = std::clamp(p[0], 0.0, double(nx - 1));
    double fy = std::clamp(p[1], 0.0, double(ny - 1));
    double fz = std::clamp(p[2], 0.0, double(nz - 1));
    int i = std::min(int(fx), std::max(nx - 2, 0));
    int j = std::min(int(fy), std::max(ny - 2, 0));
    int k = std::min(int(fz), std::max(nz - 2, 0));
    fx -= i;
    fy -= j;
    fz -= k;
    const std::size_t di = nx > 1 ? std::size_t(nc) : 0;
    const std::size_t dj = ny > 1 ? sy : 0;
    const std::size_t dk = nz > 1 ? sz : 0;
    const T* b = data + std::size_t(i) * nc + std::size_t(j) * sy + std::size_t(k) * sz + comp;
    const double c00 = double(b[0]) + fx * (double(b[di]) - double(b[0]));
    const double c10 = double(b[dj]) + fx * (double(b[dj + di]) - double(b[dj]));
    const double c01 = double(b[dk]) + fx * (double(b[dk + di]) - double(b[dk]));
    const double c11 = double(b[dk + dj]) + fx * (double(b[dk + dj + di]) - double(b[dk + dj]));
    const double c0 = c00 + fy * (c10 - c00);
    const double c1 = c01 + fy * (c11 - c01);
    return c0 + fz * (c1 - c0);
  }
};

struct RayRange
{
  double t0, t1;
};

// Entry and exit of the ray o + t d in the box [lo, hi] (per axis), within [t0, t1].
inline bool clip_box(const V3& o, const V3& d, const V3& lo, const V3& hi, RayRange& r)
{
  for (int a = 0; a < 3; ++a)
  {
    if (d[a] == 0.0)
    {
      if (o[a] < lo[a] || o[a] > hi[a])
        return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a];
    double tb = (hi[a] - o[a]) / d[a];
    if (ta > tb)
      std::swap(ta, tb);
    r.t0 = std::max(r.t0, ta);
    r.t1 = std::min(r.t1, tb);
    if (r.t0 > r.t1)
      return false;
  }
  return true;
}

// A ray's geometry: o + t d, t in [r.t0, r.t1], samples at r.t0 + k step for k = 0..kLast.
struct RayGeom
{
  V3 o, d;
  RayRange r;
  double step;
  long kLast;
};

// The ray of pixel (x, y) clipped to the box [lo, hi], the clipping planes and the depth limit;
// false when it misses.
inline bool setup_ray(const RayCastParams& P, const V3& lo, const V3& hi, int x, int y, RayGeom& g)
{
  const int W = P.width;
  const V3 o = add(add(P.near0, scaled(P.nearDx, x + 0.5)), scaled(P.nearDy, y + 0.5));
  const V3 f = add(add(P.far0, scaled(P.farDx, x + 0.5)), scaled(P.farDy, y + 0.5));
  const V3 d = sub(f, o);
  RayRange r{ 0.0, 1.0 };
  if (P.tLimit)
    r.t1 = std::min(r.t1, double(P.tLimit[std::size_t(y) * W + x]));
  if (!(r.t1 >= r.t0) || !clip_box(o, d, lo, hi, r))
    return false;
  for (const auto& pl : P.clipPlanes)
  {
    const double f0 = pl[0] * o[0] + pl[1] * o[1] + pl[2] * o[2] + pl[3];
    const double f1 = pl[0] * d[0] + pl[1] * d[1] + pl[2] * d[2];
    if (f1 == 0.0)
    {
      if (f0 < 0)
        return false;
    }
    else if (f1 > 0)
      r.t0 = std::max(r.t0, -f0 / f1);
    else
      r.t1 = std::min(r.t1, -f0 / f1);
    if (r.t0 > r.t1)
      return false;
  }
  const auto& M = P.indexToWorld;
  const double wx = M[0] * d[0] + M[1] * d[1] + M[2] * d[2];
  const double wy = M[3] * d[0] + M[4] * d[1] + M[5] * d[2];
  const double wz = M[6] * d[0] + M[7] * d[1] + M[8] * d[2];
  const double worldLen = std::sqrt(wx * wx + wy * wy + wz * wz);
  if (!(worldLen > 0))
    return false;
  g.o = o;
  g.d = d;
  g.r = r;
  g.step = P.sampleDistance / worldLen;
  // Samples at t0 + k step for k = 0..kMax; the small slack keeps the exit sample that
  // rounding would drop (axis-aligned rays ending exactly on the last voxel).
  g.kLast = long((r.t1 - r.t0) / g.step + 1e-6); // >= 0: the cast is the floor
  return true;
}

// Runs f(0), ..., f(n - 1) at once, f(0) on the calling thread, and waits for all of them.
template <class F>
void on_threads(int n, const F& f)
{
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t)
    pool.emplace_back([&f, t] { f(t); });
  f(0);
  for (auto& th : pool)
    th.join();
}

// x as a float at or above it (at or below it): rounded to nearest, then moved one float out if
// that fell on the wrong side. NaN stays NaN.
float float_at_least(double x)
{
  const float f = float(x);
  return double(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}
float float_at_most(double x)
{
  const float f = float(x);
  return double(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}

// Per pixel, the span [enter, exit] of ray parameters t (o + t d, see setup_ray) where the
// pixel's ray may be inside a block that is not empty (`needed`: their indices, in any order);
// enter > exit (+inf, -inf) where it certainly meets none. Each such block's box (its cells,
// widened by `slack` voxels) is projected onto the near plane along the rays, and the bounding
// rectangle of its corners, widened by a pixel, takes the box's range of t: every ray starts on
// the near plane (t = 0) and ends on the parallel far plane (t = 1), so t is one affine function
// of the point, the same for all rays, and its extremes over a box lie at corners. Stored as floats rounded
// outwards into `span` (kept between frames: resized, not cleared), every pixel's entry, then
// every pixel's exit (row-major, the image's width). False (cast every ray whole) where they
// cannot be made: neither a perspective nor a parallel projection, a block across the eye plane,
// or more than `maxArea` pixels to mark.
bool block_spans(const RayCastParams& P, const std::vector<std::uint32_t>& needed, const int bd[3], int B,
  const std::array<int, 3>& dims, double slack, double maxArea, int threads, std::vector<float>& span)
{
  auto dot = [](const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto cross = [](const V3& a, const V3& b) {
    return V3{ a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0] };
  };
  auto norm = [&](const V3& a) { return std::sqrt(dot(a, a)); };
  const V3 N0 = P.near0, Nx = P.nearDx, Ny = P.nearDy;
  const V3 n = cross(Nx, Ny);
  const double nx = norm(Nx), ny = norm(Ny), nn = norm(n);
  if (!(nx > 0) || !(ny > 0) || !(nn > 0) || !std::isfinite(nn))
    return false;
  // Perspective: the far plane's pixel vectors are mu times the near plane's and every ray
  // passes through the eye E = (F0 - mu N0) / (1 - mu). Parallel: mu = 1 and one direction D0.
  const double mu = norm(P.farDx) / nx;
  constexpr double tol = 1e-9;
  for (int a = 0; a < 3; ++a)
    if (!(std::abs(P.farDx[a] - mu * Nx[a]) <= tol * mu * nx) || !(std::abs(P.farDy[a] - mu * Ny[a]) <= tol * mu * ny))
      return false;
  const bool parallel = std::abs(mu - 1.0) < 1e-12;
  const V3 D0 = sub(P.far0, N0);
  // t of a point Q: its distance from the near plane over the far plane's (both along n).
  const double h = dot(D0, n);
  if (!(std::abs(h) > 1e-12 * norm(D0) * nn) || !std::isfinite(h))
    return false;
  V3 E{};
  double side = 0;
  if (!parallel)
  {
    for (int a = 0; a < 3; ++a)
      E[a] = (P.far0[a] - mu * N0[a]) / (1.0 - mu);
    side = dot(sub(N0, E), n); // the near plane's side of the eye
    if (!(std::abs(side) > 0) || !std::isfinite(side))
      return false;
  }
  const V3 ux = cross(Ny, n), uy = cross(n, Nx);
  const double ux0 = dot(Nx, ux), uy0 = dot(Ny, uy);
  const int W = P.width, H = P.height;
  constexpr float inf = std::numeric_limits<float>::infinity();
  // The point Q's t, pixel coordinates and (perspective) depth behind the eye, as affine forms
  // c + g·Q: t = (Q - N0)·n / h. Parallel: the pixel coordinates of Q - t D0, i.e.
  // u = (Q - t D0 - N0)·ux / ux0 (v likewise). Perspective: den = (Q - E)·n, and
  // u = u0 + su (Q - E)·ux / den with u0 = (E - N0)·ux / ux0, su = side / ux0 (v likewise).
  struct Form
  {
    double c;
    V3 g;
  };
  Form forms[4];
  forms[0] = { -dot(N0, n) / h, scaled(n, 1.0 / h) };
  double u0 = 0, v0 = 0, su = 0, sv = 0;
  if (parallel)
  {
    const double du = dot(D0, ux), dv = dot(D0, uy);
    for (int f = 1; f <= 2; ++f)
    {
      const V3& w = f == 1 ? ux : uy;
      const double dw = f == 1 ? du : dv, w0 = f == 1 ? ux0 : uy0;
      forms[f].c = (-dot(N0, w) - dw * forms[0].c) / w0;
      for (int a = 0; a < 3; ++a)
        forms[f].g[a] = (w[a] - dw * forms[0].g[a]) / w0;
    }
    forms[3] = { 1.0, V3{ 0, 0, 0 } };
  }
  else
  {
    forms[1] = { -dot(E, ux), ux };
    forms[2] = { -dot(E, uy), uy };
    forms[3] = { -dot(E, n), n };
    u0 = dot(sub(E, N0), ux) / ux0;
    v0 = dot(sub(E, N0), uy) / uy0;
    su = side / ux0;
    sv = side / uy0;
  }
  const double sideEps = 1e-9 * side;
  // Two phases, each split between the threads: the rectangles (and ranges of t) of the blocks
  // to sample, a slab of block layers per thread; then the pixels, a band of rows per thread.
  // Minima and maxima do not depend on the order, so the spans are the same for any split.
  struct Rect
  {
    int x0, x1, y0, y1;
    float te, tx;
  };
  const int T = std::max(1, std::min<int>(threads, int(std::min<std::size_t>(needed.size(), 1 << 20))));
  std::vector<std::vector<Rect>> rects(static_cast<std::size_t>(T));
  std::vector<double> areas(std::size_t(T), 0.0);
  std::vector<char> failures(std::size_t(T), 0);
  auto project = [&](int t) {
    std::vector<Rect>& out = rects[std::size_t(t)];
    double& area = areas[std::size_t(t)];
    bool failed = false;
    auto one = [&](int bi, int bj, int bk) {
      const int b[3] = { bi, bj, bk };
      double lo[3], hi[3];
      for (int a = 0; a < 3; ++a)
      {
        lo[a] = double(b[a] * B) - slack;
        hi[a] = double(std::min((b[a] + 1) * B, std::max(dims[a] - 1, 0))) + slack;
      }
      double umin = std::numeric_limits<double>::infinity(), umax = -umin, vmin = umin, vmax = -umin;
      double tmin = umin, tmax = -umin;
      int behind = 0;
      // Each form is affine in Q = (x, y, z): the corners' values are sums of one term per axis.
      double term[4][3][2];
      for (int f = 0; f < 4; ++f)
        for (int a = 0; a < 3; ++a)
        {
          term[f][a][0] = forms[f].g[a] * lo[a];
          term[f][a][1] = forms[f].g[a] * hi[a];
        }
      for (int c = 0; c < 8; ++c)
      {
        const int cx = c & 1, cy = (c >> 1) & 1, cz = (c >> 2) & 1;
        double val[4];
        for (int f = 0; f < 4; ++f)
          val[f] = forms[f].c + term[f][0][cx] + term[f][1][cy] + term[f][2][cz];
        const double t = val[0];
        tmin = std::min(tmin, t);
        tmax = std::max(tmax, t);
        double u, v;
        if (parallel)
        {
          u = val[1];
          v = val[2];
        }
        else
        {
          // Where the line from the eye through Q meets the near plane; Q must be on the near
          // plane's side of the eye, clearly (no ray reaches the other side).
          // (den / side > 1e-9, without the division.)
          const double den = val[3];
          if (!(side > 0 ? den > sideEps : den < sideEps))
          {
            ++behind;
            continue;
          }
          const double inv = 1.0 / den;
          u = u0 + su * val[1] * inv;
          v = v0 + sv * val[2] * inv;
        }
        umin = std::min(umin, u);
        umax = std::max(umax, u);
        vmin = std::min(vmin, v);
        vmax = std::max(vmax, v);
      }
      if (behind == 8)
        return; // wholly behind the eye: no ray goes there
      if (behind > 0 || !std::isfinite(umin + umax + vmin + vmax + tmin + tmax))
      {
        failed = true;
        return;
      }
      // Pixel x is at u = x + 0.5; one pixel of margin on each side.
      const double x0 = std::max(std::ceil(umin - 1.5), 0.0), x1 = std::min(std::floor(umax + 0.5), double(W - 1));
      const double y0 = std::max(std::ceil(vmin - 1.5), 0.0), y1 = std::min(std::floor(vmax + 0.5), double(H - 1));
      if (x0 > x1 || y0 > y1)
        return;
      area += (x1 - x0 + 1) * (y1 - y0 + 1);
      out.push_back(Rect{ int(x0), int(x1), int(y0), int(y1), float_at_most(tmin), float_at_least(tmax) });
    };
    const std::size_t n0 = needed.size() * std::size_t(t) / std::size_t(T);
    const std::size_t n1 = needed.size() * std::size_t(t + 1) / std::size_t(T);
    for (std::size_t i = n0; i < n1 && !failed && area <= maxArea; ++i)
    {
      const std::uint32_t b = needed[i];
      const std::uint32_t plane = std::uint32_t(bd[0]) * std::uint32_t(bd[1]);
      one(int(b % std::uint32_t(bd[0])), int(b / std::uint32_t(bd[0]) % std::uint32_t(bd[1])), int(b / plane));
    }
    failures[std::size_t(t)] = failed ? 1 : 0;
  };
  on_threads(T, project);
  double area = 0;
  for (int t = 0; t < T; ++t)
  {
    if (failures[std::size_t(t)])
      return false;
    area += areas[std::size_t(t)];
  }
  if (area > maxArea)
    return false;
  const std::size_t N = std::size_t(W) * H;
  span.resize(2 * N); // every entry is written below
  float* const enter = span.data();
  float* const exit = span.data() + N;
  const int TR = std::max(1, std::min(threads, H));
  auto raster = [&](int t) {
    const int r0 = H * t / TR, r1 = H * (t + 1) / TR;
    std::fill(enter + std::size_t(r0) * W, enter + std::size_t(r1) * W, inf);
    std::fill(exit + std::size_t(r0) * W, exit + std::size_t(r1) * W, -inf);
    for (const std::vector<Rect>& list : rects)
      for (const Rect& r : list)
      {
        const int y0 = std::max(r.y0, r0), y1 = std::min(r.y1, r1 - 1);
        const int count = r.x1 - r.x0 + 1;
        for (int y = y0; y <= y1; ++y)
        {
          float* e = enter + std::size_t(y) * W + std::size_t(r.x0);
          float* x = exit + std::size_t(y) * W + std::size_t(r.x0);
          for (int i = 0; i < count; ++i)
          {
            e[i] = std::min(e[i], r.te);
            x[i] = std::max(x[i], r.tx);
          }
        }
      }
  };
  on_threads(TR, raster);
  return true;
}

// The 8-bit copy of a rectangle of the image (RayCastParams::rgba8): 255 v rounded, clamped to
// [0, 255] (NaN gives 0).
inline void to_8bit(const RayCastParams& P, const float* rgba, int x0, int y0, int w, int h)
{
  if (!P.rgba8)
    return;
  const int x1 = std::min(x0 + w, P.width), y1 = std::min(y0 + h, P.height);
  for (int y = y0; y < y1; ++y)
  {
    const std::size_t i0 = (std::size_t(y) * P.width + x0) * 4, i1 = (std::size_t(y) * P.width + x1) * 4;
    for (std::size_t i = i0; i < i1; ++i)
    {
      const float v = rgba[i];
      P.rgba8[i] = static_cast<std::uint8_t>(v >= 1.0f ? 255 : (v > 0.0f ? v * 255.0f + 0.5f : 0));
    }
  }
}

// What the skipping derives from the grid and the transfer functions (kept between frames in a
// RayCastCache when the caller gives one).
struct SkipTables
{
  bool skipComposite = false, skipMaximum = false;
  // The mean without a range, on integer samples (fast kernel only, FastContext::averageZeros):
  // visibleBlocks marks the blocks holding a value other than 0.
  bool skipZeros = false;
  std::vector<std::uint8_t> visibleBlocks; // composite skipping
  std::vector<double> blockMax;            // maximum skipping: per block, per prepared channel
  // Macro blocks of 4³ blocks: their visibility (composite) or maxima (maximum).
  std::vector<std::uint8_t> macroVisible;
  std::vector<double> macroMax;
  // The fast kernel's, made on its first use: blocks that need no sample, how many do, block
  // maxima rounded up to float, and the distance field of each octant of ray directions in use.
  bool fastReady = false;
  std::vector<std::uint8_t> empty;
  std::vector<std::uint32_t> neededList; // the blocks that are not empty, ascending
  std::vector<float> blockMaxF;
  std::array<std::vector<std::uint8_t>, 8> octDist;
  // Maximum: the levels' thresholds (ascending) and fields (FastContext::levelDist), per octant
  // made on its first use like octDist.
  std::vector<double> levelTheta;
  std::array<std::array<std::vector<std::uint8_t>, detail::kMaxLevels>, 8> levelDist;
  // The pixels' spans of the last frame (block_spans), kept for the buffer.
  std::vector<float> spans;
};

} // namespace

namespace
{
// The maximum's levels (FastContext::levelDist): thresholds at fixed quantiles of the maxima of
// the blocks that are not empty, ascending and distinct; none where fewer than 64 such blocks
// exist (too few to pass over for the fields to pay). The quantiles were measured against
// (0.25, 0.5, 0.75, 0.9) and (0.7, 0.85, 0.95, 0.99) on the head CT (maximum, sample distance 1,
// 512², 2 threads, Zen 5, 2026-12-25): 37.4 and 37.7 ms a cast against 40.6 / 38.0 and 38.3 /
// 38.5; on the dense 512³ phantom 107.5 ms against 111.5 and 109.7.
std::vector<double> maximum_levels(const std::vector<double>& blockMax, const std::vector<std::uint8_t>& empty)
{
  std::vector<double> m;
  m.reserve(blockMax.size());
  for (std::size_t b = 0; b < blockMax.size(); ++b)
    if (!empty[b] && std::isfinite(blockMax[b]))
      m.push_back(blockMax[b]);
  std::vector<double> theta;
  if (m.size() < 64)
    return theta;
  std::sort(m.begin(), m.end());
  constexpr double kQuantiles[detail::kMaxLevels] = { 0.5, 0.75, 0.9, 0.97 };
  for (double q : kQuantiles)
  {
    const double t = m[std::min(m.size() - 1, std::size_t(q * double(m.size())))];
    if (theta.empty() || t > theta.back())
      theta.push_back(t);
  }
  return theta;
}

// Whether the fast kernel can march a volume of this shape under P (one component and one
// channel aside): linear interpolation, no cropping, at least 2 voxels along each axis, and
// sample indices that stay exact in single precision (and in 32 bits): at most 2^23 samples per
// ray, bounded by the world diagonal of the box over the sample distance.
bool fast_kernel_can_march(const VolumeView& volume, const RayCastParams& P)
{
  if (P.interpolation != Interpolation::Linear || P.cropping || volume.dims[0] < 2 || volume.dims[1] < 2 ||
    volume.dims[2] < 2 || volume.voxel_count() >= (std::size_t(1) << 31) - 16 ||
    !detail::fast_ray_scalar(volume.type, P.blend))
    return false;
  double m2 = 0;
  for (double m : P.indexToWorld)
    m2 += m * m;
  const double diag = std::sqrt(m2) * std::sqrt(double(volume.dims[0]) * volume.dims[0] +
    double(volume.dims[1]) * volume.dims[1] + double(volume.dims[2]) * volume.dims[2]);
  return diag / P.sampleDistance < double(1 << 23);
}

// One component of a volume of several, copied out contiguously, with its grid (the volume
// grid's minima and maxima of that component, BlockMinMaxGrid::component_grid), for
// the per-channel passes of the maximum and the mean (ray_cast_channels); kept in the cache
// while the volume's grid is the same build.
struct ComponentCopy
{
  const void* data = nullptr;
  std::array<int, 3> dims{};
  int components = 0, component = -1;
  ScalarType type = ScalarType::UInt8;
  std::uint64_t gridSerial = 0;
  std::vector<unsigned char> bytes;
  BlockMinMaxGrid grid;
  RayCastCache cache; // the channel pass's own tables
};
} // namespace

struct RayCastCache::State
{
  std::uint64_t serial = 0; // of the grid the tables come from; 0: none (no grid has serial 0)
  std::vector<double> signature;
  SkipTables tables;
  std::uint64_t hits = 0, misses = 0;
  std::vector<std::unique_ptr<ComponentCopy>> components; // see ray_cast_channels
};

RayCastCache::RayCastCache()
  : S(new State)
{
}
RayCastCache::~RayCastCache() = default;
void RayCastCache::clear()
{
  this->S->serial = 0;
  this->S->tables = SkipTables();
  this->S->components.clear();
}
std::uint64_t RayCastCache::hits() const
{
  return this->S->hits;
}
std::uint64_t RayCastCache::misses() const
{
  return this->S->misses;
}

namespace
{

struct Renderer
{
  const VolumeView& vol;
  const RayCastParams& P;
  const BlockMinMaxGrid* grid;
  SkipTables* tables = nullptr; // never null once ray_cast has set it up
  std::vector<PreparedChannel> channels;
  int B = 0, shift = 0; // block size, a power of two: 1 << shift
  int bdx = 0, bdy = 0, bdz = 0;
  int mdx = 0, mdy = 0, mdz = 0; // macro blocks (4³ blocks)

  template <typename T>
  void render_rows(const Sampler<T>& S, std::atomic<int>& nextRow, float* rgba, RayCastStats& st) const;
  // The fast kernel (RayCasterKernel.h): one component, one channel, trilinear, no cropping.
  void march_fast(detail::FastRayFn fn, const detail::FastContext& ctx, std::atomic<int>& nextTile,
    float* rgba, RayCastStats& st) const;
  template <typename T, BlendMode Mode, bool Linear>
  void march(const Sampler<T>& S, std::atomic<int>& nextRow, float* rgba, RayCastStats& st) const;
};

inline bool cropped_out(const RayCastParams& P, const V3& p)
{
  const auto& c = P.croppingPlanes;
  const int rx = p[0] < c[0] ? 0 : (p[0] > c[1] ? 2 : 1);
  const int ry = p[1] < c[2] ? 0 : (p[1] > c[3] ? 2 : 1);
  const int rz = p[2] < c[4] ? 0 : (p[2] > c[5] ? 2 : 1);
  return ((P.croppingRegionFlags >> (rx + 3 * ry + 9 * rz)) & 1) == 0;
}

template <typename T>
void Renderer::render_rows(const Sampler<T>& S, std::atomic<int>& nextRow, float* rgba, RayCastStats& total) const
{
  const bool linear = this->P.interpolation == Interpolation::Linear;
  switch (this->P.blend)
  {
    case BlendMode::Composite:
      linear ? this->march<T, BlendMode::Composite, true>(S, nextRow, rgba, total)
             : this->march<T, BlendMode::Composite, false>(S, nextRow, rgba, total);
      break;
    case BlendMode::Maximum:
      linear ? this->march<T, BlendMode::Maximum, true>(S, nextRow, rgba, total)
             : this->march<T, BlendMode::Maximum, false>(S, nextRow, rgba, total);
      break;
    case BlendMode::Average:
      linear ? this->march<T, BlendMode::Average, true>(S, nextRow, rgba, total)
             : this->march<T, BlendMode::Average, false>(S, nextRow, rgba, total);
      break;
  }
}

// One loop per (type, blend mode, interpolation), so that each is compiled without the others'
// branches. The cell of a sample (corner and weights) is found once for all channels.
template <typename T, BlendMode Mode, bool Linear>
void Renderer::march(const Sampler<T>& S, std::atomic<int>& nextRow, float* rgba, RayCastStats& total) const
{
  // Counted locally and added once at the end: the threads' stats sit side by side in memory,
  // and counting into them per sample would bounce that cache line between the cores.
  RayCastStats st;
  const int W = this->P.width, H = this->P.height;
  const int nch = int(this->channels.size());
  // The box is widened by a hair so that rays lying exactly on a face (axis-aligned views with
  // rays on the outer voxel columns) are not lost to rounding; samples are clamped into it.
  const double eps = 1e-9 * std::max({ S.nx, S.ny, S.nz });
  const V3 lo = { -eps, -eps, -eps };
  const V3 hi = { S.nx - 1 + eps, S.ny - 1 + eps, S.nz - 1 + eps };
  const double term = this->P.earlyTerminationOpacity;
  const double avgLo = this->P.averageRange[0], avgHi = this->P.averageRange[1];
  const bool cropping = this->P.cropping;
  const bool skipping = (this->tables->skipComposite || this->tables->skipMaximum) && this->grid;
  const double xmax = S.nx - 1, ymax = S.ny - 1, zmax = S.nz - 1;
  const int imax = std::max(S.nx - 2, 0), jmax = std::max(S.ny - 2, 0), kmax = std::max(S.nz - 2, 0);
  const std::size_t di = S.nx > 1 ? std::size_t(S.nc) : 0;
  const std::size_t dj = S.ny > 1 ? S.sy : 0;
  const std::size_t dk = S.nz > 1 ? S.sz : 0;
  int comp[4] = { 0, 0, 0, 0 };
  for (int c = 0; c < nch; ++c)
    comp[c] = this->channels[c].component;
  double runMax[4], sum[4];
  long count[4];
  double v[4];

  // Work comes in tiles of kTile × kTile rays: neighbouring rays read the same cache lines of
  // the volume, so a tile keeps them in cache where whole rows would evict them.
  constexpr int kTile = 16;
  const int tilesX = (W + kTile - 1) / kTile, tilesY = (H + kTile - 1) / kTile;
  for (int tile = nextRow++; tile < tilesX * tilesY; tile = nextRow++)
  {
    const int tx = (tile % tilesX) * kTile, ty = (tile / tilesX) * kTile;
    for (int pixel = 0; pixel < kTile * kTile; ++pixel)
    {
      const int x = tx + pixel % kTile, y = ty + pixel / kTile;
      if (x >= W || y >= H)
        continue;
      float* out = rgba + (std::size_t(y) * W + x) * 4;
      out[0] = out[1] = out[2] = out[3] = 0.f;
      RayGeom g;
      if (!setup_ray(this->P, lo, hi, x, y, g))
        continue;
      const V3& o = g.o;
      const V3& d = g.d;
      const RayRange r = g.r;
      const double step = g.step;
      const long kLast = g.kLast;
      ++st.rays;
      for (int c = 0; c < nch; ++c)
      {
        runMax[c] = -std::numeric_limits<double>::infinity();
        sum[c] = 0;
        count[c] = 0;
      }
      const V3 base = add(o, scaled(d, r.t0));
      const V3 dp = scaled(d, step);
      const V3 invd = { d[0] != 0.0 ? 1.0 / d[0] : 0.0, d[1] != 0.0 ? 1.0 / d[1] : 0.0, d[2] != 0.0 ? 1.0 / d[2] : 0.0 };
      double C[3] = { 0, 0, 0 }, A = 0;
      // The block grid is consulted when the ray enters a block (t reaches blockEnd), not at
      // every sample: inside a block the decision holds until the ray leaves it.
      double blockEnd = -std::numeric_limits<double>::infinity();
      for (long k = 0; k <= kLast; ++k)
      {
        const V3 p = { base[0] + k * dp[0], base[1] + k * dp[1], base[2] + k * dp[2] };
        if (skipping)
        {
          const double t = r.t0 + k * step;
          if (t >= blockEnd)
          {
            const int vi = std::min(int(std::max(p[0], 0.0)), S.nx - 1);
            const int vj = std::min(int(std::max(p[1], 0.0)), S.ny - 1);
            const int vk = std::min(int(std::max(p[2], 0.0)), S.nz - 1);
            // Macro blocks (4³ blocks) first: most of an empty region is passed over in one go.
            // Empty: invisible under the transfer functions (composite), or unable to raise any
            // running maximum (maximum).
            auto empty = [&](const std::vector<std::uint8_t>& visible, const std::vector<double>& maxima,
                           std::size_t index) {
              if (this->tables->skipComposite)
                return !visible[index];
              for (int c = 0; c < nch; ++c)
                if (!(maxima[index * nch + c] <= runMax[c]))
                  return false;
              return true;
            };
            const int ms = this->shift + 2;
            bool skip = empty(this->tables->macroVisible, this->tables->macroMax,
              (std::size_t(vk >> ms) * this->mdy + (vj >> ms)) * this->mdx + (vi >> ms));
            const int level = skip ? ms : this->shift;
            if (!skip)
            {
              skip = empty(this->tables->visibleBlocks, this->tables->blockMax,
                (std::size_t(vk >> this->shift) * this->bdy + (vj >> this->shift)) * this->bdx + (vi >> this->shift));
            }
            // Where the ray leaves this (macro) block's cells: the nearest far face.
            const int bb[3] = { vi >> level, vj >> level, vk >> level };
            double exitT = r.t1;
            for (int a = 0; a < 3; ++a)
            {
              if (d[a] != 0.0)
              {
                const double face = double((bb[a] + (d[a] > 0 ? 1 : 0)) << level);
                exitT = std::min(exitT, (face - o[a]) * invd[a]);
              }
            }
            const bool inBlock = exitT > t;
            blockEnd = inBlock ? exitT : t; // on a face (rounding): look again next sample
            if (skip && inBlock)
            {
              // The first sample at or beyond the far side (which belongs to the next block);
              // the slack absorbs rounding when a sample sits on that side.
              const double kExit = std::max((exitT - r.t0) / step - 1e-6, 0.0);
              const long kNext = long(kExit) + (double(long(kExit)) < kExit ? 1 : 0); // ceil
              if (kNext > k + 1)
              {
                st.samplesSkipped += std::uint64_t(std::min(kNext, kLast + 1) - k);
                k = kNext - 1;
                blockEnd = -std::numeric_limits<double>::infinity();
                continue;
              }
              // Not worth a jump: sample here as usual.
            }
          }
        }
        if (cropping && cropped_out(this->P, p))
          continue;
        ++st.samples;
        // The sample of every channel.
        if (Linear)
        {
          double fx = std::min(std::max(p[0], 0.0), xmax);
          double fy = std::min(std::max(p[1], 0.0), ymax);
          double fz = std::min(std::max(p[2], 0.0), zmax);
          const int i = std::min(int(fx), imax), j = std::min(int(fy), jmax), kk = std::min(int(fz), kmax);
          fx -= i;
          fy -= j;
          fz -= kk;
          const T* cell = S.data + std::size_t(i) * S.nc + std::size_t(j) * S.sy + std::size_t(kk) * S.sz;
          for (int c = 0; c < nch; ++c)
          {
            const T* b = cell + comp[c];
            const double c00 = double(b[0]) + fx * (double(b[di]) - double(b[0]));
            const double c10 = double(b[dj]) + fx * (double(b[dj + di]) - double(b[dj]));
            const double c01 = double(b[dk]) + fx * (double(b[dk + di]) - double(b[dk]));
            const double c11 = double(b[dk + dj]) + fx * (double(b[dk + dj + di]) - double(b[dk + dj]));
            const double c0 = c00 + fy * (c10 - c00);
            const double c1 = c01 + fy * (c11 - c01);
            v[c] = c0 + fz * (c1 - c0);
          }
        }
        else
        {
          for (int c = 0; c < nch; ++c)
            v[c] = S.nearest(p, comp[c]);
        }
        if (Mode == BlendMode::Composite)
        {
          double a = 0, cr = 0, cg = 0, cb = 0;
          for (int c = 0; c < nch; ++c)
          {
            if (v[c] != v[c])
              continue; // NaN: no contribution
            const PreparedChannel& ch = this->channels[c];
            const int idx = table_index(ch, v[c]);
            const double op = ch.opacity[idx] * ch.weight;
            a += op;
            cr += op * ch.rgb[3 * idx];
            cg += op * ch.rgb[3 * idx + 1];
            cb += op * ch.rgb[3 * idx + 2];
          }
          if (a > 1)
          {
            const double sc = 1 / a;
            cr *= sc;
            cg *= sc;
            cb *= sc;
            a = 1;
          }
          const double wgt = 1 - A;
          C[0] += wgt * cr;
          C[1] += wgt * cg;
          C[2] += wgt * cb;
          A += wgt * a;
          if (A >= term)
          {
            ++st.raysTerminatedEarly;
            break;
          }
        }
        else if (Mode == BlendMode::Maximum)
        {
          for (int c = 0; c < nch; ++c)
            runMax[c] = v[c] > runMax[c] ? v[c] : runMax[c]; // NaN compares false: ignored
        }
        else
        {
          for (int c = 0; c < nch; ++c)
          {
            if (v[c] >= avgLo && v[c] <= avgHi) // NaN compares false: ignored
            {
              sum[c] += v[c];
              ++count[c];
            }
          }
        }
      }
      if (Mode != BlendMode::Composite)
      {
        double a = 0, cr = 0, cg = 0, cb = 0;
        for (int c = 0; c < nch; ++c)
        {
          const PreparedChannel& ch = this->channels[c];
          double value;
          if (Mode == BlendMode::Maximum)
          {
            if (runMax[c] == -std::numeric_limits<double>::infinity())
              continue;
            value = runMax[c];
          }
          else
          {
            if (count[c] == 0)
              continue;
            value = sum[c] / double(count[c]);
          }
          const int idx = table_index(ch, value);
          const double op = ch.opacity[idx] * ch.weight;
          a += op;
          cr += op * ch.rgb[3 * idx];
          cg += op * ch.rgb[3 * idx + 1];
          cb += op * ch.rgb[3 * idx + 2];
        }
        if (a > 1)
        {
          cr /= a;
          cg /= a;
          cb /= a;
          a = 1;
        }
        C[0] = cr;
        C[1] = cg;
        C[2] = cb;
        A = a;
      }
      out[0] = float(C[0]);
      out[1] = float(C[1]);
      out[2] = float(C[2]);
      out[3] = float(A);
    }
    to_8bit(this->P, rgba, tx, ty, kTile, kTile);
  }
  total = st;
}
void Renderer::march_fast(detail::FastRayFn fn, const detail::FastContext& ctx, std::atomic<int>& nextTile,
  float* rgba, RayCastStats& total) const
{
  RayCastStats st;
  detail::FastCounters counters;
  const int W = this->P.width, H = this->P.height;
  const int nx = this->vol.dims[0], ny = this->vol.dims[1], nz = this->vol.dims[2];
  const double eps = 1e-9 * std::max({ nx, ny, nz });
  const V3 lo = { -eps, -eps, -eps };
  const V3 hi = { nx - 1 + eps, ny - 1 + eps, nz - 1 + eps };
  const PreparedChannel& ch = this->channels[0];
  const BlendMode mode = this->P.blend;
  constexpr int kTile = 16;
  const int tilesX = (W + kTile - 1) / kTile, tilesY = (H + kTile - 1) / kTile;
  // Rays are cast in groups of up to kRayGroup consecutive ones (neighbours on the image),
  // marched in turn; `outs` holds their pixels.
  detail::FastRay rays[detail::kRayGroup];
  detail::FastResult results[detail::kRayGroup];
  float* outs[detail::kRayGroup];
  long zerosOutside[detail::kRayGroup]; // the mean's samples outside the span (averageZeros)
  int grouped = 0;
  // A single channel's colour for value (maximum, mean), as the general kernel makes it.
  auto shade = [&](double value, float* out) {
    const int idx = table_index(ch, value);
    double a = ch.opacity[idx] * ch.weight;
    double cr = a * ch.rgb[3 * idx], cg = a * ch.rgb[3 * idx + 1], cb = a * ch.rgb[3 * idx + 2];
    if (a > 1)
    {
      cr /= a;
      cg /= a;
      cb /= a;
      a = 1;
    }
    out[0] = float(cr);
    out[1] = float(cg);
    out[2] = float(cb);
    out[3] = float(a);
  };
  // Maximum: where the last ray of the previous group found its maximum (see FastRay::hint).
  long hint = -1;
  auto flush = [&]() {
    if (grouped == 0)
      return;
    fn(ctx, rays, results, grouped, counters);
    for (int i = 0; i < grouped; ++i)
    {
      const detail::FastResult& res = results[i];
      float* out = outs[i];
      if (mode == BlendMode::Composite)
      {
        out[0] = res.rgba[0];
        out[1] = res.rgba[1];
        out[2] = res.rgba[2];
        out[3] = res.rgba[3];
        continue;
      }
      double value;
      if (mode == BlendMode::Maximum)
      {
        if (res.maximum == -std::numeric_limits<float>::infinity())
          continue;
        value = double(res.maximum);
      }
      else
      {
        const long n = res.count + zerosOutside[i];
        if (n == 0)
          continue;
        value = res.sum / double(n);
      }
      shade(value, out);
    }
    if (mode == BlendMode::Maximum)
      hint = results[grouped - 1].argChunk;
    grouped = 0;
  };
  for (int tile = nextTile++; tile < tilesX * tilesY; tile = nextTile++)
  {
    const int tx = (tile % tilesX) * kTile, ty = (tile / tilesX) * kTile;
    hint = -1;
    for (int pixel = 0; pixel < kTile * kTile; ++pixel)
    {
      // Rows of the tile in alternate directions, so that consecutive rays are neighbours.
      const int row = pixel / kTile, col = row % 2 ? kTile - 1 - pixel % kTile : pixel % kTile;
      const int x = tx + col, y = ty + row;
      if (x >= W || y >= H)
        continue;
      float* out = rgba + (std::size_t(y) * W + x) * 4;
      out[0] = out[1] = out[2] = out[3] = 0.f;
      RayGeom g;
      if (!setup_ray(this->P, lo, hi, x, y, g))
        continue;
      ++st.rays;
      long kFirst = 0, kLast = g.kLast;
      if (ctx.span)
      {
        // Only the samples that may lie in a block to sample: from the last multiple of 8 at
        // or before the span's entry, one sample early, to one sample past its exit.
        const std::size_t pix = std::size_t(y) * W + x;
        const float sp[2] = { ctx.span[pix], ctx.span[std::size_t(W) * H + pix] };
        const double first = std::floor((double(sp[0]) - g.r.t0) / g.step) - 1.0;
        const double last = std::ceil((double(sp[1]) - g.r.t0) / g.step) + 1.0;
        if (first > 0)
          kFirst = first < double(kLast) ? long(first) & ~7L : kLast + 1;
        if (last < double(kLast))
          kLast = last >= 0 ? long(last) : -1;
        if (!(sp[0] <= sp[1]) || kFirst > kLast)
        {
          // The ray meets no block that must be sampled: nothing to see (composite: no
          // opacity; maximum: every value below the lowest of nonzero opacity; the mean over a
          // range: no sample in it). The pixel stays 0. The mean of zeros (averageZeros) is 0.
          counters.skipped += std::uint64_t(g.kLast + 1);
          ++counters.culled;
          if (ctx.averageZeros)
            shade(0.0 / double(g.kLast + 1), out);
          continue;
        }
        counters.skipped += std::uint64_t(kFirst + (g.kLast - kLast));
      }
      zerosOutside[grouped] = ctx.averageZeros ? kFirst + (g.kLast - kLast) : 0;
      detail::FastRay& ray = rays[grouped];
      ray.hint = hint;
      for (int a = 0; a < 3; ++a)
      {
        ray.o[a] = g.o[a];
        ray.d[a] = g.d[a];
        ray.invd[a] = g.d[a] != 0.0 ? 1.0 / g.d[a] : 0.0;
        ray.base[a] = float(g.o[a] + g.d[a] * g.r.t0);
        ray.dp[a] = float(g.d[a] * g.step);
      }
      ray.t0 = g.r.t0;
      ray.t1 = g.r.t1;
      ray.step = g.step;
      ray.invStep = 1.0 / g.step;
      ray.kFirst = kFirst;
      ray.kLast = kLast;
      ray.octant = ctx.octantOf[(g.d[0] < 0 ? 1 : 0) | (g.d[1] < 0 ? 2 : 0) | (g.d[2] < 0 ? 4 : 0)];
      ray.dist = ctx.octDist[ray.octant];
      outs[grouped++] = out;
      if (grouped == detail::kRayGroup)
        flush();
    }
    flush();
    to_8bit(this->P, rgba, tx, ty, kTile, kTile);
  }
  st.samples = counters.samples;
  st.samplesSkipped = counters.skipped;
  st.raysTerminatedEarly = counters.terminated;
  st.raysCulled = counters.culled;
  total = st;
}
} // namespace

namespace detail
{
FastRayFn fast_ray_scalar(ScalarType type, BlendMode mode)
{
  return select_kernel<ScalarLanes>(type, mode);
}
} // namespace detail

bool set_pinhole_camera(RayCastParams& params, const std::array<double, 3>& eye, const std::array<double, 3>& target,
  const std::array<double, 3>& up, double fovY, double nearDistance, double farDistance)
{
  auto dot = [](const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto cross = [](const V3& a, const V3& b) {
    return V3{ a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0] };
  };
  const int W = params.width, H = params.height;
  V3 f = sub(target, eye);
  const double lf = std::sqrt(dot(f, f));
  if (W <= 0 || H <= 0 || !(lf > 0) || !std::isfinite(lf) || !(fovY > 0 && fovY < 180) ||
    !(nearDistance > 0 && nearDistance < farDistance) || !std::isfinite(farDistance))
    return false;
  f = scaled(f, 1.0 / lf);
  V3 r = cross(f, up);
  const double lr = std::sqrt(dot(r, r));
  const double lu = std::sqrt(dot(up, up));
  if (!(lr > 1e-9 * lu) || !std::isfinite(lr))
    return false;
  r = scaled(r, 1.0 / lr);
  const V3 u = cross(r, f);
  const double h = std::tan(0.5 * fovY * 3.14159265358979323846 / 180.0); // half height at distance 1
  const double w = h * double(W) / double(H);
  for (int a = 0; a < 3; ++a)
  {
    const double corner = f[a] - w * r[a] - h * u[a];
    params.near0[a] = eye[a] + nearDistance * corner;
    params.nearDx[a] = nearDistance * 2 * w * r[a] / W;
    params.nearDy[a] = nearDistance * 2 * h * u[a] / H;
    params.far0[a] = eye[a] + farDistance * corner;
    params.farDx[a] = farDistance * 2 * w * r[a] / W;
    params.farDy[a] = farDistance * 2 * h * u[a] / H;
  }
  return true;
}

VisibleRanges visible_ranges(const std::vector<ChannelTransfer>& channels, int components)
{
  VisibleRanges ranges(std::size_t(std::max(components, 0)));
  for (const ChannelTransfer& ch : channels)
  {
    if (ch.component < 0 || ch.component >= components || ch.weight <= 0 || ch.opacity.empty())
      continue;
    const int n = int(ch.opacity.size());
    const double step = n > 1 ? (ch.rangeMax - ch.rangeMin) / (n - 1) : 0;
    // Entry i covers values within half a step of its value; the ends extend to infinity
    // (values outside the range clamp to the end entries).
    for (int i = 0; i < n; ++i)
    {
      if (!(ch.opacity[i] > 0))
        continue;
      int j = i;
      while (j + 1 < n && ch.opacity[j + 1] > 0)
        ++j;
      ValueInterval iv;
      iv.low = i == 0 ? -std::numeric_limits<double>::infinity() : ch.rangeMin + (i - 0.5) * step;
      iv.high = j == n - 1 ? std::numeric_limits<double>::infinity() : ch.rangeMin + (j + 0.5) * step;
      ranges[ch.component].push_back(iv);
      i = j;
    }
  }
  return ranges;
}

namespace
{
// The maximum and the mean of several components: each channel's value depends on its own
// component alone, so each channel is marched on its own by the fast kernel, over a contiguous
// copy of its component with that component's grid (BlockMinMaxGrid::component_grid), and the colours
// are added as the general loop adds them (opacity × weight and premultiplied colour per
// channel, the sum's colour divided by its opacity where that passes 1). With every weight at
// most 1 a channel's own colour is that sum's term (its opacity never passes 1 alone). The
// images agree with the general loop's within the fast kernel's single precision.
// Where the copies cannot be allocated it leaves rgba as it was, sets `noMemory` and returns
// true: the caller then renders with the general loop, which needs no copy.
bool ray_cast_channels(const VolumeView& volume, const RayCastParams& P, const BlockMinMaxGrid* grid,
  float* rgba, RayCastStats& st, std::string& error, bool& noMemory)
{
  noMemory = false;
  const std::size_t pixels = std::size_t(P.width) * P.height;
  const std::size_t es = scalar_type_size(volume.type);
  const std::size_t voxels = volume.voxel_count();
  // Skipping as ray_cast would skip: with a grid of this volume.
  const bool skipping = grid && P.emptySpaceSkipping && !grid->empty() && grid->components() == volume.components &&
    grid->volume_dims()[0] == volume.dims[0] && grid->volume_dims()[1] == volume.dims[1] &&
    grid->volume_dims()[2] == volume.dims[2];
  const std::uint64_t gridSerial = skipping ? grid->serial() : 0;
  const std::array<int, 3> dims{ volume.dims[0], volume.dims[1], volume.dims[2] };
  std::vector<float> part, sum;
  try
  {
    part.resize(pixels * 4);
    sum.assign(pixels * 4, 0.f);
  }
  catch (const std::bad_alloc&)
  {
    noMemory = true;
    return true;
  }
  bool first = true;
  for (const ChannelTransfer& ch : P.channels)
  {
    if (!(ch.weight > 0))
      continue;
    // The copy: from the cache where it is of this volume, component and grid build (the
    // mapper builds a new grid whenever the data change); made here otherwise.
    ComponentCopy local;
    ComponentCopy* cc = &local;
    if (P.cache && skipping)
    {
      auto& list = P.cache->state().components;
      cc = nullptr;
      for (auto& c : list)
        if (c->component == ch.component)
          cc = c.get();
      if (!cc)
      {
        list.push_back(std::make_unique<ComponentCopy>());
        cc = list.back().get();
      }
    }
    const bool same = cc->data == volume.data && cc->dims == dims && cc->components == volume.components &&
      cc->component == ch.component && cc->type == volume.type && cc->gridSerial == gridSerial && !cc->bytes.empty();
    if (!same)
    {
      try
      {
        cc->bytes.resize(voxels * es);
      }
      catch (const std::bad_alloc&)
      {
        if (P.cache)
          P.cache->state().components.clear(); // give back what the other copies hold
        noMemory = true;
        return true;
      }
      const unsigned char* src = static_cast<const unsigned char*>(volume.data) + std::size_t(ch.component) * es;
      const std::size_t stride = std::size_t(volume.components) * es;
      for (std::size_t i = 0; i < voxels; ++i)
        std::memcpy(&cc->bytes[i * es], src + i * stride, es);
      cc->data = volume.data;
      cc->dims = dims;
      cc->components = volume.components;
      cc->component = ch.component;
      cc->type = volume.type;
      cc->gridSerial = gridSerial;
      cc->cache.clear();
      if (skipping)
        grid->component_grid(ch.component, cc->grid); // the component was checked by ray_cast
    }
    VolumeView v = volume;
    v.data = cc->bytes.data();
    v.components = 1;
    RayCastParams q = P;
    q.channels = { ch };
    q.channels[0].component = 0;
    q.rgba8 = nullptr;
    q.cache = &cc->cache;
    RayCastStats s;
    if (!ray_cast(v, q, skipping ? &cc->grid : nullptr, part.data(), &s, error))
      return false;
    for (std::size_t i = 0; i < pixels * 4; ++i)
      sum[i] += part[i];
    // As the general loop counts them, a sample position once for every channel: the positions
    // the busiest pass took (samples + skipped is the same in every pass); culled, the rays the
    // least culling pass left out (those no pass cast are at most as many).
    if (first || s.samples > st.samples)
    {
      st.samples = s.samples;
      st.samplesSkipped = s.samplesSkipped;
    }
    st.raysCulled = first ? s.raysCulled : std::min(st.raysCulled, s.raysCulled);
    if (first)
      st.rays = s.rays;
    st.threads = s.threads;
    st.kernel = s.kernel;
    first = false;
  }
  std::copy(sum.begin(), sum.end(), rgba);
  for (std::size_t i = 0; i < pixels; ++i)
  {
    float* o = rgba + 4 * i;
    if (o[3] > 1.f)
    {
      o[0] /= o[3];
      o[1] /= o[3];
      o[2] /= o[3];
      o[3] = 1.f;
    }
  }
  to_8bit(P, rgba, 0, 0, P.width, P.height);
  return true;
}
} // namespace

bool ray_cast(const VolumeView& volume, const RayCastParams& P, const BlockMinMaxGrid* grid,
  float* rgba, RayCastStats* stats, std::string& error)
{
  RayCastStats local;
  RayCastStats& st = stats ? *stats : local;
  st = RayCastStats();
  if (P.width <= 0 || P.height <= 0 || !rgba)
  {
    error = "ray_cast: empty image";
    return false;
  }
  std::fill(rgba, rgba + std::size_t(P.width) * P.height * 4, 0.f);
  if (P.rgba8)
    std::fill(P.rgba8, P.rgba8 + std::size_t(P.width) * P.height * 4, std::uint8_t(0));
  if (!volume.data || volume.dims[0] < 1 || volume.dims[1] < 1 || volume.dims[2] < 1 ||
    volume.components < 1 || volume.components > 4)
  {
    error = "ray_cast: invalid volume (null data, empty dimensions or not 1-4 components)";
    return false;
  }
  if (!(P.sampleDistance > 0) || !std::isfinite(P.sampleDistance))
  {
    error = "ray_cast: the sample distance must be a positive finite number";
    return false;
  }
  if (P.channels.empty() || P.channels.size() > 4)
  {
    error = "ray_cast: 1 to 4 channels are needed";
    return false;
  }
  Renderer R{ volume, P, grid };
  for (const ChannelTransfer& ch : P.channels)
  {
    if (ch.component < 0 || ch.component >= volume.components)
    {
      error = "ray_cast: channel component " + std::to_string(ch.component) + " outside the volume's components";
      return false;
    }
    const std::size_t n = ch.opacity.size();
    if (n < 1 || ch.rgb.size() != 3 * n || !(ch.rangeMax >= ch.rangeMin))
    {
      error = "ray_cast: a transfer table needs N opacities, 3N colours and rangeMin <= rangeMax";
      return false;
    }
    if (!(ch.weight > 0))
      continue; // weight 0: never sampled
    PreparedChannel pc;
    pc.component = ch.component;
    pc.lo = ch.rangeMin;
    pc.entries = int(n);
    pc.scale = ch.rangeMax > ch.rangeMin ? double(n - 1) / (ch.rangeMax - ch.rangeMin) : 0.0;
    pc.rgb = ch.rgb.data();
    pc.weight = float(ch.weight);
    pc.opacity.resize(n);
    const double unit = ch.opacityUnitDistance > 0 ? ch.opacityUnitDistance : 1.0;
    for (std::size_t i = 0; i < n; ++i)
    {
      const double a = std::clamp(double(ch.opacity[i]), 0.0, 1.0);
      // Composite: the opacity of a step of sampleDistance, as VTK corrects with
      // ScalarOpacityUnitDistance: 1 - (1 - a)^(step / unit).
      pc.opacity[i] = P.blend == BlendMode::Composite
        ? float(1.0 - std::pow(1.0 - a, P.sampleDistance / unit))
        : float(a);
    }
    R.channels.push_back(std::move(pc));
  }
  if (R.channels.empty())
  {
    return true; // every weight 0: nothing to see, a defined (empty) image
  }
  // The maximum and the mean of several components: a fast-kernel pass per channel (see
  // ray_cast_channels), where the fast kernel can march the volume and no weight passes 1.
  if (P.channelPasses && volume.components > 1 && (P.blend == BlendMode::Maximum || P.blend == BlendMode::Average) &&
    fast_kernel_can_march(volume, P) &&
    std::all_of(P.channels.begin(), P.channels.end(), [](const ChannelTransfer& c) { return !(c.weight > 1); }))
  {
    bool noMemory = false;
    if (!ray_cast_channels(volume, P, grid, rgba, st, error, noMemory))
      return false;
    if (!noMemory)
      return true;
    st = RayCastStats(); // no memory for the copies: the general loop, which needs none
  }
  SkipTables localTables;
  R.tables = &localTables;
  const int bs = grid ? grid->block_size() : 0;
  if (grid && P.emptySpaceSkipping && !grid->empty() && bs > 0 && (bs & (bs - 1)) == 0 && grid->volume_dims()[0] == volume.dims[0] &&
    grid->volume_dims()[1] == volume.dims[1] && grid->volume_dims()[2] == volume.dims[2] &&
    grid->components() == volume.components)
  {
    R.B = grid->block_size();
    while ((1 << R.shift) < R.B)
      ++R.shift;
    R.bdx = grid->block_dims()[0];
    R.bdy = grid->block_dims()[1];
    R.bdz = grid->block_dims()[2];
    R.mdx = (R.bdx + 3) / 4;
    R.mdy = (R.bdy + 3) / 4;
    R.mdz = (R.bdz + 3) / 4;
    std::vector<ChannelTransfer> active;
    for (const ChannelTransfer& ch : P.channels)
      if (ch.weight > 0)
        active.push_back(ch);
    // Average with a range (AverageIPScalarRange): a block none of whose values can fall in the
    // range holds no sample that counts, so it is skipped as an invisible block is in composite.
    const bool averageRange = averages_a_range(P);
    VisibleRanges ranges = visible_ranges(active, volume.components);
    if (averageRange)
      for (std::size_t c = 0; c < ranges.size(); ++c)
      {
        const bool used = std::any_of(active.begin(), active.end(),
          [&](const ChannelTransfer& ch) { return std::size_t(ch.component) == c; });
        ranges[c].clear();
        if (used)
          ranges[c].push_back(ValueInterval{ P.averageRange[0], P.averageRange[1] });
      }
    // The mean without a range on integer samples of one channel: the blocks all of whose values
    // are 0 hold only samples that are exactly 0, which the fast kernel counts without taking.
    const bool averageZeros = P.blend == BlendMode::Average && !averageRange && active.size() == 1 &&
      volume.type != ScalarType::Float32 && volume.type != ScalarType::Float64;
    // Everything the tables below depend on besides the grid: the blend mode, the channels'
    // components and table ranges, and where their opacities are nonzero (or the average range).
    std::vector<double> signature{ double(int(P.blend)), averageRange ? 1.0 : (averageZeros ? 2.0 : 0.0) };
    for (const ChannelTransfer& ch : active)
    {
      signature.insert(signature.end(), { double(ch.component), ch.rangeMin, ch.rangeMax, double(ch.opacity.size()) });
    }
    for (const auto& list : ranges)
    {
      signature.push_back(double(list.size()));
      for (const ValueInterval& iv : list)
        signature.insert(signature.end(), { iv.low, iv.high });
    }
    bool reuse = false;
    if (P.cache)
    {
      RayCastCache::State& cs = P.cache->state();
      reuse = cs.serial == grid->serial() && cs.signature == signature;
      ++(reuse ? cs.hits : cs.misses);
      if (!reuse)
      {
        cs.tables = SkipTables();
        cs.serial = grid->serial();
        cs.signature = signature;
      }
      R.tables = &cs.tables;
    }
    // Reused: the tables are those of an earlier frame with the same grid and transfer functions.
    SkipTables& T = *R.tables;
    if (!reuse && (P.blend == BlendMode::Composite || averageRange))
    {
      // Widened by a hair: the fast kernel computes values and table entries in single
      // precision, and a block must only be skipped when no rounding can make it visible (or,
      // for the average range, put one of its samples in the range).
      double tableStep = std::numeric_limits<double>::infinity();
      for (const ChannelTransfer& ch : active)
        if (!averageRange && ch.opacity.size() > 1 && ch.rangeMax > ch.rangeMin)
          tableStep = std::min(tableStep, (ch.rangeMax - ch.rangeMin) / double(ch.opacity.size() - 1));
      if (!std::isfinite(tableStep))
        tableStep = 0;
      for (auto& list : ranges)
        for (ValueInterval& iv : list)
        {
          const double mag = std::max({ std::isfinite(iv.low) ? std::abs(iv.low) : 0.0,
            std::isfinite(iv.high) ? std::abs(iv.high) : 0.0, 1.0 });
          const double margin = 1e-3 * tableStep + 1e-5 * mag;
          iv.low -= margin;
          iv.high += margin;
        }
      T.visibleBlocks = grid->visibility_mask(ranges);
      T.skipComposite = true;
      T.macroVisible.assign(std::size_t(R.mdx) * R.mdy * R.mdz, 0);
      for (int bk = 0; bk < R.bdz; ++bk)
        for (int bj = 0; bj < R.bdy; ++bj)
          for (int bi = 0; bi < R.bdx; ++bi)
            if (T.visibleBlocks[(std::size_t(bk) * R.bdy + bj) * R.bdx + bi])
              T.macroVisible[(std::size_t(bk >> 2) * R.mdy + (bj >> 2)) * R.mdx + (bi >> 2)] = 1;
    }
    else if (!reuse && averageZeros)
    {
      const std::size_t nb = grid->block_count();
      const int comp = active.front().component;
      T.visibleBlocks.resize(nb);
      for (std::size_t b = 0; b < nb; ++b)
        T.visibleBlocks[b] = grid->min(b, comp) == 0 && grid->max(b, comp) == 0 ? 0 : 1;
      T.skipZeros = true;
    }
    else if (!reuse && P.blend == BlendMode::Maximum)
    {
      const std::size_t nb = grid->block_count();
      const int nch = int(R.channels.size());
      T.blockMax.resize(nb * nch);
      for (std::size_t b = 0; b < nb; ++b)
        for (int c = 0; c < nch; ++c)
          T.blockMax[b * nch + c] = grid->max(b, R.channels[c].component);
      T.skipMaximum = true;
      // NaN maxima (all-NaN blocks) stay NaN: never <= anything, so never skipped.
      T.macroMax.assign(std::size_t(R.mdx) * R.mdy * R.mdz * nch, -std::numeric_limits<double>::infinity());
      for (int bk = 0; bk < R.bdz; ++bk)
        for (int bj = 0; bj < R.bdy; ++bj)
          for (int bi = 0; bi < R.bdx; ++bi)
            for (int c = 0; c < nch; ++c)
            {
              const double m = T.blockMax[((std::size_t(bk) * R.bdy + bj) * R.bdx + bi) * nch + c];
              double& mm = T.macroMax[((std::size_t(bk >> 2) * R.mdy + (bj >> 2)) * R.mdx + (bi >> 2)) * nch + c];
              mm = (m != m || mm != mm) ? std::numeric_limits<double>::quiet_NaN() : std::max(mm, m);
            }
    }
  }

  int threads = P.threads > 0 ? P.threads : int(std::thread::hardware_concurrency());
  const int tiles = ((P.width + 15) / 16) * ((P.height + 15) / 16);
  threads = std::clamp(threads, 1, std::max(1, tiles));
  std::atomic<int> nextRow{ 0 };
  std::vector<RayCastStats> perThread(threads);

  // The fast kernel where it applies (the choice depends on neither skipping nor threads).
  detail::FastRayFn fast = nullptr;
  const char* kernel = "general";
  bool onAvx512 = false;
  const bool fastApplies = volume.components == 1 && R.channels.size() == 1 && fast_kernel_can_march(volume, P);
#if defined(VOXX_HAVE_AVX2_KERNEL)
  // Plain loads read the same values as gathers (RayCastParams::gathers), faster on AMD CPUs.
  const bool loads = P.gathers == RayCastParams::Gathers::Loads ||
    (P.gathers == RayCastParams::Gathers::Auto && __builtin_cpu_is("amd"));
#endif
  if (fastApplies)
  {
#if defined(VOXX_HAVE_AVX512_KERNEL)
    if (P.simd && P.avx512 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx2"))
      if ((fast = detail::fast_ray_avx512(volume.type, P.blend, loads)))
      {
        kernel = loads ? "avx512+loads" : "avx512";
        onAvx512 = true;
      }
#endif
#if defined(VOXX_HAVE_AVX2_KERNEL)
    if (!fast && P.simd && __builtin_cpu_supports("avx2"))
      if ((fast = detail::fast_ray_avx2(volume.type, P.blend, loads)))
        kernel = loads ? "avx2+loads" : "avx2";
#endif
    if (!fast && (fast = detail::fast_ray_scalar(volume.type, P.blend)))
      kernel = "portable";
  }
  if (fast)
  {
    const PreparedChannel& ch = R.channels[0];
    std::vector<float> lut(std::size_t(4) * ch.entries);
    for (int i = 0; i < ch.entries; ++i)
    {
      const float op = ch.opacity[i] * ch.weight;
      float* e = &lut[std::size_t(4) * i];
      if (op > 1)
      {
        e[0] = 1.f;
        e[1] = ch.rgb[3 * i];
        e[2] = ch.rgb[3 * i + 1];
        e[3] = ch.rgb[3 * i + 2];
      }
      else
      {
        e[0] = op;
        e[1] = float(double(op) * ch.rgb[3 * i]);
        e[2] = float(double(op) * ch.rgb[3 * i + 1]);
        e[3] = float(double(op) * ch.rgb[3 * i + 2]);
      }
    }
    detail::FastContext ctx;
    ctx.data = volume.data;
    ctx.nx = volume.dims[0];
    ctx.ny = volume.dims[1];
    ctx.nz = volume.dims[2];
    ctx.sy = volume.dims[0];
    ctx.sz = volume.dims[0] * volume.dims[1];
    ctx.xmax = float(ctx.nx - 1);
    ctx.ymax = float(ctx.ny - 1);
    ctx.zmax = float(ctx.nz - 1);
    ctx.imax = ctx.nx - 2;
    ctx.jmax = ctx.ny - 2;
    ctx.kmax = ctx.nz - 2;
    ctx.lut = lut.data();
    ctx.lo = float(ch.lo);
    ctx.scale = float(ch.scale);
    ctx.last = float(ch.entries - 1);
    ctx.tStop = float(1.0 - P.earlyTerminationOpacity);
    if (averages_a_range(P))
    {
      ctx.averageRange = true;
      float_average_bounds(P.averageRange[0], P.averageRange[1], ctx.averageLo, ctx.averageHi);
    }
    {
      int first = 0;
      while (first < ch.entries && !(lut[std::size_t(4) * first] > 0))
        ++first;
      // x < first, i.e. x <= the float below it (x >= 0 always).
      ctx.zeroBelow = std::nextafter(float(first), -1.f);
    }
    {
      // A float sample point base + float(k)·dp differs from the exact point by a few roundings
      // of numbers no larger than the box's coordinates and diagonal: 2^-24 relative each. Take
      // ten times a generous sum (samples stay within eps of the box).
      const double maxDim = double(std::max({ volume.dims[0], volume.dims[1], volume.dims[2] }));
      const double diag = std::sqrt(double(volume.dims[0]) * volume.dims[0] +
        double(volume.dims[1]) * volume.dims[1] + double(volume.dims[2]) * volume.dims[2]);
      ctx.faceSlack = 10.0 * 6.0 * (maxDim + diag + 2.0) * std::ldexp(1.0, -24) + 1e-9;
    }
    SkipTables& T = *R.tables;
    if (grid && (T.skipComposite || T.skipMaximum || T.skipZeros))
    {
      ctx.skip = T.skipComposite || T.skipZeros ? 1 : 2;
      ctx.averageZeros = T.skipZeros;
      ctx.shift = R.shift;
      ctx.bdx = R.bdx;
      ctx.bdy = R.bdy;
      ctx.mdx = R.mdx;
      ctx.mdy = R.mdy;
      ctx.blockMax = T.blockMax.data();
      ctx.macroMax = T.macroMax.data();
      const std::size_t nb = std::size_t(R.bdx) * R.bdy * R.bdz;
      if (!T.fastReady)
      {
        // Blocks that need no samples whatever the ray: composite, those invisible under the
        // transfer function; maximum, those whose values all lie below the lowest value of
        // nonzero opacity (widened by a hair, as for composite): a ray whose maximum stays
        // there is black whatever that maximum is.
        T.empty.assign(nb, 0);
        if (T.skipComposite || T.skipZeros)
        {
          for (std::size_t b = 0; b < nb; ++b)
            T.empty[b] = T.visibleBlocks[b] ? 0 : 1;
        }
        else
        {
          double floor = -std::numeric_limits<double>::infinity();
          const ChannelTransfer* t = nullptr;
          for (const ChannelTransfer& c : P.channels)
            if (c.weight > 0)
              t = &c;
          const VisibleRanges vr = visible_ranges({ *t }, volume.components);
          const auto& list = vr[std::size_t(t->component)];
          if (list.empty())
            floor = std::numeric_limits<double>::infinity();
          else if (std::isfinite(list.front().low))
          {
            const double step = t->opacity.size() > 1 && t->rangeMax > t->rangeMin
              ? (t->rangeMax - t->rangeMin) / double(t->opacity.size() - 1) : 0.0;
            const double low = list.front().low;
            floor = low - (1e-3 * step + 1e-5 * std::max(std::abs(low), 1.0));
          }
          for (std::size_t b = 0; b < nb; ++b)
            T.empty[b] = T.blockMax[b] < floor ? 1 : 0; // NaN: not empty
          T.blockMaxF.resize(nb);
          for (std::size_t b = 0; b < nb; ++b)
            T.blockMaxF[b] = float_at_least(T.blockMax[b]);
          // The level fields take up to 4 bytes a block per octant in use (4 MiB a level and
          // octant at the limit); above it the maximum does without them.
          if (nb <= (std::size_t(1) << 22))
            T.levelTheta = maximum_levels(T.blockMax, T.empty);
        }
        T.neededList.clear();
        for (std::size_t b = 0; b < nb; ++b)
          if (!T.empty[b])
            T.neededList.push_back(std::uint32_t(b));
        T.fastReady = true;
      }
      // Composite with no empty block at all (dense data): nothing to skip, and the test per
      // chunk would only cost time. (The maximum still skips blocks below the running maximum.)
      // The mean skips zeros only where most blocks hold nothing else: its skipping kernel (AVX2)
      // takes about 3 times as long a sample as the AVX-512 mean, which samples everything, and
      // 2 times as long as the AVX2 mean without the chunk test (the thresholded sparse scene,
      // voxx-bench-raycast-core --scene masked, 24 % of its blocks holding a nonzero value:
      // 57 ms against 52 on AVX-512 and 79 on AVX2, 2 threads on a Zen 5). So: at most 1/8 of
      // the blocks to sample on an AVX-512 CPU, at most half elsewhere.
      const std::size_t zeroLimit = onAvx512 ? nb / 8 : nb / 2;
      const std::size_t needed = T.neededList.size();
      if ((T.skipComposite && needed == nb) || (T.skipZeros && needed > zeroLimit))
      {
        ctx.skip = 0;
        ctx.averageZeros = false;
      }
      ctx.anyEmpty = needed < nb;
      // The octants of the ray directions: d is affine in the pixel coordinates, so each of its
      // components takes its extreme values at the image's corners. Rounding may still give a
      // ray of a near-zero component another sign: it takes a computed octant instead (any
      // octant's field is safe for any ray, see block_at). Fields are made the first time an
      // octant is in use and kept with the other tables.
      bool sign[3][2] = {};
      for (int cy = 0; cy < 2; ++cy)
        for (int cx = 0; cx < 2; ++cx)
          for (int a = 0; a < 3; ++a)
          {
            const double u = cx ? P.width : 0.0, v = cy ? P.height : 0.0;
            const double da = (P.far0[a] - P.near0[a]) + u * (P.farDx[a] - P.nearDx[a]) + v * (P.farDy[a] - P.nearDy[a]);
            sign[a][da < 0 ? 1 : 0] = true;
          }
      int firstOctant = -1;
      for (int o = 0; o < 8; ++o)
      {
        if (!sign[0][o & 1] || !sign[1][(o >> 1) & 1] || !sign[2][(o >> 2) & 1])
          continue;
        if (T.octDist[o].empty())
        {
          T.octDist[o] = corner_cube_distance(T.empty, R.bdx, R.bdy, R.bdz, o, 255);
          T.octDist[o].resize(T.octDist[o].size() + 4, 0); // the kernel reads 4 bytes at a block's byte
        }
        ctx.octDist[o] = T.octDist[o].data();
        firstOctant = firstOctant < 0 ? o : firstOctant;
      }
      if (T.skipMaximum)
      {
        ctx.levels = int(T.levelTheta.size());
        for (int l = 0; l < ctx.levels; ++l)
        {
          // Rounded up: a running maximum at or above the float is at or above the threshold.
          ctx.levelTheta[l] = float_at_least(T.levelTheta[std::size_t(l)]);
          std::vector<std::uint8_t> low; // the level's blocks to pass over, made once for its octants
          for (int o = 0; o < 8; ++o)
          {
            if (!ctx.octDist[o])
              continue;
            std::vector<std::uint8_t>& field = T.levelDist[o][std::size_t(l)];
            if (field.empty())
            {
              if (low.empty())
              {
                low.resize(nb);
                for (std::size_t b = 0; b < nb; ++b) // NaN maxima: not low
                  low[b] = T.empty[b] || T.blockMax[b] <= T.levelTheta[std::size_t(l)] ? 1 : 0;
              }
              field = corner_cube_distance(low, R.bdx, R.bdy, R.bdz, o, 255);
              field.resize(field.size() + 4, 0);
            }
            ctx.levelDist[o][l] = field.data();
          }
        }
      }
      for (int o = 0; o < 8; ++o)
      {
        ctx.octantOf[o] = ctx.octDist[o] ? o : firstOctant;
        for (int l = 0; l < ctx.levels; ++l)
          if (!ctx.levelDist[o][l])
            ctx.levelDist[o][l] = ctx.levelDist[ctx.octantOf[o]][l];
      }
      // Rays that meet no block to sample are not cast (where few blocks must be sampled).
      if (ctx.skip && needed * 4 < nb)
      {
        const int bd[3] = { R.bdx, R.bdy, R.bdz };
        if (block_spans(P, T.neededList, bd, R.B, volume.dims, ctx.faceSlack + 1e-3, 64.0 * P.width * P.height,
              threads, T.spans))
          ctx.span = T.spans.data();
      }
      if (T.skipMaximum)
        ctx.blockMaxF = T.blockMaxF.data();
    }
#if defined(VOXX_HAVE_AVX512_KERNEL)
    // The AVX-512 mean and composite march rays in pairs without skipping; a skipping frame (an
    // average range, a composite with empty blocks) goes to the AVX2 kernel, whose control flow
    // is per ray.
    if (ctx.skip && onAvx512)
    {
      fast = detail::fast_ray_avx2(volume.type, P.blend, loads);
      kernel = loads ? "avx2+loads" : "avx2";
    }
#endif
    on_threads(threads, [&](int t) { R.march_fast(fast, ctx, nextRow, rgba, perThread[std::size_t(t)]); });
  }
  else
  dispatch_scalar_type(volume.type, [&](auto tag) {
    using T = decltype(tag);
    Sampler<T> S{ static_cast<const T*>(volume.data), volume.dims[0], volume.dims[1], volume.dims[2],
      volume.components, std::size_t(volume.dims[0]) * volume.components,
      std::size_t(volume.dims[0]) * volume.dims[1] * volume.components };
    on_threads(threads, [&](int t) { R.render_rows(S, nextRow, rgba, perThread[std::size_t(t)]); });
  });
  for (const RayCastStats& s : perThread)
  {
    st.rays += s.rays;
    st.samples += s.samples;
    st.samplesSkipped += s.samplesSkipped;
    st.raysTerminatedEarly += s.raysTerminatedEarly;
    st.raysCulled += s.raysCulled;
  }
  st.threads = threads;
  st.kernel = kernel;
  return true;
}

} // namespace voxx
