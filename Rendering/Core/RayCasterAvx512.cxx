// The ray caster's mean (AVERAGE_INTENSITY_BLEND) and composite on AVX-512, for the case
// without empty-space skipping (the mean: every sample counts; the composite: dense data, no
// empty block): two rays at a time, each in one half of a 16-lane register. Lanes 0-7 march ray
// A and lanes 8-15 ray B exactly as the eight lanes of the AVX2 and portable kernels march one
// ray (RayCasterKernel.h): the same sample points base + float(k) · dp, the same trilinear
// operations (interpolate8 and Corners are shared, instantiated on 16-lane vectors), the same
// per-lane sums (mean) or prefix products and horizontal sums (composite) in the same order and
// the same final reduction. So the image is the same bit for bit; only twice as many samples go
// through each instruction.
//
// Skipping frames (the mean over a range whose blocks can be passed over, the composite with
// empty blocks) stay on the AVX2 kernel (RayCaster.cxx chooses it once the skipping is known):
// their control flow is per ray. This file is compiled with -mavx512f -ffp-contract=off
// and only called when the CPU has AVX-512F.
#define VOXX_RAYCAST_KERNEL_IMPL
#include "RayCasterKernel.h"

#if defined(__AVX512F__)
#include <immintrin.h>
#include <type_traits>

namespace voxx
{
namespace
{

// The subset of the lane interface that Corners<B, T>::load and interpolate8<B, T, false> use,
// on 16 lanes.
struct Avx512Lanes
{
  static constexpr bool kLut4 = false; // the composite's table: gathers (lut16)
  using F = __m512;
  using I = __m512i;
  static F set1(float x) { return _mm512_set1_ps(x); }
  static I set1i(std::int32_t x) { return _mm512_set1_epi32(x); }
  static F add(F a, F b) { return _mm512_add_ps(a, b); }
  static F sub(F a, F b) { return _mm512_sub_ps(a, b); }
  static F mul(F a, F b) { return _mm512_mul_ps(a, b); }
  // minps/maxps: the second operand when unordered, as the 8-lane kernels.
  static F min(F a, F b) { return _mm512_min_ps(a, b); }
  static F max(F a, F b) { return _mm512_max_ps(a, b); }
  static I addi(I a, I b) { return _mm512_add_epi32(a, b); }
  static I mullo(I a, I b) { return _mm512_mullo_epi32(a, b); }
  static I mini(I a, I b) { return _mm512_min_epi32(a, b); }
  static I andi(I a, std::int32_t m) { return _mm512_and_si512(a, _mm512_set1_epi32(m)); }
  template <int N>
  static I srli(I a)
  {
    return _mm512_srli_epi32(a, N);
  }
  template <int N>
  static I srai(I a)
  {
    return _mm512_srai_epi32(a, N);
  }
  template <int N>
  static I slli(I a)
  {
    return _mm512_slli_epi32(a, N);
  }
  static F cvt(I a) { return _mm512_cvtepi32_ps(a); }
  static I cvtt(F a) { return _mm512_cvttps_epi32(a); }
  template <int S>
  static I gather(const void* base, I idx)
  {
    return _mm512_i32gather_epi32(idx, base, S);
  }
  static F gatherf(const float* base, I idx) { return _mm512_i32gather_ps(idx, base, 4); }
};

// The same lanes reading with one plain load a lane (RayCastParams::gathers): the same values.
struct Avx512LoadLanes : Avx512Lanes
{
  static constexpr bool kLut4 = true; // the composite's table: one 16-byte load a lane (lut16)
  template <int S>
  static I gather(const void* base, I idx)
  {
    alignas(64) std::int32_t o[16];
    _mm512_store_si512(o, idx);
    const char* b = static_cast<const char*>(base);
    alignas(64) std::int32_t v[16];
    for (int l = 0; l < 16; ++l)
      std::memcpy(&v[l], b + std::ptrdiff_t(o[l]) * S, 4);
    return _mm512_load_si512(v);
  }
  static F gatherf(const float* base, I idx)
  {
    alignas(64) std::int32_t o[16];
    _mm512_store_si512(o, idx);
    alignas(64) float v[16];
    for (int l = 0; l < 16; ++l)
      v[l] = base[o[l]];
    return _mm512_load_ps(v);
  }
};


// Two rays' values in the two halves: lanes 0-7 a, lanes 8-15 b.
inline __m512 pair_ps(float a, float b)
{
  return _mm512_castpd_ps(
    _mm512_insertf64x4(_mm512_castps_pd(_mm512_set1_ps(a)), _mm256_castps_pd(_mm256_set1_ps(b)), 1));
}
inline __m512i pair_epi32(std::int32_t a, std::int32_t b)
{
  return _mm512_inserti64x4(_mm512_set1_epi32(a), _mm256_set1_epi32(b), 1);
}

// cells8 of RayCasterKernel.h for two rays: the same operations lane for lane.
template <class L>
inline Cells<L> cells_pair(const detail::FastContext& c, const detail::FastRay& a, const detail::FastRay& b,
  __m512i ks)
{
  const __m512 base[3] = { pair_ps(a.base[0], b.base[0]), pair_ps(a.base[1], b.base[1]), pair_ps(a.base[2], b.base[2]) };
  const __m512 dp[3] = { pair_ps(a.dp[0], b.dp[0]), pair_ps(a.dp[1], b.dp[1]), pair_ps(a.dp[2], b.dp[2]) };
  return cells_at<L>(c, _mm512_cvtepi32_ps(ks), base, dp);
}

// The mean of two rays (b may be a ray with no samples). Per lane: sum += (ok ? v : 0) and
// count += ok, chunk after chunk from each ray's kFirst, as AverageMarch does; a ray that has
// ended adds zeros, which leaves its sums as they are.
template <class L, typename T>
void mean_pair(const detail::FastContext& c, const detail::FastRay& a, const detail::FastRay& b, bool hasB,
  detail::FastResult& ra, detail::FastResult* rb, detail::FastCounters& n)
{
  const long endA = a.kLast + 1, endB = hasB ? b.kLast + 1 : b.kFirst;
  long kA = a.kFirst, kB = b.kFirst;
  if (kA < endA)
    n.samples += std::uint64_t(endA - kA);
  if (kB < endB)
    n.samples += std::uint64_t(endB - kB);
  const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7);
  // Lane k indices stay below 2^23 (fastApplies), so the int32 comparisons below are exact.
  const __m512i kEnd = pair_epi32(std::int32_t(endA), std::int32_t(endB));
  const __m512 lo = _mm512_set1_ps(c.averageLo), hi = _mm512_set1_ps(c.averageHi);
  __m512 sum = _mm512_setzero_ps();
  __m512i count = _mm512_setzero_si512();
  while (kA < endA || kB < endB)
  {
    const __m512i ks = _mm512_add_epi32(pair_epi32(std::int32_t(kA), std::int32_t(kB)), iota);
    const __m512 v = interpolate8<L, T, false>(c, cells_pair<L>(c, a, b, ks));
    __mmask16 ok = _mm512_cmp_ps_mask(v, v, _CMP_ORD_Q) & _mm512_cmplt_epi32_mask(ks, kEnd);
    if (c.averageRange)
      ok &= _mm512_cmp_ps_mask(lo, v, _CMP_LE_OQ) & _mm512_cmp_ps_mask(v, hi, _CMP_LE_OQ);
    sum = _mm512_add_ps(sum, _mm512_maskz_mov_ps(ok, v));
    count = _mm512_mask_add_epi32(count, ok, count, _mm512_set1_epi32(1));
    kA += 8;
    kB += 8;
  }
  alignas(64) float s[16];
  alignas(64) std::int32_t cn[16];
  _mm512_store_ps(s, sum);
  _mm512_store_si512(cn, count);
  for (int half = 0; half < (hasB ? 2 : 1); ++half)
  {
    double total = 0;
    long cnt = 0;
    for (int l = 0; l < 8; ++l)
    {
      total += double(s[8 * half + l]);
      cnt += cn[8 * half + l];
    }
    detail::FastResult& r = half ? *rb : ra;
    r.sum = total;
    r.count = cnt;
  }
}

// Rays in pairs. Only for the mean without skipping (FastContext::skip 0): RayCaster.cxx gives
// skipping frames to the AVX2 kernel, whose control flow is per ray.
template <class L, typename T>
void march_mean(const detail::FastContext& c, const detail::FastRay* rays, detail::FastResult* res, int count,
  detail::FastCounters& n)
{
  for (int i = 0; i < count; i += 2)
  {
    const bool hasB = i + 1 < count;
    mean_pair<L, T>(c, rays[i], rays[hasB ? i + 1 : i], hasB, res[i], hasB ? &res[i + 1] : nullptr, n);
  }
}

using FastRayFnPtr = detail::FastRayFn;

// ---- Composite: two rays a register ----------------------------------------------------------
// CompositeMarch of RayCasterKernel.h (without skipping) for the rays in the two halves: each
// half does the AVX2 kernel's operations on its eight lanes in the same order (the same prefix
// product, the same horizontal sums through the same 256-bit additions), including its two
// shortcuts (a chunk whose table positions all lie below the first visible entry, a chunk of no
// positive opacity: no colour, no termination test), so a ray's colour is the same bit for bit.
// When a ray ends, the next ray of the group takes its half.

// Lane l of each half from lane l − S of that half, 1 in its first S lanes (Avx2Lanes::shift_up).
template <int S>
inline __m512 shift_up_halves(__m512 a)
{
  const __m512i idx = S == 1 ? _mm512_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6, 8, 8, 9, 10, 11, 12, 13, 14)
    : S == 2                 ? _mm512_setr_epi32(0, 0, 0, 1, 2, 3, 4, 5, 8, 8, 8, 9, 10, 11, 12, 13)
                             : _mm512_setr_epi32(0, 0, 0, 0, 0, 1, 2, 3, 8, 8, 8, 8, 8, 9, 10, 11);
  constexpr __mmask16 first = __mmask16(((1 << S) - 1) | (((1 << S) - 1) << 8));
  return _mm512_mask_blend_ps(first, _mm512_permutexvar_ps(idx, a), _mm512_set1_ps(1.f));
}

inline __m256 half_of(__m512 a, int h)
{
  return h ? _mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(a), 1)) : _mm512_castps512_ps256(a);
}

// Avx2Lanes::hsum3_add on one half.
inline void hsum3_add_half(__m512 x, __m512 y, __m512 z, int h, float* C)
{
  const __m256 h1 = _mm256_hadd_ps(half_of(x, h), half_of(y, h));
  const __m256 h2 = _mm256_hadd_ps(half_of(z, h), _mm256_setzero_ps());
  const __m256 hh = _mm256_hadd_ps(h1, h2);
  const __m128 sum = _mm_add_ps(_mm256_castps256_ps128(hh), _mm256_extractf128_ps(hh, 1));
  _mm_store_ps(C, _mm_add_ps(_mm_load_ps(C), sum));
}

inline float lane_of(__m512 a, int l)
{
  return _mm_cvtss_f32(_mm512_castps512_ps128(_mm512_permutexvar_ps(_mm512_set1_epi32(l), a)));
}

// The table entries (opacity, r, g, b) of 16 lanes: gathers, or (L::kLut4) one 16-byte load a
// lane.
template <class L>
inline void lut16(const float* lut, __m512i e, __m512& a, __m512& r, __m512& g, __m512& b)
{
  if constexpr (!L::kLut4)
  {
    a = _mm512_i32gather_ps(e, lut, 4);
    r = _mm512_i32gather_ps(e, lut + 1, 4);
    g = _mm512_i32gather_ps(e, lut + 2, 4);
    b = _mm512_i32gather_ps(e, lut + 3, 4);
  }
  else
  {
    alignas(64) std::int32_t o[16];
    _mm512_store_si512(o, e);
    // Rows of lanes l, l + 4, l + 8, l + 12 in the four 128-bit parts; transposed per part.
    __m512 t[4];
    for (int q = 0; q < 4; ++q)
    {
      __m512 row = _mm512_castps128_ps512(_mm_loadu_ps(lut + o[q]));
      row = _mm512_insertf32x4(row, _mm_loadu_ps(lut + o[q + 4]), 1);
      row = _mm512_insertf32x4(row, _mm_loadu_ps(lut + o[q + 8]), 2);
      t[q] = _mm512_insertf32x4(row, _mm_loadu_ps(lut + o[q + 12]), 3);
    }
    const __m512 u0 = _mm512_unpacklo_ps(t[0], t[1]); // a0 a1 r0 r1 | a4 a5 r4 r5 | ...
    const __m512 u1 = _mm512_unpackhi_ps(t[0], t[1]); // g0 g1 b0 b1 | ...
    const __m512 u2 = _mm512_unpacklo_ps(t[2], t[3]); // a2 a3 r2 r3 | ...
    const __m512 u3 = _mm512_unpackhi_ps(t[2], t[3]);
    a = _mm512_shuffle_ps(u0, u2, _MM_SHUFFLE(1, 0, 1, 0));
    r = _mm512_shuffle_ps(u0, u2, _MM_SHUFFLE(3, 2, 3, 2));
    g = _mm512_shuffle_ps(u1, u3, _MM_SHUFFLE(1, 0, 1, 0));
    b = _mm512_shuffle_ps(u1, u3, _MM_SHUFFLE(3, 2, 3, 2));
  }
}

struct CompositeHalf
{
  int ray = -1; // index into the group; -1: empty
  long k = 0, kEnd = 0;
  float Tr = 1.f;
  alignas(16) float C[4] = { 0.f, 0.f, 0.f, 0.f };
};

template <class L, typename T>
void march_composite(const detail::FastContext& c, const detail::FastRay* rays, detail::FastResult* res, int count,
  detail::FastCounters& n)
{
  CompositeHalf hv[2];
  int next = 0;
  auto finish = [&](CompositeHalf& h) {
    detail::FastResult& r = res[h.ray];
    r.rgba[0] = h.C[0];
    r.rgba[1] = h.C[1];
    r.rgba[2] = h.C[2];
    r.rgba[3] = 1.f - h.Tr;
    h.ray = -1;
  };
  // The next ray with samples into half h (CompositeMarch::start); rays without any finish at once.
  auto take = [&](CompositeHalf& h) {
    while (next < count)
    {
      h = CompositeHalf();
      h.ray = next++;
      h.k = rays[h.ray].kFirst;
      h.kEnd = rays[h.ray].kLast + 1;
      if (h.k < h.kEnd)
        return;
      finish(h);
    }
  };
  take(hv[0]);
  take(hv[1]);
  const __m512i iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7);
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.f);
  const __m512 lo = _mm512_set1_ps(c.lo), scale = _mm512_set1_ps(c.scale), half = _mm512_set1_ps(0.5f);
  const __m512 last = _mm512_set1_ps(c.last), zeroBelow = _mm512_set1_ps(c.zeroBelow), tStop = _mm512_set1_ps(c.tStop);
  while (hv[0].ray >= 0 || hv[1].ray >= 0)
  {
    // An empty half marches its neighbour's ray (its lanes are not live and count for nothing).
    const CompositeHalf& ha = hv[0].ray >= 0 ? hv[0] : hv[1];
    const CompositeHalf& hb = hv[1].ray >= 0 ? hv[1] : hv[0];
    const detail::FastRay& ra = rays[ha.ray];
    const detail::FastRay& rb = rays[hb.ray];
    const __m512i ks = _mm512_add_epi32(pair_epi32(std::int32_t(ha.k), std::int32_t(hb.k)), iota);
    const __mmask16 live = _mm512_cmplt_epi32_mask(ks, pair_epi32(std::int32_t(ha.kEnd), std::int32_t(hb.kEnd))) &
      __mmask16((hv[0].ray >= 0 ? 0x00FF : 0) | (hv[1].ray >= 0 ? 0xFF00 : 0));
    long lanes[2];
    for (int h = 0; h < 2; ++h)
    {
      lanes[h] = hv[h].kEnd - hv[h].k < 8 ? hv[h].kEnd - hv[h].k : 8;
      hv[h].k += 8;
    }
    const __m512 v = interpolate8<L, T, false>(c, cells_pair<L>(c, ra, rb, ks));
    __m512 x = _mm512_add_ps(_mm512_mul_ps(_mm512_sub_ps(v, lo), scale), half);
    x = _mm512_min_ps(_mm512_max_ps(x, zero), last);
    // Halves whose chunk takes the shortcuts: every position below the first visible entry, or
    // (after the table) no positive opacity.
    const __mmask16 below = _mm512_cmp_ps_mask(x, zeroBelow, _CMP_LE_OQ);
    bool quiet[2] = { (below & 0x00FF) == 0x00FF, (below & 0xFF00) == 0xFF00 };
    if (!(quiet[0] && quiet[1]))
    {
      const __m512i e = _mm512_slli_epi32(_mm512_cvttps_epi32(x), 2);
      __m512 lutA, lutR, lutG, lutB;
      lut16<L>(c.lut, e, lutA, lutR, lutG, lutB);
      const __mmask16 ok = _mm512_cmp_ps_mask(v, v, _CMP_ORD_Q) & live;
      const __m512 a = _mm512_maskz_mov_ps(ok, lutA);
      const __mmask16 positive = _mm512_cmp_ps_mask(a, zero, _CMP_GT_OQ);
      quiet[0] = quiet[0] || (positive & 0x00FF) == 0;
      quiet[1] = quiet[1] || (positive & 0xFF00) == 0;
      if (!(quiet[0] && quiet[1]))
      {
        const __m512 om = _mm512_sub_ps(one, a);
        __m512 inc = _mm512_mul_ps(om, shift_up_halves<1>(om));
        inc = _mm512_mul_ps(inc, shift_up_halves<2>(inc));
        inc = _mm512_mul_ps(inc, shift_up_halves<4>(inc));
        const __m512 tr = pair_ps(hv[0].Tr, hv[1].Tr);
        __m512 w = _mm512_mul_ps(shift_up_halves<1>(inc), tr);
        const __mmask16 endsAll = _mm512_cmp_ps_mask(_mm512_mul_ps(inc, tr), tStop, _CMP_LE_OQ);
        int endLane[2] = { 7, 7 };
        bool ends[2] = { false, false };
        __mmask16 keep = ok;
        for (int h = 0; h < 2; ++h)
        {
          if (quiet[h])
          {
            keep &= __mmask16(h ? 0x00FF : 0xFF00);
            continue;
          }
          const unsigned bits = (unsigned(endsAll) >> (8 * h)) & 0xFFu;
          if (bits)
          {
            ends[h] = true;
            endLane[h] = __builtin_ctz(bits);
            // The lanes after the end do not count.
            keep &= __mmask16(~((0xFFu << (endLane[h] + 1)) & 0xFFu) << (8 * h) | (h ? 0x00FF : 0xFF00));
          }
        }
        w = _mm512_maskz_mov_ps(keep, w);
        const __m512 cr = _mm512_mul_ps(w, lutR), cg = _mm512_mul_ps(w, lutG), cb = _mm512_mul_ps(w, lutB);
        for (int h = 0; h < 2; ++h)
        {
          if (quiet[h])
            continue;
          CompositeHalf& hh = hv[h];
          hsum3_add_half(cr, cg, cb, h, hh.C);
          hh.Tr = hh.Tr * lane_of(inc, 8 * h + endLane[h]);
          n.samples += std::uint64_t(ends[h] ? endLane[h] + 1 : lanes[h]);
          if (ends[h])
          {
            ++n.terminated;
            hh.k = hh.kEnd; // ends below
          }
        }
      }
    }
    for (int h = 0; h < 2; ++h)
    {
      CompositeHalf& hh = hv[h];
      if (hh.ray < 0)
        continue;
      if (quiet[h])
        n.samples += std::uint64_t(lanes[h]);
      if (hh.k >= hh.kEnd)
      {
        finish(hh);
        take(hh);
      }
    }
  }
}

template <class L, typename T>
FastRayFnPtr march_for(BlendMode mode)
{
  return mode == BlendMode::Composite ? &march_composite<L, T> : &march_mean<L, T>;
}

template <class L>
FastRayFnPtr select(ScalarType type, BlendMode mode)
{
  switch (type)
  {
    case ScalarType::UInt8:
      return march_for<L, std::uint8_t>(mode);
    case ScalarType::Int8:
      return march_for<L, std::int8_t>(mode);
    case ScalarType::UInt16:
      return march_for<L, std::uint16_t>(mode);
    case ScalarType::Int16:
      return march_for<L, std::int16_t>(mode);
    case ScalarType::Float32:
      return march_for<L, float>(mode);
    default:
      return nullptr;
  }
}

} // namespace

namespace detail
{
FastRayFn fast_ray_avx512(ScalarType type, BlendMode mode, bool loads)
{
  if ((mode != BlendMode::Average && mode != BlendMode::Composite) || !fast_ray_avx2(type, mode, loads))
    return nullptr;
  return loads ? select<Avx512LoadLanes>(type, mode) : select<Avx512Lanes>(type, mode);
}
} // namespace detail
} // namespace voxx

#else

namespace voxx
{
namespace detail
{
FastRayFn fast_ray_avx512(ScalarType, BlendMode, bool)
{
  return nullptr;
}
} // namespace detail
} // namespace voxx

#endif
