// The GPU ray caster: Context::upload_volume / ray_cast / ray_cast_rgba8 (VoxxCuda.h).
//
// It follows voxx::ray_cast (Rendering/Core/RayCaster.cxx and RayCasterKernel.h) step by step:
//   - ray set-up in double precision with the same operations in the same order (no fused
//     multiply-add: __dmul_rn/__dadd_rn), so t0, t1, the step and the number of samples are the
//     CPU's bit for bit;
//   - sample k at the float point base + float(k) · dp (__fmul_rn/__fadd_rn, as the CPU's fast
//     kernel), so both sample the same points;
//   - the CPU's table lookup (entry floor((v − lo) · scale + 0.5), clamped), opacity correction
//     1 − (1 − a)^(step / unit) done on the host in double, the sum over channels normalised
//     when the opacity exceeds 1;
//   - composite front to back with early termination once the transmittance is <= 1 − threshold;
//     maximum and mean per channel, then the table; NaN samples never contribute;
//   - empty-space skipping with the CPU's rule (RayCasterKernel.h block_at): the block grid's
//     chessboard distance to the nearest block that must be sampled, region exit faces in double
//     moved inwards by a bound of the float points' error; for the maximum also blocks (and 4³
//     macro blocks) whose maxima cannot raise the running maxima;
//   - cropping regions (VTK semantics) per sample, clipping planes and the depth limit per ray.
// One thread casts one ray; a block covers 16 × 8 pixels.
#include "Internal.cuh"

#include "AverageRange.h"       // Rendering/Core: the mean's range as the CPU core restricts it
#include "ChessboardDistance.h" // Rendering/Core: the same distance field as the CPU core

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>
#include <type_traits>

namespace voxx
{
namespace cuda
{

using detail::cuda_failure;

namespace
{

constexpr int BlockX = 16, BlockY = 8;
constexpr int MacroShift = 2; // macro blocks of 4³ blocks, as the CPU core
constexpr std::size_t MaxTableEntries = std::size_t(1) << 22; // per channel

struct DevChannel
{
  int comp;         // component of the volume (and of the texture)
  float lo, scale;  // per-sample table index = (v − lo) · scale + 0.5
  float last;       // entries − 1
  // Filtering::Float's composite of one uint8 or uint16 channel: the index from the normalised
  // value vn in one fused multiply-add, vn · nScale + nOffset (nScale = valueScale · scale,
  // nOffset = 0.5 − lo · scale).
  float nScale, nOffset;
  double dlo, dscale; // the same in double (maximum and mean: the final lookup)
  int lut;          // first entry in the LUT
};

struct DevParams
{
  int W, H;
  double near0[3], nearDx[3], nearDy[3], far0[3], farDx[3], farDy[3];
  double M[9];
  double sampleDistance;
  double eps, hi[3]; // the box [−eps, n − 1 + eps]
  int nclip;
  double clip[MaxClipPlanes][4];
  const float* tLimit;
  int nx, ny, nz;
  float xmax, ymax, zmax;
  int imax, jmax, kmax;
  float fimax, fjmax, fkmax; // the same as floats
  cudaTextureObject_t texLinear, texPoint;
  const void* voxels; // the linear copy (Context::Impl::voxels), null when there is none
  cudaTextureObject_t texGather; // the gather texture (Context::Impl::texGather), 0 when there is none
  cudaTextureObject_t texGatherNorm; // the same as normalised floats (uint8, uint16)
  float xBelow, yBelow, zBelow;  // the largest floats below n − 1 (Filtering::Float's clamp)
  const float4* gatherOrigin;    // per cell layer k: (x, y) of slices k and k + 1 in it, + 1
  int slice;          // nx · ny: the elements from a voxel to its z neighbour (nx to its y one)
  int type; // SampleType
  float valueScale;
  int nch;
  DevChannel ch[4];
  const float4* lut; // (opacity, premultiplied r, g, b)
  float tStop;
  int cropping;
  double crop[6];
  int cropFlags;
  int skip; // 0 none, 1 composite, 2 maximum
  int shift, bdx, bdy, mdx, mdy, gridComps;
  const unsigned char* dist;
  const float* blockMax;
  const float* macroMax;
  double faceSlack;
  float4* outF;
  uchar4* out8;
  unsigned long long* counters; // rays, samples, skipped, terminated
  int avgRange;         // mean: only samples in [avgLo, avgHi] count
  float avgLo, avgHi;   // the float bounds that admit exactly the samples in the double range
};

// ---- texture fetches -----------------------------------------------------------------------------

// Point fetch of texel (i, j, k) as floats (element type: exact values).
template <int C>
__device__ inline float4 texel(const DevParams& P, int i, int j, int k)
{
  const float x = i + 0.5f, y = j + 0.5f, z = k + 0.5f;
  const cudaTextureObject_t t = P.texPoint;
  switch (P.type)
  {
    case int(SampleType::UInt8):
      if (C == 1)
        return make_float4(float(tex3D<unsigned char>(t, x, y, z)), 0.f, 0.f, 0.f);
      else if (C == 2)
      {
        const uchar2 v = tex3D<uchar2>(t, x, y, z);
        return make_float4(v.x, v.y, 0.f, 0.f);
      }
      else
      {
        const uchar4 v = tex3D<uchar4>(t, x, y, z);
        return make_float4(v.x, v.y, v.z, v.w);
      }
    case int(SampleType::UInt16):
      if (C == 1)
        return make_float4(float(tex3D<unsigned short>(t, x, y, z)), 0.f, 0.f, 0.f);
      else if (C == 2)
      {
        const ushort2 v = tex3D<ushort2>(t, x, y, z);
        return make_float4(v.x, v.y, 0.f, 0.f);
      }
      else
      {
        const ushort4 v = tex3D<ushort4>(t, x, y, z);
        return make_float4(v.x, v.y, v.z, v.w);
      }
    case int(SampleType::Int16):
      if (C == 1)
        return make_float4(float(tex3D<short>(t, x, y, z)), 0.f, 0.f, 0.f);
      else if (C == 2)
      {
        const short2 v = tex3D<short2>(t, x, y, z);
        return make_float4(v.x, v.y, 0.f, 0.f);
      }
      else
      {
        const short4 v = tex3D<short4>(t, x, y, z);
        return make_float4(v.x, v.y, v.z, v.w);
      }
    default:
      if (C == 1)
        return make_float4(tex3D<float>(t, x, y, z), 0.f, 0.f, 0.f);
      else if (C == 2)
      {
        const float2 v = tex3D<float2>(t, x, y, z);
        return make_float4(v.x, v.y, 0.f, 0.f);
      }
      else
        return tex3D<float4>(t, x, y, z);
  }
}

// The texture unit's trilinear sample at index-space point p (texel centres at i + 0.5).
template <int C>
__device__ inline float4 hardware_linear(const DevParams& P, float px, float py, float pz)
{
  const float x = px + 0.5f, y = py + 0.5f, z = pz + 0.5f;
  const float s = P.valueScale;
  if (C == 1)
    return make_float4(tex3D<float>(P.texLinear, x, y, z) * s, 0.f, 0.f, 0.f);
  else if (C == 2)
  {
    const float2 v = tex3D<float2>(P.texLinear, x, y, z);
    return make_float4(v.x * s, v.y * s, 0.f, 0.f);
  }
  else
  {
    const float4 v = tex3D<float4>(P.texLinear, x, y, z);
    return make_float4(v.x * s, v.y * s, v.z * s, v.w * s);
  }
}

__device__ inline float lerp_rn(float a, float b, float f)
{
  return __fadd_rn(a, __fmul_rn(f, __fsub_rn(b, a)));
}

__device__ inline float clampf_cpu(float p, float pmax)
{
  // The CPU's min(max(p, 0), pmax) with x86 semantics (the second operand when unordered).
  float f = p > 0.f ? p : 0.f;
  return f < pmax ? f : pmax;
}

// The CPU fast kernel's trilinear interpolation of the eight corner values (RayCasterKernel.h
// interpolate8), operation for operation.
template <int C>
__device__ inline float4 trilinear8(const float4 (&v)[8], float fx, float fy, float fz)
{
  const float4 &v000 = v[0], &v100 = v[1], &v010 = v[2], &v110 = v[3];
  const float4 &v001 = v[4], &v101 = v[5], &v011 = v[6], &v111 = v[7];
  const float a000[4] = { v000.x, v000.y, v000.z, v000.w }, a100[4] = { v100.x, v100.y, v100.z, v100.w };
  const float a010[4] = { v010.x, v010.y, v010.z, v010.w }, a110[4] = { v110.x, v110.y, v110.z, v110.w };
  const float a001[4] = { v001.x, v001.y, v001.z, v001.w }, a101[4] = { v101.x, v101.y, v101.z, v101.w };
  const float a011[4] = { v011.x, v011.y, v011.z, v011.w }, a111[4] = { v111.x, v111.y, v111.z, v111.w };
  float out[4] = { 0.f, 0.f, 0.f, 0.f };
#pragma unroll
  for (int c = 0; c < 4; ++c)
  {
    if (c < C)
    {
      const float c00 = lerp_rn(a000[c], a100[c], fx);
      const float c10 = lerp_rn(a010[c], a110[c], fx);
      const float c01 = lerp_rn(a001[c], a101[c], fx);
      const float c11 = lerp_rn(a011[c], a111[c], fx);
      const float c0 = lerp_rn(c00, c10, fy);
      const float c1 = lerp_rn(c01, c11, fy);
      out[c] = lerp_rn(c0, c1, fz);
    }
  }
  return make_float4(out[0], out[1], out[2], out[3]);
}

// The cell of point p (RayCasterKernel.h): its lower corner and the fractions inside it.
struct Cell
{
  int i, j, k;
  float fx, fy, fz;
  float gi, gj; // i and j as floats
};

__device__ inline Cell cell_at(const DevParams& P, float px, float py, float pz)
{
  Cell c;
  c.fx = clampf_cpu(px, P.xmax);
  c.fy = clampf_cpu(py, P.ymax);
  c.fz = clampf_cpu(pz, P.zmax);
  c.i = min(int(c.fx), P.imax);
  c.j = min(int(c.fy), P.jmax);
  c.k = min(int(c.fz), P.kmax);
  c.gi = float(c.i);
  c.gj = float(c.j);
  c.fx = __fsub_rn(c.fx, c.gi);
  c.fy = __fsub_rn(c.fy, c.gj);
  c.fz = __fsub_rn(c.fz, float(c.k));
  return c;
}

// Exact trilinear interpolation from the texture: eight point fetches (the volume's own array;
// used when the linear copy did not fit). The texture clamps i + 1 on an axis of one voxel.
template <int C>
__device__ inline float4 exact_linear(const DevParams& P, float px, float py, float pz)
{
  const Cell c = cell_at(P, px, py, pz);
  const float4 v[8] = { texel<C>(P, c.i, c.j, c.k), texel<C>(P, c.i + 1, c.j, c.k), texel<C>(P, c.i, c.j + 1, c.k),
    texel<C>(P, c.i + 1, c.j + 1, c.k), texel<C>(P, c.i, c.j, c.k + 1), texel<C>(P, c.i + 1, c.j, c.k + 1),
    texel<C>(P, c.i, c.j + 1, c.k + 1), texel<C>(P, c.i + 1, c.j + 1, c.k + 1) };
  return trilinear8<C>(v, c.fx, c.fy, c.fz);
}

// A voxel of the linear copy: C elements of type T (3 components are padded to 4).
template <typename T, int C>
struct Voxel;
template <> struct Voxel<unsigned char, 1> { using V = unsigned char; };
template <> struct Voxel<unsigned char, 2> { using V = uchar2; };
template <> struct Voxel<unsigned char, 4> { using V = uchar4; };
template <> struct Voxel<unsigned short, 1> { using V = unsigned short; };
template <> struct Voxel<unsigned short, 2> { using V = ushort2; };
template <> struct Voxel<unsigned short, 4> { using V = ushort4; };
template <> struct Voxel<short, 1> { using V = short; };
template <> struct Voxel<short, 2> { using V = short2; };
template <> struct Voxel<short, 4> { using V = short4; };
template <> struct Voxel<float, 1> { using V = float; };
template <> struct Voxel<float, 2> { using V = float2; };
template <> struct Voxel<float, 4> { using V = float4; };

// Element values as floats, exactly, without the conversion unit (an eighth of the FP32 rate on
// sm_90, and eight values a sample): an integer v below 2^23 is the float 2^23 + v with v in its
// mantissa bits, and subtracting 2^23 is exact. int16 is first shifted by 2^15 (the low 16 bits
// xor 0x8000).
__device__ inline float exact_float(unsigned char v)
{
  return __fsub_rn(__int_as_float(0x4B000000 | int(v)), 8388608.f);
}
__device__ inline float exact_float(unsigned short v)
{
  return __fsub_rn(__int_as_float(0x4B000000 | int(v)), 8388608.f);
}
__device__ inline float exact_float(short v)
{
  return __fsub_rn(__int_as_float(0x4B000000 | ((int(v) & 0xFFFF) ^ 0x8000)), 8421376.f); // 2^23 + 2^15
}
__device__ inline float exact_float(float v)
{
  return v;
}
template <typename S>
__device__ inline float4 as_float4(S v)
{
  return make_float4(exact_float(v), 0.f, 0.f, 0.f);
}
template <typename S2>
__device__ inline float4 as_float4_2(S2 v)
{
  return make_float4(exact_float(v.x), exact_float(v.y), 0.f, 0.f);
}
template <typename S4>
__device__ inline float4 as_float4_4(S4 v)
{
  return make_float4(exact_float(v.x), exact_float(v.y), exact_float(v.z), exact_float(v.w));
}
__device__ inline float4 as_float4(uchar2 v) { return as_float4_2(v); }
__device__ inline float4 as_float4(ushort2 v) { return as_float4_2(v); }
__device__ inline float4 as_float4(short2 v) { return as_float4_2(v); }
__device__ inline float4 as_float4(float2 v) { return as_float4_2(v); }
__device__ inline float4 as_float4(uchar4 v) { return as_float4_4(v); }
__device__ inline float4 as_float4(ushort4 v) { return as_float4_4(v); }
__device__ inline float4 as_float4(short4 v) { return as_float4_4(v); }
__device__ inline float4 as_float4(float4 v) { return v; }

// floor(c) for 0 <= c < 2^23, as an int and as a float, without the conversion unit: c + 2^23
// rounded toward zero is 2^23 + floor(c), exactly.
__device__ inline int floor_small(float c, float& f)
{
  const float t = __fadd_rz(c, 8388608.f);
  f = __fsub_rn(t, 8388608.f);
  return __float_as_int(t) - 0x4B000000;
}

// cell_at with the same results (int(c) of a clamped c >= 0 is its floor; min on the int and on
// the float agree), from FP32 and integer operations only.
__device__ inline Cell cell_at_fast(const DevParams& P, float px, float py, float pz)
{
  Cell c;
  const float cx = clampf_cpu(px, P.xmax), cy = clampf_cpu(py, P.ymax), cz = clampf_cpu(pz, P.zmax);
  float gx, gy, gz;
  c.i = min(floor_small(cx, gx), P.imax);
  c.j = min(floor_small(cy, gy), P.jmax);
  c.k = min(floor_small(cz, gz), P.kmax);
  c.gi = fminf(gx, P.fimax);
  c.gj = fminf(gy, P.fjmax);
  c.fx = __fsub_rn(cx, c.gi);
  c.fy = __fsub_rn(cy, c.gj);
  c.fz = __fsub_rn(cz, fminf(gz, P.fkmax));
  return c;
}

// Exact trilinear interpolation from the linear copy: eight plain loads through the read-only
// cache, no branch on the type (T is the kernel's), no conversion instruction; the same values
// as the texture's fetches. The copy exists only where every axis has two voxels or more.
template <int C, typename T>
__device__ inline float4 exact_linear_copy(const DevParams& P, float px, float py, float pz)
{
  using V = typename Voxel<T, C>::V;
  const Cell c = cell_at_fast(P, px, py, pz);
  const V* p = static_cast<const V*>(P.voxels) + ((long long)c.k * P.slice + (c.j * P.nx + c.i));
  const V* q = p + P.slice;
  const int oy = P.nx;
  const float4 v[8] = { as_float4(__ldg(p)), as_float4(__ldg(p + 1)), as_float4(__ldg(p + oy)),
    as_float4(__ldg(p + oy + 1)), as_float4(__ldg(q)), as_float4(__ldg(q + 1)), as_float4(__ldg(q + oy)),
    as_float4(__ldg(q + oy + 1)) };
  return trilinear8<C>(v, c.fx, c.fy, c.fz);
}

// The four voxels (i, j + 1), (i + 1, j + 1), (i + 1, j), (i, j) around the unnormalised
// texture coordinate (i + 1, j + 1) of a 2D texture of one component: one gather (tld4, the
// bilinear footprint, exact element values; CUDA has tex2Dgather for this, but it returns the
// element type, and the values are wanted as 32-bit integers). Integer values as exact floats
// without the conversion unit, as exact_float does.
template <typename T>
__device__ inline float4 gather4(cudaTextureObject_t t, float x, float y);
template <>
__device__ inline float4 gather4<float>(cudaTextureObject_t t, float x, float y)
{
  float4 r;
  asm("tld4.r.2d.v4.f32.f32 {%0, %1, %2, %3}, [%4, {%5, %6}];"
      : "=f"(r.x), "=f"(r.y), "=f"(r.z), "=f"(r.w)
      : "l"(t), "f"(x), "f"(y));
  return r;
}
__device__ inline float4 gather4_u32(cudaTextureObject_t t, float x, float y, int bias, float fbias)
{
  int a, b, c, d;
  asm("tld4.r.2d.v4.u32.f32 {%0, %1, %2, %3}, [%4, {%5, %6}];"
      : "=r"(a), "=r"(b), "=r"(c), "=r"(d)
      : "l"(t), "f"(x), "f"(y));
  return make_float4(__fsub_rn(__int_as_float(bias + a), fbias), __fsub_rn(__int_as_float(bias + b), fbias),
    __fsub_rn(__int_as_float(bias + c), fbias), __fsub_rn(__int_as_float(bias + d), fbias));
}
template <>
__device__ inline float4 gather4<unsigned char>(cudaTextureObject_t t, float x, float y)
{
  return gather4_u32(t, x, y, 0x4B000000, 8388608.f); // 2^23 + v
}
template <>
__device__ inline float4 gather4<unsigned short>(cudaTextureObject_t t, float x, float y)
{
  return gather4_u32(t, x, y, 0x4B000000, 8388608.f);
}
template <>
__device__ inline float4 gather4<short>(cudaTextureObject_t t, float x, float y)
{
  // Sign-extended v: 2^23 + 2^15 + v, in [2^23, 2^23 + 2^16).
  return gather4_u32(t, x, y, 0x4B008000, 8421376.f);
}

// Exact trilinear interpolation from the gather texture (one component): the cell's 2×2 voxels
// in slices k and k + 1, two gathers, then the same lerps as the linear copy's. The cell is
// cell_at_fast's; the voxels are the same elements, so the value is the same to the bit.
template <typename T>
__device__ inline float4 exact_gather(const DevParams& P, float px, float py, float pz)
{
  const Cell c = cell_at_fast(P, px, py, pz); // its integer i and j are not needed (dropped)
  const float4 o = __ldg(&P.gatherOrigin[c.k]);
  // Integers below 2^24: the sums are exact.
  const float4 a = gather4<T>(P.texGather, __fadd_rn(c.gi, o.x), __fadd_rn(c.gj, o.y));
  const float4 b = gather4<T>(P.texGather, __fadd_rn(c.gi, o.z), __fadd_rn(c.gj, o.w));
  const float4 v[8] = { make_float4(a.w, 0.f, 0.f, 0.f), make_float4(a.z, 0.f, 0.f, 0.f),
    make_float4(a.x, 0.f, 0.f, 0.f), make_float4(a.y, 0.f, 0.f, 0.f), make_float4(b.w, 0.f, 0.f, 0.f),
    make_float4(b.z, 0.f, 0.f, 0.f), make_float4(b.x, 0.f, 0.f, 0.f), make_float4(b.y, 0.f, 0.f, 0.f) };
  return trilinear8<1>(v, c.fx, c.fy, c.fz);
}

// Filtering::Float from the gather texture (one component): the same sample points (so cropping
// and skipping decide as for Exact), cells and voxels, but the point clamped below n − 1 (so the
// cell needs no clamp), the voxels of uint8 and uint16 read as
// normalised floats (the texture converts them) and scaled once after the lerps, and lerps of one
// fused multiply-add. The value is meant to be within a few units in the last place of the
// exact one (on an H100 every test scene was as close to the CPU as Exact's).
template <typename T, bool Scale = true>
__device__ inline float4 float_gather(const DevParams& P, float px, float py, float pz)
{
  const float cx = fminf(fmaxf(px, 0.f), P.xBelow), cy = fminf(fmaxf(py, 0.f), P.yBelow),
              cz = fminf(fmaxf(pz, 0.f), P.zBelow);
  float gx, gy, gz;
  floor_small(cx, gx);
  floor_small(cy, gy);
  const int k = floor_small(cz, gz);
  const float fx = cx - gx, fy = cy - gy, fz = cz - gz;
  const float4 o = __ldg(&P.gatherOrigin[k]);
  constexpr bool Norm = std::is_same<T, unsigned char>::value || std::is_same<T, unsigned short>::value;
  using G = typename std::conditional<Norm, float, T>::type;
  const cudaTextureObject_t t = Norm ? P.texGatherNorm : P.texGather;
  const float4 a = gather4<G>(t, gx + o.x, gy + o.y);
  const float4 b = gather4<G>(t, gx + o.z, gy + o.w);
  auto lerp = [](float u, float w, float f) { return fmaf(f, w - u, u); };
  const float c00 = lerp(a.w, a.z, fx), c10 = lerp(a.x, a.y, fx);
  const float c01 = lerp(b.w, b.z, fx), c11 = lerp(b.x, b.y, fx);
  const float v = lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
  return make_float4(Norm && Scale ? v * P.valueScale : v, 0.f, 0.f, 0.f); // !Scale: normalised
}

// The CPU's nearest voxel: int(max(p, 0) + 0.5), at most n − 1.
template <int C>
__device__ inline float4 nearest(const DevParams& P, float px, float py, float pz)
{
  const int i = min(int(fmaxf(px, 0.f) + 0.5f), P.nx - 1);
  const int j = min(int(fmaxf(py, 0.f) + 0.5f), P.ny - 1);
  const int k = min(int(fmaxf(pz, 0.f) + 0.5f), P.nz - 1);
  return texel<C>(P, i, j, k);
}

__device__ inline float component(const float4& v, int c)
{
  return c == 0 ? v.x : (c == 1 ? v.y : (c == 2 ? v.z : v.w));
}

// ---- the ray ------------------------------------------------------------------------------------

struct Ray
{
  double o[3], d[3];
  double t0, t1, step;
  long long kLast;
};

__device__ inline double dmax_cpu(double a, double b)
{
  return a < b ? b : a; // std::max
}
__device__ inline double dmin_cpu(double a, double b)
{
  return b < a ? b : a; // std::min
}

// RayCaster.cxx setup_ray, operation for operation (the CPU builds it with -ffp-contract=off).
__device__ bool setup_ray(const DevParams& P, int x, int y, Ray& g)
{
  const double fx = x + 0.5, fy = y + 0.5;
  double o[3], d[3];
#pragma unroll
  for (int a = 0; a < 3; ++a)
  {
    o[a] = __dadd_rn(__dadd_rn(P.near0[a], __dmul_rn(P.nearDx[a], fx)), __dmul_rn(P.nearDy[a], fy));
    const double f = __dadd_rn(__dadd_rn(P.far0[a], __dmul_rn(P.farDx[a], fx)), __dmul_rn(P.farDy[a], fy));
    d[a] = __dsub_rn(f, o[a]);
  }
  double t0 = 0.0, t1 = 1.0;
  if (P.tLimit)
    t1 = dmin_cpu(t1, double(P.tLimit[std::size_t(y) * P.W + x]));
  if (!(t1 >= t0))
    return false;
#pragma unroll
  for (int a = 0; a < 3; ++a)
  {
    const double lo = -P.eps, hi = P.hi[a];
    if (d[a] == 0.0)
    {
      if (o[a] < lo || o[a] > hi)
        return false;
      continue;
    }
    double ta = __ddiv_rn(__dsub_rn(lo, o[a]), d[a]);
    double tb = __ddiv_rn(__dsub_rn(hi, o[a]), d[a]);
    if (ta > tb)
    {
      const double s = ta;
      ta = tb;
      tb = s;
    }
    t0 = dmax_cpu(t0, ta);
    t1 = dmin_cpu(t1, tb);
    if (t0 > t1)
      return false;
  }
  for (int p = 0; p < P.nclip; ++p)
  {
    const double* pl = P.clip[p];
    const double f0 = __dadd_rn(__dadd_rn(__dadd_rn(__dmul_rn(pl[0], o[0]), __dmul_rn(pl[1], o[1])),
                                  __dmul_rn(pl[2], o[2])), pl[3]);
    const double f1 = __dadd_rn(__dadd_rn(__dmul_rn(pl[0], d[0]), __dmul_rn(pl[1], d[1])), __dmul_rn(pl[2], d[2]));
    if (f1 == 0.0)
    {
      if (f0 < 0)
        return false;
    }
    else if (f1 > 0)
      t0 = dmax_cpu(t0, __ddiv_rn(-f0, f1));
    else
      t1 = dmin_cpu(t1, __ddiv_rn(-f0, f1));
    if (t0 > t1)
      return false;
  }
  const double* M = P.M;
  const double wx = __dadd_rn(__dadd_rn(__dmul_rn(M[0], d[0]), __dmul_rn(M[1], d[1])), __dmul_rn(M[2], d[2]));
  const double wy = __dadd_rn(__dadd_rn(__dmul_rn(M[3], d[0]), __dmul_rn(M[4], d[1])), __dmul_rn(M[5], d[2]));
  const double wz = __dadd_rn(__dadd_rn(__dmul_rn(M[6], d[0]), __dmul_rn(M[7], d[1])), __dmul_rn(M[8], d[2]));
  const double worldLen = __dsqrt_rn(__dadd_rn(__dadd_rn(__dmul_rn(wx, wx), __dmul_rn(wy, wy)), __dmul_rn(wz, wz)));
  if (!(worldLen > 0))
    return false;
#pragma unroll
  for (int a = 0; a < 3; ++a)
  {
    g.o[a] = o[a];
    g.d[a] = d[a];
  }
  g.t0 = t0;
  g.t1 = t1;
  g.step = __ddiv_rn(P.sampleDistance, worldLen);
  g.kLast = (long long)(__dadd_rn(__ddiv_rn(__dsub_rn(t1, t0), g.step), 1e-6));
  return true;
}

__device__ inline int cell_of(float p, float pmax, int imax)
{
  const int i = int(clampf_cpu(p, pmax));
  return i < imax ? i : imax;
}

__device__ inline bool cropped_out(const DevParams& P, float px, float py, float pz)
{
  const double x = px, y = py, z = pz;
  const double* c = P.crop;
  const int rx = x < c[0] ? 0 : (x > c[1] ? 2 : 1);
  const int ry = y < c[2] ? 0 : (y > c[3] ? 2 : 1);
  const int rz = z < c[4] ? 0 : (z > c[5] ? 2 : 1);
  return ((P.cropFlags >> (rx + 3 * ry + 9 * rz)) & 1) == 0;
}

__device__ inline unsigned char to_byte(float v)
{
  return (unsigned char)(v >= 1.0f ? 255 : (v > 0.0f ? int(v * 255.0f + 0.5f) : 0));
}

// Samples fetched before any is blended (exact and nearest interpolation): their loads are in
// flight together.
#ifndef VOXX_RAY_BATCH
#define VOXX_RAY_BATCH 4
#endif
// Blocks of 128 threads each multiprocessor is to hold (the register cap: 65536 / (128 · n)).
// The kernels wait on their fetches, and more warps hide more of that. Measured with one channel:
// - without the grid, 16 (32 registers, every warp slot filled): on an H200 (2026-12-25 13:13
//   UTC) the dense Float composite took 4.85 ms at 8 blocks (46 registers), 4.24 at 12, 3.88 at
//   16, the Float mean 3.88 / 3.39 / 2.86, the exact mean 4.31 / 4.20 / 3.92 (the exact
//   composite 5.18 / 4.87 / 4.98). The exact reads of the linear copy (Interp 2) spill most
//   at 16 (up to 388 bytes, `-Xptxas -v`) and ran 8-10 % slower than at 8 (H100, 13:49): they
//   keep 8;
// - with the grid, 16 (was 6, 80 registers): on the H100 at 13:49 the sparse Float composite
//   took 1.53 ms at 6, 1.41 at 8, 1.26 at 10, and on an H200 at 14:21 1.27 at 10, 1.23 at 12,
//   1.21 at 16 (the sparse Float maximum 0.88 / 0.86 / 0.86, the sparse exact composite 1.59 /
//   1.50 / 1.47). The linear copy's exact reads were slower at 16 than at 10 (the sparse
//   composite 1.70 against 1.58 ms): they take 10.
// Several channels keep 8 and 6 (not measured at more).
#ifndef VOXX_RAY_MIN_BLOCKS
#define VOXX_RAY_MIN_BLOCKS 16
#endif
#ifndef VOXX_RAY_MIN_BLOCKS_COPY
#define VOXX_RAY_MIN_BLOCKS_COPY 8
#endif
#ifndef VOXX_RAY_MIN_BLOCKS_MULTI
#define VOXX_RAY_MIN_BLOCKS_MULTI 8
#endif
#ifndef VOXX_RAY_MIN_BLOCKS_SKIP
#define VOXX_RAY_MIN_BLOCKS_SKIP 16
#endif
#ifndef VOXX_RAY_MIN_BLOCKS_SKIP_COPY
#define VOXX_RAY_MIN_BLOCKS_SKIP_COPY 10
#endif
#ifndef VOXX_RAY_MIN_BLOCKS_SKIP_MULTI
#define VOXX_RAY_MIN_BLOCKS_SKIP_MULTI 6
#endif
template <int C, bool Skip, int Interp>
constexpr int ray_min_blocks()
{
  if (C != 1)
    return Skip ? VOXX_RAY_MIN_BLOCKS_SKIP_MULTI : VOXX_RAY_MIN_BLOCKS_MULTI;
  if (Interp == 2) // the linear copy's exact reads
    return Skip ? VOXX_RAY_MIN_BLOCKS_SKIP_COPY : VOXX_RAY_MIN_BLOCKS_COPY;
  return Skip ? VOXX_RAY_MIN_BLOCKS_SKIP : VOXX_RAY_MIN_BLOCKS;
}
constexpr int Batch = VOXX_RAY_BATCH;
#ifndef VOXX_RAY_BATCH_FLOAT
#define VOXX_RAY_BATCH_FLOAT 1
#endif
// Filtering::Float: one sample at a time (two and four were slower on the H100, 2026-12-25 10:48).
constexpr int BatchFloat = VOXX_RAY_BATCH_FLOAT;

// The value at sample point p. Interp: 0 nearest, 1 hardware trilinear, 2 exact trilinear, from
// the linear copy of element type T, or (T void) from the texture's point fetches; 3 exact
// trilinear from the gather texture (one component; T the volume's element type: whether NaNs can
// occur); 4 Filtering::Float from the gather texture.
template <int C, int Interp, typename T, bool Scale = true>
__device__ inline float4 fetch(const DevParams& P, float px, float py, float pz)
{
  if constexpr (Interp == 0)
    return nearest<C>(P, px, py, pz);
  else if constexpr (Interp == 1)
    return hardware_linear<C>(P, px, py, pz);
  else if constexpr (Interp == 3)
  {
    static_assert(C == 1, "the gather texture has one component");
    return exact_gather<T>(P, px, py, pz);
  }
  else if constexpr (Interp == 4)
  {
    static_assert(C == 1, "the gather texture has one component");
    return float_gather<T, Scale>(P, px, py, pz);
  }
  else if constexpr (std::is_void<T>::value)
    return exact_linear<C>(P, px, py, pz);
  else
    return exact_linear_copy<C, T>(P, px, py, pz);
}

// Skip: the block grid is consulted (the register caps: ray_min_blocks).
// The samples between two looks at the grid are fetched Batch at a time, all of a batch's loads
// issued before the first is blended; then they are blended one by one in order, exactly as one
// at a time (a batch's samples past the run, past a cropped sample or past early termination
// are fetched and dropped).
template <int C, int Mode, int Interp, bool Skip, typename T, bool Single>
__global__ void __launch_bounds__(BlockX* BlockY, ray_min_blocks<C, Skip, Interp>()) ray_cast_kernel(const DevParams P)
{
  const int x = blockIdx.x * BlockX + threadIdx.x;
  const int y = blockIdx.y * BlockY + threadIdx.y;
  const bool inside = x < P.W && y < P.H;
  float out[4] = { 0.f, 0.f, 0.f, 0.f };
  unsigned int nRays = 0, nSamples = 0, nSkipped = 0, nTerminated = 0; // this thread's ray
  Ray g;
  if (inside && setup_ray(P, x, y, g))
  {
    nRays = 1;
    float base[3], dp[3];
    double invd[3];
#pragma unroll
    for (int a = 0; a < 3; ++a)
    {
      base[a] = __double2float_rn(__dadd_rn(g.o[a], __dmul_rn(g.d[a], g.t0)));
      dp[a] = __double2float_rn(__dmul_rn(g.d[a], g.step));
      invd[a] = g.d[a] != 0.0 ? 1.0 / g.d[a] : 0.0;
    }
    const double invStep = 1.0 / g.step;
    // Sample indices stay exact in float up to 2^24 (the mapper's sample distance limit keeps
    // rays far below that).
    const int kEnd = int(g.kLast < (1 << 24) ? g.kLast + 1 : (1 << 24));
    const int nch = Single ? 1 : P.nch; // Single: one channel, known when compiled
    // Samples fetched together: the hardware filter's one fetch a sample gains nothing from it
    // (measured, H100: it lost 7 %).
    constexpr int B = Interp == 1 ? 1 : (Interp == 4 ? BatchFloat : Batch);
    constexpr bool MayBeNaN = !std::is_integral<T>::value; // samples of an integer copy never are
    float Tr = 1.f, Cr = 0.f, Cg = 0.f, Cb = 0.f; // composite
    float runMax[4] = { -INFINITY, -INFINITY, -INFINITY, -INFINITY };
    float part[4] = { 0.f, 0.f, 0.f, 0.f }; // mean: float partial sums, flushed to double
    double sum[4] = { 0.0, 0.0, 0.0, 0.0 };
    int count[4] = { 0, 0, 0, 0 };
    const bool countAll = !MayBeNaN && !P.avgRange; // the mean counts every sample
    int kCheck = 0; // the next sample at which the block grid is consulted
    int k = 0;
    bool stop = false; // early termination
    // Sample k's point. The CPU's: base + kf · dp rounded twice, a coordinate. Filtering::Float's
    // (approximate anyway): one fused multiply-add, within an ulp of it; the grid is consulted at
    // the same points as sampled (the region's exits are moved inwards by faceSlack, far more),
    // and cropping still decides on the CPU's points, computed only when cropping is on.
    constexpr bool FmaPoints = Interp == 4;
    auto cpu_point = [&](float kf, float& px, float& py, float& pz) {
      px = __fadd_rn(base[0], __fmul_rn(kf, dp[0]));
      py = __fadd_rn(base[1], __fmul_rn(kf, dp[1]));
      pz = __fadd_rn(base[2], __fmul_rn(kf, dp[2]));
    };
    auto point = [&](float kf, float& px, float& py, float& pz) {
      if (FmaPoints)
      {
        px = __fmaf_rn(kf, dp[0], base[0]);
        py = __fmaf_rn(kf, dp[1], base[1]);
        pz = __fmaf_rn(kf, dp[2], base[2]);
      }
      else
        cpu_point(kf, px, py, pz);
    };
    // Filtering::Float's composite of one uint8 or uint16 channel takes the normalised value and
    // makes its table index in one fused multiply-add (DevChannel::nScale).
    constexpr bool FusedIndex = Interp == 4 && Mode == int(BlendMode::Composite) && Single &&
      (std::is_same<T, unsigned char>::value || std::is_same<T, unsigned short>::value);
    while (k < kEnd)
    {
      if (Skip && k >= kCheck)
      {
        float px, py, pz;
        point(float(k), px, py, pz);
        // RayCasterKernel.h block_at: the region around sample k that may be passed over.
        const int b0 = cell_of(px, P.xmax, P.imax) >> P.shift;
        const int b1 = cell_of(py, P.ymax, P.jmax) >> P.shift;
        const int b2 = cell_of(pz, P.zmax, P.kmax) >> P.shift;
        const std::size_t block = (std::size_t(b2) * P.bdy + b1) * P.bdx + b0;
        const int D = P.dist[block];
        bool empty = D > 0;
        int level = P.shift;
        int lo[3] = { b0, b1, b2 }, hi[3] = { b0, b1, b2 };
        if (empty)
        {
#pragma unroll
          for (int a = 0; a < 3; ++a)
          {
            lo[a] -= D - 1;
            hi[a] += D - 1;
          }
        }
        else if (Mode == int(BlendMode::Maximum))
        {
          const std::size_t macro =
            (std::size_t(b2 >> MacroShift) * P.mdy + (b1 >> MacroShift)) * P.mdx + (b0 >> MacroShift);
          bool below = true;
#pragma unroll
          for (int c = 0; c < 4 && c < nch; ++c)
            below = below && P.macroMax[macro * P.gridComps + P.ch[c].comp] <= runMax[c];
          if (below)
          {
            empty = true;
            level = P.shift + MacroShift;
#pragma unroll
            for (int a = 0; a < 3; ++a)
              lo[a] = hi[a] = (a == 0 ? b0 : (a == 1 ? b1 : b2)) >> MacroShift;
          }
          else
          {
            below = true;
#pragma unroll
            for (int c = 0; c < 4 && c < nch; ++c)
              below = below && P.blockMax[block * P.gridComps + P.ch[c].comp] <= runMax[c];
            empty = below;
          }
        }
        double exitT = g.t1;
#pragma unroll
        for (int a = 0; a < 3; ++a)
        {
          if (g.d[a] != 0.0)
          {
            const double face = g.d[a] > 0 ? double((hi[a] + 1) * (1 << level)) - P.faceSlack
                                            : double(lo[a] * (1 << level)) + P.faceSlack;
            const double t = (face - g.o[a]) * invd[a];
            exitT = t < exitT ? t : exitT;
          }
        }
        double kExit = (exitT - g.t0) * invStep - 1e-6;
        kExit = kExit > 0 ? kExit : 0;
        double kc = double(kEnd) < kExit ? double(kEnd) : kExit;
        int kn = int(kc);
        if (double(kn) < kc)
          ++kn;
        kn = kn < kEnd ? kn : kEnd;
        kn = kn > k + 1 ? kn : k + 1;
        if (empty)
        {
          nSkipped += unsigned(kn - k);
          k = kn;
          continue;
        }
        kCheck = kn; // samples before kn lie in this block: no need to look again
      }
      // Samples k .. runEnd − 1 lie where the grid was consulted (all of them without skipping).
      // The mean adds its samples in float runs of at most 256 (flushed to double after each):
      // no per-sample count of the partial sums.
      const int runEnd0 = Skip ? kCheck : kEnd;
      const int runEnd = Mode == int(BlendMode::Average) ? min(runEnd0, k + 256) : runEnd0;
      const float kfLast = float(runEnd - 1);
      // float(k): the mean carries it as k advances (sample indices are exact in float); the
      // other modes convert k each time, which measured faster for the exact composite (H100,
      // 11:45 UTC: 5.69 ms with the carried float against 5.24 without, 10:48).
      float kf0 = float(k);
      while (k < runEnd)
      {
        if (Mode != int(BlendMode::Average))
          kf0 = float(k);
        float4 val[B];
        bool use[B];
#pragma unroll
        for (int u = 0; u < B; ++u)
        {
          // float(min(k + u, runEnd − 1)): sample indices are exact in float.
          const float kf = u == 0 ? kf0 : fminf(__fadd_rn(kf0, float(u)), kfLast);
          float px, py, pz;
          point(kf, px, py, pz);
          auto cropped = [&]() {
            if (!FmaPoints)
              return cropped_out(P, px, py, pz);
            float cx, cy, cz;
            cpu_point(kf, cx, cy, cz);
            return cropped_out(P, cx, cy, cz);
          };
          use[u] = k + u < runEnd && !(P.cropping && cropped());
          val[u] = fetch<C, Interp, T, !FusedIndex>(P, px, py, pz);
        }
#pragma unroll
        for (int u = 0; u < B; ++u)
        {
          if (!use[u])
            continue;
          ++nSamples;
          if (Mode == int(BlendMode::Composite) && Single)
          {
            // One channel: its entry as it is (the sums below would add it to zeros), and no
            // normalisation (the table's opacities of one channel are at most 1, see render).
            const float v = C == 1 ? val[u].x : component(val[u], P.ch[0].comp);
            if (MayBeNaN && v != v)
              continue; // NaN: no contribution
            float e = FusedIndex ? __fmaf_rn(v, P.ch[0].nScale, P.ch[0].nOffset)
                                 : __fadd_rn(__fmul_rn(__fsub_rn(v, P.ch[0].lo), P.ch[0].scale), 0.5f);
            e = e > 0.f ? e : 0.f;
            e = e < P.ch[0].last ? e : P.ch[0].last;
            float unused;
            const float4 L = __ldg(&P.lut[P.ch[0].lut + floor_small(e, unused)]); // int(e), e >= 0
            if (L.x > 0.f)
            {
              Cr += Tr * L.y;
              Cg += Tr * L.z;
              Cb += Tr * L.w;
              Tr *= 1.f - L.x;
              if (Tr <= P.tStop)
              {
                stop = true;
                break;
              }
            }
          }
          else if (Mode == int(BlendMode::Composite))
          {
            float a = 0.f, cr = 0.f, cg = 0.f, cb = 0.f;
#pragma unroll
            for (int c = 0; c < 4 && c < nch; ++c)
            {
              const float v = C == 1 ? val[u].x : component(val[u], P.ch[c].comp);
              if (MayBeNaN && v != v)
                continue; // NaN: no contribution
              float e = __fadd_rn(__fmul_rn(__fsub_rn(v, P.ch[c].lo), P.ch[c].scale), 0.5f);
              e = e > 0.f ? e : 0.f;
              e = e < P.ch[c].last ? e : P.ch[c].last;
              float unused;
              const float4 L = __ldg(&P.lut[P.ch[c].lut + floor_small(e, unused)]); // int(e), e >= 0
              a += L.x;
              cr += L.y;
              cg += L.z;
              cb += L.w;
            }
            if (a > 1.f)
            {
              const float s = 1.f / a;
              cr *= s;
              cg *= s;
              cb *= s;
              a = 1.f;
            }
            if (a > 0.f)
            {
              Cr += Tr * cr;
              Cg += Tr * cg;
              Cb += Tr * cb;
              Tr *= 1.f - a;
              if (Tr <= P.tStop)
              {
                stop = true;
                break;
              }
            }
          }
          else if (Mode == int(BlendMode::Maximum))
          {
#pragma unroll
            for (int c = 0; c < 4 && c < nch; ++c)
            {
              const float v = C == 1 ? val[u].x : component(val[u], P.ch[c].comp);
              runMax[c] = v > runMax[c] ? v : runMax[c]; // NaN: ignored
            }
          }
          else
          {
#pragma unroll
            for (int c = 0; c < 4 && c < nch; ++c)
            {
              const float v = C == 1 ? val[u].x : component(val[u], P.ch[c].comp);
              // NaN never counts, nor (with a range) a sample outside it; NaN bounds admit none.
              // Without either every sample counts: the count is nSamples.
              if (countAll)
                part[c] += v;
              else if ((!MayBeNaN || v == v) && (!P.avgRange || (v >= P.avgLo && v <= P.avgHi)))
              {
                part[c] += v;
                ++count[c];
              }
            }
          }
        }
        if (stop)
          break;
        k = k + B < runEnd ? k + B : runEnd;
        if (Mode == int(BlendMode::Average))
          kf0 = __fadd_rn(kf0, float(B));
      }
      if (Mode == int(BlendMode::Average))
      {
#pragma unroll
        for (int c = 0; c < 4 && c < nch; ++c)
        {
          sum[c] += double(part[c]);
          part[c] = 0.f;
        }
      }
      if (stop)
        break;
    }
    nTerminated = stop ? 1 : 0;
    if (Mode == int(BlendMode::Composite))
    {
      out[0] = Cr;
      out[1] = Cg;
      out[2] = Cb;
      out[3] = 1.f - Tr;
    }
    else
    {
      double a = 0, cr = 0, cg = 0, cb = 0;
#pragma unroll
      for (int c = 0; c < 4 && c < nch; ++c)
      {
        double value;
        if (Mode == int(BlendMode::Maximum))
        {
          if (runMax[c] == -INFINITY)
            continue;
          value = double(runMax[c]);
        }
        else
        {
          const int n = countAll ? int(nSamples) : count[c];
          if (n == 0)
            continue;
          value = sum[c] / double(n);
        }
        // RayCaster.cxx table_index, in double.
        const DevChannel& ch = P.ch[c];
        const double xx = (value - ch.dlo) * ch.dscale + 0.5;
        int idx;
        if (!(xx > 0))
          idx = 0;
        else if (xx >= double(ch.last))
          idx = int(ch.last);
        else
          idx = int(xx);
        const float4 L = __ldg(&P.lut[ch.lut + idx]);
        a += L.x;
        cr += L.y;
        cg += L.z;
        cb += L.w;
      }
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
    }
  }
  if (inside)
  {
    const std::size_t idx = std::size_t(y) * P.W + x;
    if (P.outF)
      P.outF[idx] = make_float4(out[0], out[1], out[2], out[3]);
    if (P.out8)
      P.out8[idx] = make_uchar4(to_byte(out[0]), to_byte(out[1]), to_byte(out[2]), to_byte(out[3]));
  }
  if (P.counters)
  {
    // One atomic per warp and counter.
    unsigned long long c[4] = { nRays, nSamples, nSkipped, nTerminated };
#pragma unroll
    for (int i = 0; i < 4; ++i)
      for (int off = 16; off > 0; off >>= 1)
        c[i] += __shfl_down_sync(0xffffffffu, c[i], off);
    if (((threadIdx.y * BlockX + threadIdx.x) & 31) == 0)
    {
#pragma unroll
      for (int i = 0; i < 4; ++i)
        atomicAdd(&P.counters[i], c[i]);
    }
  }
}

// One kernel per element type (Interp 2, 3, 4 read the volume's own elements).
template <int C, int Mode, int Interp, bool Skip, bool Single>
void launch_typed(const DevParams& P, dim3 grid, dim3 block, cudaStream_t s)
{
  if (P.type == int(SampleType::UInt8))
    ray_cast_kernel<C, Mode, Interp, Skip, unsigned char, Single><<<grid, block, 0, s>>>(P);
  else if (P.type == int(SampleType::UInt16))
    ray_cast_kernel<C, Mode, Interp, Skip, unsigned short, Single><<<grid, block, 0, s>>>(P);
  else if (P.type == int(SampleType::Int16))
    ray_cast_kernel<C, Mode, Interp, Skip, short, Single><<<grid, block, 0, s>>>(P);
  else
    ray_cast_kernel<C, Mode, Interp, Skip, float, Single><<<grid, block, 0, s>>>(P);
}

template <int C, int Mode, bool Skip, bool Single>
void launch_interp_single(const DevParams& P, int interp, dim3 grid, dim3 block, cudaStream_t s)
{
  switch (interp)
  {
    case 0:
      ray_cast_kernel<C, Mode, 0, Skip, void, Single><<<grid, block, 0, s>>>(P);
      break;
    case 1:
      ray_cast_kernel<C, Mode, 1, Skip, void, Single><<<grid, block, 0, s>>>(P);
      break;
    case 4:
      // Float: from the gather texture (uint8 and uint16 through its normalised twin); without
      // them as Exact.
      if constexpr (C == 1)
      {
        const bool norm = P.type == int(SampleType::UInt8) || P.type == int(SampleType::UInt16);
        if (P.texGather && (P.texGatherNorm || !norm))
        {
          launch_typed<C, Mode, 4, Skip, Single>(P, grid, block, s);
          break;
        }
      }
      [[fallthrough]];
    default:
      // Exact: from the gather texture or the linear copy; else the texture's fetches.
      if constexpr (C == 1)
      {
        if (P.texGather)
        {
          launch_typed<C, Mode, 3, Skip, Single>(P, grid, block, s);
          break;
        }
      }
      if (P.voxels)
        launch_typed<C, Mode, 2, Skip, Single>(P, grid, block, s);
      else
        ray_cast_kernel<C, Mode, 2, Skip, void, Single><<<grid, block, 0, s>>>(P);
      break;
  }
}

// One component read by one channel (the usual case) has its own kernels: the loops over the
// channels then vanish when compiled.
template <int C, int Mode, bool Skip>
void launch_interp(const DevParams& P, int interp, dim3 grid, dim3 block, cudaStream_t s)
{
  if constexpr (C == 1)
  {
    if (P.nch == 1)
    {
      launch_interp_single<C, Mode, Skip, true>(P, interp, grid, block, s);
      return;
    }
  }
  launch_interp_single<C, Mode, Skip, false>(P, interp, grid, block, s);
}

template <int C, int Mode>
cudaError_t launch_mode(const DevParams& P, int interp, dim3 grid, dim3 block, cudaStream_t s)
{
  // The mean skips only with an average range (blocks holding no value in it).
  if (P.skip)
    launch_interp<C, Mode, true>(P, interp, grid, block, s);
  else
    launch_interp<C, Mode, false>(P, interp, grid, block, s);
  return cudaGetLastError();
}

template <int C>
cudaError_t launch_comps(const DevParams& P, int mode, int interp, dim3 grid, dim3 block, cudaStream_t s)
{
  switch (mode)
  {
    case int(BlendMode::Composite):
      return launch_mode<C, int(BlendMode::Composite)>(P, interp, grid, block, s);
    case int(BlendMode::Maximum):
      return launch_mode<C, int(BlendMode::Maximum)>(P, interp, grid, block, s);
    default:
      return launch_mode<C, int(BlendMode::Average)>(P, interp, grid, block, s);
  }
}

// ---- the block grid on the device (from the texture: exact element values) ----------------------

template <int C>
__global__ void grid_kernel(const DevParams P, int bs, int nbx, int nby, int comps, float* __restrict__ outMin,
  float* __restrict__ outMax)
{
  const long long brick = blockIdx.x;
  const int bx = int(brick % nbx), by = int((brick / nbx) % nby), bz = int(brick / ((long long)nbx * nby));
  const int x0 = bx * bs, y0 = by * bs, z0 = bz * bs;
  const int wx = min(x0 + bs, P.nx - 1) - x0 + 1;
  const int wy = min(y0 + bs, P.ny - 1) - y0 + 1;
  const int wz = min(z0 + bs, P.nz - 1) - z0 + 1;
  const int voxels = wx * wy * wz;
  float mn[4] = { INFINITY, INFINITY, INFINITY, INFINITY }, mx[4] = { -INFINITY, -INFINITY, -INFINITY, -INFINITY };
  for (int i = threadIdx.x; i < voxels; i += blockDim.x)
  {
    const int lx = i % wx, ly = (i / wx) % wy, lz = i / (wx * wy);
    const float4 v = texel<C>(P, x0 + lx, y0 + ly, z0 + lz);
    const float a[4] = { v.x, v.y, v.z, v.w };
#pragma unroll
    for (int c = 0; c < 4; ++c)
    {
      mn[c] = fminf(mn[c], a[c]); // NaN: the other operand
      mx[c] = fmaxf(mx[c], a[c]);
    }
  }
  __shared__ float sMin[4][4], sMax[4][4];
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
#pragma unroll
  for (int c = 0; c < 4; ++c)
  {
    for (int off = 16; off > 0; off >>= 1)
    {
      mn[c] = fminf(mn[c], __shfl_down_sync(0xffffffffu, mn[c], off));
      mx[c] = fmaxf(mx[c], __shfl_down_sync(0xffffffffu, mx[c], off));
    }
    if (lane == 0)
    {
      sMin[warp][c] = mn[c];
      sMax[warp][c] = mx[c];
    }
  }
  __syncthreads();
  if (threadIdx.x < comps)
  {
    const int c = threadIdx.x;
    float a = sMin[0][c], b = sMax[0][c];
    for (int w = 1; w < 4; ++w)
    {
      a = fminf(a, sMin[w][c]);
      b = fmaxf(b, sMax[w][c]);
    }
    outMin[brick * comps + c] = a;
    outMax[brick * comps + c] = b;
  }
}

// ---- host helpers -------------------------------------------------------------------------------

std::string mib(std::size_t bytes)
{
  return std::to_string((bytes + (std::size_t(1) << 19)) >> 20) + " MiB";
}

cudaChannelFormatDesc channel_desc(SampleType t, int c)
{
  const int bits = int(sample_size(t)) * 8;
  const cudaChannelFormatKind kind = t == SampleType::Float32
    ? cudaChannelFormatKindFloat
    : (t == SampleType::Int16 ? cudaChannelFormatKindSigned : cudaChannelFormatKindUnsigned);
  return cudaCreateChannelDesc(bits, c >= 2 ? bits : 0, c >= 3 ? bits : 0, c >= 4 ? bits : 0, kind);
}

struct Interval
{
  double low, high;
};

// RayCaster.cxx visible_ranges: per component, the values whose table entry has opacity > 0.
std::vector<std::vector<Interval>> visible_ranges(const std::vector<const ChannelTransfer*>& channels, int components)
{
  std::vector<std::vector<Interval>> ranges(std::size_t(std::max(components, 0)));
  const double inf = std::numeric_limits<double>::infinity();
  for (const ChannelTransfer* ch : channels)
  {
    const int n = int(ch->opacity.size());
    const double step = n > 1 ? (ch->rangeMax - ch->rangeMin) / (n - 1) : 0;
    for (int i = 0; i < n; ++i)
    {
      if (!(ch->opacity[i] > 0))
        continue;
      int j = i;
      while (j + 1 < n && ch->opacity[j + 1] > 0)
        ++j;
      Interval iv;
      iv.low = i == 0 ? -inf : ch->rangeMin + (i - 0.5) * step;
      iv.high = j == n - 1 ? inf : ch->rangeMin + (j + 0.5) * step;
      ranges[std::size_t(ch->component)].push_back(iv);
      i = j;
    }
  }
  return ranges;
}

double table_step(const ChannelTransfer& ch)
{
  return ch.opacity.size() > 1 && ch.rangeMax > ch.rangeMin
    ? (ch.rangeMax - ch.rangeMin) / double(ch.opacity.size() - 1)
    : 0.0;
}


// FNV-1a over the transfer functions and what the tables depend on.
struct Hash
{
  std::uint64_t h = 1469598103934665603ull;
  void add(const void* p, std::size_t n)
  {
    const unsigned char* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i)
      h = (h ^ b[i]) * 1099511628211ull;
  }
  template <typename T>
  void add(const T& v)
  {
    this->add(&v, sizeof(v));
  }
};

} // namespace

// ---- Context: volume ------------------------------------------------------------------------------

std::size_t Context::volume_bytes(const VolumeDesc& v)
{
  const int c = v.components == 3 ? 4 : v.components;
  const std::size_t voxels = std::size_t(std::max(v.dims[0], 0)) * std::size_t(std::max(v.dims[1], 0)) *
    std::size_t(std::max(v.dims[2], 0));
  const std::size_t blocks = std::size_t((v.dims[0] + DefaultBlockSize - 1) / DefaultBlockSize) *
    ((v.dims[1] + DefaultBlockSize - 1) / DefaultBlockSize) * ((v.dims[2] + DefaultBlockSize - 1) / DefaultBlockSize);
  // The array (CUDA may pad rows; allow 1/16), the grid (min, max, macro, distance) and a margin
  // for images and tables.
  return voxels * c * sample_size(v.type) + voxels * c * sample_size(v.type) / 16 +
    blocks * (std::size_t(2) * 4 * v.components + 1) + (std::size_t(64) << 20);
}

bool Context::has_volume() const
{
  return this->P && this->P->array != nullptr;
}

const BlockMinMaxResult& Context::block_grid() const
{
  return this->P->grid;
}

void Context::set_memory_limit(std::size_t bytes)
{
  this->P->memoryLimit = bytes;
}

Status Context::release_volume()
{
  if (!this->initialized())
    return Status::success();
  VOXX_CUDA_CHECK(cudaSetDevice(this->P->device));
  return this->P->free_volume();
}

namespace
{
Status upload_full(Context::Impl& p, const VolumeDesc& v, UploadStats* stats, const UploadOptions& options);

// Block mean by `f` on every axis (NaNs ignored; a block of NaNs stays NaN), same type.
template <typename T>
void downsample_into(const VolumeDesc& v, int f, const int out[3], std::vector<unsigned char>& dst)
{
  const T* src = static_cast<const T*>(v.data);
  const int nc = v.components;
  dst.resize(std::size_t(out[0]) * out[1] * out[2] * nc * sizeof(T));
  T* o = reinterpret_cast<T*>(dst.data());
  const int threads = int(std::max(1u, std::min(16u, std::thread::hardware_concurrency())));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (int z = t; z < out[2]; z += threads)
        for (int y = 0; y < out[1]; ++y)
          for (int x = 0; x < out[0]; ++x)
            for (int c = 0; c < nc; ++c)
            {
              double sum = 0;
              long count = 0;
              for (int k = z * f; k < std::min(z * f + f, v.dims[2]); ++k)
                for (int j = y * f; j < std::min(y * f + f, v.dims[1]); ++j)
                  for (int i = x * f; i < std::min(x * f + f, v.dims[0]); ++i)
                  {
                    const double s = double(src[((std::size_t(k) * v.dims[1] + j) * v.dims[0] + i) * nc + c]);
                    if (s == s)
                    {
                      sum += s;
                      ++count;
                    }
                  }
              const double m = count ? sum / double(count) : std::numeric_limits<double>::quiet_NaN();
              o[((std::size_t(z) * out[1] + y) * out[0] + x) * nc + c] =
                std::is_floating_point<T>::value ? T(m) : T(std::lround(m));
            }
    });
  for (auto& th : pool)
    th.join();
}
} // namespace

int Context::downsample_factor() const
{
  return this->P ? this->P->factor : 1;
}

Status Context::upload_volume(const VolumeDesc& v, UploadStats* stats, const UploadOptions& options)
{
  if (stats)
    *stats = UploadStats();
  if (v.data && v.dims[0] >= 1 && v.dims[1] >= 1 && v.dims[2] >= 1 && v.components >= 1 && v.components <= 4 &&
    !this->initialized())
  {
    const Status s = this->initialize(0);
    if (!s.ok)
      return s;
  }
  Impl* p = this->P.get();
  Status s = upload_full(*p, v, stats, options);
  if (s.ok || !s.outOfMemory || !options.downsampleToFit)
    return s;
  // Too large: the smallest factor whose copy fits (the memory check comes before any allocation).
  const auto start = std::chrono::steady_clock::now();
  for (int f = 2; f <= 64; ++f)
  {
    VolumeDesc d = v;
    for (int a = 0; a < 3; ++a)
      d.dims[a] = (v.dims[a] + f - 1) / f;
    std::size_t freeBytes = 0, totalBytes = 0;
    VOXX_CUDA_CHECK(cudaMemGetInfo(&freeBytes, &totalBytes));
    if (p->memoryLimit > 0)
      freeBytes = std::min(freeBytes, p->memoryLimit);
    if (volume_bytes(d) > freeBytes)
      continue;
    std::vector<unsigned char> copy;
    switch (v.type)
    {
      case SampleType::UInt8:
        downsample_into<std::uint8_t>(v, f, d.dims, copy);
        break;
      case SampleType::UInt16:
        downsample_into<std::uint16_t>(v, f, d.dims, copy);
        break;
      case SampleType::Int16:
        downsample_into<std::int16_t>(v, f, d.dims, copy);
        break;
      case SampleType::Float32:
        downsample_into<float>(v, f, d.dims, copy);
        break;
    }
    d.data = copy.data();
    Status t = upload_full(*p, d, stats, options);
    if (t.ok)
    {
      p->factor = f;
      if (stats)
      {
        stats->downsample = f;
        stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
      return t;
    }
    if (!t.outOfMemory)
      return t;
  }
  return s;
}

namespace
{
// The gather texture of a one-component volume, from its linear copy (on the device), which it
// then replaces: the slices side by side, `across` to a row of tiles, in a 2D array made for
// gathers. Not made (success, the copy stays) when a slice or the tiles exceed the card's
// largest gather texture or there is no room for it beside `room` − 256 MiB; out of memory
// likewise (not sticky). Other failures come back after the partial texture is freed.
Status make_gather_texture(Context::Impl& p, const VolumeDesc& v, const cudaChannelFormatDesc& desc,
  const cudaDeviceProp& prop, std::size_t room)
{
  const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
  const int maxW = prop.maxTexture2DGather[0], maxH = prop.maxTexture2DGather[1];
  if (nx < 2 || ny < 2 || nz < 2 || nx > maxW || ny > maxH)
    return Status::success();
  const int across = std::min(nz, maxW / nx);
  const int down = (nz + across - 1) / across;
  if (static_cast<long long>(down) * ny > maxH)
    return Status::success();
  const std::size_t es = sample_size(v.type);
  const std::size_t W = std::size_t(across) * nx, H = std::size_t(down) * ny;
  const std::size_t bytes = W * H * es;
  if (bytes + (std::size_t(256) << 20) > room)
    return Status::success();
  auto undo = [&p](Status s) {
    p.free_gather(); // the failure being reported is the one that matters
    if (s.outOfMemory)
      return Status::success(); // the copy stays
    return s;
  };
  cudaError_t e = cudaMallocArray(&p.gatherArray, &desc, W, H, cudaArrayTextureGather);
  if (e != cudaSuccess)
  {
    p.gatherArray = nullptr;
    Status s = cuda_failure("cudaMallocArray (gather texture)", e, __FILE__, __LINE__);
    s.outOfMemory = s.outOfMemory || e == cudaErrorMemoryAllocation;
    return undo(s);
  }
  const std::size_t row = std::size_t(nx) * es, slice = row * std::size_t(ny);
  const unsigned char* src = static_cast<const unsigned char*>(p.voxels.ptr);
  for (int k = 0; k < nz && e == cudaSuccess; ++k)
  {
    e = cudaMemcpy2DToArrayAsync(p.gatherArray, std::size_t(k % across) * row, std::size_t(k / across) * ny,
      src + std::size_t(k) * slice, row, row, std::size_t(ny), cudaMemcpyDeviceToDevice, p.stream);
  }
  if (e != cudaSuccess)
    return undo(cuda_failure("cudaMemcpy2DToArrayAsync (gather texture)", e, __FILE__, __LINE__));
  // Per cell layer k (0 .. nz − 2): slice k's and k + 1's tile corners, + 1 (below 2^24: exact).
  std::vector<float4> origin(std::size_t(nz - 1));
  for (int k = 0; k + 1 < nz; ++k)
  {
    origin[std::size_t(k)] = make_float4(float((k % across) * nx + 1), float((k / across) * ny + 1),
      float(((k + 1) % across) * nx + 1), float(((k + 1) / across) * ny + 1));
  }
  {
    const Status r = p.reserve(p.gatherOrigin, origin.size() * sizeof(float4));
    if (!r.ok)
      return undo(r);
  }
  e = cudaMemcpyAsync(p.gatherOrigin.ptr, origin.data(), origin.size() * sizeof(float4), cudaMemcpyHostToDevice,
    p.stream);
  if (e == cudaSuccess)
    e = cudaStreamSynchronize(p.stream); // origin is freed on return; the copy is freed below
  if (e != cudaSuccess)
    return undo(cuda_failure("cudaMemcpyAsync (gather origins)", e, __FILE__, __LINE__));
  cudaResourceDesc res = {};
  res.resType = cudaResourceTypeArray;
  res.res.array.array = p.gatherArray;
  cudaTextureDesc td = {};
  td.addressMode[0] = td.addressMode[1] = cudaAddressModeClamp;
  td.normalizedCoords = 0;
  td.filterMode = cudaFilterModePoint;
  td.readMode = cudaReadModeElementType;
  e = cudaCreateTextureObject(&p.texGather, &res, &td, nullptr);
  if (e != cudaSuccess)
  {
    p.texGather = 0;
    return undo(cuda_failure("cudaCreateTextureObject (gather texture)", e, __FILE__, __LINE__));
  }
  if (v.type == SampleType::UInt8 || v.type == SampleType::UInt16)
  {
    // Filtering::Float's; without it Float renders as Exact.
    td.readMode = cudaReadModeNormalizedFloat;
    if (cudaCreateTextureObject(&p.texGatherNorm, &res, &td, nullptr) != cudaSuccess)
    {
      p.texGatherNorm = 0;
      cudaGetLastError(); // not sticky: clear it
    }
  }
  p.gatherBytes = bytes;
  Status freed;
  Context::Impl::free_into(p.voxels, freed);
  return freed;
}

Status upload_full(Context::Impl& p, const VolumeDesc& v, UploadStats* stats, const UploadOptions& options)
{
  const auto start = std::chrono::steady_clock::now();
  if (!v.data)
    return Status::failure("voxx::cuda::upload_volume: no volume data");
  if (v.dims[0] < 1 || v.dims[1] < 1 || v.dims[2] < 1)
    return Status::failure("voxx::cuda::upload_volume: dimensions must be at least 1, got " +
      std::to_string(v.dims[0]) + "x" + std::to_string(v.dims[1]) + "x" + std::to_string(v.dims[2]));
  if (v.components < 1 || v.components > 4)
    return Status::failure("voxx::cuda::upload_volume: 1 to 4 components supported, got " + std::to_string(v.components));
  if (sample_size(v.type) == 0)
    return Status::failure("voxx::cuda::upload_volume: unknown sample type");
  if (p.device < 0)
    return Status::failure("voxx::cuda::upload_volume: the context has no device");
  VOXX_CUDA_CHECK(cudaSetDevice(p.device));
  {
    const Status s = p.free_volume();
    if (!s.ok)
      return s;
  }
  cudaDeviceProp prop;
  VOXX_CUDA_CHECK(cudaGetDeviceProperties(&prop, p.device));
  for (int a = 0; a < 3; ++a)
  {
    if (v.dims[a] > prop.maxTexture3D[a])
    {
      return Status::out_of_memory("voxx::cuda::upload_volume: " + std::to_string(v.dims[0]) + "x" +
        std::to_string(v.dims[1]) + "x" + std::to_string(v.dims[2]) + " exceeds the largest 3D texture of " +
        prop.name + " (" + std::to_string(prop.maxTexture3D[0]) + "x" + std::to_string(prop.maxTexture3D[1]) + "x" +
        std::to_string(prop.maxTexture3D[2]) + ")");
    }
  }
  std::size_t freeBytes = 0, totalBytes = 0;
  VOXX_CUDA_CHECK(cudaMemGetInfo(&freeBytes, &totalBytes));
  if (p.memoryLimit > 0)
    freeBytes = std::min(freeBytes, p.memoryLimit);
  const std::size_t needed = Context::volume_bytes(v);
  if (needed > freeBytes)
  {
    return Status::out_of_memory("voxx::cuda::upload_volume: the " + std::to_string(v.dims[0]) + "x" +
      std::to_string(v.dims[1]) + "x" + std::to_string(v.dims[2]) + " " + sample_type_name(v.type) + " volume (" +
      std::to_string(v.components) + " components) needs " + mib(needed) + " of device memory; " + prop.name +
      " has " + mib(freeBytes) + " free" + (p.memoryLimit > 0 ? " (limit set)" : "") +
      ". Downsample the volume or render it on the CPU.");
  }

  const int C = v.components == 3 ? 4 : v.components;
  const std::size_t es = sample_size(v.type);
  const cudaChannelFormatDesc desc = channel_desc(v.type, C);
  const cudaExtent extent = make_cudaExtent(std::size_t(v.dims[0]), std::size_t(v.dims[1]), std::size_t(v.dims[2]));
  {
    const cudaError_t e = cudaMalloc3DArray(&p.array, &desc, extent);
    if (e != cudaSuccess)
    {
      p.array = nullptr;
      Status s = cuda_failure("cudaMalloc3DArray", e, __FILE__, __LINE__);
      s.outOfMemory = s.outOfMemory || e == cudaErrorMemoryAllocation;
      return s;
    }
  }
  const std::size_t rowBytes = std::size_t(v.dims[0]) * C * es;
  const std::size_t layer = std::size_t(v.dims[0]) * v.dims[1];
  const std::size_t copyBytes = layer * v.dims[2] * C * es;
  // The linear copy that exact interpolation reads with plain loads, when the card has room for
  // it beside the array and 256 MiB to spare (never under a memory limit: the UploadOptions tests
  // and the downsampled fallback) and every axis has two voxels or more (the x neighbour is then
  // always the next element). Without it exact interpolation takes eight point fetches.
  if (p.memoryLimit == 0 && v.dims[0] > 1 && v.dims[1] > 1 && v.dims[2] > 1 &&
    freeBytes >= needed + copyBytes + (std::size_t(256) << 20))
  {
    const Status a = p.reserve(p.voxels, copyBytes);
    if (!a.ok && !a.outOfMemory)
    {
      p.free_volume();
      return a;
    }
    // Out of memory: not sticky (cuda_failure cleared it); go on without the copy.
  }
  // Layers z0 .. z0 + nz − 1 (C components each) from host memory into the copy, or straight
  // into the array when there is none.
  auto copy_layers = [&](const void* src, int z0, int nz) -> cudaError_t {
    if (p.voxels.ptr)
      return cudaMemcpyAsync(static_cast<unsigned char*>(p.voxels.ptr) + std::size_t(z0) * layer * C * es, src,
        layer * std::size_t(nz) * C * es, cudaMemcpyHostToDevice, p.stream);
    cudaMemcpy3DParms cp = {};
    cp.srcPtr = make_cudaPitchedPtr(const_cast<void*>(src), rowBytes, std::size_t(v.dims[0]), std::size_t(v.dims[1]));
    cp.dstArray = p.array;
    cp.dstPos = make_cudaPos(0, 0, std::size_t(z0));
    cp.extent = make_cudaExtent(std::size_t(v.dims[0]), std::size_t(v.dims[1]), std::size_t(nz));
    cp.kind = cudaMemcpyHostToDevice;
    return cudaMemcpy3DAsync(&cp, p.stream);
  };
  if (C == v.components)
  {
    const cudaError_t e = copy_layers(v.data, 0, v.dims[2]);
    if (e != cudaSuccess)
    {
      Status s = cuda_failure(p.voxels.ptr ? "cudaMemcpyAsync (linear copy)" : "cudaMemcpy3DAsync", e, __FILE__, __LINE__);
      p.free_volume();
      return s;
    }
  }
  else
  {
    // Three components: padded to four, a slab of layers at a time.
    const int slab = int(std::max<std::size_t>(1, (std::size_t(16) << 20) / std::max<std::size_t>(1, layer * C * es)));
    std::vector<unsigned char> staging(layer * std::size_t(std::min(slab, v.dims[2])) * C * es, 0);
    for (int z0 = 0; z0 < v.dims[2]; z0 += slab)
    {
      const int nz = std::min(slab, v.dims[2] - z0);
      const unsigned char* src = static_cast<const unsigned char*>(v.data) + std::size_t(z0) * layer * 3 * es;
      for (std::size_t i = 0; i < layer * std::size_t(nz); ++i)
        std::memcpy(&staging[i * 4 * es], src + i * 3 * es, 3 * es);
      cudaError_t e = copy_layers(staging.data(), z0, nz);
      if (e == cudaSuccess)
        e = cudaStreamSynchronize(p.stream); // the staging buffer is reused
      if (e != cudaSuccess)
      {
        Status s = cuda_failure(p.voxels.ptr ? "cudaMemcpyAsync (linear copy)" : "cudaMemcpy3DAsync", e, __FILE__, __LINE__);
        p.free_volume();
        return s;
      }
    }
  }
  if (p.voxels.ptr)
  {
    // The array from the copy, on the device.
    cudaMemcpy3DParms cp = {};
    cp.srcPtr = make_cudaPitchedPtr(p.voxels.ptr, rowBytes, std::size_t(v.dims[0]), std::size_t(v.dims[1]));
    cp.dstArray = p.array;
    cp.extent = extent;
    cp.kind = cudaMemcpyDeviceToDevice;
    const cudaError_t e = cudaMemcpy3DAsync(&cp, p.stream);
    if (e != cudaSuccess)
    {
      Status s = cuda_failure("cudaMemcpy3DAsync (array from the linear copy)", e, __FILE__, __LINE__);
      p.free_volume();
      return s;
    }
    if (C == 1 && options.exactGather)
    {
      const Status g = make_gather_texture(p, v, desc, prop, freeBytes - std::min(freeBytes, needed + copyBytes));
      if (!g.ok)
      {
        p.free_volume();
        return g;
      }
    }
  }
  cudaResourceDesc res = {};
  res.resType = cudaResourceTypeArray;
  res.res.array.array = p.array;
  cudaTextureDesc td = {};
  for (int a = 0; a < 3; ++a)
    td.addressMode[a] = cudaAddressModeClamp;
  td.normalizedCoords = 0;
  td.filterMode = cudaFilterModeLinear;
  td.readMode = v.type == SampleType::Float32 ? cudaReadModeElementType : cudaReadModeNormalizedFloat;
  cudaError_t e = cudaCreateTextureObject(&p.texLinear, &res, &td, nullptr);
  if (e == cudaSuccess)
  {
    td.filterMode = cudaFilterModePoint;
    td.readMode = cudaReadModeElementType;
    e = cudaCreateTextureObject(&p.texPoint, &res, &td, nullptr);
  }
  if (e != cudaSuccess)
  {
    Status s = cuda_failure("cudaCreateTextureObject", e, __FILE__, __LINE__);
    p.free_volume();
    return s;
  }
  p.dims[0] = v.dims[0];
  p.dims[1] = v.dims[1];
  p.dims[2] = v.dims[2];
  p.components = v.components;
  p.texComponents = C;
  p.type = v.type;
  switch (v.type)
  {
    case SampleType::UInt8:
      p.valueScale = 255.f;
      break;
    case SampleType::UInt16:
      p.valueScale = 65535.f;
      break;
    case SampleType::Int16:
      p.valueScale = 32767.f;
      break;
    default:
      p.valueScale = 1.f;
      break;
  }

  // The block grid: min/max per block and component (the CPU core's BlockMinMaxGrid layout).
  const int bs = DefaultBlockSize;
  int bdims[3];
  for (int a = 0; a < 3; ++a)
    bdims[a] = (v.dims[a] + bs - 1) / bs;
  const std::size_t blocks = std::size_t(bdims[0]) * bdims[1] * bdims[2];
  const std::size_t gridBytes = blocks * v.components * sizeof(float);
  Status s = p.reserve(p.mins, gridBytes);
  if (s.ok)
    s = p.reserve(p.gridMax, gridBytes);
  if (!s.ok)
  {
    p.free_volume();
    return s;
  }
  DevParams gp = {};
  gp.nx = v.dims[0];
  gp.ny = v.dims[1];
  gp.nz = v.dims[2];
  gp.texPoint = p.texPoint;
  gp.type = int(v.type);
  const unsigned int bricks = unsigned(blocks);
  float* dMin = static_cast<float*>(p.mins.ptr);
  float* dMax = static_cast<float*>(p.gridMax.ptr);
  switch (C)
  {
    case 1:
      grid_kernel<1><<<bricks, 128, 0, p.stream>>>(gp, bs, bdims[0], bdims[1], v.components, dMin, dMax);
      break;
    case 2:
      grid_kernel<2><<<bricks, 128, 0, p.stream>>>(gp, bs, bdims[0], bdims[1], v.components, dMin, dMax);
      break;
    default:
      grid_kernel<4><<<bricks, 128, 0, p.stream>>>(gp, bs, bdims[0], bdims[1], v.components, dMin, dMax);
      break;
  }
  e = cudaGetLastError();
  BlockMinMaxResult& grid = p.grid;
  grid.blockSize = bs;
  grid.components = v.components;
  for (int a = 0; a < 3; ++a)
    grid.blockDims[a] = bdims[a];
  grid.min.resize(blocks * v.components);
  grid.max.resize(blocks * v.components);
  if (e == cudaSuccess)
    e = cudaMemcpyAsync(grid.min.data(), dMin, gridBytes, cudaMemcpyDeviceToHost, p.stream);
  if (e == cudaSuccess)
    e = cudaMemcpyAsync(grid.max.data(), dMax, gridBytes, cudaMemcpyDeviceToHost, p.stream);
  if (e == cudaSuccess)
    e = cudaStreamSynchronize(p.stream);
  if (e != cudaSuccess)
  {
    Status f = cuda_failure("block grid (grid_kernel, cudaMemcpyAsync)", e, __FILE__, __LINE__);
    p.free_volume();
    return f;
  }
  // Macro blocks (4³ blocks): their maxima, for the maximum's skipping (NaN stays NaN: never skipped).
  for (int a = 0; a < 3; ++a)
    p.macroDims[a] = (bdims[a] + 3) / 4;
  const std::size_t macros = std::size_t(p.macroDims[0]) * p.macroDims[1] * p.macroDims[2];
  p.macroMaxHost.assign(macros * v.components, -std::numeric_limits<float>::infinity());
  for (int bz = 0; bz < bdims[2]; ++bz)
    for (int by = 0; by < bdims[1]; ++by)
      for (int bx = 0; bx < bdims[0]; ++bx)
        for (int c = 0; c < v.components; ++c)
        {
          const float m = grid.max[((std::size_t(bz) * bdims[1] + by) * bdims[0] + bx) * v.components + c];
          float& mm = p.macroMaxHost[((std::size_t(bz >> 2) * p.macroDims[1] + (by >> 2)) * p.macroDims[0] + (bx >> 2)) *
              v.components + c];
          mm = (m != m || mm != mm) ? std::numeric_limits<float>::quiet_NaN() : std::max(mm, m);
        }
  s = p.reserve(p.macroMax, p.macroMaxHost.size() * sizeof(float));
  if (!s.ok)
  {
    p.free_volume();
    return s;
  }
  e = cudaMemcpyAsync(p.macroMax.ptr, p.macroMaxHost.data(), p.macroMaxHost.size() * sizeof(float),
    cudaMemcpyHostToDevice, p.stream);
  if (e == cudaSuccess)
    e = cudaStreamSynchronize(p.stream);
  if (e != cudaSuccess)
  {
    Status f = cuda_failure("cudaMemcpyAsync (macro maxima)", e, __FILE__, __LINE__);
    p.free_volume();
    return f;
  }
  p.tfValid = false;
  if (stats)
  {
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    stats->bytes = copyBytes + (p.voxels.ptr ? copyBytes : 0) + p.gatherBytes;
    stats->blocks = blocks;
    stats->linearCopy = p.voxels.ptr != nullptr;
    stats->gather = p.texGather != 0;
  }
  return Status::success();
}
} // namespace

// ---- Context: ray casting --------------------------------------------------------------------------

namespace
{
Status check_params(const RayCastParams& P, int components)
{
  if (P.width <= 0 || P.height <= 0)
    return Status::failure("voxx::cuda::ray_cast: empty image");
  if (!(P.sampleDistance > 0) || !std::isfinite(P.sampleDistance))
    return Status::failure("voxx::cuda::ray_cast: the sample distance must be a positive finite number");
  if (P.channels.empty() || P.channels.size() > 4)
    return Status::failure("voxx::cuda::ray_cast: 1 to 4 channels are needed");
  if (P.clipPlanes.size() > std::size_t(MaxClipPlanes))
    return Status::failure("voxx::cuda::ray_cast: at most " + std::to_string(MaxClipPlanes) + " clipping planes");
  for (const ChannelTransfer& ch : P.channels)
  {
    if (ch.component < 0 || ch.component >= components)
      return Status::failure("voxx::cuda::ray_cast: channel component " + std::to_string(ch.component) +
        " outside the volume's components");
    const std::size_t n = ch.opacity.size();
    if (n < 1 || ch.rgb.size() != 3 * n || !(ch.rangeMax >= ch.rangeMin))
      return Status::failure("voxx::cuda::ray_cast: a transfer table needs N opacities, 3N colours and rangeMin <= rangeMax");
    if (n > MaxTableEntries) // the kernel's table index (floor_small) is exact below 2^23
      return Status::failure("voxx::cuda::ray_cast: a transfer table of " + std::to_string(n) +
        " entries; the GPU path takes at most " + std::to_string(MaxTableEntries));
  }
  return Status::success();
}
} // namespace

// Shared by ray_cast and ray_cast_rgba8: renders into the device buffers outF and/or out8.
static Status render(Context::Impl& p, const RayCastParams& P, bool wantFloat, bool want8, RayCastStats* stats,
  bool& emptyImage)
{
  emptyImage = false;
  if (!p.array)
    return Status::failure("voxx::cuda::ray_cast: no volume uploaded (call upload_volume first)");
  {
    const Status s = check_params(P, p.components);
    if (!s.ok)
      return s;
  }
  p.tuningFrame = false; // set below for a frame the skipping tuner times
  VOXX_CUDA_CHECK(cudaSetDevice(p.device));
  std::vector<const ChannelTransfer*> active;
  for (const ChannelTransfer& ch : P.channels)
    if (ch.weight > 0)
      active.push_back(&ch);
  const std::size_t pixels = std::size_t(P.width) * P.height;
  if (active.empty())
  {
    emptyImage = true; // every weight 0: a defined, empty image
    return Status::success();
  }
  const int nch = int(active.size());

  DevParams d = {};
  d.W = P.width;
  d.H = P.height;
  for (int a = 0; a < 3; ++a)
  {
    d.near0[a] = P.near0[a];
    d.nearDx[a] = P.nearDx[a];
    d.nearDy[a] = P.nearDy[a];
    d.far0[a] = P.far0[a];
    d.farDx[a] = P.farDx[a];
    d.farDy[a] = P.farDy[a];
  }
  for (int i = 0; i < 9; ++i)
    d.M[i] = P.indexToWorld[i];
  // A downsampled volume: original index p = f p' + (f − 1) / 2, so the parameters (given in the
  // original index space) map to the copy's p' = (p − h) / f; world lengths stay the same.
  const double f = double(p.factor), hf = (f - 1) / 2;
  if (p.factor > 1)
  {
    for (int a = 0; a < 3; ++a)
    {
      d.near0[a] = (d.near0[a] - hf) / f;
      d.far0[a] = (d.far0[a] - hf) / f;
      d.nearDx[a] /= f;
      d.nearDy[a] /= f;
      d.farDx[a] /= f;
      d.farDy[a] /= f;
    }
    for (int i = 0; i < 9; ++i)
      d.M[i] *= f;
  }
  d.sampleDistance = P.sampleDistance;
  d.nx = p.dims[0];
  d.ny = p.dims[1];
  d.nz = p.dims[2];
  d.eps = 1e-9 * std::max({ d.nx, d.ny, d.nz });
  d.hi[0] = d.nx - 1 + d.eps;
  d.hi[1] = d.ny - 1 + d.eps;
  d.hi[2] = d.nz - 1 + d.eps;
  d.nclip = int(P.clipPlanes.size());
  for (int i = 0; i < d.nclip; ++i)
    for (int c = 0; c < 4; ++c)
      d.clip[i][c] = P.clipPlanes[std::size_t(i)][std::size_t(c)];
  if (p.factor > 1)
    for (int i = 0; i < d.nclip; ++i)
    {
      d.clip[i][3] += hf * (d.clip[i][0] + d.clip[i][1] + d.clip[i][2]);
      for (int c = 0; c < 3; ++c)
        d.clip[i][c] *= f;
    }
  d.xmax = float(d.nx - 1);
  d.ymax = float(d.ny - 1);
  d.zmax = float(d.nz - 1);
  d.imax = std::max(d.nx - 2, 0);
  d.jmax = std::max(d.ny - 2, 0);
  d.kmax = std::max(d.nz - 2, 0);
  d.texLinear = p.texLinear;
  d.texPoint = p.texPoint;
  d.fimax = float(d.imax);
  d.fjmax = float(d.jmax);
  d.fkmax = float(d.kmax);
  d.voxels = p.voxels.ptr;
  d.texGather = p.texGather;
  d.texGatherNorm = p.texGatherNorm;
  d.xBelow = std::nextafter(d.xmax, 0.f);
  d.yBelow = std::nextafter(d.ymax, 0.f);
  d.zBelow = std::nextafter(d.zmax, 0.f);
  d.gatherOrigin = static_cast<const float4*>(p.gatherOrigin.ptr);
  d.slice = d.nx * d.ny;
  d.type = int(p.type);
  d.valueScale = p.valueScale;
  d.nch = nch;
  d.tStop = float(1.0 - P.earlyTerminationOpacity);
  d.cropping = P.cropping ? 1 : 0;
  for (int i = 0; i < 6; ++i)
    d.crop[i] = (P.croppingPlanes[i] - hf) / f;
  d.cropFlags = P.croppingRegionFlags;
  // The mean over a range, with the CPU core's float bounds (Rendering/Core/AverageRange.h).
  const bool ranged = P.blend == BlendMode::Average && restricts_average(P.averageRange[0], P.averageRange[1]);
  if (ranged)
  {
    d.avgRange = 1;
    float_average_bounds(P.averageRange[0], P.averageRange[1], d.avgLo, d.avgHi);
  }

  // Tables and skipping structures: rebuilt only when what they depend on changes.
  Hash h;
  h.add(int(P.blend));
  h.add(P.sampleDistance);
  h.add(P.emptySpaceSkipping);
  h.add(ranged);
  if (ranged)
  {
    h.add(P.averageRange[0]);
    h.add(P.averageRange[1]);
  }
  for (const ChannelTransfer* ch : active)
  {
    h.add(ch->component);
    h.add(ch->rangeMin);
    h.add(ch->rangeMax);
    h.add(ch->opacityUnitDistance);
    h.add(ch->weight);
    h.add(ch->opacity.size());
    h.add(ch->opacity.data(), ch->opacity.size() * sizeof(float));
    h.add(ch->rgb.data(), ch->rgb.size() * sizeof(float));
  }
  int lutOffset[4] = { 0, 0, 0, 0 };
  {
    int off = 0;
    for (int c = 0; c < nch; ++c)
    {
      lutOffset[c] = off;
      off += int(active[std::size_t(c)]->opacity.size());
    }
  }
  if (!p.tfValid || p.tfKey != h.h)
  {
    p.tfValid = false;
    std::vector<float> lut;
    for (int c = 0; c < nch; ++c)
    {
      const ChannelTransfer& ch = *active[std::size_t(c)];
      const std::size_t n = ch.opacity.size();
      const double unit = ch.opacityUnitDistance > 0 ? ch.opacityUnitDistance : 1.0;
      for (std::size_t i = 0; i < n; ++i)
      {
        const double a = std::min(std::max(double(ch.opacity[i]), 0.0), 1.0);
        const float corrected = P.blend == BlendMode::Composite ? float(1.0 - std::pow(1.0 - a, P.sampleDistance / unit))
                                                                : float(a);
        const float op = corrected * float(ch.weight);
        if (nch == 1 && op > 1)
        {
          // One channel: the normalisation of an opacity above 1 baked in (as the CPU fast kernel).
          lut.insert(lut.end(), { 1.f, ch.rgb[3 * i], ch.rgb[3 * i + 1], ch.rgb[3 * i + 2] });
        }
        else
        {
          lut.insert(lut.end(), { op, float(double(op) * ch.rgb[3 * i]), float(double(op) * ch.rgb[3 * i + 1]),
                                  float(double(op) * ch.rgb[3 * i + 2]) });
        }
      }
    }
    Status s = p.reserve(p.lut, lut.size() * sizeof(float));
    if (!s.ok)
      return s;
    VOXX_CUDA_CHECK(cudaMemcpyAsync(p.lut.ptr, lut.data(), lut.size() * sizeof(float), cudaMemcpyHostToDevice, p.stream));

    // Skipping (RayCaster.cxx): composite, blocks invisible under the transfer functions (their
    // ranges widened by a hair); maximum, blocks whose values all lie below each channel's lowest
    // visible value.
    p.skipMode = 0;
    const BlockMinMaxResult& grid = p.grid;
    const std::size_t nb = grid.block_count();
    if (P.emptySpaceSkipping && nb > 0 && (P.blend != BlendMode::Average || ranged))
    {
      std::vector<std::uint8_t> empty(nb, 0);
      const int gc = grid.components;
      if (ranged)
      {
        // The mean over a range: blocks where no channel has a value in the range add nothing
        // (a block's samples lie within its minimum and maximum; the range is widened by a hair
        // against rounding). All-NaN blocks add nothing either.
        const double lo = P.averageRange[0], hi = P.averageRange[1];
        const double margin = 1e-5 *
          std::max({ std::isfinite(lo) ? std::abs(lo) : 0.0, std::isfinite(hi) ? std::abs(hi) : 0.0, 1.0 });
        bool anyEmpty = false;
        for (std::size_t b = 0; b < nb; ++b)
        {
          bool needed = false;
          for (int c = 0; c < nch && !needed; ++c)
          {
            const int comp = active[std::size_t(c)]->component;
            const double mn = grid.min[b * gc + comp], mx = grid.max[b * gc + comp];
            needed = mn <= mx && mx >= lo - margin && mn <= hi + margin; // NaN: not needed
          }
          empty[b] = needed ? 0 : 1;
          anyEmpty = anyEmpty || !needed;
        }
        p.skipMode = anyEmpty ? 1 : 0;
      }
      else if (P.blend == BlendMode::Composite)
      {
        auto ranges = visible_ranges(active, p.components);
        double tableStep = std::numeric_limits<double>::infinity();
        for (const ChannelTransfer* ch : active)
          if (ch->opacity.size() > 1 && ch->rangeMax > ch->rangeMin)
            tableStep = std::min(tableStep, table_step(*ch));
        if (!std::isfinite(tableStep))
          tableStep = 0;
        for (auto& list : ranges)
          for (Interval& iv : list)
          {
            const double mag = std::max({ std::isfinite(iv.low) ? std::abs(iv.low) : 0.0,
              std::isfinite(iv.high) ? std::abs(iv.high) : 0.0, 1.0 });
            const double margin = 1e-3 * tableStep + 1e-5 * mag;
            iv.low -= margin;
            iv.high += margin;
          }
        bool anyEmpty = false;
        for (std::size_t b = 0; b < nb; ++b)
        {
          bool visible = false;
          for (int c = 0; c < gc && !visible; ++c)
          {
            const double mn = grid.min[b * gc + c], mx = grid.max[b * gc + c];
            if (!(mn <= mx))
              continue; // all NaN: nothing there
            for (const Interval& iv : ranges[std::size_t(c)])
              if (mx >= iv.low && mn <= iv.high)
              {
                visible = true;
                break;
              }
          }
          empty[b] = visible ? 0 : 1;
          anyEmpty = anyEmpty || !visible;
        }
        p.skipMode = anyEmpty ? 1 : 0; // dense: nothing to skip, no test per block
      }
      else
      {
        double floors[4];
        for (int c = 0; c < nch; ++c)
        {
          const ChannelTransfer& t = *active[std::size_t(c)];
          const auto vr = visible_ranges({ &t }, p.components);
          const auto& list = vr[std::size_t(t.component)];
          double floor = -std::numeric_limits<double>::infinity();
          if (list.empty())
            floor = std::numeric_limits<double>::infinity();
          else if (std::isfinite(list.front().low))
          {
            const double low = list.front().low;
            floor = low - (1e-3 * table_step(t) + 1e-5 * std::max(std::abs(low), 1.0));
          }
          floors[c] = floor;
        }
        for (std::size_t b = 0; b < nb; ++b)
        {
          bool below = true;
          for (int c = 0; c < nch && below; ++c)
            below = double(grid.max[b * gc + active[std::size_t(c)]->component]) < floors[c]; // NaN: not below
          empty[b] = below ? 1 : 0;
        }
        p.skipMode = 2;
      }
      if (p.skipMode)
      {
        const std::vector<std::uint8_t> dist =
          chessboard_distance(empty, grid.blockDims[0], grid.blockDims[1], grid.blockDims[2], 16);
        s = p.reserve(p.dist, dist.size());
        if (!s.ok)
          return s;
        VOXX_CUDA_CHECK(cudaMemcpyAsync(p.dist.ptr, dist.data(), dist.size(), cudaMemcpyHostToDevice, p.stream));
      }
    }
    // The uploads above read host vectors that go out of scope here.
    VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream));
    p.tfKey = h.h;
    p.tfValid = true;
  }
  d.lut = static_cast<const float4*>(p.lut.ptr);
  for (int c = 0; c < nch; ++c)
  {
    const ChannelTransfer& ch = *active[std::size_t(c)];
    const int n = int(ch.opacity.size());
    const double scale = ch.rangeMax > ch.rangeMin ? double(n - 1) / (ch.rangeMax - ch.rangeMin) : 0.0;
    d.ch[c].comp = ch.component;
    d.ch[c].lo = float(ch.rangeMin);
    d.ch[c].scale = float(scale);
    d.ch[c].last = float(n - 1);
    d.ch[c].nScale = float(double(p.valueScale) * scale);
    d.ch[c].nOffset = float(0.5 - ch.rangeMin * scale);
    d.ch[c].dlo = ch.rangeMin;
    d.ch[c].dscale = scale;
    d.ch[c].lut = lutOffset[c];
  }
  d.skip = p.skipMode;
  if (d.skip == 2 && P.maximumSkipTuning)
  {
    Hash tk;
    tk.add(h.h);
    tk.add(P.width);
    tk.add(P.height);
    tk.add(int(P.interpolation));
    tk.add(int(P.filtering));
    p.tuningFrame = true;
    if (!p.skipTuner.choose(tk.h))
    {
      d.skip = 0;
    }
  }
  if (stats)
  {
    stats->blockGridUsed = d.skip != 0;
  }
  if (d.skip)
  {
    d.shift = 3; // DefaultBlockSize = 8
    d.bdx = p.grid.blockDims[0];
    d.bdy = p.grid.blockDims[1];
    d.mdx = p.macroDims[0];
    d.mdy = p.macroDims[1];
    d.gridComps = p.grid.components;
    d.dist = static_cast<const unsigned char*>(p.dist.ptr);
    d.blockMax = static_cast<const float*>(p.gridMax.ptr);
    d.macroMax = static_cast<const float*>(p.macroMax.ptr);
    const double maxDim = double(std::max({ d.nx, d.ny, d.nz }));
    const double diag = std::sqrt(double(d.nx) * d.nx + double(d.ny) * d.ny + double(d.nz) * d.nz);
    d.faceSlack = 10.0 * 6.0 * (maxDim + diag + 2.0) * std::ldexp(1.0, -24) + 1e-9;
  }
  if (P.tLimit)
  {
    Status s = p.reserve(p.tLimit, pixels * sizeof(float));
    if (!s.ok)
      return s;
    VOXX_CUDA_CHECK(cudaMemcpyAsync(p.tLimit.ptr, P.tLimit, pixels * sizeof(float), cudaMemcpyHostToDevice, p.stream));
    d.tLimit = static_cast<const float*>(p.tLimit.ptr);
  }
  if (wantFloat)
  {
    Status s = p.reserve(p.outF, pixels * sizeof(float4));
    if (!s.ok)
      return s;
    d.outF = static_cast<float4*>(p.outF.ptr);
  }
  if (want8)
  {
    Status s = p.reserve(p.out8, pixels * sizeof(uchar4));
    if (!s.ok)
      return s;
    d.out8 = static_cast<uchar4*>(p.out8.ptr);
  }
  const bool count = stats && stats->countSamples;
  if (count)
  {
    Status s = p.reserve(p.counters, 4 * sizeof(unsigned long long));
    if (!s.ok)
      return s;
    VOXX_CUDA_CHECK(cudaMemsetAsync(p.counters.ptr, 0, 4 * sizeof(unsigned long long), p.stream));
    d.counters = static_cast<unsigned long long*>(p.counters.ptr);
  }
  const int interp = P.interpolation == Interpolation::Nearest
    ? 0
    : (P.filtering == Filtering::Hardware ? 1 : (P.filtering == Filtering::Float ? 4 : 2));
  const dim3 block(BlockX, BlockY);
  const dim3 grid((P.width + BlockX - 1) / BlockX, (P.height + BlockY - 1) / BlockY);
  VOXX_CUDA_CHECK(cudaEventRecord(p.evStart, p.stream));
  switch (p.texComponents)
  {
    case 1:
      VOXX_CUDA_CHECK((launch_comps<1>(d, int(P.blend), interp, grid, block, p.stream)));
      break;
    case 2:
      VOXX_CUDA_CHECK((launch_comps<2>(d, int(P.blend), interp, grid, block, p.stream)));
      break;
    default:
      VOXX_CUDA_CHECK((launch_comps<4>(d, int(P.blend), interp, grid, block, p.stream)));
      break;
  }
  VOXX_CUDA_CHECK(cudaEventRecord(p.evStop, p.stream));
  if (stats)
  {
    unsigned long long c[4] = { 0, 0, 0, 0 };
    if (count)
      VOXX_CUDA_CHECK(cudaMemcpyAsync(c, p.counters.ptr, sizeof(c), cudaMemcpyDeviceToHost, p.stream));
    VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream)); // kernel faults surface here
    float ms = 0;
    VOXX_CUDA_CHECK(cudaEventElapsedTime(&ms, p.evStart, p.evStop));
    stats->rays = c[0];
    stats->samples = c[1];
    stats->samplesSkipped = c[2];
    stats->raysTerminatedEarly = c[3];
    stats->kernelMilliseconds = ms;
  }
  return Status::success();
}

// After the frame's read-back has synchronised: the kernel time for the skipping tuner.
static Status finish_tuning(Context::Impl& p)
{
  if (p.tuningFrame)
  {
    p.tuningFrame = false;
    float ms = 0;
    VOXX_CUDA_CHECK(cudaEventElapsedTime(&ms, p.evStart, p.evStop));
    p.skipTuner.record(ms);
  }
  return Status::success();
}

// A frame's statistics back to zero, keeping their one input (countSamples).
static void clear_stats(RayCastStats* stats)
{
  if (!stats)
    return;
  const bool count = stats->countSamples;
  *stats = RayCastStats();
  stats->countSamples = count;
}

Status Context::ray_cast(const RayCastParams& params, float* rgba, RayCastStats* stats)
{
  clear_stats(stats);
  if (!rgba)
    return Status::failure("voxx::cuda::ray_cast: no output image");
  if (!this->initialized())
    return Status::failure("voxx::cuda::ray_cast: no volume uploaded (call upload_volume first)");
  Impl& p = *this->P;
  bool empty = false;
  const Status s = render(p, params, true, false, stats, empty);
  if (params.width > 0 && params.height > 0 && (!s.ok || empty))
    std::fill(rgba, rgba + std::size_t(params.width) * params.height * 4, 0.f);
  if (!s.ok || empty)
    return s;
  const std::size_t bytes = std::size_t(params.width) * params.height * 4 * sizeof(float);
  VOXX_CUDA_CHECK(cudaMemcpyAsync(rgba, p.outF.ptr, bytes, cudaMemcpyDeviceToHost, p.stream));
  VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream));
  return finish_tuning(p);
}

Status Context::ray_cast_rgba8(const RayCastParams& params, const unsigned char** rgba8, RayCastStats* stats)
{
  clear_stats(stats);
  if (!rgba8)
    return Status::failure("voxx::cuda::ray_cast_rgba8: no output pointer");
  *rgba8 = nullptr;
  if (!this->initialized())
    return Status::failure("voxx::cuda::ray_cast: no volume uploaded (call upload_volume first)");
  Impl& p = *this->P;
  bool empty = false;
  Status s = render(p, params, false, true, stats, empty);
  if (!s.ok)
    return s;
  const std::size_t bytes = std::size_t(params.width) * params.height * 4;
  if (p.pinnedCapacity < bytes)
  {
    VOXX_CUDA_CHECK(cudaSetDevice(p.device));
    if (p.pinned)
    {
      VOXX_CUDA_CHECK(cudaFreeHost(p.pinned));
      p.pinned = nullptr;
      p.pinnedCapacity = 0;
    }
    VOXX_CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&p.pinned), bytes));
    p.pinnedCapacity = bytes;
  }
  if (empty)
    std::memset(p.pinned, 0, bytes);
  else
  {
    VOXX_CUDA_CHECK(cudaMemcpyAsync(p.pinned, p.out8.ptr, bytes, cudaMemcpyDeviceToHost, p.stream));
    VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream));
  }
  *rgba8 = p.pinned;
  return finish_tuning(p);
}

} // namespace cuda
} // namespace voxx
