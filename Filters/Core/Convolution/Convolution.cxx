// voxx::convolve: the execution engine (see Convolution.h for the semantics).
//
// Three paths share the row machinery:
// - separable (Gaussian, box, sharpen, custom kernels that factor): each thread owns a range of
//   output z slices and a slab: the x pass writes (ny + 2 ry) rows of one slice, the y pass turns
//   them into one filtered slice kept in a ring of 2 rz + 1 slices, the z pass combines the ring
//   into an output slice. Memory per thread: the ring plus one slice, never a full-size buffer.
// - general linear (non-separable custom, Laplacian, Sobel): per output row, the input rows the
//   kernel reaches are padded once and accumulated tap by tap (vectorisable along x).
// - median: per output row, the window's padded rows, then a selection per voxel.
// Threads are std::threads (ParaView's vtkSMPTools default backend is sequential); the calling
// thread only reports progress and relays an abort.
#include "Convolution/Convolution.h"
#include "Convolution/ConvolutionArithmetic.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <thread>
#include <type_traits>

namespace voxx
{
namespace
{

template <class In>
using AccOf = std::conditional_t<(sizeof(In) <= 2), float, double>; // see Convolution.h

template <class Out, class Acc>
inline Out store_value(Acc v)
{
  if constexpr (std::is_floating_point<Out>::value)
  {
    return static_cast<Out>(v);
  }
  else if constexpr (sizeof(Out) <= 4)
  {
    return conv::round_to_integer<Out>(v); // shared with the CUDA twin
  }
  else
  {
    if (!(v == v))
    {
      return Out(0);
    }
    const double d = std::floor(static_cast<double>(v) + 0.5);
    constexpr double lo = static_cast<double>(std::numeric_limits<Out>::lowest());
    constexpr double hi = static_cast<double>(std::numeric_limits<Out>::max());
    if (d <= lo)
    {
      return std::numeric_limits<Out>::lowest();
    }
    if (d >= hi)
    {
      return std::numeric_limits<Out>::max();
    }
    return static_cast<Out>(d);
  }
}

// Geometry shared by the paths.
struct Geometry
{
  Extent6 whole{};
  Extent6 inExt{};
  Extent6 outExt{};
  std::int64_t inDims[3]{};
  std::int64_t outDims[3]{};
  std::int64_t wholeDims[3]{};
  int comps = 1;
  BoundaryMode boundary = BoundaryMode::Clamp;

  // Global index g + delta along axis a mapped into the input's local index; -1 = zero.
  std::int64_t map(int a, std::int64_t g) const
  {
    const std::int64_t m = boundary_index(g - whole[2 * a], wholeDims[a], boundary);
    if (m < 0)
    {
      return -1;
    }
    return m + whole[2 * a] - inExt[2 * a];
  }
};

// Loads the input row (local y, z indices already mapped), component c, into dst covering the
// global x range [outExt x0 - rx, outExt x1 + rx] with the x boundary applied.
template <class In, class Acc>
void load_row(const Geometry& g, const In* in, std::int64_t ly, std::int64_t lz, int c, int rx,
  Acc* dst)
{
  const std::int64_t n = g.outDims[0] + 2 * rx;
  const std::int64_t x0 = g.outExt[0] - rx; // global x of dst[0]
  const In* row = in + ((lz * g.inDims[1] + ly) * g.inDims[0]) * g.comps + c;
  // Range of j whose global x lies inside the input extent (always inside the whole extent).
  const std::int64_t jLo = std::max<std::int64_t>(0, g.inExt[0] - x0);
  const std::int64_t jHi = std::min<std::int64_t>(n, g.inExt[1] - x0 + 1);
  for (std::int64_t j = 0; j < jLo; ++j)
  {
    const std::int64_t lx = g.map(0, x0 + j);
    dst[j] = lx < 0 ? Acc(0) : static_cast<Acc>(row[lx * g.comps]);
  }
  const In* src = row + (x0 + jLo - g.inExt[0]) * g.comps;
  if (g.comps == 1)
  {
    for (std::int64_t j = jLo; j < jHi; ++j)
    {
      dst[j] = static_cast<Acc>(src[j - jLo]);
    }
  }
  else
  {
    for (std::int64_t j = jLo; j < jHi; ++j)
    {
      dst[j] = static_cast<Acc>(src[(j - jLo) * g.comps]);
    }
  }
  for (std::int64_t j = std::max(jHi, jLo); j < n; ++j)
  {
    const std::int64_t lx = g.map(0, x0 + j);
    dst[j] = lx < 0 ? Acc(0) : static_cast<Acc>(row[lx * g.comps]);
  }
}

// A 1D kernel in the arithmetic type, and whether it is symmetric (worked out once, not per row).
template <class Acc>
struct Taps
{
  std::vector<Acc> w;
  bool symmetric = false;

  explicit Taps(const std::vector<double>& weights)
    : w(weights.begin(), weights.end())
  {
    symmetric = true;
    for (std::size_t c = 0; c < w.size() / 2; ++c)
    {
      symmetric = symmetric && w[c] == w[w.size() - 1 - c];
    }
  }
};

// dst[i] = sum_c w[c] src[i + 2r - c], i < n (src holds n + 2r values).
template <class Acc>
inline void convolve_line(const Acc* src, const Taps<Acc>& taps1d, std::int64_t n, Acc* dst)
{
  const std::vector<Acc>& w = taps1d.w;
  const int taps = static_cast<int>(w.size());
  const int r2 = taps - 1;
  if (taps == 1)
  {
    const Acc w0 = w[0];
    for (std::int64_t i = 0; i < n; ++i)
    {
      dst[i] = w0 * src[i];
    }
    return;
  }
  // Symmetric kernels (Gaussian, box): pair the taps.
  const int r = r2 / 2;
  if (taps1d.symmetric)
  {
    const Acc wc = w[r];
    for (std::int64_t i = 0; i < n; ++i)
    {
      dst[i] = wc * src[i + r];
    }
    for (int c = 0; c < r; ++c)
    {
      const Acc wv = w[c];
      const Acc* a = src + r2 - c;
      const Acc* b = src + c;
      for (std::int64_t i = 0; i < n; ++i)
      {
        dst[i] += wv * (a[i] + b[i]);
      }
    }
    return;
  }
  for (std::int64_t i = 0; i < n; ++i)
  {
    dst[i] = Acc(0);
  }
  for (int c = 0; c < taps; ++c)
  {
    const Acc wv = w[c];
    if (wv == Acc(0))
    {
      continue;
    }
    const Acc* a = src + r2 - c;
    for (std::int64_t i = 0; i < n; ++i)
    {
      dst[i] += wv * a[i];
    }
  }
}

// Runs worker(thread id) on `threads` threads while the calling thread reports progress
// (done / total) and relays an abort. Returns false when aborted.
struct Parallel
{
  std::atomic<std::int64_t> done{ 0 };
  std::atomic<bool> abort{ false };
  std::mutex mutex;
  std::string error;

  void fail(const std::string& e)
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (error.empty())
    {
      error = e;
    }
    abort = true;
  }

  template <class Worker>
  bool run(int threads, std::int64_t total, const ConvolutionRun& run, Worker&& worker)
  {
    std::mutex m;
    std::condition_variable cv;
    int finished = 0;
    std::vector<std::thread> pool;
    auto body = [&](int tid) {
      try
      {
        worker(tid);
      }
      catch (const std::bad_alloc&)
      {
        fail("out of memory for the convolution buffers");
      }
      catch (const std::exception& e)
      {
        fail(e.what());
      }
      std::lock_guard<std::mutex> lock(m);
      ++finished;
      cv.notify_all();
    };
    try
    {
      for (int t = 0; t < threads; ++t)
      {
        pool.emplace_back(body, t);
      }
    }
    catch (const std::exception&)
    {
      // Could not start all threads: the ones started take the work of the rest.
      fail("could not start the convolution threads");
    }
    const int started = static_cast<int>(pool.size());
    bool userAbort = false;
    if (run.progress && !run.progress(0.0))
    {
      userAbort = true;
      abort = true;
    }
    {
      std::unique_lock<std::mutex> lock(m);
      while (finished < started)
      {
        cv.wait_for(lock, std::chrono::milliseconds(50));
        if (run.progress && !userAbort)
        {
          lock.unlock();
          const double f = total > 0 ? static_cast<double>(done.load()) / total : 1.0;
          if (!run.progress(std::min(1.0, f)))
          {
            userAbort = true;
            abort = true;
          }
          lock.lock();
        }
      }
    }
    for (auto& t : pool)
    {
      t.join();
    }
    return !userAbort;
  }
};

template <class In, class Out>
struct Engine
{
  using Acc = AccOf<In>;
  const ConvolutionSettings& s;
  const BuiltKernel& k;
  const Geometry& g;
  const In* in;
  Out* out;
  Parallel& par;

  // Post-op and store of one output row (component c) from the filtered values v.
  void store_row(std::int64_t oy, std::int64_t oz, int c, const Acc* v) const
  {
    const std::int64_t nx = g.outDims[0];
    Out* dst = out + ((oz * g.outDims[1] + oy) * nx) * g.comps + c;
    if (k.type == KernelType::Sharpen)
    {
      // The original voxel: same global position in the input.
      const std::int64_t lz = oz + g.outExt[4] - g.inExt[4];
      const std::int64_t ly = oy + g.outExt[2] - g.inExt[2];
      const std::int64_t lx0 = g.outExt[0] - g.inExt[0];
      const In* src = in + ((lz * g.inDims[1] + ly) * g.inDims[0] + lx0) * g.comps + c;
      const Acc a = static_cast<Acc>(k.sharpenAmount);
      for (std::int64_t i = 0; i < nx; ++i)
      {
        const Acc o = static_cast<Acc>(src[i * g.comps]);
        dst[i * g.comps] = store_value<Out>(o + a * (o - v[i]));
      }
      return;
    }
    for (std::int64_t i = 0; i < nx; ++i)
    {
      dst[i * g.comps] = store_value<Out>(v[i]);
    }
  }

  // ---- separable ---------------------------------------------------------------------------
  // Output rows [ya, yb] of slices [za, zb] (local output indices), every component.
  void separable_chunk(std::int64_t za, std::int64_t zb, std::int64_t ya, std::int64_t yb,
    const Taps<Acc>& wx, const std::vector<Acc>& wy, const std::vector<Acc>& wz)
  {
    const int rx = k.radius[0], ry = k.radius[1], rz = k.radius[2];
    const std::int64_t nx = g.outDims[0];
    const std::int64_t ny = yb - ya + 1;
    const std::int64_t slice = nx * ny;
    const int ringN = 2 * rz + 1;
    std::vector<Acc> P(nx + 2 * rx);
    std::vector<Acc> T((ny + 2 * ry) * nx);
    std::vector<char> rowZero(ny + 2 * ry);
    std::vector<Acc> ring(ringN * slice);
    std::vector<char> sliceZero(ringN);
    std::vector<Acc> acc(nx);
    const std::int64_t first = za - rz; // position of ring slot 0's first slice
    auto slotOf = [&](std::int64_t pos) { return static_cast<int>((pos - first) % ringN); };

    for (int c = 0; c < g.comps; ++c)
    {
      for (std::int64_t pos = za - rz; pos <= zb + rz; ++pos)
      {
        if (par.abort)
        {
          return;
        }
        // Filter input slice (output position pos, mapped by the z boundary) in x and y.
        const int slot = slotOf(pos);
        const std::int64_t lz = g.map(2, g.outExt[4] + pos);
        sliceZero[slot] = lz < 0;
        if (lz >= 0)
        {
          for (std::int64_t j = 0; j < ny + 2 * ry; ++j)
          {
            const std::int64_t ly = g.map(1, g.outExt[2] + ya - ry + j);
            rowZero[j] = ly < 0;
            if (ly >= 0)
            {
              load_row(g, in, ly, lz, c, rx, P.data());
              convolve_line(P.data(), wx, nx, T.data() + j * nx);
            }
          }
          Acc* S = ring.data() + slot * slice;
          for (std::int64_t y = 0; y < ny; ++y)
          {
            Acc* dst = S + y * nx;
            std::fill(dst, dst + nx, Acc(0));
            for (int cc = 0; cc <= 2 * ry; ++cc)
            {
              const std::int64_t j = y + 2 * ry - cc;
              if (rowZero[j])
              {
                continue;
              }
              const Acc wv = wy[cc];
              const Acc* src = T.data() + j * nx;
              for (std::int64_t i = 0; i < nx; ++i)
              {
                dst[i] += wv * src[i];
              }
            }
          }
        }
        if (pos < za + rz)
        {
          continue; // the ring is not full yet
        }
        // Output slice oz = pos - rz: sum over positions oz + rz - cc.
        const std::int64_t oz = pos - rz;
        for (std::int64_t y = 0; y < ny; ++y)
        {
          const Acc* v = acc.data();
          if (rz == 0 && wz[0] == Acc(1))
          {
            v = ring.data() + slotOf(oz) * slice + y * nx;
            if (sliceZero[slotOf(oz)])
            {
              std::fill(acc.begin(), acc.end(), Acc(0));
              v = acc.data();
            }
          }
          else
          {
            std::fill(acc.begin(), acc.end(), Acc(0));
            for (int cc = 0; cc <= 2 * rz; ++cc)
            {
              const int sl = slotOf(oz + rz - cc);
              if (sliceZero[sl])
              {
                continue;
              }
              const Acc wv = wz[cc];
              const Acc* src = ring.data() + sl * slice + y * nx;
              for (std::int64_t i = 0; i < nx; ++i)
              {
                acc[i] += wv * src[i];
              }
            }
          }
          store_row(ya + y, oz, c, v);
        }
        par.done += ny;
      }
    }
  }

  bool separable(int threads, const ConvolutionRun& run)
  {
    const std::int64_t nz = g.outDims[2], ny = g.outDims[1];
    const int zParts = static_cast<int>(std::min<std::int64_t>(threads, nz));
    const int yParts = static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(ny, threads / zParts)));
    const Taps<Acc> wx(k.factors[0]);
    const std::vector<Acc> wy(k.factors[1].begin(), k.factors[1].end());
    const std::vector<Acc> wz(k.factors[2].begin(), k.factors[2].end());
    return par.run(zParts * yParts, nz * ny * g.comps, run, [&](int t) {
      const int zp = t / yParts, yp = t % yParts;
      const std::int64_t za = nz * zp / zParts, zb = nz * (zp + 1) / zParts - 1;
      const std::int64_t ya = ny * yp / yParts, yb = ny * (yp + 1) / yParts - 1;
      if (za <= zb && ya <= yb)
      {
        separable_chunk(za, zb, ya, yb, wx, wy, wz);
      }
    });
  }

  // ---- row-wise paths (general linear, median) ----------------------------------------------
  // Hands out output rows (component, z, y) in blocks to `threads` workers.
  template <class RowFn>
  bool rows(int threads, const ConvolutionRun& run, RowFn&& makeRowWorker)
  {
    const std::int64_t ny = g.outDims[1], nz = g.outDims[2];
    const std::int64_t total = ny * nz * g.comps;
    std::atomic<std::int64_t> next{ 0 };
    const std::int64_t block = 4;
    const int t = static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(threads, total)));
    return par.run(t, total, run, [&](int) {
      auto rowWorker = makeRowWorker(); // per-thread buffers
      for (;;)
      {
        const std::int64_t b = next.fetch_add(block);
        if (b >= total || par.abort)
        {
          return;
        }
        const std::int64_t e = std::min(total, b + block);
        for (std::int64_t id = b; id < e; ++id)
        {
          const int c = static_cast<int>(id / (ny * nz));
          const std::int64_t rem = id % (ny * nz);
          rowWorker(rem % ny, rem / ny, c);
        }
        par.done += e - b;
      }
    });
  }

  bool general(int threads, const ConvolutionRun& run)
  {
    const int rx = k.radius[0], ry = k.radius[1], rz = k.radius[2];
    const int kx = 2 * rx + 1, ky = 2 * ry + 1, kz = 2 * rz + 1;
    const std::int64_t nx = g.outDims[0];
    const std::size_t M = k.full.size();
    std::vector<std::vector<Acc>> K(M);
    std::vector<char> rowUsed(static_cast<std::size_t>(ky) * kz, 0);
    for (std::size_t m = 0; m < M; ++m)
    {
      K[m].assign(k.full[m].begin(), k.full[m].end());
      for (int r = 0; r < ky * kz; ++r)
      {
        for (int cx = 0; cx < kx; ++cx)
        {
          rowUsed[r] = rowUsed[r] || K[m][r * kx + cx] != Acc(0);
        }
      }
    }
    const bool magnitude = k.type == KernelType::Sobel;
    return rows(threads, run, [&]() {
      auto P = std::make_shared<std::vector<Acc>>(nx + 2 * rx);
      auto acc = std::make_shared<std::vector<Acc>>(M * nx);
      return [&, P, acc](std::int64_t y, std::int64_t oz, int c) {
        std::fill(acc->begin(), acc->end(), Acc(0));
        for (int cz = 0; cz < kz; ++cz)
        {
          const std::int64_t lz = g.map(2, g.outExt[4] + oz + rz - cz);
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
            const std::int64_t ly = g.map(1, g.outExt[2] + y + ry - cy);
            if (ly < 0)
            {
              continue;
            }
            load_row(g, in, ly, lz, c, rx, P->data());
            for (std::size_t m = 0; m < M; ++m)
            {
              Acc* dst = acc->data() + m * nx;
              for (int cx = 0; cx < kx; ++cx)
              {
                const Acc wv = K[m][r * kx + cx];
                if (wv == Acc(0))
                {
                  continue;
                }
                const Acc* src = P->data() + 2 * rx - cx;
                for (std::int64_t i = 0; i < nx; ++i)
                {
                  dst[i] += wv * src[i];
                }
              }
            }
          }
        }
        if (magnitude)
        {
          Acc* v = acc->data();
          for (std::int64_t i = 0; i < nx; ++i)
          {
            Acc sum = v[i] * v[i];
            for (std::size_t m = 1; m < M; ++m)
            {
              sum += v[m * nx + i] * v[m * nx + i];
            }
            v[i] = std::sqrt(sum);
          }
        }
        store_row(y, oz, c, acc->data());
      };
    });
  }

  bool median(int threads, const ConvolutionRun& run)
  {
    const int rx = k.radius[0], ry = k.radius[1], rz = k.radius[2];
    const int kx = 2 * rx + 1, ky = 2 * ry + 1, kz = 2 * rz + 1;
    const std::int64_t nx = g.outDims[0];
    const std::int64_t stride = nx + 2 * rx;
    const int window = kx * ky * kz;
    return rows(threads, run, [&]() {
      auto R = std::make_shared<std::vector<Acc>>(static_cast<std::size_t>(ky) * kz * stride);
      auto buf = std::make_shared<std::vector<Acc>>(window);
      auto v = std::make_shared<std::vector<Acc>>(nx);
      return [&, R, buf, v](std::int64_t y, std::int64_t oz, int c) {
        for (int cz = 0; cz < kz; ++cz)
        {
          const std::int64_t lz = g.map(2, g.outExt[4] + oz + rz - cz);
          for (int cy = 0; cy < ky; ++cy)
          {
            Acc* row = R->data() + (cz * ky + cy) * stride;
            const std::int64_t ly = g.map(1, g.outExt[2] + y + ry - cy);
            if (lz < 0 || ly < 0)
            {
              std::fill(row, row + stride, Acc(0)); // Zero policy: outside voxels are 0
            }
            else
            {
              load_row(g, in, ly, lz, c, rx, row);
            }
          }
        }
        Acc* b = buf->data();
        for (std::int64_t i = 0; i < nx; ++i)
        {
          int n = 0;
          for (int r = 0; r < ky * kz; ++r)
          {
            const Acc* row = R->data() + r * stride + i;
            for (int cx = 0; cx < kx; ++cx)
            {
              b[n++] = row[cx];
            }
          }
          if constexpr (std::is_floating_point<In>::value)
          {
            n = static_cast<int>(std::partition(b, b + n, [](Acc a) { return a == a; }) - b);
            if (n == 0)
            {
              (*v)[i] = std::numeric_limits<Acc>::quiet_NaN();
              continue;
            }
          }
          Acc* mid = b + (n - 1) / 2;
          std::nth_element(b, mid, b + n);
          (*v)[i] = *mid;
        }
        store_row(y, oz, c, v->data());
      };
    });
  }
};

bool inside(const Extent6& a, const Extent6& b) // a inside b
{
  for (int i = 0; i < 3; ++i)
  {
    if (a[2 * i] < b[2 * i] || a[2 * i + 1] > b[2 * i + 1])
    {
      return false;
    }
  }
  return true;
}

std::string extent_text(const Extent6& e)
{
  return conv::extent_text(e.data());
}

} // namespace

template <class In, class Out>
ConvolutionStatus convolve(const ConvolutionSettings& settings, const ImageSpan<const In>& in,
  const Extent6& whole, const ImageSpan<Out>& out, const ConvolutionRun& run)
{
  ConvolutionStatus status;
  std::array<std::int64_t, 3> wholeDims{};
  for (int a = 0; a < 3; ++a)
  {
    wholeDims[a] = whole[2 * a + 1] - whole[2 * a] + 1;
    if (wholeDims[a] < 1)
    {
      status.error = "the whole extent " + extent_text(whole) + " is empty";
      return status;
    }
  }
  for (int a = 0; a < 3; ++a)
  {
    if (out.extent[2 * a + 1] < out.extent[2 * a])
    {
      status.ok = true; // nothing requested
      return status;
    }
  }
  if (in.components < 1 || in.components != out.components)
  {
    status.error = "input and output must have the same number (>= 1) of components";
    return status;
  }
  if (!in.data || !out.data)
  {
    status.error = "missing input or output buffer";
    return status;
  }
  BuiltKernel kernel;
  status.error = build_kernel(settings, wholeDims, kernel);
  if (!status.error.empty())
  {
    return status;
  }
  if (!inside(out.extent, whole))
  {
    status.error = "the output extent " + extent_text(out.extent) + " is not inside the whole extent " +
      extent_text(whole);
    return status;
  }
  const Extent6 need = required_input_extent(kernel.radius, settings.boundary, whole, out.extent);
  if (!inside(need, in.extent) || !inside(in.extent, whole))
  {
    status.error = "the input extent " + extent_text(in.extent) + " does not cover " + extent_text(need) +
      " (the output extent grown by the kernel radius) inside the whole extent " + extent_text(whole);
    return status;
  }

  Geometry g;
  g.whole = whole;
  g.inExt = in.extent;
  g.outExt = out.extent;
  for (int a = 0; a < 3; ++a)
  {
    g.inDims[a] = in.extent[2 * a + 1] - in.extent[2 * a] + 1;
    g.outDims[a] = out.extent[2 * a + 1] - out.extent[2 * a] + 1;
    g.wholeDims[a] = wholeDims[a];
  }
  g.comps = in.components;
  g.boundary = settings.boundary;

  int threads = run.threads > 0 ? run.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, threads);

  Parallel par;
  Engine<In, Out> engine{ settings, kernel, g, in.data, out.data, par };
  bool completed = false;
  if (kernel.type == KernelType::Median)
  {
    completed = engine.median(threads, run);
  }
  else if (kernel.separable)
  {
    completed = engine.separable(threads, run);
  }
  else
  {
    completed = engine.general(threads, run);
  }
  if (!par.error.empty())
  {
    status.error = par.error;
    return status;
  }
  if (!completed)
  {
    status.aborted = true;
    return status;
  }
  status.ok = true;
  return status;
}

#define VOXX_CONVOLVE_INSTANTIATE(In, Out)                                                         \
  template ConvolutionStatus convolve<In, Out>(const ConvolutionSettings&,                         \
    const ImageSpan<const In>&, const Extent6&, const ImageSpan<Out>&, const ConvolutionRun&);
#define VOXX_CONVOLVE_INSTANTIATE_TYPE(T)                                                          \
  VOXX_CONVOLVE_INSTANTIATE(T, T)                                                                  \
  VOXX_CONVOLVE_INSTANTIATE(T, float)

VOXX_CONVOLVE_INSTANTIATE_TYPE(std::int8_t)
VOXX_CONVOLVE_INSTANTIATE_TYPE(std::uint8_t)
VOXX_CONVOLVE_INSTANTIATE_TYPE(std::int16_t)
VOXX_CONVOLVE_INSTANTIATE_TYPE(std::uint16_t)
VOXX_CONVOLVE_INSTANTIATE_TYPE(std::int32_t)
VOXX_CONVOLVE_INSTANTIATE_TYPE(std::uint32_t)
VOXX_CONVOLVE_INSTANTIATE_TYPE(std::int64_t)
VOXX_CONVOLVE_INSTANTIATE_TYPE(std::uint64_t)
VOXX_CONVOLVE_INSTANTIATE(float, float)
VOXX_CONVOLVE_INSTANTIATE(double, double)
VOXX_CONVOLVE_INSTANTIATE(double, float)

} // namespace voxx
