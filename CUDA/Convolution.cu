// Context::convolve: the GPU twin of voxx::convolve's linear paths (see VoxxCuda.h). Every value
// is computed with the CPU core's operations in the CPU core's order (Filters/Core/Convolution/
// Convolution.cxx), this file being compiled without fused multiply-add (--fmad=false), so the
// results are the CPU's to the bit:
// - separable: the x pass of one row (convolve_line: symmetric kernels pair their taps), the y
//   pass summing the x-filtered rows in tap order (rows outside under the Zero policy skipped),
//   the z pass summing the xy-filtered slices in tap order (slices outside skipped), then the
//   post-operation (sharpen) and the rounding (ConvolutionArithmetic.h). One kernel does all
//   three: a block owns a TX × TY tile of output columns and a run of output slices, keeps the
//   2 rz + 1 latest xy-filtered slices in a ring in shared memory and marches along z, so the
//   input is read about once and the output written once.
// - general (Laplacian, Sobel, non-separable custom): one thread per output voxel sums its
//   kernel rows in the CPU's order (z, y, then the kernel's taps along x; zero weights skipped),
//   then the Sobel magnitude.
#include "Internal.cuh"

#include "Convolution/ConvolutionArithmetic.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

namespace voxx
{
namespace cuda
{
namespace
{

using detail::cuda_failure;

template <class T>
struct AccOf
{
  using type = float; // 8- and 16-bit samples (as the CPU core)
};
template <>
struct AccOf<float>
{
  using type = double;
};

template <class Out, class Acc>
__device__ inline Out store_value(Acc v)
{
  if constexpr (std::is_same<Out, float>::value)
  {
    return static_cast<float>(v);
  }
  else
  {
    return conv::round_to_integer<Out>(v);
  }
}

// The geometry of one call, by value into the kernels.
struct Geometry
{
  long long whole0[3];    // first global index of the whole extent per axis
  long long wholeDims[3];
  long long in0[3];       // first global index of the input
  long long inDims[3];
  long long out0[3];      // first global index of the output
  long long outDims[3];
  int comps;
  int policy;
  int radius[3];

  // Global index g along axis a mapped into the input's local index; -1: zero.
  __device__ long long map(int a, long long g) const
  {
    const long long m = conv::boundary_map(g - whole0[a], wholeDims[a], policy);
    return m < 0 ? -1 : m + whole0[a] - in0[a];
  }
};

// Weights in the arithmetic type: x taps, y taps, z taps (separable) or the full kernels.
template <class Acc>
struct Weights
{
  const Acc* wx;
  const Acc* wy;
  const Acc* wz;
  int xSymmetric; // the x taps read the same from both ends (the CPU pairs them then)
  int zIdentity;  // rz == 0 and wz[0] == 1: the z pass passes the slice through
  int post;       // ConvolutionPost
  Acc sharpen;
};

constexpr int TileX = 32;

// Separable: the block (TileX × tileY threads) owns output columns [bx·TileX, +TileX) ×
// [by·tileY, +tileY) and slices [z0, z1]; blockIdx.z = zChunk + zChunks · component.
// Shared memory: the tile's row and column offsets into the input (-1: a zero; mapped once,
// they do not change along z), the weights, P (rows × (TileX + 2 rx)) loaded input, T (rows ×
// TileX) the x pass, R the ring (2 rz + 1 slices of tileY × TileX), then two flags arrays.
// separable_smem_bytes gives its size.
__host__ __device__ inline std::size_t separable_smem_bytes(int tileY, const int r[3], std::size_t accSize)
{
  const std::size_t rows = std::size_t(tileY) + 2 * r[1], px = std::size_t(TileX) + 2 * r[0];
  const std::size_t nw = std::size_t(2 * r[0] + 1) + std::size_t(2 * r[1] + 1) + std::size_t(2 * r[2] + 1);
  return (rows + px) * sizeof(long long) +
    (nw + rows * px + rows * TileX + std::size_t(2 * r[2] + 1) * tileY * TileX) * accSize + rows + (2 * r[2] + 1);
}

template <class In, class Out, class Acc>
// Four blocks of 512 threads per multiprocessor (at most 32 registers a thread; ptxas spills
// nothing): with the 96 registers it took unbounded, one block held the SM and each slice
// step's loads stalled it whole.
__global__ void __launch_bounds__(TileX * 16, 4) separable_kernel(const In* __restrict__ in, Out* __restrict__ out, Geometry g,
  Weights<Acc> w, int tileY, int zChunk, int zChunks)
{
  extern __shared__ unsigned char smem[];
  const int rx = g.radius[0], ry = g.radius[1], rz = g.radius[2];
  const int rows = tileY + 2 * ry;
  const int px = TileX + 2 * rx;
  const int ringN = 2 * rz + 1;
  long long* rowOff = reinterpret_cast<long long*>(smem);
  long long* colOff = rowOff + rows;
  Acc* wx = reinterpret_cast<Acc*>(colOff + px);
  Acc* wy = wx + (2 * rx + 1);
  Acc* wz = wy + (2 * ry + 1);
  Acc* P = wz + (2 * rz + 1);
  Acc* T = P + rows * px;
  Acc* R = T + rows * TileX;
  unsigned char* rowZero = reinterpret_cast<unsigned char*>(R + ringN * tileY * TileX);
  unsigned char* sliceZero = rowZero + rows;
  Acc* Rcol = R + threadIdx.y * TileX + threadIdx.x;

  const int c = blockIdx.z / zChunks;
  const long long z0 = static_cast<long long>(blockIdx.z % zChunks) * zChunk;
  const long long z1 = min(z0 + zChunk, g.outDims[2]) - 1;
  const long long tx0 = static_cast<long long>(blockIdx.x) * TileX;
  const long long ty0 = static_cast<long long>(blockIdx.y) * tileY;
  const int tid = threadIdx.y * TileX + threadIdx.x;
  const int nthreads = TileX * tileY;
  const long long ox = tx0 + threadIdx.x, oy = ty0 + threadIdx.y;
  const bool active = ox < g.outDims[0] && oy < g.outDims[1];
  const long long sx = g.comps, sy = g.inDims[0] * g.comps, sz = g.inDims[1] * g.inDims[0] * g.comps;
  // This thread's column in T and in the ring, the ring's slice stride, its output offsets.
  const Acc* const Tcol = T + threadIdx.x;
  const int sliceStride = tileY * TileX;
  const long long outCol = (oy * g.outDims[0] + ox) * g.comps + c;
  const long long outSlice = g.outDims[1] * g.outDims[0] * g.comps;
  // Whether any row of the tile or any slice of the ring window is a zero of the boundary
  // policy (only the Zero policy makes them): without any, the y and z sums run without the
  // per-tap test (the same terms in the same order). The window's zero slices as a bit mask
  // (ring slots; kept when the ring has at most 64 slots, else every tap is tested).
  bool anyRowZero = false;
  for (int j = 0; j < rows; ++j)
  {
    const long long gy = ty0 - ry + j;
    anyRowZero = anyRowZero || (gy < -ry || gy >= g.outDims[1] + ry) || g.map(1, g.out0[1] + gy) < 0;
  }
  const bool maskable = ringN <= 64;
  unsigned long long zeroMask = 0;

  // Once per block: row j is output row ty0 - ry + j, column i output column tx0 - rx + i; only
  // the rows and columns some output of the image needs are read (the others, and those the
  // boundary policy makes zero, are -1), and the weights.
  for (int j = tid; j < rows; j += nthreads)
  {
    const long long gy = ty0 - ry + j;
    const long long ly = (gy < -ry || gy >= g.outDims[1] + ry) ? -1 : g.map(1, g.out0[1] + gy);
    rowOff[j] = ly < 0 ? -1 : ly * sy;
    rowZero[j] = (gy < -ry || gy >= g.outDims[1] + ry) ? 1 : (g.map(1, g.out0[1] + gy) < 0);
  }
  for (int i = tid; i < px; i += nthreads)
  {
    const long long gx = tx0 - rx + i;
    const long long lx = (gx < -rx || gx >= g.outDims[0] + rx) ? -1 : g.map(0, g.out0[0] + gx);
    colOff[i] = lx < 0 ? -1 : lx * sx + c;
  }
  for (int k = tid; k < 2 * rx + 1; k += nthreads)
    wx[k] = w.wx[k];
  for (int k = tid; k < 2 * ry + 1; k += nthreads)
    wy[k] = w.wy[k];
  for (int k = tid; k < 2 * rz + 1; k += nthreads)
    wz[k] = w.wz[k];

  // The ring slot of slice pos is (pos - (z0 - rz)) mod ringN, kept in 32 bits and advanced by
  // one a step (no 64-bit division in the loop); slice pos - k sits at slot - k (mod ringN).
  int slot = -1;
  for (long long pos = z0 - rz; pos <= z1 + rz; ++pos)
  {
    slot = slot + 1 == ringN ? 0 : slot + 1;
    const long long lz = g.map(2, g.out0[2] + pos);
    // All threads read the flags of the previous step before they change: sync first.
    __syncthreads();
    if (tid == 0)
    {
      sliceZero[slot] = lz < 0;
    }
    if (maskable)
    {
      zeroMask = lz < 0 ? (zeroMask | (1ull << slot)) : (zeroMask & ~(1ull << slot));
    }
    if (lz >= 0)
    {
      // Load the slice's tile from the offsets mapped above.
      const In* slice = in + lz * sz;
      for (int j = threadIdx.y; j < rows; j += tileY)
      {
        const long long ro = rowOff[j];
        Acc* dst = P + j * px;
        for (int i = threadIdx.x; i < px; i += TileX)
        {
          const long long co = colOff[i];
          dst[i] = (ro >= 0 && co >= 0) ? static_cast<Acc>(slice[ro + co]) : Acc(0);
        }
      }
      __syncthreads();
      // x pass (convolve_line): T[j][i] from P[j][i .. i + 2 rx].
      for (int e = tid; e < rows * TileX; e += nthreads)
      {
        const int j = e / TileX, i = e - j * TileX;
        const Acc* src = P + j * px + i;
        Acc d;
        if (rx == 0)
        {
          d = wx[0] * src[0];
        }
        else if (w.xSymmetric)
        {
          d = wx[rx] * src[rx];
          for (int k = 0; k < rx; ++k)
          {
            d += wx[k] * (src[2 * rx - k] + src[k]);
          }
        }
        else
        {
          d = Acc(0);
          for (int k = 0; k <= 2 * rx; ++k)
          {
            const Acc wv = wx[k];
            if (wv != Acc(0))
            {
              d += wv * src[2 * rx - k];
            }
          }
        }
        T[e] = d;
      }
      __syncthreads();
      // y pass into the ring: slice row y from T rows y .. y + 2 ry.
      {
        Acc d = Acc(0);
        if (!anyRowZero)
        {
          const Acc* t = Tcol + (threadIdx.y + 2 * ry) * TileX;
          for (int k = 0; k <= 2 * ry; ++k, t -= TileX)
          {
            d += wy[k] * *t;
          }
        }
        else
        {
          for (int k = 0; k <= 2 * ry; ++k)
          {
            const int j = threadIdx.y + 2 * ry - k;
            if (!rowZero[j])
            {
              d += wy[k] * Tcol[j * TileX];
            }
          }
        }
        Rcol[slot * sliceStride] = d;
      }
    }
    __syncthreads();
    if (pos < z0 + rz)
    {
      continue; // the ring is not full yet
    }
    // z pass: output slice oz = pos − rz from ring positions oz + rz − k.
    const long long oz = pos - rz;
    if (active)
    {
      Acc v;
      if (w.zIdentity)
      {
        const int sl = slot; // rz == 0: the slice just filtered
        v = sliceZero[sl] ? Acc(0) : Rcol[sl * sliceStride];
      }
      else if (maskable && zeroMask == 0)
      {
        v = Acc(0);
        int sl = slot; // slice oz + rz - k = pos - k, k = 0, 1, ...
        for (int k = 0; k <= 2 * rz; ++k)
        {
          v += wz[k] * Rcol[sl * sliceStride];
          sl = sl == 0 ? ringN - 1 : sl - 1;
        }
      }
      else
      {
        v = Acc(0);
        for (int k = 0; k <= 2 * rz; ++k)
        {
          const int sl = slot - k < 0 ? slot - k + ringN : slot - k; // slice oz + rz - k = pos - k
          if (!sliceZero[sl])
          {
            v += wz[k] * Rcol[sl * sliceStride];
          }
        }
      }
      const long long o = oz * outSlice + outCol;
      if (w.post == static_cast<int>(ConvolutionPost::Sharpen))
      {
        const long long lz0 = oz + g.out0[2] - g.in0[2], ly0 = oy + g.out0[1] - g.in0[1],
                        lx0 = ox + g.out0[0] - g.in0[0];
        const Acc orig = static_cast<Acc>(in[lz0 * sz + ly0 * sy + lx0 * sx + c]);
        out[o] = store_value<Out>(orig + w.sharpen * (orig - v));
      }
      else
      {
        out[o] = store_value<Out>(v);
      }
    }
  }
}

// ---- The register-blocked separable kernel -----------------------------------------------------
// For the common case (8/16-bit samples, the same radius R ≤ 8 along the three axes, symmetric x
// taps, no identity z pass): the same sums in the same order as separable_kernel, with what
// costs instructions taken out of the slice loop. A block of 32 × 8 threads owns a 32 × 32 tile
// of output columns and a run of slices; each thread owns one column and four consecutive rows
// of the tile.
// - The taps are kernel arguments (constant bank operands of the multiplies) and every tap loop
//   is unrolled; the load offsets of the tile (32-bit, within a slice) are computed once.
// - The next slice's samples are loaded into registers while this slice is filtered.
// - The x pass slides along four outputs of a row (2 R + 4 shared loads for 4 outputs); the y
//   pass along the thread's four rows (2 R + 4 loads for 4 outputs); the z window of each of the
//   four outputs (2 R + 1 xy-filtered values) lives in registers, so the z pass reads no memory.
// Two barriers a slice. FastTileX/Y are the tile, FastRows the outputs per thread along y.
constexpr int FastTileX = 32;
constexpr int FastThreadsY = 8;
constexpr int FastRows = 4;
constexpr int FastTileY = FastThreadsY * FastRows;
constexpr int FastThreads = FastTileX * FastThreadsY;
constexpr int FastMaxRadius = 8;

template <int R>
struct FastTaps
{
  float wx[2 * R + 1];
  float wy[2 * R + 1];
  float wz[2 * R + 1];
};

template <int R>
struct FastShape
{
  static constexpr int K = 2 * R + 1;
  static constexpr int PX = FastTileX + 2 * R;                 // loaded columns
  static constexpr int PY = FastTileY + 2 * R;                 // loaded rows
  static constexpr int PXp = PX | 1;                           // odd row stride: no bank conflicts
  static constexpr int Loads = (PX * PY + FastThreads - 1) / FastThreads; // per thread
  static constexpr int XItems = PY * (FastTileX / 4);          // x-pass work items (4 outputs each)
// Two blocks a multiprocessor (at most 128 registers a thread) up to this radius, one above.
// At radius 6 (Gaussian sigma 2) two blocks make ptxas spill 56 bytes a thread; that is the
// configuration measured on a card (H200, 2026-12-15 15:43 UTC). Building with 5 keeps radius 6
// in registers at half the occupancy: not yet timed on a card.
#ifndef VOXX_FAST_TWO_BLOCKS_MAX_RADIUS
#define VOXX_FAST_TWO_BLOCKS_MAX_RADIUS 6
#endif
  static constexpr int MinBlocks = R <= VOXX_FAST_TWO_BLOCKS_MAX_RADIUS ? 2 : 1;
};

template <class In, int R>
__global__ void __launch_bounds__(FastThreads, FastShape<R>::MinBlocks) separable_fast_kernel(const In* __restrict__ in,
  void* __restrict__ outRaw, int outFloat, Geometry g, FastTaps<R> w, int post, float sharpen, int zChunk, int zChunks)
{
  using S = FastShape<R>;
  constexpr int K = S::K;
  __shared__ float P[S::PY * S::PXp];
  __shared__ __align__(16) float T[S::PY * FastTileX];

  const int tx = threadIdx.x, ty = threadIdx.y;
  const int tid = ty * FastTileX + tx;
  const int c = blockIdx.z / zChunks;
  const long long z0 = static_cast<long long>(blockIdx.z % zChunks) * zChunk;
  const long long z1 = min(z0 + zChunk, g.outDims[2]) - 1;
  const long long tx0 = static_cast<long long>(blockIdx.x) * FastTileX;
  const long long ty0 = static_cast<long long>(blockIdx.y) * FastTileY;
  const int sx = g.comps, sy = static_cast<int>(g.inDims[0]) * g.comps;
  const long long sz = g.inDims[1] * g.inDims[0] * g.comps;

  // The loaded tile: element e = tid + i · threads is row e / PX, column e % PX (output row
  // ty0 - R + row, column tx0 - R + column); -1: a zero (outside what any output needs, or the
  // Zero policy), else its offset within a slice. Row zeros under the Zero policy are also kept
  // as a mask of this thread's 2 R + 4 y-pass rows.
  int off[S::Loads];
#pragma unroll
  for (int i = 0; i < S::Loads; ++i)
  {
    const int e = tid + i * FastThreads;
    off[i] = -1;
    if (e < S::PX * S::PY)
    {
      const int j = e / S::PX, col = e - j * S::PX;
      const long long gy = ty0 - R + j, gx = tx0 - R + col;
      const bool needY = gy >= -R && gy < g.outDims[1] + R, needX = gx >= -R && gx < g.outDims[0] + R;
      const long long ly = needY ? g.map(1, g.out0[1] + gy) : -1;
      const long long lx = needX ? g.map(0, g.out0[0] + gx) : -1;
      off[i] = (ly < 0 || lx < 0) ? -1 : static_cast<int>(ly * sy + lx * sx + c);
    }
  }
  unsigned rowZero = 0; // bit m: tile row ty · FastRows + m is a zero of the boundary policy
#pragma unroll
  for (int m = 0; m < FastRows + 2 * R; ++m)
  {
    const long long gy = ty0 - R + ty * FastRows + m;
    const bool needY = gy >= -R && gy < g.outDims[1] + R;
    if (!needY || g.map(1, g.out0[1] + gy) < 0)
    {
      rowZero |= 1u << m;
    }
  }
  // Whether any thread of the block has a zero row: then all take the tested y pass (the same
  // terms in the same order, zeros skipped as the CPU skips them).
  const bool rowsTested = __syncthreads_or(rowZero != 0);

  // The z window of the thread's four outputs: win[n][k], k = 2 R the newest slice; zeroWin bit
  // k: that slice is a zero of the boundary policy (skipped in the z sum, as the CPU does).
  float win[FastRows][K];
#pragma unroll
  for (int n = 0; n < FastRows; ++n)
  {
#pragma unroll
    for (int k = 0; k < K; ++k)
    {
      win[n][k] = 0.f;
    }
  }
  unsigned zeroWin = 0;

  const long long ox = tx0 + tx;
  const long long oyFirst = ty0 + ty * FastRows;
  const long long outSlice = g.outDims[1] * g.outDims[0] * g.comps;
  const long long outRow = g.outDims[0] * g.comps;
  const long long outCol = (oyFirst * g.outDims[0] + ox) * g.comps + c;
  const bool colActive = ox < g.outDims[0];

  // Prefetch the first slice.
  In pre[S::Loads];
  long long lz = g.map(2, g.out0[2] + z0 - R);
  {
    const In* slice = in + (lz < 0 ? 0 : lz) * sz;
#pragma unroll
    for (int i = 0; i < S::Loads; ++i)
    {
      pre[i] = (lz >= 0 && off[i] >= 0) ? slice[off[i]] : In(0);
    }
  }

  for (long long pos = z0 - R; pos <= z1 + R; ++pos)
  {
    const bool sliceZero = lz < 0;
    if (!sliceZero)
    {
#pragma unroll
      for (int i = 0; i < S::Loads; ++i)
      {
        const int e = tid + i * FastThreads;
        if (e < S::PX * S::PY)
        {
          const int j = e / S::PX;
          P[e + j * (S::PXp - S::PX)] = static_cast<float>(pre[i]);
        }
      }
    }
    // Next slice into registers while this one is filtered.
    if (pos < z1 + R)
    {
      lz = g.map(2, g.out0[2] + pos + 1);
      const In* slice = in + (lz < 0 ? 0 : lz) * sz;
#pragma unroll
      for (int i = 0; i < S::Loads; ++i)
      {
        pre[i] = (lz >= 0 && off[i] >= 0) ? slice[off[i]] : In(0);
      }
    }
    // Shift the z window.
#pragma unroll
    for (int n = 0; n < FastRows; ++n)
    {
#pragma unroll
      for (int k = 0; k < K - 1; ++k)
      {
        win[n][k] = win[n][k + 1];
      }
    }
    zeroWin = (zeroWin >> 1) | (sliceZero ? (1u << (K - 1)) : 0u);
    if (!sliceZero) // uniform over the block
    {
      __syncthreads();
      // x pass (convolve_line, symmetric taps paired): T[row][4q .. 4q + 3] from P[row][4q ..].
      for (int item = tid; item < S::XItems; item += FastThreads)
      {
        const int row = item / (FastTileX / 4), q = item - row * (FastTileX / 4);
        const float* src = P + row * S::PXp + 4 * q;
        float v[4 + 2 * R];
#pragma unroll
        for (int t = 0; t < 4 + 2 * R; ++t)
        {
          v[t] = src[t];
        }
        float4 d;
        float* dd = &d.x;
#pragma unroll
        for (int n = 0; n < 4; ++n)
        {
          float a = w.wx[R] * v[n + R];
#pragma unroll
          for (int k = 0; k < R; ++k)
          {
            a += w.wx[k] * (v[n + 2 * R - k] + v[n + k]);
          }
          dd[n] = a;
        }
        *reinterpret_cast<float4*>(T + row * FastTileX + 4 * q) = d;
      }
      __syncthreads();
      // y pass: the thread's four rows from T rows ty · 4 + n .. + 2 R, into the z window.
      float col[FastRows + 2 * R];
#pragma unroll
      for (int m = 0; m < FastRows + 2 * R; ++m)
      {
        col[m] = T[(ty * FastRows + m) * FastTileX + tx];
      }
#pragma unroll
      for (int n = 0; n < FastRows; ++n)
      {
        float a = 0.f;
        if (!rowsTested)
        {
#pragma unroll
          for (int k = 0; k < K; ++k)
          {
            a += w.wy[k] * col[n + 2 * R - k];
          }
        }
        else
        {
#pragma unroll
          for (int k = 0; k < K; ++k)
          {
            if (!((rowZero >> (n + 2 * R - k)) & 1u))
            {
              a += w.wy[k] * col[n + 2 * R - k];
            }
          }
        }
        win[n][K - 1] = a;
      }
    }
    if (pos < z0 + R)
    {
      continue; // the window is not full yet
    }
    // z pass: output slice pos - R from window slices pos - k, k = 0 .. 2 R (index 2 R - k).
    const long long oz = pos - R;
#pragma unroll
    for (int n = 0; n < FastRows; ++n)
    {
      float v = 0.f;
      if (zeroWin == 0)
      {
#pragma unroll
        for (int k = 0; k < K; ++k)
        {
          v += w.wz[k] * win[n][K - 1 - k];
        }
      }
      else
      {
#pragma unroll
        for (int k = 0; k < K; ++k)
        {
          if (!((zeroWin >> (K - 1 - k)) & 1u))
          {
            v += w.wz[k] * win[n][K - 1 - k];
          }
        }
      }
      const long long oy = oyFirst + n;
      if (colActive && oy < g.outDims[1])
      {
        if (post == static_cast<int>(ConvolutionPost::Sharpen))
        {
          const long long lz0 = oz + g.out0[2] - g.in0[2], ly0 = oy + g.out0[1] - g.in0[1],
                          lx0 = ox + g.out0[0] - g.in0[0];
          const float orig = static_cast<float>(in[lz0 * sz + ly0 * sy + lx0 * sx + c]);
          v = orig + sharpen * (orig - v);
        }
        const long long o = oz * outSlice + outCol + n * outRow;
        if (outFloat)
        {
          static_cast<float*>(outRaw)[o] = v;
        }
        else
        {
          static_cast<In*>(outRaw)[o] = conv::round_to_integer<In>(v);
        }
      }
    }
  }
}

// General: one thread per output voxel and component. K holds `kernels` full kernels, rowUsed
// marks the (cz, cy) rows where any of them is non-zero.
template <class In, class Out, class Acc>
__global__ void general_kernel(const In* __restrict__ in, Out* __restrict__ out, Geometry g,
  const Acc* __restrict__ K, const unsigned char* __restrict__ rowUsed, int kernels, int post,
  Acc sharpen)
{
  const long long n = g.outDims[0] * g.outDims[1] * g.outDims[2] * g.comps;
  const long long id = static_cast<long long>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (id >= n)
  {
    return;
  }
  const int c = static_cast<int>(id % g.comps);
  const long long voxel = id / g.comps;
  const long long ox = voxel % g.outDims[0];
  const long long oy = (voxel / g.outDims[0]) % g.outDims[1];
  const long long oz = voxel / (g.outDims[0] * g.outDims[1]);
  const int rx = g.radius[0], ry = g.radius[1], rz = g.radius[2];
  const int kx = 2 * rx + 1, ky = 2 * ry + 1, kz = 2 * rz + 1;
  const long long sx = g.comps, sy = g.inDims[0] * g.comps, sz = g.inDims[1] * g.inDims[0] * g.comps;
  Acc acc[3] = { Acc(0), Acc(0), Acc(0) };
  for (int cz = 0; cz < kz; ++cz)
  {
    const long long lz = g.map(2, g.out0[2] + oz + rz - cz);
    if (lz < 0)
    {
      continue;
    }
    for (int cy = 0; cy < ky; ++cy)
    {
      const int r = cz * ky + cy;
      if (!rowUsed[r])
      {
        continue;
      }
      const long long ly = g.map(1, g.out0[1] + oy + ry - cy);
      if (ly < 0)
      {
        continue;
      }
      const In* row = in + lz * sz + ly * sy + c;
      for (int m = 0; m < kernels; ++m)
      {
        const Acc* Km = K + static_cast<long long>(m) * kx * ky * kz + r * kx;
        for (int cx = 0; cx < kx; ++cx)
        {
          const Acc wv = Km[cx];
          if (wv == Acc(0))
          {
            continue;
          }
          const long long lx = g.map(0, g.out0[0] + ox + rx - cx);
          const Acc v = lx < 0 ? Acc(0) : static_cast<Acc>(row[lx * sx]);
          acc[m] += wv * v;
        }
      }
    }
  }
  Acc v = acc[0];
  if (post == static_cast<int>(ConvolutionPost::Magnitude))
  {
    Acc sum = acc[0] * acc[0];
    for (int m = 1; m < kernels; ++m)
    {
      sum += acc[m] * acc[m];
    }
    v = sqrt(sum);
  }
  const long long o = voxel * g.comps + c;
  if (post == static_cast<int>(ConvolutionPost::Sharpen))
  {
    const long long lz0 = oz + g.out0[2] - g.in0[2], ly0 = oy + g.out0[1] - g.in0[1], lx0 = ox + g.out0[0] - g.in0[0];
    const Acc orig = static_cast<Acc>(in[lz0 * sz + ly0 * sy + lx0 * sx + c]);
    out[o] = store_value<Out>(orig + sharpen * (orig - v));
  }
  else
  {
    out[o] = store_value<Out>(v);
  }
}

using conv::extent_text;

Status bad(const std::string& what)
{
  return Status::failure("voxx::cuda::convolve: " + what);
}

// Checks the call; fills g.
Status check(const ConvolutionKernel& k, const ConvolutionImage& im, Geometry& g)
{
  if (!im.input || !im.output)
  {
    return bad("missing input or output buffer");
  }
  if (im.components < 1)
  {
    return bad("the number of components must be at least 1, got " + std::to_string(im.components));
  }
  if (im.outputType != im.inputType && im.outputType != SampleType::Float32)
  {
    return bad(std::string("the output type must be the input type or float32, got ") +
      sample_type_name(im.outputType) + " for " + sample_type_name(im.inputType));
  }
  if (static_cast<int>(k.boundary) < 0 || static_cast<int>(k.boundary) > 3)
  {
    return bad("unknown boundary policy");
  }
  for (int a = 0; a < 3; ++a)
  {
    if (k.radius[a] < 0 || k.radius[a] > 4096)
    {
      return bad("kernel radius " + std::to_string(k.radius[a]) + " along axis " + std::to_string(a) + " is out of range");
    }
    if (im.wholeExtent[2 * a + 1] < im.wholeExtent[2 * a] || im.inputExtent[2 * a + 1] < im.inputExtent[2 * a] ||
      im.outputExtent[2 * a + 1] < im.outputExtent[2 * a])
    {
      return bad("empty extent (whole " + extent_text(im.wholeExtent) + ", input " + extent_text(im.inputExtent) +
        ", output " + extent_text(im.outputExtent) + ")");
    }
    if (im.outputExtent[2 * a] < im.wholeExtent[2 * a] || im.outputExtent[2 * a + 1] > im.wholeExtent[2 * a + 1] ||
      im.inputExtent[2 * a] < im.wholeExtent[2 * a] || im.inputExtent[2 * a + 1] > im.wholeExtent[2 * a + 1])
    {
      return bad("the input " + extent_text(im.inputExtent) + " and output " + extent_text(im.outputExtent) +
        " extents must lie inside the whole extent " + extent_text(im.wholeExtent));
    }
    g.whole0[a] = im.wholeExtent[2 * a];
    g.wholeDims[a] = im.wholeExtent[2 * a + 1] - im.wholeExtent[2 * a] + 1;
    g.in0[a] = im.inputExtent[2 * a];
    g.inDims[a] = im.inputExtent[2 * a + 1] - im.inputExtent[2 * a] + 1;
    g.out0[a] = im.outputExtent[2 * a];
    g.outDims[a] = im.outputExtent[2 * a + 1] - im.outputExtent[2 * a] + 1;
    g.radius[a] = k.radius[a];
    // Every input index an output voxel reads must lie in the input (exactly as the kernels map
    // them): one pass over the reach of the axis.
    const long long lo = g.out0[a] - k.radius[a], hi = g.out0[a] + g.outDims[a] - 1 + k.radius[a];
    for (long long x = lo; x <= hi; ++x)
    {
      const long long m = conv::boundary_map(x - g.whole0[a], g.wholeDims[a], static_cast<int>(k.boundary));
      const long long local = m < 0 ? 0 : m + g.whole0[a] - g.in0[a];
      if (local < 0 || local >= g.inDims[a])
      {
        return bad("the input extent " + extent_text(im.inputExtent) + " does not cover what the output extent " +
          extent_text(im.outputExtent) + " reads (global index " + std::to_string(m + g.whole0[a]) + " along axis " +
          std::to_string(a) + ")");
      }
    }
  }
  g.comps = im.components;
  g.policy = static_cast<int>(k.boundary);
  const std::size_t kx = 2 * k.radius[0] + 1, ky = 2 * k.radius[1] + 1, kz = 2 * k.radius[2] + 1;
  if (k.separable)
  {
    for (int a = 0; a < 3; ++a)
    {
      if (k.factors[a].size() != std::size_t(2 * k.radius[a] + 1))
      {
        return bad("separable kernel: axis " + std::to_string(a) + " has " + std::to_string(k.factors[a].size()) +
          " weights for radius " + std::to_string(k.radius[a]));
      }
    }
    if (k.post == ConvolutionPost::Magnitude)
    {
      return bad("the magnitude post-operation needs the general path");
    }
  }
  else
  {
    if (k.full.empty() || k.full.size() > 3)
    {
      return bad("general kernel: 1 to 3 full kernels, got " + std::to_string(k.full.size()));
    }
    for (const auto& f : k.full)
    {
      if (f.size() != kx * ky * kz)
      {
        return bad("general kernel: " + std::to_string(f.size()) + " weights for a " + std::to_string(kx) + "x" +
          std::to_string(ky) + "x" + std::to_string(kz) + " kernel");
      }
    }
  }
  return Status::success();
}

template <class T>
T* typed(void* p)
{
  return static_cast<T*>(p);
}

// The register-blocked kernel for radius R: occupancy, launch shape, launch. Only for 8/16-bit
// samples (float arithmetic); see fast_path_applies.
template <class In, int R>
Status launch_fast(Context::Impl& p, const In* dIn, void* dOut, bool outFloat, const Geometry& g,
  const std::vector<float>& weights, int post, float sharpen)
{
  using S = FastShape<R>;
  FastTaps<R> taps;
  for (int k = 0; k < S::K; ++k)
  {
    taps.wx[k] = weights[k];
    taps.wy[k] = weights[S::K + k];
    taps.wz[k] = weights[2 * S::K + k];
  }
  int sms = 1, perSm = 1;
  VOXX_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, p.device));
  VOXX_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&perSm, separable_fast_kernel<In, R>, FastThreads, 0));
  const long long bx = (g.outDims[0] + FastTileX - 1) / FastTileX, by = (g.outDims[1] + FastTileY - 1) / FastTileY;
  // About four waves of blocks, but runs of slices long enough that the 2 R halo slices each
  // block filters without output stay a small part of its work.
  const long long target = 4LL * sms * std::max(1, perSm);
  const long long perSlab = bx * by * g.comps;
  const long long chunks = std::max<long long>(1, (target + perSlab - 1) / perSlab);
  long long chunk = (g.outDims[2] + chunks - 1) / chunks;
  chunk = std::max<long long>(chunk, std::min<long long>(g.outDims[2], std::max(16, 8 * R)));
  const long long zChunks = (g.outDims[2] + chunk - 1) / chunk;
  if (by > 65535 || zChunks * g.comps > 65535)
  {
    return bad("the output is too large for one launch");
  }
  const dim3 grid(static_cast<unsigned>(bx), static_cast<unsigned>(by), static_cast<unsigned>(zChunks * g.comps));
  separable_fast_kernel<In, R><<<grid, dim3(FastTileX, FastThreadsY, 1), 0, p.stream>>>(dIn, dOut, outFloat ? 1 : 0,
    g, taps, post, sharpen, static_cast<int>(chunk), static_cast<int>(zChunks));
  return Status::success();
}

template <class In>
Status launch_fast_radius(int r, Context::Impl& p, const In* dIn, void* dOut, bool outFloat, const Geometry& g,
  const std::vector<float>& weights, int post, float sharpen)
{
  switch (r)
  {
    case 1: return launch_fast<In, 1>(p, dIn, dOut, outFloat, g, weights, post, sharpen);
    case 2: return launch_fast<In, 2>(p, dIn, dOut, outFloat, g, weights, post, sharpen);
    case 3: return launch_fast<In, 3>(p, dIn, dOut, outFloat, g, weights, post, sharpen);
    case 4: return launch_fast<In, 4>(p, dIn, dOut, outFloat, g, weights, post, sharpen);
    case 5: return launch_fast<In, 5>(p, dIn, dOut, outFloat, g, weights, post, sharpen);
    case 6: return launch_fast<In, 6>(p, dIn, dOut, outFloat, g, weights, post, sharpen);
    case 7: return launch_fast<In, 7>(p, dIn, dOut, outFloat, g, weights, post, sharpen);
    case 8: return launch_fast<In, 8>(p, dIn, dOut, outFloat, g, weights, post, sharpen);
    default: return bad("internal: no register-blocked kernel of radius " + std::to_string(r));
  }
}

// Runs the kernels for one (In, Out) pair.
template <class In, class Out>
Status run_convolution(Context::Impl& p, const ConvolutionKernel& k, const ConvolutionImage& im, const Geometry& g,
  ConvolutionStats& st)
{
  using Acc = typename AccOf<In>::type;
  const std::size_t inCount = std::size_t(g.inDims[0]) * g.inDims[1] * g.inDims[2] * g.comps;
  const std::size_t outCount = std::size_t(g.outDims[0]) * g.outDims[1] * g.outDims[2] * g.comps;
  // Weights in the arithmetic type, converted as the CPU converts them.
  std::vector<Acc> weights;
  std::vector<unsigned char> rowUsed;
  const int kx = 2 * g.radius[0] + 1, ky = 2 * g.radius[1] + 1, kz = 2 * g.radius[2] + 1;
  bool xSymmetric = false, zIdentity = false;
  if (k.separable)
  {
    for (int a = 0; a < 3; ++a)
    {
      for (double v : k.factors[a])
      {
        weights.push_back(static_cast<Acc>(v));
      }
    }
    // Taps<Acc> in the CPU core: symmetric when the converted taps read the same both ways.
    xSymmetric = true;
    for (int c = 0; c < kx / 2; ++c)
    {
      xSymmetric = xSymmetric && weights[c] == weights[kx - 1 - c];
    }
    zIdentity = g.radius[2] == 0 && weights[kx + ky] == Acc(1);
  }
  else
  {
    rowUsed.assign(std::size_t(ky) * kz, 0);
    for (const auto& f : k.full)
    {
      for (std::size_t i = 0; i < f.size(); ++i)
      {
        const Acc v = static_cast<Acc>(f[i]);
        weights.push_back(v);
        rowUsed[i / kx] = rowUsed[i / kx] || v != Acc(0);
      }
    }
  }
  const std::size_t weightBytes = weights.size() * sizeof(Acc) + rowUsed.size();

  // The register-blocked kernel takes 8/16-bit samples with one radius from 1 to
  // FastMaxRadius along every axis, symmetric x taps and a real z pass; the slice offsets must
  // fit 32 bits.
  const bool fast = std::is_same<Acc, float>::value && k.registerBlocked && k.separable && xSymmetric && !zIdentity &&
    g.radius[0] == g.radius[1] && g.radius[1] == g.radius[2] && g.radius[0] >= 1 && g.radius[0] <= FastMaxRadius &&
    g.inDims[0] * g.inDims[1] * g.comps < 0x7fffffffLL;

  // Launch shape of the shared-ring separable kernel: the tallest tile whose shared memory fits
  // (launch_fast shapes the register-blocked one).
  int tileY = 0;
  std::size_t smemBytes = 0;
  int zChunk = 1, zChunks = 1;
  dim3 grid, block;
  if (k.separable && !fast)
  {
    int optin = 0, sms = 1;
    VOXX_CUDA_CHECK(cudaDeviceGetAttribute(&optin, cudaDevAttrMaxSharedMemoryPerBlockOptin, p.device));
    VOXX_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, p.device));
    const int rx = g.radius[0], ry = g.radius[1], rz = g.radius[2];
    for (int ty : { 16, 8, 4, 2, 1 })
    {
      const std::size_t bytes = separable_smem_bytes(ty, g.radius, sizeof(Acc));
      if (bytes <= std::size_t(optin))
      {
        tileY = ty;
        smemBytes = bytes;
        break;
      }
    }
    if (tileY == 0)
    {
      return bad("the kernel (radius " + std::to_string(rx) + ", " + std::to_string(ry) + ", " + std::to_string(rz) +
        ") needs more shared memory than the device has per block (" + std::to_string(optin) + " bytes)");
    }
    const long long bx = (g.outDims[0] + TileX - 1) / TileX, by = (g.outDims[1] + tileY - 1) / tileY;
    if (by > 65535)
    {
      return bad("the output is too tall for one launch (" + std::to_string(g.outDims[1]) + " rows)");
    }
    // Enough blocks for the card (8 per multiprocessor), but runs of slices long enough that the
    // 2 rz halo slices each recomputes stay a small part of its work.
    const long long target = 8LL * sms;
    const long long perSlab = bx * by * g.comps;
    long long chunks = std::max<long long>(1, (target + perSlab - 1) / perSlab);
    long long chunk = (g.outDims[2] + chunks - 1) / chunks;
    chunk = std::max<long long>(chunk, std::min<long long>(g.outDims[2], std::max<long long>(16, 4LL * rz)));
    zChunk = static_cast<int>(chunk);
    zChunks = static_cast<int>((g.outDims[2] + chunk - 1) / chunk);
    if (static_cast<long long>(zChunks) * g.comps > 65535)
    {
      return bad("too many slices for one launch");
    }
    grid = dim3(static_cast<unsigned>(bx), static_cast<unsigned>(by), static_cast<unsigned>(zChunks * g.comps));
    block = dim3(TileX, tileY, 1);
    VOXX_CUDA_CHECK(cudaFuncSetAttribute(separable_kernel<In, Out, Acc>, cudaFuncAttributeMaxDynamicSharedMemorySize,
      static_cast<int>(smemBytes)));
  }

  Status s = p.reserve(p.convIn, inCount * sizeof(In));
  if (s.ok)
  {
    s = p.reserve(p.convOut, outCount * sizeof(Out));
  }
  if (s.ok)
  {
    s = p.reserve(p.convWeights, weightBytes);
  }
  if (!s.ok)
  {
    return s;
  }
  st.deviceBytes = inCount * sizeof(In) + outCount * sizeof(Out) + weightBytes;
  Acc* dW = typed<Acc>(p.convWeights.ptr);
  unsigned char* dRows = reinterpret_cast<unsigned char*>(dW + weights.size());

  cudaEvent_t ev[4] = { nullptr, nullptr, nullptr, nullptr };
  struct EventGuard
  {
    cudaEvent_t* e;
    ~EventGuard()
    {
      for (int i = 0; i < 4; ++i)
      {
        if (e[i])
        {
          cudaEventDestroy(e[i]);
        }
      }
    }
  } guard{ ev };
  for (auto& e : ev)
  {
    VOXX_CUDA_CHECK(cudaEventCreate(&e));
  }
  VOXX_CUDA_CHECK(cudaEventRecord(ev[0], p.stream));
  VOXX_CUDA_CHECK(cudaMemcpyAsync(p.convIn.ptr, im.input, inCount * sizeof(In), cudaMemcpyHostToDevice, p.stream));
  VOXX_CUDA_CHECK(cudaMemcpyAsync(dW, weights.data(), weights.size() * sizeof(Acc), cudaMemcpyHostToDevice, p.stream));
  if (!rowUsed.empty())
  {
    VOXX_CUDA_CHECK(cudaMemcpyAsync(dRows, rowUsed.data(), rowUsed.size(), cudaMemcpyHostToDevice, p.stream));
  }
  VOXX_CUDA_CHECK(cudaEventRecord(ev[1], p.stream));
  const In* dIn = typed<const In>(p.convIn.ptr);
  Out* dOut = typed<Out>(p.convOut.ptr);
  const Acc sharpen = static_cast<Acc>(k.sharpenAmount);
  if (fast)
  {
    if constexpr (std::is_same<Acc, float>::value)
    {
      const Status ls = launch_fast_radius<In>(g.radius[0], p, dIn, dOut, std::is_same<Out, float>::value, g, weights,
        static_cast<int>(k.post), sharpen);
      if (!ls.ok)
      {
        return ls;
      }
    }
    st.passes = 1;
    st.kernel = "separable, register-blocked";
  }
  else if (k.separable)
  {
    Weights<Acc> w;
    w.wx = dW;
    w.wy = dW + kx;
    w.wz = dW + kx + ky;
    w.xSymmetric = xSymmetric;
    w.zIdentity = zIdentity;
    w.post = static_cast<int>(k.post);
    w.sharpen = sharpen;
    separable_kernel<In, Out, Acc><<<grid, block, smemBytes, p.stream>>>(dIn, dOut, g, w, tileY, zChunk, zChunks);
    st.passes = 1;
    st.kernel = "separable, shared ring";
  }
  else
  {
    const long long n = static_cast<long long>(outCount);
    const int threads = 256;
    const long long blocks = (n + threads - 1) / threads;
    if (blocks > 0x7fffffffLL)
    {
      return bad("the output is too large for one launch");
    }
    general_kernel<In, Out, Acc><<<static_cast<unsigned>(blocks), threads, 0, p.stream>>>(dIn, dOut, g, dW, dRows,
      static_cast<int>(k.full.size()), static_cast<int>(k.post), sharpen);
    st.passes = 1;
    st.kernel = "general";
  }
  VOXX_CUDA_CHECK(cudaGetLastError());
  VOXX_CUDA_CHECK(cudaEventRecord(ev[2], p.stream));
  VOXX_CUDA_CHECK(cudaMemcpyAsync(im.output, dOut, outCount * sizeof(Out), cudaMemcpyDeviceToHost, p.stream));
  VOXX_CUDA_CHECK(cudaEventRecord(ev[3], p.stream));
  VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream)); // kernel faults surface here
  float ms = 0;
  VOXX_CUDA_CHECK(cudaEventElapsedTime(&ms, ev[0], ev[1]));
  st.uploadMilliseconds = ms;
  VOXX_CUDA_CHECK(cudaEventElapsedTime(&ms, ev[1], ev[2]));
  st.kernelMilliseconds = ms;
  VOXX_CUDA_CHECK(cudaEventElapsedTime(&ms, ev[2], ev[3]));
  st.downloadMilliseconds = ms;
  return Status::success();
}

} // namespace

Status Context::convolve(const ConvolutionKernel& kernel, const ConvolutionImage& image, ConvolutionStats* stats)
{
  Geometry g;
  Status s = check(kernel, image, g);
  if (!s.ok)
  {
    return s;
  }
  s = this->make_current();
  if (!s.ok)
  {
    return s;
  }
  Impl& p = *this->P;
  ConvolutionStats st;
  const bool toFloat = image.outputType == SampleType::Float32;
  switch (image.inputType)
  {
    case SampleType::UInt8:
      s = toFloat ? run_convolution<std::uint8_t, float>(p, kernel, image, g, st)
                  : run_convolution<std::uint8_t, std::uint8_t>(p, kernel, image, g, st);
      break;
    case SampleType::UInt16:
      s = toFloat ? run_convolution<std::uint16_t, float>(p, kernel, image, g, st)
                  : run_convolution<std::uint16_t, std::uint16_t>(p, kernel, image, g, st);
      break;
    case SampleType::Int16:
      s = toFloat ? run_convolution<std::int16_t, float>(p, kernel, image, g, st)
                  : run_convolution<std::int16_t, std::int16_t>(p, kernel, image, g, st);
      break;
    case SampleType::Float32:
      s = run_convolution<float, float>(p, kernel, image, g, st);
      break;
    default:
      s = bad("unknown sample type");
  }
  if (s.ok && stats)
  {
    *stats = st;
  }
  return s;
}

} // namespace cuda
} // namespace voxx
