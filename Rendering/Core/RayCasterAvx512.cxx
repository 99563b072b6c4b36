// The ray caster's mean (AVERAGE_INTENSITY_BLEND) on AVX-512, for the case where every sample
// counts (no empty-space skipping): two rays at a time, each in one half of a 16-lane register.
// Lanes 0-7 march ray A and lanes 8-15 ray B exactly as the eight lanes of the AVX2 and
// portable kernels march one ray (RayCasterKernel.h): the same sample points base + float(k) ·
// dp, the same trilinear operations (interpolate8 and Corners are shared, instantiated on
// 16-lane vectors), the same per-lane sums in the same order and the same final reduction. So
// the image is the same bit for bit; only twice as many samples go through each instruction.
//
// The mean with skipping (an average range whose blocks can be passed over) stays on the AVX2
// kernel (RayCaster.cxx chooses it once the skipping is known): its control flow is per ray. This file is compiled with -mavx512f -ffp-contract=off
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

template <class L>
FastRayFnPtr select_mean(ScalarType type)
{
  switch (type)
  {
    case ScalarType::UInt8:
      return &march_mean<L, std::uint8_t>;
    case ScalarType::Int8:
      return &march_mean<L, std::int8_t>;
    case ScalarType::UInt16:
      return &march_mean<L, std::uint16_t>;
    case ScalarType::Int16:
      return &march_mean<L, std::int16_t>;
    case ScalarType::Float32:
      return &march_mean<L, float>;
    default:
      return nullptr;
  }
}

} // namespace

namespace detail
{
FastRayFn fast_ray_avx512(ScalarType type, BlendMode mode, bool loads)
{
  if (mode != BlendMode::Average || !fast_ray_avx2(type, mode, loads))
    return nullptr;
  return loads ? select_mean<Avx512LoadLanes>(type) : select_mean<Avx512Lanes>(type);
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
