// The ray caster's fast kernel (RayCasterKernel.h) on AVX2: eight samples of a ray per
// instruction, hardware gathers for the voxels and the transfer table. This file is compiled
// with -mavx2 -ffp-contract=off (see CMakeLists.txt) and only called when the CPU has AVX2; it
// does the same single-precision operations as the portable ScalarLanes, so the images match
// bit for bit.
#define VOXX_RAYCAST_KERNEL_IMPL
#include "RayCasterKernel.h"

#if defined(__AVX2__)
#include <immintrin.h>

namespace voxx
{
namespace
{

struct Avx2Lanes
{
  static constexpr bool kLut4 = false; // see CompositeMarch
  using F = __m256;
  using I = __m256i;
  static F set1(float x) { return _mm256_set1_ps(x); }
  static I set1i(std::int32_t x) { return _mm256_set1_epi32(x); }
  static I iota() { return _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7); }
  static F add(F a, F b) { return _mm256_add_ps(a, b); }
  static F sub(F a, F b) { return _mm256_sub_ps(a, b); }
  static F mul(F a, F b) { return _mm256_mul_ps(a, b); }
  static F min(F a, F b) { return _mm256_min_ps(a, b); }
  static F max(F a, F b) { return _mm256_max_ps(a, b); }
  static I addi(I a, I b) { return _mm256_add_epi32(a, b); }
  static I subi(I a, I b) { return _mm256_sub_epi32(a, b); }
  static I mullo(I a, I b) { return _mm256_mullo_epi32(a, b); }
  static I mini(I a, I b) { return _mm256_min_epi32(a, b); }
  static I andi(I a, std::int32_t m) { return _mm256_and_si256(a, _mm256_set1_epi32(m)); }
  template <int N>
  static I srli(I a)
  {
    return _mm256_srli_epi32(a, N);
  }
  template <int N>
  static I srai(I a)
  {
    return _mm256_srai_epi32(a, N);
  }
  template <int N>
  static I slli(I a)
  {
    return _mm256_slli_epi32(a, N);
  }
  static F cvt(I a) { return _mm256_cvtepi32_ps(a); }
  static I cvtt(F a) { return _mm256_cvttps_epi32(a); }
  template <int S>
  static I gather(const void* base, I idx)
  {
    return _mm256_i32gather_epi32(static_cast<const int*>(base), idx, S);
  }
  static F gatherf(const float* base, I idx) { return _mm256_i32gather_ps(base, idx, 4); }
  static I lt(I k, I kEnd) { return _mm256_cmpgt_epi32(kEnd, k); }
  static F select(I mask, F a, F b) { return _mm256_blendv_ps(b, a, _mm256_castsi256_ps(mask)); }
  static F keep(F a, F v, I mask)
  {
    const F ok = _mm256_and_ps(_mm256_cmp_ps(v, v, _CMP_ORD_Q), _mm256_castsi256_ps(mask));
    return _mm256_and_ps(a, ok);
  }
  static I ordered(F v, I mask)
  {
    return _mm256_and_si256(_mm256_castps_si256(_mm256_cmp_ps(v, v, _CMP_ORD_Q)), mask);
  }
  static bool any_positive(F a)
  {
    return _mm256_movemask_ps(_mm256_cmp_ps(a, _mm256_setzero_ps(), _CMP_GT_OQ)) != 0;
  }
  static I srl(I a, int n) { return _mm256_srl_epi32(a, _mm_cvtsi32_si128(n)); }
  static I select_i(I mask, I a, I b) { return _mm256_blendv_epi8(b, a, mask); }
  static I le(F a, F b) { return _mm256_castps_si256(_mm256_cmp_ps(a, b, _CMP_LE_OQ)); }
  static I and_not(I a, I b) { return _mm256_andnot_si256(a, b); }
  static bool all_positive(I a, bool& deep)
  {
    const int pos = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(a, _mm256_setzero_si256())));
    const int two = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(a, _mm256_set1_epi32(1))));
    deep = two == 0xFF;
    return pos == 0xFF;
  }
  static void gather_block(const std::uint8_t* dist, const float* maxima, I idx, I& d, F& m)
  {
    d = andi(gather<1>(dist, idx), 0xFF);
    m = gatherf(maxima, idx);
  }
  template <int S>
  static F shift_up(F a)
  {
    const __m256i idx = S == 1 ? _mm256_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6)
      : S == 2                 ? _mm256_setr_epi32(0, 0, 0, 1, 2, 3, 4, 5)
                               : _mm256_setr_epi32(0, 0, 0, 0, 0, 1, 2, 3);
    const F moved = _mm256_permutevar8x32_ps(a, idx);
    return _mm256_blend_ps(moved, _mm256_set1_ps(1.f), (1 << S) - 1);
  }
  static void hsum3_add(F x, F y, F z, float* C)
  {
    const F h1 = _mm256_hadd_ps(x, y);                    // x0+x1, x2+x3, y0+y1, y2+y3 | 4..7
    const F h2 = _mm256_hadd_ps(z, _mm256_setzero_ps()); // z0+z1, z2+z3, 0, 0 | 4..7
    const F h = _mm256_hadd_ps(h1, h2);                   // (x0+x1)+(x2+x3), y.., z.., 0 | 4..7
    const __m128 sum = _mm_add_ps(_mm256_castps256_ps128(h), _mm256_extractf128_ps(h, 1));
    _mm_store_ps(C, _mm_add_ps(_mm_load_ps(C), sum));
  }
  static float lane(F a, int l)
  {
    return _mm_cvtss_f32(_mm256_castps256_ps128(_mm256_permutevar8x32_ps(a, _mm256_set1_epi32(l))));
  }
  static int lanes_le(F a, float t) { return _mm256_movemask_ps(_mm256_cmp_ps(a, _mm256_set1_ps(t), _CMP_LE_OQ)); }
  static void store(float* p, F a) { _mm256_storeu_ps(p, a); }
  static void storei(std::int32_t* p, I a) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), a); }
};

// The same lanes reading with one plain load a lane (RayCastParams::gathers): the same values.
struct Avx2LoadLanes : Avx2Lanes
{
  template <int S>
  static I gather(const void* base, I idx)
  {
    alignas(32) std::int32_t o[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(o), idx);
    const char* b = static_cast<const char*>(base);
    std::int32_t v[8];
    for (int l = 0; l < 8; ++l)
      std::memcpy(&v[l], b + std::ptrdiff_t(o[l]) * S, 4);
    return _mm256_setr_epi32(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]);
  }
  static F gatherf(const float* base, I idx)
  {
    alignas(32) std::int32_t o[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(o), idx);
    return _mm256_setr_ps(base[o[0]], base[o[1]], base[o[2]], base[o[3]], base[o[4]], base[o[5]], base[o[6]], base[o[7]]);
  }
  // One store of the indices for both arrays.
  VOXX_KERNEL_INLINE static void gather_block(const std::uint8_t* dist, const float* maxima, I idx, I& d, F& m)
  {
    alignas(32) std::int32_t o[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(o), idx);
    d = _mm256_setr_epi32(dist[o[0]], dist[o[1]], dist[o[2]], dist[o[3]], dist[o[4]], dist[o[5]], dist[o[6]], dist[o[7]]);
    m = _mm256_setr_ps(maxima[o[0]], maxima[o[1]], maxima[o[2]], maxima[o[3]], maxima[o[4]], maxima[o[5]],
      maxima[o[6]], maxima[o[7]]);
  }
  // The table entries (opacity, r, g, b) at lut + idx: one 16-byte load a lane, transposed.
  static constexpr bool kLut4 = true;
  static void lut4(const float* lut, I idx, F& a, F& r, F& g, F& b)
  {
    alignas(32) std::int32_t o[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(o), idx);
    // Rows of lanes l and l + 4 side by side; the two 4 x 4 transposes below keep lanes 0-3 in
    // the low half and 4-7 in the high half.
    const F t0 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(lut + o[0])), _mm_loadu_ps(lut + o[4]), 1);
    const F t1 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(lut + o[1])), _mm_loadu_ps(lut + o[5]), 1);
    const F t2 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(lut + o[2])), _mm_loadu_ps(lut + o[6]), 1);
    const F t3 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(lut + o[3])), _mm_loadu_ps(lut + o[7]), 1);
    const F u0 = _mm256_unpacklo_ps(t0, t1); // a0 a1 r0 r1 | a4 a5 r4 r5
    const F u1 = _mm256_unpackhi_ps(t0, t1); // g0 g1 b0 b1 | g4 g5 b4 b5
    const F u2 = _mm256_unpacklo_ps(t2, t3); // a2 a3 r2 r3 | a6 a7 r6 r7
    const F u3 = _mm256_unpackhi_ps(t2, t3); // g2 g3 b2 b3 | g6 g7 b6 b7
    a = _mm256_shuffle_ps(u0, u2, _MM_SHUFFLE(1, 0, 1, 0));
    r = _mm256_shuffle_ps(u0, u2, _MM_SHUFFLE(3, 2, 3, 2));
    g = _mm256_shuffle_ps(u1, u3, _MM_SHUFFLE(1, 0, 1, 0));
    b = _mm256_shuffle_ps(u1, u3, _MM_SHUFFLE(3, 2, 3, 2));
  }
};

} // namespace

namespace detail
{
FastRayFn fast_ray_avx2(ScalarType type, BlendMode mode, bool loads)
{
  return loads ? select_kernel<Avx2LoadLanes>(type, mode) : select_kernel<Avx2Lanes>(type, mode);
}
} // namespace detail
} // namespace voxx

#else

namespace voxx
{
namespace detail
{
FastRayFn fast_ray_avx2(ScalarType, BlendMode, bool)
{
  return nullptr;
}
} // namespace detail
} // namespace voxx

#endif
