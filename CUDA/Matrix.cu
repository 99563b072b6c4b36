// Context::intervoxel_matrix: the GPU twin of voxx::compute_intervoxel_matrix
// (Filters/Core/CMap/MinimalMap.cxx), byte for byte.
//
// The CPU makes the matrix in two passes: (1) per pointel, the face and edge bits and the vertex
// bit where the local edge degree is neither 0 nor 2; (2) close_vertexless_loops: every closed
// chain of edge linels without a vertex gets one at its first pointel in scan order. Here:
//
// Kernel 1 (matrix_bits_kernel) does pass 1 in one read of the region image. A warp holds
// 32 consecutive pointels of one row and marches up z, keeping the voxel plane below in registers
// and taking the x - 1 neighbours from the next lane down (shuffles), so each label is loaded
// about once. The bits are intervoxel::pointel_bits, the CPU's own function. Degree-2 pointels
// off straight runs get no exact test, as on the CPU: needs_vertex there depends on the twelve
// surfels around the pointel alone and says no on every one of the 4140 ways its eight voxels
// can be equal (MinimalMap.NoDegreeTwoPointelNeedsAVertexOnAnyPattern), so only the loop pass
// below makes degree-2 vertices. Every pointel with an edge also gets parent[p] = p for the loop pass.
//
// The loop pass. A pointel with edges and no vertex bit has exactly two edge linels (its degree is
// 2), so the edge linels whose ends are not both vertices form chains; the chains are joined at
// vertex pointels, and a chain with no vertex at all is a closed loop. On the CPU the walk from
// the first pointel of such a loop in scan order comes back to its start and marks it; that
// pointel is the loop's smallest index (an earlier scan position on the loop would have been
// that start), and both its linels leave it (the other end of a linel arriving at it would have
// a smaller index), so its own edge bits show it. So here: kernel 2 (loop_union_kernel) unites the
// two ends of every edge linel that has a non-vertex end, with a lock-free union-find whose root
// is always the set's first element in the order "vertices first, then by pointel index" (a root
// is hooked, by compare-and-swap, only under one that precedes it). A set's root is therefore a
// vertex whenever the set touches one, and otherwise the smallest index of a vertexless loop.
// Kernel 3 (loop_close_kernel) gives every non-vertex root the vertex bit: the CPU's choice.
// Every non-vertex end of such a linel is a pointel of degree 2 (a chain pointel), and kernel 1
// lists those with their two linels' directions (warp-aggregated appends), so the loop pass can
// work on that list alone (chain_union_kernel, chain_close_kernel): on few regions or Voronoi
// cells at most a few million entries instead of two passes over a byte per pointel. Where the list would overflow (noisy labels, or a capacity set
// low) kernels 2 and 3 walk the whole matrix instead; the count, read back after kernel 1, decides. Each
// warp appends once per ZBatch planes, and stops appending (only counts) once it finds the list
// full, so overflowing costs few atomics.
//
// Kernel 1's warps load the voxels of ZBatch planes at once (that many loads in flight a
// thread), and a warp whose 32 pointels all lie inside one region skips pointel_bits.
//
// The same kernels make the matrix of an 8- or 16-bit label image directly (the twin of
// voxx::intervoxel_matrix_of_labels): every bit compares two face-adjacent voxels, equal labels
// there meaning one region, so only the value standing for outside changes (-1 instead of 0).
//
// Device memory: the region image (4 bytes a voxel; a label image: 1 or 2), the matrix (1 byte a pointel) and the
// work buffer (three counters, then the union-find's parent per pointel: 4 bytes a pointel, written
// only where a pointel has an edge; then the chain list, 8 bytes an entry, by default 1 per 16 pointels).
#include "Internal.cuh"

#include "CMap/IntervoxelGeometry.h"

#include <algorithm>
#include <cstdint>
#include <string>

namespace voxx
{
namespace cuda
{

namespace
{

namespace iv = voxx::intervoxel;

constexpr unsigned FullMask = 0xffffffffu;
constexpr int RowsPerBlock = 8;       // kernel 1: warps per block, one pointel row each
constexpr int MaxChunk = 32;          // kernel 1: pointels along z per thread, at most
constexpr int ZBatch = 4;             // kernel 1: planes whose voxels are loaded together
constexpr int LoopThreads = 256;      // kernels 2 and 3: threads per block (4 pointels each)
constexpr std::size_t CountersBytes = 256; // the counters' slot at the start of the work buffer
constexpr std::uint32_t EdgeBits4 = 0x38383838u; // kEdgeX | kEdgeY | kEdgeZ in each byte of a word

struct MatrixCounters
{
  unsigned long long degreeTwoTests;
  unsigned long long loopsClosed;
  unsigned long long chainPointels; // pointels on edges without a vertex, listed or not
};

// ---- kernel 1: face, edge and vertex bits ----------------------------------------------------
// One block: 32 x RowsPerBlock pointels of one z slab (`chunk` planes); blockIdx.x names the tile
// (x fastest). Threads past the row's end (x > nx) still load (the outside value) and shuffle,
// but store nothing; a warp is one row, so a row past the end (y > ny) leaves as a whole.
// T: int32 region ids (outside 0), or 8- and 16-bit labels compared as int32 (outside -1, which
// no such label is), as the CPU's intervoxel_matrix_of_labels compares them.
template <class T>
__global__ void __launch_bounds__(32 * RowsPerBlock) matrix_bits_kernel(
  const T* __restrict__ regions, std::int32_t outside, int nx, int ny, int nz, int chunk,
  unsigned long long tilesX, unsigned long long tilesY, std::uint8_t* __restrict__ matrix,
  std::uint32_t* __restrict__ parent, unsigned long long* __restrict__ chainList,
  unsigned long long chainCapacity, MatrixCounters* __restrict__ counters)
{
  const unsigned long long tile = blockIdx.x;
  const int tx = static_cast<int>(tile % tilesX);
  const int ty = static_cast<int>((tile / tilesX) % tilesY);
  const int tz = static_cast<int>(tile / (tilesX * tilesY));
  const int lane = static_cast<int>(threadIdx.x);
  const int x = tx * 32 + lane;
  const int y = ty * RowsPerBlock + static_cast<int>(threadIdx.y);
  const int PX = nx + 1, PY = ny + 1, PZ = nz + 1;
  if (y >= PY)
  {
    return;
  }
  const int z0 = tz * chunk;
  const int z1 = min(z0 + chunk, PZ);
  const bool active = x < PX;

  // The four voxel columns a pointel row reads: (x, y) and (x, y - 1), and for lane 0 also
  // (x - 1, y) and (x - 1, y - 1) (the other lanes take those from the lane below). A column
  // outside the image reads `outside` at every z; offsets are only dereferenced inside.
  const std::size_t planeV = static_cast<std::size_t>(nx) * ny;
  const bool xIn = x < nx, x1In = x >= 1 && x - 1 < nx, yIn = y < ny, y1In = y >= 1 && y - 1 < ny;
  const std::size_t offA = static_cast<std::size_t>(x) + static_cast<std::size_t>(nx) * y;
  const std::size_t offB = offA - nx, offA0 = offA - 1, offB0 = offA - nx - 1;
  const bool inA = xIn && yIn, inB = xIn && y1In, inA0 = x1In && yIn, inB0 = x1In && y1In;
  auto at = [&](std::size_t off, bool in, int vz) -> std::int32_t {
    return in && vz >= 0 && vz < nz ? static_cast<std::int32_t>(__ldg(regions + off + planeV * vz)) : outside;
  };

  // Names as intervoxel::pointel_bits: a (x, y, z), b (x, y - 1, z), c (x, y, z - 1),
  // d (x, y - 1, z - 1); a0 .. d0 the same at x - 1 (from lane - 1; lane 0 loads its own).
  std::int32_t c = at(offA, inA, z0 - 1), d = at(offB, inB, z0 - 1);
  std::int32_t c0 = __shfl_up_sync(FullMask, c, 1), d0 = __shfl_up_sync(FullMask, d, 1);
  if (lane == 0)
  {
    c0 = at(offA0, inA0, z0 - 1);
    d0 = at(offB0, inB0, z0 - 1);
  }
  const std::size_t plane = static_cast<std::size_t>(PX) * PY;
  std::size_t p = static_cast<std::size_t>(x) +
    static_cast<std::size_t>(PX) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(PY) * z0);
  unsigned long long tests = 0;
  unsigned long long unlisted = 0; // chain pointels met after this warp found the list full
  bool listFull = false;           // the same for the whole warp
  for (int zb = z0; zb < z1; zb += ZBatch)
  {
    // The voxels of ZBatch planes are loaded before any is used, so that each thread has that
    // many loads in flight (planes past z1 read nothing the loop uses).
    std::int32_t A[ZBatch], B[ZBatch], A0[ZBatch], B0[ZBatch];
    unsigned chainDirs[ZBatch], chainBallot[ZBatch];
#pragma unroll
    for (int k = 0; k < ZBatch; ++k)
    {
      A[k] = at(offA, inA, zb + k);
      B[k] = at(offB, inB, zb + k);
      A0[k] = B0[k] = 0;
      if (lane == 0)
      {
        A0[k] = at(offA0, inA0, zb + k);
        B0[k] = at(offB0, inB0, zb + k);
      }
    }
#pragma unroll
    for (int k = 0; k < ZBatch; ++k)
    {
      chainDirs[k] = chainBallot[k] = 0;
      if (zb + k >= z1) // the same for the whole warp
      {
        continue;
      }
      const std::int32_t a = A[k], b = B[k];
      std::int32_t a0 = __shfl_up_sync(FullMask, a, 1), b0 = __shfl_up_sync(FullMask, b, 1);
      if (lane == 0)
      {
        a0 = A0[k];
        b0 = B0[k];
      }
      // Inside one region (all eight voxels equal) a pointel has no bit; pointel_bits says so
      // too, but a warp whose 32 pointels are all such skips its arithmetic.
      const bool inside = (a == b) & (a == a0) & (a == b0) & (a == c) & (c == d) & (c == c0) & (c == d0);
      std::uint8_t bits = 0;
      std::int32_t two = 0, degree = 0;
      unsigned dirs = 0;
      if (!inside)
      {
        bits = iv::pointel_bits(a, a0, b, b0, c, c0, d, d0, two, degree, &dirs);
      }
      // A pointel on an edge without a vertex (degree 2) goes on the chain list (below).
      const bool chain = active && degree == 2;
      chainDirs[k] = chain ? dirs : 0u; // a chain pointel has two directions, so never 0
      chainBallot[k] = __ballot_sync(FullMask, chain);
      if (active)
      {
        const std::size_t pk = p + k * plane;
        tests += two; // counted; no test: such a pointel never needs a vertex (see the header)
        matrix[pk] = bits;
        if (degree != 0)
        {
          parent[pk] = static_cast<std::uint32_t>(pk);
        }
      }
      c = a;
      c0 = a0;
      d = b;
      d0 = b0;
    }
    // The batch's chain pointels: one append for the warp (one atomic), in plane then lane order.
    // Once the list is full the warp only counts (the count decides the loop pass and is reported).
    unsigned batchChains = 0;
#pragma unroll
    for (int k = 0; k < ZBatch; ++k)
    {
      batchChains += __popc(chainBallot[k]);
    }
    if (batchChains) // the same for the whole warp
    {
      if (listFull)
      {
        unlisted += batchChains;
      }
      else
      {
        unsigned long long base = 0;
        if (lane == 0)
        {
          base = atomicAdd(&counters->chainPointels, static_cast<unsigned long long>(batchChains));
        }
        base = __shfl_sync(FullMask, base, 0);
        listFull = base + batchChains >= chainCapacity;
        unsigned long long slot = base;
#pragma unroll
        for (int k = 0; k < ZBatch; ++k)
        {
          if (chainDirs[k])
          {
            const unsigned long long entry = slot + __popc(chainBallot[k] & ((1u << lane) - 1u));
            if (entry < chainCapacity)
            {
              chainList[entry] = (static_cast<unsigned long long>(p + k * plane) << 8) | chainDirs[k];
            }
          }
          slot += __popc(chainBallot[k]);
        }
      }
    }
    p += ZBatch * plane;
  }
  for (int offset = 16; offset > 0; offset >>= 1)
  {
    tests += __shfl_down_sync(FullMask, tests, offset);
  }
  if (lane == 0 && tests)
  {
    atomicAdd(&counters->degreeTwoTests, tests);
  }
  if (lane == 0 && unlisted)
  {
    atomicAdd(&counters->chainPointels, unlisted);
  }
}

// ---- kernels 2 and 3: vertexless loops ----------------------------------------------------------
// Four matrix bytes at p0 (a multiple of 4; the buffer is 256-byte aligned), zeros past the end.
__device__ __forceinline__ std::uint32_t load_word(const std::uint8_t* matrix, unsigned long long p0,
  unsigned long long P)
{
  if (p0 + 4 <= P)
  {
    return *reinterpret_cast<const std::uint32_t*>(matrix + p0);
  }
  std::uint32_t w = 0;
  for (unsigned long long j = 0; p0 + j < P; ++j)
  {
    w |= static_cast<std::uint32_t>(matrix[p0 + j]) << (8 * j);
  }
  return w;
}

// The union-find's order: vertex pointels first, then by index. Roots only ever get hooked under
// a pointel that precedes them, so a set's root is its first element in this order.
__device__ __forceinline__ bool precedes(const std::uint8_t* __restrict__ matrix, std::uint32_t u,
  std::uint32_t v)
{
  const bool vu = (__ldg(matrix + u) & kVertex) != 0;
  const bool vv = (__ldg(matrix + v) & kVertex) != 0;
  return vu != vv ? vu : u < v;
}

// The root of u's set, with path splitting (each node on the way is pointed at its grandparent:
// always one of its ancestors, so concurrent splits and hooks keep every path valid; a node that
// is not a root never becomes one again, so these plain stores never meet the CAS on a root).
// Loads bypass L1 (__ldcg) to see other blocks' hooks soon; a stale value is still an ancestor.
__device__ __forceinline__ std::uint32_t find_root(std::uint32_t* parent, std::uint32_t u)
{
  std::uint32_t pu = __ldcg(parent + u);
  while (pu != u)
  {
    const std::uint32_t gu = __ldcg(parent + pu);
    if (gu != pu)
    {
      parent[u] = gu;
    }
    u = pu;
    pu = gu;
  }
  return u;
}

__device__ void unite(std::uint32_t* parent, const std::uint8_t* __restrict__ matrix, std::uint32_t u,
  std::uint32_t v)
{
  for (;;)
  {
    u = find_root(parent, u);
    v = find_root(parent, v);
    if (u == v)
    {
      return;
    }
    if (precedes(matrix, v, u))
    {
      const std::uint32_t t = u;
      u = v;
      v = t;
    }
    // Hook v (the later root) under u, unless v stopped being a root meanwhile: then retry.
    if (atomicCAS(parent + v, v, u) == v)
    {
      return;
    }
  }
}

// Unites the two ends of every edge linel (p, a) -> p + stride[a] that has a non-vertex end. An
// edge bit is never set on a linel leaving the image (its four voxels are all outside), so
// p + stride[a] is a pointel. Each thread takes four pointels (one 32-bit load of the matrix).
__global__ void loop_union_kernel(const std::uint8_t* __restrict__ matrix, std::uint32_t* parent,
  unsigned long long P, std::uint32_t strideY, std::uint32_t strideZ)
{
  const unsigned long long p0 = (static_cast<unsigned long long>(blockIdx.x) * blockDim.x + threadIdx.x) * 4;
  if (p0 >= P)
  {
    return;
  }
  const std::uint32_t word = load_word(matrix, p0, P);
  if (!(word & EdgeBits4))
  {
    return;
  }
  const std::uint32_t stride[3] = { 1u, strideY, strideZ };
  for (int j = 0; j < 4; ++j)
  {
    const std::uint32_t m = (word >> (8 * j)) & 0xffu;
    if (!(m & (kEdgeX | kEdgeY | kEdgeZ)))
    {
      continue;
    }
    const std::uint32_t p = static_cast<std::uint32_t>(p0) + j;
    for (int a = 0; a < 3; ++a)
    {
      if (m & (kEdgeX << a))
      {
        const std::uint32_t q = p + stride[a];
        if (!(m & kVertex) || !(__ldg(matrix + q) & kVertex))
        {
          unite(parent, matrix, p, q);
        }
      }
    }
  }
}

// A pointel with edges, no vertex bit and itself as root is the first pointel of a vertexless
// loop: it gets the vertex bit. (Such a root has only edge linels leaving it, so the test on its
// own edge bits finds it.) Each thread writes only bytes of its own word.
__global__ void loop_close_kernel(std::uint8_t* __restrict__ matrix, const std::uint32_t* __restrict__ parent,
  unsigned long long P, MatrixCounters* __restrict__ counters)
{
  const unsigned long long p0 = (static_cast<unsigned long long>(blockIdx.x) * blockDim.x + threadIdx.x) * 4;
  if (p0 >= P)
  {
    return;
  }
  const std::uint32_t word = load_word(matrix, p0, P);
  if (!(word & EdgeBits4))
  {
    return;
  }
  unsigned long long closed = 0;
  for (int j = 0; j < 4 && p0 + j < P; ++j)
  {
    const std::uint32_t m = (word >> (8 * j)) & 0xffu;
    const std::uint32_t p = static_cast<std::uint32_t>(p0) + j;
    if ((m & (kEdgeX | kEdgeY | kEdgeZ)) && !(m & kVertex) && parent[p] == p)
    {
      matrix[p] = static_cast<std::uint8_t>(m | kVertex);
      ++closed;
    }
  }
  if (closed)
  {
    atomicAdd(&counters->loopsClosed, closed);
  }
}

// The same two steps on the chain list, one entry a thread: every non-vertex end of a linel that
// kernel 2 unites is a chain pointel, so uniting each listed pointel with the far ends of its two
// edge linels, leaving (bits 0-2 of its directions) or arriving (bits 3-5), unites the same
// linels, hence the same sets and roots; and every listed pointel has edges and no vertex bit.
__global__ void chain_union_kernel(const std::uint8_t* __restrict__ matrix, std::uint32_t* parent,
  std::uint32_t strideY, std::uint32_t strideZ, const unsigned long long* __restrict__ chainList,
  unsigned long long n)
{
  const unsigned long long i = static_cast<unsigned long long>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= n)
  {
    return;
  }
  const std::uint32_t stride[3] = { 1u, strideY, strideZ };
  const unsigned long long e = chainList[i];
  const std::uint32_t q = static_cast<std::uint32_t>(e >> 8);
  const unsigned dirs = static_cast<unsigned>(e & 0xffu);
  for (int a = 0; a < 3; ++a)
  {
    if (dirs & (1u << a))
    {
      unite(parent, matrix, q, q + stride[a]);
    }
    if (dirs & (8u << a))
    {
      unite(parent, matrix, q, q - stride[a]);
    }
  }
}

__global__ void chain_close_kernel(std::uint8_t* __restrict__ matrix, const std::uint32_t* __restrict__ parent,
  const unsigned long long* __restrict__ chainList, unsigned long long n, MatrixCounters* __restrict__ counters)
{
  const unsigned long long i = static_cast<unsigned long long>(blockIdx.x) * blockDim.x + threadIdx.x;
  const std::uint32_t q = i < n ? static_cast<std::uint32_t>(chainList[i] >> 8) : 0;
  const bool closes = i < n && parent[q] == q;
  if (closes)
  {
    matrix[q] = static_cast<std::uint8_t>(matrix[q] | kVertex);
  }
  const unsigned closed = __popc(__ballot_sync(FullMask, closes));
  if ((threadIdx.x & 31) == 0 && closed)
  {
    atomicAdd(&counters->loopsClosed, static_cast<unsigned long long>(closed));
  }
}

} // namespace

// The pass for voxel values of type T (see matrix_bits_kernel); `what` is the error for a null input.
template <class T>
Status Context::matrix_pass(const T* regions, std::int32_t outside, const char* what, const int dims[3],
  std::uint8_t* matrix, MatrixStats* stats)
{
  if (stats)
  {
    *stats = MatrixStats();
  }
  // Arguments first: these errors need no device.
  if (!dims)
  {
    return Status::failure("voxx::cuda::intervoxel_matrix: no dimensions (dims is null)");
  }
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1)
  {
    return Status::failure("voxx::cuda::intervoxel_matrix: the image is empty (dimensions " +
      std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
      "; each must be at least 1)");
  }
  if (!regions)
  {
    return Status::failure(std::string("voxx::cuda::intervoxel_matrix: no ") + what);
  }
  if (!matrix)
  {
    return Status::failure("voxx::cuda::intervoxel_matrix: no output (matrix is null)");
  }
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  const unsigned long long PX = nx + 1ull, PY = ny + 1ull, PZ = nz + 1ull;
  // Each factor is at most 2^31, so PX PY fits 64 bits, and (PX PY) PZ does once PX PY < 2^32.
  if (PX * PY >= (1ull << 32) || PX * PY * PZ >= (1ull << 32))
  {
    return Status::failure("voxx::cuda::intervoxel_matrix: the image is too large for 32-bit pointel "
                           "indices (" + std::to_string(nx) + "x" + std::to_string(ny) + "x" +
      std::to_string(nz) + " voxels: (nx+1)(ny+1)(nz+1) must be below 2^32, as on the CPU)");
  }
  const unsigned long long P = PX * PY * PZ;
  const std::size_t voxels = static_cast<std::size_t>(nx) * ny * nz;
  const std::size_t regionBytes = voxels * sizeof(T);
  // The chain list: as set (set_matrix_chain_list_capacity), else one entry per 16 pointels.
  const unsigned long long chainCapacity =
    this->P->matChainCapacity == AutoChainListCapacity ? P / 16 : std::min<unsigned long long>(this->P->matChainCapacity, P);
  const std::size_t parentBytes = P * sizeof(std::uint32_t);
  const std::size_t workBytes = CountersBytes + (parentBytes + 7) / 8 * 8 + chainCapacity * sizeof(unsigned long long);

  Status s = this->make_current();
  if (!s.ok)
  {
    return s;
  }
  Impl& p = *this->P;
  s = p.reserve(p.matRegions, regionBytes);
  if (s.ok)
  {
    s = p.reserve(p.matMatrix, P);
  }
  if (s.ok)
  {
    s = p.reserve(p.matWork, workBytes);
  }
  if (!s.ok)
  {
    return s;
  }
  T* dRegions = static_cast<T*>(p.matRegions.ptr);
  std::uint8_t* dMatrix = static_cast<std::uint8_t*>(p.matMatrix.ptr);
  MatrixCounters* dCounters = static_cast<MatrixCounters*>(p.matWork.ptr);
  std::uint32_t* dParent = reinterpret_cast<std::uint32_t*>(static_cast<char*>(p.matWork.ptr) + CountersBytes);
  // After the parents, at a multiple of 8 bytes (CountersBytes and 4 P rounded up).
  unsigned long long* dChains = reinterpret_cast<unsigned long long*>(
    static_cast<char*>(p.matWork.ptr) + CountersBytes + (parentBytes + 7) / 8 * 8);

  // Kernel 1's tiles: enough z slabs to fill the GPU a few times over, at most MaxChunk planes each.
  int sms = 0;
  VOXX_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, p.device));
  const unsigned long long tilesX = (PX + 31) / 32, tilesY = (PY + RowsPerBlock - 1) / RowsPerBlock;
  const double threadsPerSlab = double(tilesX) * 32 * double(tilesY) * RowsPerBlock;
  const double wanted = double(std::max(sms, 1)) * 2048.0 * 4.0; // resident threads x 4
  const int chunk = static_cast<int>(std::max(1.0, std::min(double(MaxChunk), threadsPerSlab * double(PZ) / wanted)));
  const unsigned long long tilesZ = (PZ + chunk - 1) / chunk;
  const unsigned long long tiles = tilesX * tilesY * tilesZ; // <= P / 4 (nx, ny >= 1)
  const unsigned long long loopBlocks = ((P + 3) / 4 + LoopThreads - 1) / LoopThreads;
  if (tiles > 0x7fffffffull || loopBlocks > 0x7fffffffull)
  {
    return Status::failure("voxx::cuda::intervoxel_matrix: too many thread blocks for the image (" +
      std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz) + ")");
  }

  // Upload.
  float uploadMs = 0, kernelMs = 0, bitsMs = 0, downloadMs = 0;
  VOXX_CUDA_CHECK(cudaEventRecord(p.evStart, p.stream));
  VOXX_CUDA_CHECK(cudaMemcpyAsync(dRegions, regions, regionBytes, cudaMemcpyHostToDevice, p.stream));
  VOXX_CUDA_CHECK(cudaEventRecord(p.evStop, p.stream));
  VOXX_CUDA_CHECK(cudaEventSynchronize(p.evStop));
  VOXX_CUDA_CHECK(cudaEventElapsedTime(&uploadMs, p.evStart, p.evStop));

  // The three kernels. Kernel 1's counters decide, on the host, which loop pass runs: on the chain
  // list when every chain pointel is on it, else over the whole matrix (one small read-back).
  VOXX_CUDA_CHECK(cudaEventRecord(p.evStart, p.stream));
  VOXX_CUDA_CHECK(cudaMemsetAsync(dCounters, 0, sizeof(MatrixCounters), p.stream));
  matrix_bits_kernel<T><<<static_cast<unsigned int>(tiles), dim3(32, RowsPerBlock), 0, p.stream>>>(
    dRegions, outside, nx, ny, nz, chunk, tilesX, tilesY, dMatrix, dParent, dChains, chainCapacity, dCounters);
  VOXX_CUDA_CHECK(cudaGetLastError());
  VOXX_CUDA_CHECK(cudaEventRecord(p.evMid, p.stream));
  MatrixCounters counters{ 0, 0, 0 };
  VOXX_CUDA_CHECK(cudaMemcpyAsync(&counters, dCounters, sizeof(counters), cudaMemcpyDeviceToHost, p.stream));
  VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream)); // kernel faults surface here
  const unsigned long long chains = counters.chainPointels;
  const bool listed = chains <= chainCapacity;
  if (listed && chains > 0)
  {
    const unsigned long long blocks = (chains + LoopThreads - 1) / LoopThreads; // <= P / 256
    chain_union_kernel<<<static_cast<unsigned int>(blocks), LoopThreads, 0, p.stream>>>(
      dMatrix, dParent, static_cast<std::uint32_t>(PX), static_cast<std::uint32_t>(PX * PY), dChains, chains);
    VOXX_CUDA_CHECK(cudaGetLastError());
    chain_close_kernel<<<static_cast<unsigned int>(blocks), LoopThreads, 0, p.stream>>>(
      dMatrix, dParent, dChains, chains, dCounters);
    VOXX_CUDA_CHECK(cudaGetLastError());
  }
  else if (!listed)
  {
    loop_union_kernel<<<static_cast<unsigned int>(loopBlocks), LoopThreads, 0, p.stream>>>(
      dMatrix, dParent, P, static_cast<std::uint32_t>(PX), static_cast<std::uint32_t>(PX * PY));
    VOXX_CUDA_CHECK(cudaGetLastError());
    loop_close_kernel<<<static_cast<unsigned int>(loopBlocks), LoopThreads, 0, p.stream>>>(
      dMatrix, dParent, P, dCounters);
    VOXX_CUDA_CHECK(cudaGetLastError());
  }
  VOXX_CUDA_CHECK(cudaEventRecord(p.evStop, p.stream));
  VOXX_CUDA_CHECK(cudaMemcpyAsync(&counters, dCounters, sizeof(counters), cudaMemcpyDeviceToHost, p.stream));
  VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream));
  VOXX_CUDA_CHECK(cudaEventElapsedTime(&kernelMs, p.evStart, p.evStop));
  VOXX_CUDA_CHECK(cudaEventElapsedTime(&bitsMs, p.evStart, p.evMid));

  // Download.
  VOXX_CUDA_CHECK(cudaEventRecord(p.evStart, p.stream));
  VOXX_CUDA_CHECK(cudaMemcpyAsync(matrix, dMatrix, P, cudaMemcpyDeviceToHost, p.stream));
  VOXX_CUDA_CHECK(cudaEventRecord(p.evStop, p.stream));
  VOXX_CUDA_CHECK(cudaStreamSynchronize(p.stream));
  VOXX_CUDA_CHECK(cudaEventElapsedTime(&downloadMs, p.evStart, p.evStop));

  if (stats)
  {
    stats->uploadMilliseconds = uploadMs;
    stats->kernelMilliseconds = kernelMs;
    stats->bitsMilliseconds = bitsMs;
    stats->downloadMilliseconds = downloadMs;
    stats->degreeTwoTests = counters.degreeTwoTests;
    stats->loopsClosed = counters.loopsClosed;
    stats->chainPointels = counters.chainPointels;
    stats->chainsListed = listed;
    stats->deviceBytes = regionBytes + P + workBytes;
  }
  return Status::success();
}

void Context::set_matrix_chain_list_capacity(std::size_t entries)
{
  if (this->P) // not a moved-from context
  {
    this->P->matChainCapacity = entries;
  }
}

Status Context::intervoxel_matrix(const std::int32_t* regions, const int dims[3], std::uint8_t* matrix,
  MatrixStats* stats)
{
  return this->matrix_pass(regions, 0, "region image (regions is null)", dims, matrix, stats);
}

Status Context::intervoxel_matrix_of_labels(const std::uint16_t* labels, const int dims[3], std::uint8_t* matrix,
  MatrixStats* stats)
{
  return this->matrix_pass(labels, -1, "label image (labels is null)", dims, matrix, stats);
}

Status Context::intervoxel_matrix_of_labels(const std::uint8_t* labels, const int dims[3], std::uint8_t* matrix,
  MatrixStats* stats)
{
  return this->matrix_pass(labels, -1, "label image (labels is null)", dims, matrix, stats);
}

} // namespace cuda
} // namespace voxx
