// RayCasterKernel: the ray caster's fast kernel, internal to the Rendering core (included by
// RayCaster.cxx and RayCasterAvx2.cxx only; not installed, not part of the API).
//
// The kernel marches rays eight samples at a time, a few neighbouring rays in turn (march_rays:
// while one ray waits on its loads or a mispredicted branch, the others go on, and they share
// cache lines); each ray's samples and sums are its own. Sample k of a ray sits at the single
// precision point base + float(k) · dp, a function of k alone, so a sample's value never depends
// on which samples were taken before it (skipping stays exact). It is written once against a
// tiny 8-lane vector interface and compiled twice:
//   - `ScalarLanes` (this header, plain C++ loops over 8 lanes) for every CPU, and
//   - `Avx2Lanes` (RayCasterAvx2.cxx, compiled with -mavx2) for CPUs that have AVX2, chosen at
//     run time with __builtin_cpu_supports.
// Both do the same IEEE single-precision operations in the same order (no FMA contraction: both
// translation units are compiled with -ffp-contract=off, and min/max/truncation follow the x86
// instructions' semantics), so they give bit-identical images.
//
// Handled here: one component, one channel, trilinear interpolation, no cropping, 8/16-bit
// integers and float; composite (front to back, early termination), maximum and mean, with the
// block grid's empty-space skipping for composite and maximum. Everything else takes the general
// (double precision) path in RayCaster.cxx.
#pragma once

#include "RayCaster.h"

#include <cstdint>
#include <cstring>
#include <limits>

namespace voxx
{
namespace detail
{

// One ray, set up by RayCaster.cxx: samples k = kFirst..kLast at base + k dp (float), the same
// points as o + (t0 + k step) d (double, used for the block exits).
struct FastRay
{
  double o[3], d[3], invd[3];
  double t0, t1, step, invStep;
  // Composite and maximum: the first sample to take (a multiple of 8, so that chunks start
  // where they would from 0) and the last; the samples before and after lie in empty blocks.
  long kFirst, kLast;
  float base[3], dp[3];
  // Maximum: a sample index where the maximum of a neighbouring ray lay (-1: none). Sampling
  // there first gives a high running maximum early (any sample of the ray is a lower bound of
  // its maximum, so the image does not depend on it).
  long hint;
  // The empty-space field of this ray's octant (FastContext::octDist[octant]); bit a of
  // `octant` set: the field's cubes grow towards -a on axis a.
  const std::uint8_t* dist;
  int octant;
};

struct FastResult
{
  float rgba[4];        // composite: premultiplied colour and opacity
  float maximum;        // maximum: the largest sample (-inf: none)
  long argChunk;        // maximum: the first sample of the chunk that raised it last (-1: none)
  double sum;           // mean: sum and count of the samples
  long count;
};

struct FastCounters
{
  std::uint64_t samples = 0, skipped = 0, terminated = 0, culled = 0;
};

constexpr int kMaxLevels = 4; // FastContext::levels at most

struct FastContext
{
  const void* data = nullptr;
  int nx = 0, ny = 0, nz = 0;
  int sy = 0, sz = 0; // strides in values
  float xmax = 0, ymax = 0, zmax = 0;
  int imax = 0, jmax = 0, kmax = 0;
  // Composite: per table entry opacity, then premultiplied r, g, b (weight, step correction and
  // the α > 1 normalisation folded in). Entry = min(max((v - lo) · scale + 0.5, 0), last).
  const float* lut = nullptr;
  float lo = 0, scale = 0, last = 0;
  float tStop = 0; // composite: stop once the transmittance is <= tStop
  // Composite: table positions x <= zeroBelow have zero opacity (every entry before the first
  // nonzero one; negative when entry 0 has opacity).
  float zeroBelow = -1;
  int skip = 0;    // 0: no skipping, 1: composite (visibility), 2: maximum (block maxima)
  int shift = 0, bdx = 0, bdy = 0, mdx = 0, mdy = 0;
  // Per octant of ray directions, per block, the edge (in blocks, capped) of the largest cube of
  // empty blocks that has the block as the corner such rays enter first (corner_cube_distance):
  // 0 for a block that must be sampled. Composite: blocks invisible under the transfer function
  // are empty; maximum: blocks whose values all have zero opacity (a ray whose maximum stays in
  // them is black whatever that maximum is). Octants no ray has may be null.
  const std::uint8_t* octDist[8] = {};
  int octantOf[8] = {}; // the computed octant a ray of each octant uses
  // Per pixel (row-major, the image's width), the span of ray parameters t (see setup_ray:
  // o + t d from the near plane at t = 0 to the far plane at t = 1) where the pixel's ray may
  // meet a block that must be sampled, (enter, exit) rounded outwards, every pixel's enter and
  // then every pixel's exit: empty (enter > exit) where it meets none, so that the ray is not
  // cast at all. Samples outside the span lie in empty blocks and are not taken. Null: every ray
  // is cast whole.
  const float* span = nullptr;
  // Maximum: block and macro block (4³ blocks) maxima, for the running-maximum test.
  const double* blockMax = nullptr;
  const double* macroMax = nullptr;
  const float* blockMaxF = nullptr; // blockMax rounded up to float (NaN stays NaN)
  // An upper bound of |float sample point − exact point| (voxels), see block_at.
  double faceSlack = 0;
  // Maximum: whether any block is empty whatever the running maximum (dist > 0 somewhere); when
  // none is, the chunk test reads no dist (all zero) until the ray reaches a level below.
  bool anyEmpty = true;
  // Maximum: `levels` thresholds, ascending (floats at or above the exact ones), and per octant
  // in use and threshold the corner-cube field of the blocks that are empty or hold no value
  // above the threshold. A ray whose running maximum has reached a threshold passes over such
  // cubes whole (none of their samples can raise it); before the first, it uses `octDist`.
  int levels = 0;
  float levelTheta[kMaxLevels] = {};
  const std::uint8_t* levelDist[8][kMaxLevels] = {};
  // Average: only samples in [averageLo, averageHi] count (RayCastParams::averageRange).
  bool averageRange = false;
  float averageLo = 0, averageHi = 0;
  // Average without a range, on integer samples: the empty blocks are those whose every value
  // is 0, where every sample is exactly 0; the samples passed over there count, adding nothing.
  bool averageZeros = false;
};

// Marches `count` rays (1 to kRayGroup) in turn; each gets the result it would get alone.
constexpr int kRayGroup = 4;
using FastRayFn = void (*)(const FastContext&, const FastRay* rays, FastResult* results, int count, FastCounters&);

// Null when the type or mode is not handled. The AVX2 one is null when it was not built. The
// AVX-512 one (RayCasterAvx512.cxx) handles the mean only (null otherwise, or when not built).
// `loads`: lanes read with plain loads instead of gather instructions (the same values).
FastRayFn fast_ray_scalar(ScalarType type, BlendMode mode);
FastRayFn fast_ray_avx2(ScalarType type, BlendMode mode, bool loads);
FastRayFn fast_ray_avx512(ScalarType type, BlendMode mode, bool loads);

} // namespace detail
} // namespace voxx

#ifdef VOXX_RAYCAST_KERNEL_IMPL
// Everything below has internal linkage: each translation unit gets its own copy, compiled with
// its own instruction set (an inline function shared between the two would let the linker pick
// the AVX2 copy for the baseline code).
namespace voxx
{
namespace
{

// The per-chunk skip tests run once every eight samples: inlined into the march (GCC otherwise
// calls them; with the single index store and the movemask test below, skipping frames became
// 2-5 % faster, Zen 5, 2026-12-25).
#if defined(__GNUC__)
#define VOXX_KERNEL_INLINE inline __attribute__((always_inline))
#else
#define VOXX_KERNEL_INLINE inline
#endif

// The 8-lane interface, plain C++. min/max/truncation as the x86 instructions define them:
// min(a, b) = a < b ? a : b, max(a, b) = a > b ? a : b (the second operand when unordered).
struct ScalarLanes
{
  static constexpr bool kLut4 = false; // see CompositeMarch
  struct F
  {
    float v[8];
  };
  struct I
  {
    std::int32_t v[8];
  };
#define VOXX_LANES(expr)                                                                           \
  for (int l = 0; l < 8; ++l)                                                                      \
  {                                                                                                \
    expr;                                                                                          \
  }
  static F set1(float x)
  {
    F r;
    VOXX_LANES(r.v[l] = x)
    return r;
  }
  static I set1i(std::int32_t x)
  {
    I r;
    VOXX_LANES(r.v[l] = x)
    return r;
  }
  static I iota()
  {
    I r;
    VOXX_LANES(r.v[l] = l)
    return r;
  }
  static F add(F a, F b)
  {
    VOXX_LANES(a.v[l] = a.v[l] + b.v[l])
    return a;
  }
  static F sub(F a, F b)
  {
    VOXX_LANES(a.v[l] = a.v[l] - b.v[l])
    return a;
  }
  static F mul(F a, F b)
  {
    VOXX_LANES(a.v[l] = a.v[l] * b.v[l])
    return a;
  }
  static F min(F a, F b)
  {
    VOXX_LANES(a.v[l] = a.v[l] < b.v[l] ? a.v[l] : b.v[l])
    return a;
  }
  static F max(F a, F b)
  {
    VOXX_LANES(a.v[l] = a.v[l] > b.v[l] ? a.v[l] : b.v[l])
    return a;
  }
  static I addi(I a, I b)
  {
    VOXX_LANES(a.v[l] = std::int32_t(std::uint32_t(a.v[l]) + std::uint32_t(b.v[l])))
    return a;
  }
  static I mullo(I a, I b)
  {
    VOXX_LANES(a.v[l] = std::int32_t(std::uint32_t(a.v[l]) * std::uint32_t(b.v[l])))
    return a;
  }
  static I mini(I a, I b)
  {
    VOXX_LANES(a.v[l] = a.v[l] < b.v[l] ? a.v[l] : b.v[l])
    return a;
  }
  static I andi(I a, std::int32_t m)
  {
    VOXX_LANES(a.v[l] = a.v[l] & m)
    return a;
  }
  template <int N>
  static I srli(I a)
  {
    VOXX_LANES(a.v[l] = std::int32_t(std::uint32_t(a.v[l]) >> N))
    return a;
  }
  template <int N>
  static I srai(I a)
  {
    // Arithmetic shift (what GCC and Clang do for signed >>, and what C++20 guarantees).
    VOXX_LANES(a.v[l] = a.v[l] >> N)
    return a;
  }
  template <int N>
  static I slli(I a)
  {
    VOXX_LANES(a.v[l] = std::int32_t(std::uint32_t(a.v[l]) << N))
    return a;
  }
  static F cvt(I a)
  {
    F r;
    VOXX_LANES(r.v[l] = float(a.v[l]))
    return r;
  }
  // Truncation; only called on finite values within int range.
  static I cvtt(F a)
  {
    I r;
    VOXX_LANES(r.v[l] = std::int32_t(a.v[l]))
    return r;
  }
  // 32 bits at base + idx · S bytes.
  template <int S>
  static I gather(const void* base, I idx)
  {
    I r;
    VOXX_LANES(std::memcpy(&r.v[l], static_cast<const char*>(base) + std::ptrdiff_t(idx.v[l]) * S, 4))
    return r;
  }
  static F gatherf(const float* base, I idx)
  {
    F r;
    VOXX_LANES(r.v[l] = base[idx.v[l]])
    return r;
  }
  // Lanes with k < kEnd: all ones, else zero.
  static I lt(I k, I kEnd)
  {
    VOXX_LANES(k.v[l] = k.v[l] < kEnd.v[l] ? -1 : 0)
    return k;
  }
  // mask ? a : b (mask lanes all ones or zero).
  static F select(I mask, F a, F b)
  {
    VOXX_LANES(a.v[l] = mask.v[l] ? a.v[l] : b.v[l])
    return a;
  }
  // a where v is not NaN and mask is set, else 0.
  static F keep(F a, F v, I mask)
  {
    VOXX_LANES(a.v[l] = (mask.v[l] && v.v[l] == v.v[l]) ? a.v[l] : 0.f)
    return a;
  }
  static I ordered(F v, I mask)
  {
    VOXX_LANES(mask.v[l] = (mask.v[l] && v.v[l] == v.v[l]) ? -1 : 0)
    return mask;
  }
  static I subi(I a, I b)
  {
    VOXX_LANES(a.v[l] = std::int32_t(std::uint32_t(a.v[l]) - std::uint32_t(b.v[l])))
    return a;
  }
  static bool any_positive(F a)
  {
    bool r = false;
    VOXX_LANES(r = r || a.v[l] > 0.f)
    return r;
  }
  static I srl(I a, int n)
  {
    VOXX_LANES(a.v[l] = std::int32_t(std::uint32_t(a.v[l]) >> n))
    return a;
  }
  // mask ? a : b
  static I select_i(I mask, I a, I b)
  {
    VOXX_LANES(a.v[l] = mask.v[l] ? a.v[l] : b.v[l])
    return a;
  }
  // All ones where a <= b (ordered), else zero.
  static I le(F a, F b)
  {
    I r;
    VOXX_LANES(r.v[l] = a.v[l] <= b.v[l] ? -1 : 0)
    return r;
  }
  // ~a & b
  static I and_not(I a, I b)
  {
    VOXX_LANES(a.v[l] = ~a.v[l] & b.v[l])
    return a;
  }
  // Whether every lane is > 0; `deep`: whether every lane is > 1.
  static bool all_positive(I a, bool& deep)
  {
    bool pos = true, two = true;
    VOXX_LANES(pos = pos && a.v[l] > 0; two = two && a.v[l] > 1)
    deep = two;
    return pos;
  }
  // The blocks' distances (bytes) and maxima at idx (the empty-space tests' two gathers).
  static void gather_block(const std::uint8_t* dist, const float* maxima, I idx, I& d, F& m)
  {
    VOXX_LANES(d.v[l] = dist[idx.v[l]]; m.v[l] = maxima[idx.v[l]])
  }
  // Lanes moved up by S, the first S lanes 1.
  template <int S>
  static F shift_up(F a)
  {
    F r;
    VOXX_LANES(r.v[l] = l < S ? 1.f : a.v[l - S])
    return r;
  }
  // C[0..2] += the sums of x, y, z, each as ((v0 + v1) + (v2 + v3)) + ((v4 + v5) + (v6 + v7)),
  // the order of the AVX2 reduction (C[3] += 0).
  static void hsum3_add(F x, F y, F z, float* C)
  {
    const F* in[3] = { &x, &y, &z };
    for (int i = 0; i < 3; ++i)
    {
      const float* v = in[i]->v;
      C[i] = C[i] + (((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7])));
    }
    C[3] = C[3] + 0.f;
  }
  static float lane(F a, int l) { return a.v[l]; }
  // Bit l set where lane l <= t.
  static int lanes_le(F a, float t)
  {
    int m = 0;
    VOXX_LANES(m |= (a.v[l] <= t ? 1 : 0) << l)
    return m;
  }
  static void store(float* p, F a) { std::memcpy(p, a.v, sizeof(a.v)); }
  static void storei(std::int32_t* p, I a) { std::memcpy(p, a.v, sizeof(a.v)); }
#undef VOXX_LANES
};

constexpr float kNegInf = -std::numeric_limits<float>::infinity();

inline float lane_max(float a, float b)
{
  return a > b ? a : b;
}

// The cell of a coordinate, exactly as the vector code computes it.
inline int cell_of(float p, float pmax, int imax)
{
  float f = p > 0.f ? p : 0.f;
  f = f < pmax ? f : pmax;
  const int i = int(f);
  return i < imax ? i : imax;
}

// The eight corners of each lane's cell as floats: row (j, k), (j+1, k), (j, k+1), (j+1, k+1),
// each as the pair (i, i+1).
template <class B, typename T>
struct Corners;

// 16-bit: one 32-bit load holds both x neighbours (i and i+1 are both inside the row).
template <class B>
struct Corners<B, std::uint16_t>
{
  static void load(const void* data, typename B::I idx, int dj, int dk, typename B::F* lo, typename B::F* hi)
  {
    using I = typename B::I;
    const I offs[4] = { idx, B::addi(idx, B::set1i(dj)), B::addi(idx, B::set1i(dk)),
      B::addi(idx, B::set1i(dj + dk)) };
    for (int r = 0; r < 4; ++r)
    {
      const I g = B::template gather<2>(data, offs[r]);
      lo[r] = B::cvt(B::andi(g, 0xFFFF));
      hi[r] = B::cvt(B::template srli<16>(g));
    }
  }
};
template <class B>
struct Corners<B, std::int16_t>
{
  static void load(const void* data, typename B::I idx, int dj, int dk, typename B::F* lo, typename B::F* hi)
  {
    using I = typename B::I;
    const I offs[4] = { idx, B::addi(idx, B::set1i(dj)), B::addi(idx, B::set1i(dk)),
      B::addi(idx, B::set1i(dj + dk)) };
    for (int r = 0; r < 4; ++r)
    {
      const I g = B::template gather<2>(data, offs[r]);
      lo[r] = B::cvt(B::template srai<16>(B::template slli<16>(g)));
      hi[r] = B::cvt(B::template srai<16>(g));
    }
  }
};
// 8-bit: rows j and j+1 of layer k are read from i (bytes 0, 1 of 4; bytes 2, 3 exist: row j+1
// follows), rows of layer k+1 from i - 2 (bytes 2, 3; the bytes before exist: layer k precedes),
// so that no load leaves the volume.
template <class B>
struct Corners<B, std::uint8_t>
{
  static void load(const void* data, typename B::I idx, int dj, int dk, typename B::F* lo, typename B::F* hi)
  {
    using I = typename B::I;
    const I g0 = B::template gather<1>(data, idx);
    const I g1 = B::template gather<1>(data, B::addi(idx, B::set1i(dj)));
    const I g2 = B::template gather<1>(data, B::addi(idx, B::set1i(dk - 2)));
    const I g3 = B::template gather<1>(data, B::addi(idx, B::set1i(dj + dk - 2)));
    lo[0] = B::cvt(B::andi(g0, 0xFF));
    hi[0] = B::cvt(B::andi(B::template srli<8>(g0), 0xFF));
    lo[1] = B::cvt(B::andi(g1, 0xFF));
    hi[1] = B::cvt(B::andi(B::template srli<8>(g1), 0xFF));
    lo[2] = B::cvt(B::andi(B::template srli<16>(g2), 0xFF));
    hi[2] = B::cvt(B::template srli<24>(g2));
    lo[3] = B::cvt(B::andi(B::template srli<16>(g3), 0xFF));
    hi[3] = B::cvt(B::template srli<24>(g3));
  }
};
template <class B>
struct Corners<B, std::int8_t>
{
  static void load(const void* data, typename B::I idx, int dj, int dk, typename B::F* lo, typename B::F* hi)
  {
    using I = typename B::I;
    const I g0 = B::template gather<1>(data, idx);
    const I g1 = B::template gather<1>(data, B::addi(idx, B::set1i(dj)));
    const I g2 = B::template gather<1>(data, B::addi(idx, B::set1i(dk - 2)));
    const I g3 = B::template gather<1>(data, B::addi(idx, B::set1i(dj + dk - 2)));
    lo[0] = B::cvt(B::template srai<24>(B::template slli<24>(g0)));
    hi[0] = B::cvt(B::template srai<24>(B::template slli<16>(g0)));
    lo[1] = B::cvt(B::template srai<24>(B::template slli<24>(g1)));
    hi[1] = B::cvt(B::template srai<24>(B::template slli<16>(g1)));
    lo[2] = B::cvt(B::template srai<24>(B::template slli<8>(g2)));
    hi[2] = B::cvt(B::template srai<24>(g2));
    lo[3] = B::cvt(B::template srai<24>(B::template slli<8>(g3)));
    hi[3] = B::cvt(B::template srai<24>(g3));
  }
};
template <class B>
struct Corners<B, float>
{
  static void load(const void* data, typename B::I idx, int dj, int dk, typename B::F* lo, typename B::F* hi)
  {
    using I = typename B::I;
    const float* f = static_cast<const float*>(data);
    const I one = B::set1i(1);
    const I offs[4] = { idx, B::addi(idx, B::set1i(dj)), B::addi(idx, B::set1i(dk)),
      B::addi(idx, B::set1i(dj + dk)) };
    for (int r = 0; r < 4; ++r)
    {
      lo[r] = B::gatherf(f, offs[r]);
      hi[r] = B::gatherf(f, B::addi(offs[r], one));
    }
  }
};

// The cells of the samples ks (8 lanes) of a ray: corner indices and weights.
template <class B>
struct Cells
{
  typename B::F fx, fy, fz;
  typename B::I i, j, k;
};

// The cells of the sample points base + kf · dp (per lane; cells8 broadcasts one ray's base and
// dp, the AVX-512 mean two rays').
template <class B>
inline Cells<B> cells_at(const detail::FastContext& c, typename B::F kf, const typename B::F base[3],
  const typename B::F dp[3])
{
  using F = typename B::F;
  const F zero = B::set1(0.f);
  Cells<B> q;
  q.fx = B::add(base[0], B::mul(kf, dp[0]));
  q.fy = B::add(base[1], B::mul(kf, dp[1]));
  q.fz = B::add(base[2], B::mul(kf, dp[2]));
  q.fx = B::min(B::max(q.fx, zero), B::set1(c.xmax));
  q.fy = B::min(B::max(q.fy, zero), B::set1(c.ymax));
  q.fz = B::min(B::max(q.fz, zero), B::set1(c.zmax));
  q.i = B::mini(B::cvtt(q.fx), B::set1i(c.imax));
  q.j = B::mini(B::cvtt(q.fy), B::set1i(c.jmax));
  q.k = B::mini(B::cvtt(q.fz), B::set1i(c.kmax));
  q.fx = B::sub(q.fx, B::cvt(q.i));
  q.fy = B::sub(q.fy, B::cvt(q.j));
  q.fz = B::sub(q.fz, B::cvt(q.k));
  return q;
}

// The cells of the samples ks (8 lanes) of a ray: corner indices and weights.
template <class B>
inline Cells<B> cells8(const detail::FastContext& c, const detail::FastRay& r, typename B::I ks)
{
  using F = typename B::F;
  const F base[3] = { B::set1(r.base[0]), B::set1(r.base[1]), B::set1(r.base[2]) };
  const F dp[3] = { B::set1(r.dp[0]), B::set1(r.dp[1]), B::set1(r.dp[2]) };
  return cells_at<B>(c, B::cvt(ks), base, dp);
}

// The block of each lane's cell (the cell's eight voxels all belong to that block).
template <class B>
inline typename B::I block8(const detail::FastContext& c, const Cells<B>& q)
{
  const typename B::I bi = B::srl(q.i, c.shift), bj = B::srl(q.j, c.shift), bk = B::srl(q.k, c.shift);
  return B::addi(B::mullo(B::addi(B::mullo(bk, B::set1i(c.bdy)), bj), B::set1i(c.bdx)), bi);
}

// The trilinear samples of the cells q. With `Bound`, each is also capped by the largest of its
// eight corners (rounding could otherwise put it an ulp above the block maximum that the
// maximum skipping compares with; NaN samples stay NaN).
template <class B, typename T, bool Bound>
inline typename B::F interpolate8(const detail::FastContext& c, const Cells<B>& q)
{
  using F = typename B::F;
  using I = typename B::I;
  const I idx = B::addi(B::addi(q.i, B::mullo(q.j, B::set1i(c.sy))), B::mullo(q.k, B::set1i(c.sz)));
  F lo[4], hi[4];
  Corners<B, T>::load(c.data, idx, c.sy, c.sz, lo, hi);
  const F c00 = B::add(lo[0], B::mul(q.fx, B::sub(hi[0], lo[0])));
  const F c10 = B::add(lo[1], B::mul(q.fx, B::sub(hi[1], lo[1])));
  const F c01 = B::add(lo[2], B::mul(q.fx, B::sub(hi[2], lo[2])));
  const F c11 = B::add(lo[3], B::mul(q.fx, B::sub(hi[3], lo[3])));
  const F c0 = B::add(c00, B::mul(q.fy, B::sub(c10, c00)));
  const F c1 = B::add(c01, B::mul(q.fy, B::sub(c11, c01)));
  const F v = B::add(c0, B::mul(q.fz, B::sub(c1, c0)));
  if (!Bound)
    return v;
  const F m = B::max(B::max(B::max(lo[0], hi[0]), B::max(lo[1], hi[1])),
    B::max(B::max(lo[2], hi[2]), B::max(lo[3], hi[3])));
  return B::min(m, v); // m < v ? m : v: a NaN v stays NaN
}

template <class B, typename T, bool Bound>
inline typename B::F sample8(const detail::FastContext& c, const detail::FastRay& r, typename B::I ks)
{
  return interpolate8<B, T, Bound>(c, cells8<B>(c, r, ks));
}

template <class B>
inline float hmax(typename B::F v)
{
  alignas(32) float a[8];
  B::store(a, v);
  float m = a[0];
  for (int l = 1; l < 8; ++l)
    m = lane_max(a[l], m);
  return m;
}

// The empty region at the sample k: whether the ray may pass over it, and the first sample
// past it (k + 1 at least). `dist` is the ray's octant field (for the maximum, that of the
// highest level its running maximum has reached; null: all 0). It makes empty regions cubes of
// `dist` blocks with the sample's block at the corner the ray enters, crossed in one jump (on
// an axis where the ray moves against the cube's direction, which rounding of a near-zero
// direction can give, it leaves through its own block's face: still inside); for the maximum, blocks (or 4³
// macro blocks) whose maxima cannot raise the running maximum are passed over too. Every
// sample in [k, next) lies in a cell of the region: sample k by construction, the others as
// the region's exit faces are found in double and moved inwards by more than the float points
// can differ from the exact ones (and the cells along a ray are monotonic).
inline bool block_at(const detail::FastContext& c, const detail::FastRay& r, const std::uint8_t* dist, long k,
  long kEnd, float runMax, long& next)
{
  const float kf = float(k);
  const int ci = cell_of(r.base[0] + kf * r.dp[0], c.xmax, c.imax);
  const int cj = cell_of(r.base[1] + kf * r.dp[1], c.ymax, c.jmax);
  const int ck = cell_of(r.base[2] + kf * r.dp[2], c.zmax, c.kmax);
  const int b[3] = { ci >> c.shift, cj >> c.shift, ck >> c.shift };
  const std::size_t block = (std::size_t(b[2]) * c.bdy + b[1]) * c.bdx + b[0];
  const int D = dist ? dist[block] : 0;
  bool empty = D > 0;
  int level = c.shift;
  int lo[3] = { b[0], b[1], b[2] }, hi[3] = { b[0], b[1], b[2] };
  if (empty)
  {
    for (int a = 0; a < 3; ++a)
    {
      if ((r.octant >> a) & 1)
        lo[a] = b[a] - (D - 1);
      else
        hi[a] = b[a] + (D - 1);
    }
  }
  else if (c.skip == 2)
  {
    const double rm = double(runMax);
    const std::size_t macro = (std::size_t(b[2] >> 2) * c.mdy + (b[1] >> 2)) * c.mdx + (b[0] >> 2);
    if (c.macroMax[macro] <= rm)
    {
      empty = true;
      level = c.shift + 2;
      for (int a = 0; a < 3; ++a)
        lo[a] = hi[a] = b[a] >> 2;
    }
    else
      empty = c.blockMax[block] <= rm;
  }
  // The region's exit faces, each moved inwards by faceSlack, a bound of the distance between
  // a float sample point and its exact position: every sample before the moved faces lies in
  // the region (no float sample can reach a face the exact point is that far from).
  double exitT = r.t1;
  for (int a = 0; a < 3; ++a)
  {
    if (r.d[a] != 0.0)
    {
      const double face = r.d[a] > 0 ? double((hi[a] + 1) * (1 << level)) - c.faceSlack
                                      : double(lo[a] * (1 << level)) + c.faceSlack;
      const double t = (face - r.o[a]) * r.invd[a];
      exitT = t < exitT ? t : exitT;
    }
  }
  // The first sample at or past the exit (the slack absorbs the rounding of the division).
  double kExit = (exitT - r.t0) * r.invStep - 1e-6;
  kExit = kExit > 0 ? kExit : 0;
  long kn = long(kExit);
  if (double(kn) < kExit)
    ++kn;
  kn = kn < kEnd ? kn : kEnd;
  kn = kn > k + 1 ? kn : k + 1;
  next = kn;
  return empty;
}

// Whether every live lane's block is empty (dist > 0; lanes past the ray count as empty), and
// (`deep`) whether each is 2 or more.
template <class B>
VOXX_KERNEL_INLINE bool chunk_empty(const std::uint8_t* dist, typename B::I bidx, typename B::I live, bool& deep)
{
  const typename B::I d = B::andi(B::template gather<1>(dist, bidx), 0xFF);
  return B::all_positive(B::select_i(live, d, B::set1i(255)), deep);
}

// Each blend mode is a march: start() sets a ray up, step() takes one chunk of eight samples (or
// one jump) and says whether the ray goes on, finish() gives the result. A ray's samples, sums
// and their order depend on that ray alone, so marching a few neighbouring rays in turn (see
// march_rays) gives each the image it would have alone, while the loads and the branches of one
// ray overlap the others' and their samples share cache lines.
// After an empty chunk ending at kn (the next chunk's start): deep in empty space (`deep`),
// the first chunk start past the empty region, counting what it passes over as skipped; kn
// itself otherwise. Chunks start at multiples of 8, so the lanes keep their samples.
inline long past_empty(const detail::FastContext& c, const detail::FastRay& r, long kn, long kEnd, bool deep,
  detail::FastCounters& n)
{
  long next;
  if (deep && kn < kEnd && block_at(c, r, r.dist, kn, kEnd, 0.f, next) && (next & ~7L) > kn)
  {
    next &= ~7L;
    n.skipped += std::uint64_t(next - kn);
    return next;
  }
  return kn;
}

template <class B, typename T>
struct CompositeMarch
{
  using F = typename B::F;
  using I = typename B::I;
  long k = 0, kEnd = 0;
  float Tr = 1.f;
  alignas(16) float C[4] = { 0.f, 0.f, 0.f, 0.f };
  Cells<B> q;
  bool deep = false;
  bool empty = false;

  bool start(const detail::FastContext& c, const detail::FastRay& r, detail::FastCounters&)
  {
    k = r.kFirst;
    kEnd = r.kLast + 1;
    // The emptiness of a chunk is found one chunk ahead, so that the branch on it does not wait
    // for its loads.
    const I ks = B::addi(B::set1i(std::int32_t(k)), B::iota());
    q = cells8<B>(c, r, ks);
    empty = c.skip && chunk_empty<B>(r.dist, block8<B>(c, q), B::lt(ks, B::set1i(std::int32_t(kEnd))), deep);
    return k < kEnd;
  }

  bool step(const detail::FastContext& c, const detail::FastRay& r, detail::FastCounters& n)
  {
    const I kEndV = B::set1i(std::int32_t(kEnd));
    const long lanes = kEnd - k < 8 ? kEnd - k : 8;
    const I ks = B::addi(B::set1i(std::int32_t(k)), B::iota());
    const I live = B::lt(ks, kEndV);
    Cells<B> cur;
    if (!c.skip)
    {
      // Nothing to skip: the cells of this chunk now (the same values as one chunk ahead).
      cur = cells8<B>(c, r, ks);
      k += 8;
    }
    else
    {
      cur = q;
      const bool curEmpty = empty;
      const bool curDeep = deep;
      long kn = k + 8;
      if (curEmpty)
      {
        // Every sample of the chunk lies in an invisible block. Deep in empty space, jump.
        n.skipped += std::uint64_t(lanes);
        kn = past_empty(c, r, kn, kEnd, curDeep, n);
      }
      const I ksn = B::addi(B::set1i(std::int32_t(kn)), B::iota());
      q = cells8<B>(c, r, ksn);
      empty = chunk_empty<B>(r.dist, block8<B>(c, q), B::lt(ksn, kEndV), deep);
      k = kn;
      if (curEmpty)
        return k < kEnd;
    }
    const F zero = B::set1(0.f);
    const F v = interpolate8<B, T, false>(c, cur);
    F x = B::add(B::mul(B::sub(v, B::set1(c.lo)), B::set1(c.scale)), B::set1(0.5f));
    x = B::min(B::max(x, zero), B::set1(c.last));
    if (B::lanes_le(x, c.zeroBelow) == 0xFF)
    {
      // Every entry below the first of nonzero opacity (NaN lanes read entry 0): nothing to add,
      // no table reads.
      n.samples += std::uint64_t(lanes);
      return k < kEnd;
    }
    const I e = B::template slli<2>(B::cvtt(x));
    // Lanes that read with loads take each entry's four values at once (B::lut4); gathers take
    // the colours only where some opacity is positive.
    F lutA, lutR, lutG, lutB;
    if constexpr (B::kLut4)
      B::lut4(c.lut, e, lutA, lutR, lutG, lutB);
    else
      lutA = B::gatherf(c.lut, e);
    const F a = B::keep(lutA, v, live);
    if (!B::any_positive(a))
    {
      n.samples += std::uint64_t(lanes);
      return k < kEnd;
    }
    // Front to back within the chunk: the transmittance before lane l is Tr · P_l with P_l the
    // product of (1 − α_m) over the lanes m < l (a prefix product in three steps). A lane of zero
    // opacity and colour changes nothing (factor 1, term 0), so a chunk that starts at the same
    // k gives the same sums whatever was skipped around it: chunks start at multiples of 8.
    const F one = B::set1(1.f);
    const F om = B::sub(one, a);
    F inc = B::mul(om, B::template shift_up<1>(om));
    inc = B::mul(inc, B::template shift_up<2>(inc));
    inc = B::mul(inc, B::template shift_up<4>(inc));
    F w = B::mul(B::template shift_up<1>(inc), B::set1(Tr));
    const int ends = B::lanes_le(B::mul(inc, B::set1(Tr)), c.tStop);
    long taken = lanes;
    int endLane = 7;
    if (ends)
    {
      // The ray ends at the first such lane: the lanes after it do not count.
      endLane = 0;
      while (!((ends >> endLane) & 1))
        ++endLane;
      w = B::select(B::lt(B::iota(), B::set1i(endLane + 1)), w, zero);
      taken = endLane + 1;
    }
    w = B::keep(w, v, live); // lanes past the ray or NaN: no colour
    if constexpr (!B::kLut4)
    {
      lutR = B::gatherf(c.lut + 1, e);
      lutG = B::gatherf(c.lut + 2, e);
      lutB = B::gatherf(c.lut + 3, e);
    }
    B::hsum3_add(B::mul(w, lutR), B::mul(w, lutG), B::mul(w, lutB), C);
    Tr = Tr * B::lane(inc, endLane);
    n.samples += std::uint64_t(taken);
    if (ends)
    {
      ++n.terminated;
      return false;
    }
    return k < kEnd;
  }

  void finish(detail::FastResult& res) const
  {
    res.rgba[0] = C[0];
    res.rgba[1] = C[1];
    res.rgba[2] = C[2];
    res.rgba[3] = 1.f - Tr;
  }
};

// Maximum: whether every live lane may be passed over: its block holds only values of zero
// opacity (dist > 0) or none above the running maximum.
template <class B>
VOXX_KERNEL_INLINE bool chunk_below(const detail::FastContext& c, const std::uint8_t* dist, typename B::I bidx,
  typename B::I live, float runMax, bool& deep)
{
  typename B::I d;
  typename B::F m;
  if (dist)
    B::gather_block(dist, c.blockMaxF, bidx, d, m);
  else
  {
    d = B::set1i(0);
    m = B::gatherf(c.blockMaxF, bidx);
  }
  const typename B::I low = B::le(m, B::set1(runMax));
  return B::all_positive(B::select_i(B::and_not(low, live), d, B::set1i(255)), deep);
}

template <class B, typename T>
struct MaximumMarch
{
  using F = typename B::F;
  using I = typename B::I;
  long k = 0, kEnd = 0;
  F vmax;
  // The test of a chunk is made one chunk ahead (against the running maximum before the chunk
  // in between: still a lower bound of the ray's maximum, so the image does not change).
  float runMax = kNegInf;
  long argChunk = -1;
  Cells<B> q;
  bool deep = false;
  bool below = false;
  // The skip field in use: the ray's octant field below the first level, then that of the
  // highest level the running maximum has reached (null: no block is empty at all and no level
  // is reached, so every dist would be 0).
  const std::uint8_t* dist = nullptr;
  int level = -1;

  void raise_level(const detail::FastContext& c, const detail::FastRay& r)
  {
    while (level + 1 < c.levels && runMax >= c.levelTheta[level + 1])
      ++level;
    dist = level >= 0 ? c.levelDist[r.octant][level] : (c.anyEmpty ? r.dist : nullptr);
  }

  bool start(const detail::FastContext& c, const detail::FastRay& r, detail::FastCounters& n)
  {
    kEnd = r.kLast + 1;
    level = -1;
    const I kEndV = B::set1i(std::int32_t(kEnd));
    const F ninfV = B::set1(kNegInf);
    vmax = ninfV;
    if (c.skip && r.hint >= 0 && r.hint <= r.kLast)
    {
      const I ks = B::addi(B::set1i(std::int32_t(r.hint)), B::iota());
      vmax = B::max(B::select(B::lt(ks, kEndV), sample8<B, T, true>(c, r, ks), ninfV), vmax);
      runMax = hmax<B>(vmax);
      argChunk = r.hint;
      n.samples += std::uint64_t(kEnd - r.hint < 8 ? kEnd - r.hint : 8);
    }
    raise_level(c, r);
    k = r.kFirst;
    const I ks = B::addi(B::set1i(std::int32_t(k)), B::iota());
    q = cells8<B>(c, r, ks);
    below = c.skip && chunk_below<B>(c, dist, block8<B>(c, q), B::lt(ks, kEndV), runMax, deep);
    return k < kEnd;
  }

  bool step(const detail::FastContext& c, const detail::FastRay& r, detail::FastCounters& n)
  {
    const I kEndV = B::set1i(std::int32_t(kEnd));
    const long lanes = kEnd - k < 8 ? kEnd - k : 8;
    const I live = B::lt(B::addi(B::set1i(std::int32_t(k)), B::iota()), kEndV);
    const Cells<B> cur = q;
    const long k0 = k;
    const bool curBelow = below;
    const bool curDeep = deep;
    long kn = k + 8;
    if (curBelow)
    {
      n.skipped += std::uint64_t(lanes);
      long next;
      if (curDeep && kn < kEnd && block_at(c, r, dist, kn, kEnd, runMax, next))
      {
        n.skipped += std::uint64_t(next - kn);
        kn = next;
      }
    }
    const I ksn = B::addi(B::set1i(std::int32_t(kn)), B::iota());
    q = cells8<B>(c, r, ksn);
    below = c.skip && chunk_below<B>(c, dist, block8<B>(c, q), B::lt(ksn, kEndV), runMax, deep);
    k = kn;
    if (curBelow)
      return k < kEnd;
    const F v = interpolate8<B, T, true>(c, cur);
    vmax = B::max(B::select(live, v, B::set1(kNegInf)), vmax); // NaN: ignored
    if (c.skip)
    {
      const float m = hmax<B>(vmax);
      argChunk = m > runMax ? k0 : argChunk;
      runMax = m;
      if (level + 1 < c.levels && runMax >= c.levelTheta[level + 1])
        raise_level(c, r);
    }
    n.samples += std::uint64_t(lanes);
    return k < kEnd;
  }

  void finish(detail::FastResult& res) const
  {
    res.maximum = hmax<B>(vmax);
    res.argChunk = argChunk;
  }
};

template <class B, typename T>
struct AverageMarch
{
  using F = typename B::F;
  using I = typename B::I;
  long k = 0, kEnd = 0;
  F sum;
  I count;
  long zeros = 0; // samples passed over that count as 0 (FastContext::averageZeros)

  // The lanes of `ok` whose samples lie in the average range (all of them without a range).
  static I in_range(const detail::FastContext& c, F v, I ok)
  {
    if (!c.averageRange)
      return ok;
    const I zero = B::set1i(0);
    const I inside = B::select_i(B::le(B::set1(c.averageLo), v), B::le(v, B::set1(c.averageHi)), zero);
    return B::select_i(inside, ok, zero);
  }

  bool start(const detail::FastContext& c, const detail::FastRay& r, detail::FastCounters& n)
  {
    k = r.kFirst;
    kEnd = r.kLast + 1;
    sum = B::set1(0.f);
    count = B::set1i(0);
    zeros = 0;
    if (!c.skip && k < kEnd)
      n.samples += std::uint64_t(kEnd - k);
    return k < kEnd;
  }

  bool step(const detail::FastContext& c, const detail::FastRay& r, detail::FastCounters& n)
  {
    if (c.skip)
    {
      // With an average range: chunks whose samples all lie in blocks that hold no value in
      // the range add nothing and are passed over (deep in such space, jumped), one chunk a
      // step; chunks start at multiples of 8 as without skipping, so every lane sums the same
      // samples in the same order and the image is the same bit for bit. Without a range
      // (averageZeros) the blocks passed over hold only zeros: their samples, exactly 0, would
      // each add +0 to a lane's sum (which never changes it) and count one, so they are counted.
      const I ks = B::addi(B::set1i(std::int32_t(k)), B::iota());
      const I live = B::lt(ks, B::set1i(std::int32_t(kEnd)));
      const Cells<B> q = cells8<B>(c, r, ks);
      const long lanes = kEnd - k < 8 ? kEnd - k : 8;
      bool deep = false;
      if (chunk_empty<B>(r.dist, block8<B>(c, q), live, deep))
      {
        n.skipped += std::uint64_t(lanes);
        const long next = past_empty(c, r, k + 8, kEnd, deep, n);
        if (c.averageZeros)
          zeros += (next < kEnd ? next : kEnd) - k;
        k = next;
        return k < kEnd;
      }
      const F v = interpolate8<B, T, false>(c, q);
      const I ok = in_range(c, v, B::ordered(v, live));
      sum = B::add(sum, B::select(ok, v, B::set1(0.f)));
      count = B::subi(count, ok);
      n.samples += std::uint64_t(lanes);
      k += 8;
      return k < kEnd;
    }
    // Two chunks a step where the ray has them (fewer turns of the ray loop); the sums per lane
    // are added in the same order as one chunk a step would add them.
    const I kEndV = B::set1i(std::int32_t(kEnd));
    const I ks = B::addi(B::set1i(std::int32_t(k)), B::iota());
    const F v = sample8<B, T, false>(c, r, ks);
    const I ok = in_range(c, v, B::ordered(v, B::lt(ks, kEndV)));
    if (k + 8 < kEnd)
    {
      const I ks2 = B::addi(ks, B::set1i(8));
      const F v2 = sample8<B, T, false>(c, r, ks2);
      const I ok2 = in_range(c, v2, B::ordered(v2, B::lt(ks2, kEndV)));
      sum = B::add(sum, B::select(ok, v, B::set1(0.f)));
      sum = B::add(sum, B::select(ok2, v2, B::set1(0.f)));
      count = B::subi(B::subi(count, ok), ok2);
      k += 16;
      return k < kEnd;
    }
    sum = B::add(sum, B::select(ok, v, B::set1(0.f)));
    count = B::subi(count, ok);
    k += 8;
    return k < kEnd;
  }

  void finish(detail::FastResult& res) const
  {
    alignas(32) float s[8];
    alignas(32) std::int32_t cn[8];
    B::store(s, sum);
    B::storei(cn, count);
    double total = 0;
    long cnt = 0;
    for (int l = 0; l < 8; ++l)
    {
      total += double(s[l]);
      cnt += cn[l];
    }
    res.sum = total;
    res.count = cnt + zeros;
  }
};

// Up to detail::kRayGroup rays marched in turn, one step each per round.
template <class M>
void march_rays(const detail::FastContext& c, const detail::FastRay* rays, detail::FastResult* res, int count,
  detail::FastCounters& n)
{
  M m[detail::kRayGroup];
  int live[detail::kRayGroup];
  int alive = 0;
  for (int i = 0; i < count; ++i)
    if (m[i].start(c, rays[i], n))
      live[alive++] = i;
  while (alive > 0)
  {
    int kept = 0;
    for (int j = 0; j < alive; ++j)
    {
      const int i = live[j];
      if (m[i].step(c, rays[i], n))
        live[kept++] = i;
    }
    alive = kept;
  }
  for (int i = 0; i < count; ++i)
    m[i].finish(res[i]);
}

template <class B, typename T>
detail::FastRayFn select_for_type(BlendMode mode)
{
  switch (mode)
  {
    case BlendMode::Composite:
      return &march_rays<CompositeMarch<B, T>>;
    case BlendMode::Maximum:
      return &march_rays<MaximumMarch<B, T>>;
    case BlendMode::Average:
      return &march_rays<AverageMarch<B, T>>;
  }
  return nullptr;
}

template <class B>
detail::FastRayFn select_kernel(ScalarType type, BlendMode mode)
{
  switch (type)
  {
    case ScalarType::UInt8:
      return select_for_type<B, std::uint8_t>(mode);
    case ScalarType::Int8:
      return select_for_type<B, std::int8_t>(mode);
    case ScalarType::UInt16:
      return select_for_type<B, std::uint16_t>(mode);
    case ScalarType::Int16:
      return select_for_type<B, std::int16_t>(mode);
    case ScalarType::Float32:
      return select_for_type<B, float>(mode);
    default:
      return nullptr;
  }
}

} // namespace
} // namespace voxx
#endif
