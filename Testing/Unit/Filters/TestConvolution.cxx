// voxx::convolve against an independent brute-force, double-precision direct convolution written
// here from the definitions (its own kernels, its own boundary mapping), on random data of every
// scalar type, every kernel and boundary policy, 2D and 3D; pieces against the whole; errors.
#include "Convolution/Convolution.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <type_traits>
#include <vector>

using voxx::BoundaryMode;
using voxx::ConvolutionSettings;
using voxx::Extent6;
using voxx::KernelType;

namespace
{

struct Dims
{
  int x, y, z;
  std::int64_t count() const { return static_cast<std::int64_t>(x) * y * z; }
};

// --- the reference --------------------------------------------------------------------------
// Boundary by repeated reflection / stepping, written differently from the core on purpose.
int ref_index(int i, int n, BoundaryMode b)
{
  if (i >= 0 && i < n)
  {
    return i;
  }
  switch (b)
  {
    case BoundaryMode::Zero:
      return -1;
    case BoundaryMode::Clamp:
      return std::min(std::max(i, 0), n - 1);
    case BoundaryMode::Wrap:
      while (i < 0)
      {
        i += n;
      }
      while (i >= n)
      {
        i -= n;
      }
      return i;
    case BoundaryMode::Mirror:
      if (n == 1)
      {
        return 0;
      }
      while (i < 0 || i >= n)
      {
        i = i < 0 ? -i : 2 * (n - 1) - i;
      }
      return i;
  }
  return -1;
}

// A full 3D kernel (sizes odd), x fastest.
struct RefKernel
{
  int n[3] = { 1, 1, 1 };
  std::vector<double> w;
  double at(int i, int j, int k) const { return w[(static_cast<std::size_t>(k) * n[1] + j) * n[0] + i]; }
};

std::vector<double> ref_gauss(double sigmaWorld, double h, double factor)
{
  const double s = sigmaWorld / h;
  const int r = static_cast<int>(std::ceil(factor * s));
  std::vector<double> w;
  double sum = 0;
  for (int k = -r; k <= r; ++k)
  {
    w.push_back(std::exp(-(k * k) / (2 * s * s)));
    sum += w.back();
  }
  for (double& v : w)
  {
    v /= sum;
  }
  return w;
}

RefKernel outer(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& c)
{
  RefKernel K;
  K.n[0] = static_cast<int>(a.size());
  K.n[1] = static_cast<int>(b.size());
  K.n[2] = static_cast<int>(c.size());
  for (double vc : c)
  {
    for (double vb : b)
    {
      for (double va : a)
      {
        K.w.push_back(va * vb * vc);
      }
    }
  }
  return K;
}

// out(x) = sum_k K(k) in(x - k) over the whole image, channel c.
double ref_linear_at(const std::vector<double>& in, Dims d, int comps, int c, const RefKernel& K,
  BoundaryMode b, int x, int y, int z)
{
  const int r[3] = { K.n[0] / 2, K.n[1] / 2, K.n[2] / 2 };
  double sum = 0;
  for (int k = 0; k < K.n[2]; ++k)
  {
    const int zz = ref_index(z - (k - r[2]), d.z, b);
    for (int j = 0; j < K.n[1]; ++j)
    {
      const int yy = ref_index(y - (j - r[1]), d.y, b);
      for (int i = 0; i < K.n[0]; ++i)
      {
        const int xx = ref_index(x - (i - r[0]), d.x, b);
        if (xx < 0 || yy < 0 || zz < 0)
        {
          continue;
        }
        sum += K.at(i, j, k) * in[((static_cast<std::size_t>(zz) * d.y + yy) * d.x + xx) * comps + c];
      }
    }
  }
  return sum;
}

double ref_median_at(const std::vector<double>& in, Dims d, int comps, int c, const int size[3],
  BoundaryMode b, int x, int y, int z)
{
  std::vector<double> v;
  for (int k = -size[2] / 2; k <= size[2] / 2; ++k)
  {
    for (int j = -size[1] / 2; j <= size[1] / 2; ++j)
    {
      for (int i = -size[0] / 2; i <= size[0] / 2; ++i)
      {
        const int xx = ref_index(x + i, d.x, b), yy = ref_index(y + j, d.y, b), zz = ref_index(z + k, d.z, b);
        const double s = (xx < 0 || yy < 0 || zz < 0)
          ? 0.0
          : in[((static_cast<std::size_t>(zz) * d.y + yy) * d.x + xx) * comps + c];
        if (!std::isnan(s))
        {
          v.push_back(s);
        }
      }
    }
  }
  if (v.empty())
  {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::sort(v.begin(), v.end());
  return v[(v.size() - 1) / 2];
}

// The whole reference image for settings s (double, every channel).
// sumAbs: the sum of |coefficients| over the linear terms (the rounding-error gain).
std::vector<double> reference(const ConvolutionSettings& s, const std::vector<double>& in, Dims d, int comps,
  double* sumAbs = nullptr)
{
  const bool three = s.dimensionality == 3;
  std::vector<double> out(in.size());
  std::vector<RefKernel> kernels; // linear terms
  const std::vector<double> one{ 1.0 };
  switch (s.kernel)
  {
    case KernelType::Gaussian:
    case KernelType::Sharpen:
      kernels.push_back(outer(ref_gauss(s.standardDeviation[0], s.spacing[0], s.radiusFactor),
        ref_gauss(s.standardDeviation[1], s.spacing[1], s.radiusFactor),
        three ? ref_gauss(s.standardDeviation[2], s.spacing[2], s.radiusFactor) : one));
      break;
    case KernelType::Box:
    {
      std::vector<double> f[3];
      for (int a = 0; a < 3; ++a)
      {
        const int n = (a == 2 && !three) ? 1 : s.kernelSize[a];
        f[a].assign(n, 1.0 / n);
      }
      kernels.push_back(outer(f[0], f[1], f[2]));
      break;
    }
    case KernelType::Custom:
    {
      RefKernel K;
      for (int a = 0; a < 3; ++a)
      {
        K.n[a] = s.kernelSize[a];
      }
      K.w = s.coefficients;
      kernels.push_back(K);
      break;
    }
    case KernelType::Laplacian:
    {
      // Sum of one second difference per axis: three 1D kernels.
      for (int a = 0; a < (three ? 3 : 2); ++a)
      {
        const double h2 = s.spacing[a] * s.spacing[a];
        const std::vector<double> second{ 1 / h2, -2 / h2, 1 / h2 };
        kernels.push_back(outer(a == 0 ? second : one, a == 1 ? second : one, a == 2 ? second : one));
      }
      break;
    }
    case KernelType::Sobel:
    {
      const std::vector<double> smooth{ 0.25, 0.5, 0.25 };
      for (int a = 0; a < (three ? 3 : 2); ++a)
      {
        // (in(x+1) - in(x-1)) / 2h as a convolution: K(-1) = +1/2h, K(+1) = -1/2h.
        const std::vector<double> deriv{ 1 / (2 * s.spacing[a]), 0, -1 / (2 * s.spacing[a]) };
        const std::vector<double>& sz = three ? smooth : one;
        kernels.push_back(outer(a == 0 ? deriv : smooth, a == 1 ? deriv : smooth, a == 2 ? deriv : sz));
      }
      break;
    }
    case KernelType::Median:
      break;
  }
  if (sumAbs)
  {
    *sumAbs = 1;
    for (const RefKernel& K : kernels)
    {
      double a = 0;
      for (double w : K.w)
      {
        a += std::abs(w);
      }
      *sumAbs = std::max(*sumAbs, a * kernels.size());
    }
  }
  for (int c = 0; c < comps; ++c)
  {
    for (int z = 0; z < d.z; ++z)
    {
      for (int y = 0; y < d.y; ++y)
      {
        for (int x = 0; x < d.x; ++x)
        {
          const std::size_t at = ((static_cast<std::size_t>(z) * d.y + y) * d.x + x) * comps + c;
          double v = 0;
          if (s.kernel == KernelType::Median)
          {
            const int size[3] = { s.kernelSize[0], s.kernelSize[1], three ? s.kernelSize[2] : 1 };
            v = ref_median_at(in, d, comps, c, size, s.boundary, x, y, z);
          }
          else if (s.kernel == KernelType::Sobel)
          {
            for (const RefKernel& K : kernels)
            {
              const double gk = ref_linear_at(in, d, comps, c, K, s.boundary, x, y, z);
              v += gk * gk;
            }
            v = std::sqrt(v);
          }
          else
          {
            for (const RefKernel& K : kernels)
            {
              v += ref_linear_at(in, d, comps, c, K, s.boundary, x, y, z);
            }
            if (s.kernel == KernelType::Sharpen)
            {
              v = in[at] + s.sharpenAmount * (in[at] - v);
            }
          }
          out[at] = v;
        }
      }
    }
  }
  return out;
}

// --- helpers --------------------------------------------------------------------------------
template <class T>
std::vector<T> random_image(Dims d, int comps, unsigned seed)
{
  std::mt19937 rng(seed);
  std::vector<T> v(static_cast<std::size_t>(d.count()) * comps);
  for (T& x : v)
  {
    if constexpr (std::is_floating_point<T>::value)
    {
      x = static_cast<T>(std::uniform_real_distribution<double>(-1000, 1000)(rng));
    }
    else if constexpr (sizeof(T) <= 2)
    {
      x = static_cast<T>(std::uniform_int_distribution<long long>(
        std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max())(rng));
    }
    else
    {
      // Wide integers: values a double represents exactly and sums that stay inside the type.
      const long long lo = std::is_signed<T>::value ? -(1LL << 40) : 0;
      x = static_cast<T>(std::uniform_int_distribution<long long>(lo, 1LL << 40)(rng));
    }
  }
  return v;
}

Extent6 whole_of(Dims d)
{
  return Extent6{ 0, d.x - 1, 0, d.y - 1, 0, d.z - 1 };
}

template <class In, class Out>
std::vector<Out> run(const ConvolutionSettings& s, const std::vector<In>& in, Dims d, int comps,
  int threads = 2, voxx::ConvolutionStatus* statusOut = nullptr)
{
  std::vector<Out> out(in.size());
  voxx::ImageSpan<const In> is{ in.data(), whole_of(d), comps };
  voxx::ImageSpan<Out> os{ out.data(), whole_of(d), comps };
  voxx::ConvolutionRun r;
  r.threads = threads;
  const voxx::ConvolutionStatus st = voxx::convolve<In, Out>(s, is, whole_of(d), os, r);
  if (statusOut)
  {
    *statusOut = st;
  }
  else
  {
    EXPECT_TRUE(st.ok) << st.error;
  }
  return out;
}

// Compares against the reference: float outputs within a relative tolerance of the data scale,
// integer outputs the rounded, clamped reference within 1 (a tie moved by rounding error).
template <class In, class Out>
void expect_matches(const ConvolutionSettings& s, const std::vector<In>& in, Dims d, int comps,
  const std::string& what)
{
  std::vector<double> din(in.begin(), in.end());
  double gain = 1;
  const std::vector<double> ref = reference(s, din, d, comps, &gain);
  const std::vector<Out> got = run<In, Out>(s, in, d, comps);
  double scale = 1;
  for (double v : din)
  {
    scale = std::max(scale, std::abs(v));
  }
  // Rounding error of the core's arithmetic (float for <= 16-bit integer input, double
  // otherwise; a float output rounds once more): a few dozen operations of eps each, times the
  // kernel's gain, the data scale and the sharpen amount.
  const bool floatAcc = sizeof(In) <= 2;
  const double eps = (floatAcc || std::is_same<Out, float>::value) ? 6e-8 : 1.2e-16;
  const double tol = 64 * eps * gain * scale * (1 + std::abs(s.sharpenAmount));
  int bad = 0;
  for (std::size_t i = 0; i < ref.size() && bad < 5; ++i)
  {
    if constexpr (std::is_floating_point<Out>::value)
    {
      if (!(std::abs(static_cast<double>(got[i]) - ref[i]) <= tol))
      {
        ADD_FAILURE() << what << " voxel " << i << ": got " << got[i] << ", reference " << ref[i]
                      << " (tolerance " << tol << ")";
        ++bad;
      }
    }
    else
    {
      const double lo = static_cast<double>(std::numeric_limits<Out>::lowest());
      const double hi = static_cast<double>(std::numeric_limits<Out>::max());
      const double want = std::min(hi, std::max(lo, ref[i]));
      if (!(std::abs(static_cast<double>(got[i]) - want) <= 0.5 + tol + 1e-9 * std::abs(want)))
      {
        ADD_FAILURE() << what << " voxel " << i << ": got " << +got[i] << ", reference " << ref[i];
        ++bad;
      }
    }
  }
}

const BoundaryMode kModes[] = { BoundaryMode::Zero, BoundaryMode::Clamp, BoundaryMode::Mirror,
  BoundaryMode::Wrap };

ConvolutionSettings settings_for(KernelType t, BoundaryMode b, int dim)
{
  ConvolutionSettings s;
  s.kernel = t;
  s.boundary = b;
  s.dimensionality = dim;
  s.spacing = { 0.5, 0.7, 1.3 };
  s.standardDeviation = { 0.8, 0.9, 1.1 }; // world: radii 5, 4, 3 voxels at factor 3
  s.kernelSize = { 3, 5, 3 };
  if (t == KernelType::Custom)
  {
    // Non-separable, asymmetric: a true convolution is distinguishable from a correlation.
    s.kernelSize = { 3, 3, dim == 3 ? 3 : 1 };
    std::mt19937 rng(7);
    s.coefficients.resize(9 * s.kernelSize[2]);
    for (double& c : s.coefficients)
    {
      c = std::uniform_real_distribution<double>(-1, 1)(rng);
    }
  }
  if (t == KernelType::Sharpen)
  {
    s.sharpenAmount = 0.7;
  }
  return s;
}

const KernelType kKernels[] = { KernelType::Gaussian, KernelType::Box, KernelType::Laplacian,
  KernelType::Sharpen, KernelType::Sobel, KernelType::Median, KernelType::Custom };

} // namespace

// Every kernel x every boundary policy x 2D/3D, uint16 input, float and uint16 output, 2 channels.
TEST(Convolution, EveryKernelAndBoundaryAgainstBruteForce)
{
  const Dims d{ 11, 9, 8 };
  const auto in = random_image<std::uint16_t>(d, 2, 1);
  for (KernelType t : kKernels)
  {
    for (BoundaryMode b : kModes)
    {
      for (int dim : { 2, 3 })
      {
        const ConvolutionSettings s = settings_for(t, b, dim);
        const std::string what = std::string(voxx::kernel_type_name(t)) + "/" +
          voxx::boundary_mode_name(b) + "/" + std::to_string(dim) + "D";
        expect_matches<std::uint16_t, float>(s, in, d, 2, what + " float");
        expect_matches<std::uint16_t, std::uint16_t>(s, in, d, 2, what + " uint16");
      }
    }
  }
}

// Every scalar type, odd sizes, several kernels, in its own type and float.
template <class T>
void every_kernel_for_type(unsigned seed)
{
  const Dims d{ 7, 5, 9 };
  const auto in = random_image<T>(d, 1, seed);
  for (KernelType t : { KernelType::Gaussian, KernelType::Custom, KernelType::Median,
         KernelType::Sobel, KernelType::Sharpen })
  {
    for (BoundaryMode b : { BoundaryMode::Zero, BoundaryMode::Mirror, BoundaryMode::Wrap })
    {
      ConvolutionSettings s = settings_for(t, b, 3);
      s.standardDeviation = { 0.4, 0.4, 1.2 };
      const std::string what = std::string(voxx::kernel_type_name(t)) + "/" + voxx::boundary_mode_name(b);
      expect_matches<T, T>(s, in, d, 1, what + " same type");
      expect_matches<T, float>(s, in, d, 1, what + " float");
    }
  }
}

TEST(Convolution, EveryScalarType)
{
  every_kernel_for_type<std::int8_t>(2);
  every_kernel_for_type<std::uint8_t>(3);
  every_kernel_for_type<std::int16_t>(4);
  every_kernel_for_type<std::uint16_t>(5);
  every_kernel_for_type<std::int32_t>(6);
  every_kernel_for_type<std::uint32_t>(7);
  every_kernel_for_type<std::int64_t>(8);
  every_kernel_for_type<std::uint64_t>(9);
  every_kernel_for_type<float>(10);
  every_kernel_for_type<double>(11);
}

// A delta gives back the sampled, normalised Gaussian (anisotropic spacing and sigma).
TEST(Convolution, GaussianOfDeltaIsTheSampledGaussian)
{
  const Dims d{ 31, 27, 23 };
  std::vector<float> in(d.count(), 0.0f);
  const int cx = 15, cy = 13, cz = 11;
  in[(static_cast<std::size_t>(cz) * d.y + cy) * d.x + cx] = 1.0f;
  ConvolutionSettings s;
  s.kernel = KernelType::Gaussian;
  s.boundary = BoundaryMode::Zero;
  s.spacing = { 0.2, 0.25, 0.5 };
  s.standardDeviation = { 0.5, 0.4, 1.0 }; // sigma in voxels 2.5, 1.6, 2
  s.radiusFactor = 3;
  const auto out = run<float, float>(s, in, d, 1);
  const double sv[3] = { 2.5, 1.6, 2.0 };
  const int r[3] = { 8, 5, 6 }; // ceil(3 sigma)
  double norm[3] = { 0, 0, 0 };
  for (int a = 0; a < 3; ++a)
  {
    for (int k = -r[a]; k <= r[a]; ++k)
    {
      norm[a] += std::exp(-k * k / (2 * sv[a] * sv[a]));
    }
  }
  double total = 0;
  for (int z = 0; z < d.z; ++z)
  {
    for (int y = 0; y < d.y; ++y)
    {
      for (int x = 0; x < d.x; ++x)
      {
        const int dx = x - cx, dy = y - cy, dz = z - cz;
        double want = 0;
        if (std::abs(dx) <= r[0] && std::abs(dy) <= r[1] && std::abs(dz) <= r[2])
        {
          want = std::exp(-dx * dx / (2 * sv[0] * sv[0])) / norm[0] *
            std::exp(-dy * dy / (2 * sv[1] * sv[1])) / norm[1] * std::exp(-dz * dz / (2 * sv[2] * sv[2])) / norm[2];
        }
        const float got = out[(static_cast<std::size_t>(z) * d.y + y) * d.x + x];
        total += got;
        ASSERT_NEAR(got, want, 1e-7) << "at " << x << " " << y << " " << z;
      }
    }
  }
  EXPECT_NEAR(total, 1.0, 1e-5);
}

// Pieces (2, 3, 4 of them along each axis, and a 2 x 2 x 2 split) equal the whole, bit for bit:
// each piece is computed from a copy of only its required input extent.
TEST(Convolution, PiecesEqualTheWhole)
{
  const Dims d{ 23, 19, 17 };
  const auto in = random_image<std::uint16_t>(d, 2, 21);
  const Extent6 whole = whole_of(d);
  for (KernelType t : kKernels)
  {
    for (BoundaryMode b : kModes)
    {
      ConvolutionSettings s = settings_for(t, b, 3);
      const auto full = run<std::uint16_t, float>(s, in, d, 2);
      voxx::BuiltKernel k;
      ASSERT_EQ(voxx::build_kernel(s, { d.x, d.y, d.z }, k), "");
      struct Split
      {
        int parts[3];
      };
      for (Split sp : { Split{ { 2, 1, 1 } }, Split{ { 1, 3, 1 } }, Split{ { 1, 1, 4 } }, Split{ { 2, 2, 2 } } })
      {
        for (int pz = 0; pz < sp.parts[2]; ++pz)
          for (int py = 0; py < sp.parts[1]; ++py)
            for (int px = 0; px < sp.parts[0]; ++px)
            {
              const int p[3] = { px, py, pz };
              const int n[3] = { d.x, d.y, d.z };
              Extent6 oe{};
              for (int a = 0; a < 3; ++a)
              {
                oe[2 * a] = n[a] * p[a] / sp.parts[a];
                oe[2 * a + 1] = n[a] * (p[a] + 1) / sp.parts[a] - 1;
              }
              const Extent6 ie = voxx::required_input_extent(k.radius, b, whole, oe);
              // Copy only the required input: anything else the piece touched would be missing.
              const Dims id{ int(ie[1] - ie[0] + 1), int(ie[3] - ie[2] + 1), int(ie[5] - ie[4] + 1) };
              std::vector<std::uint16_t> sub(id.count() * 2);
              for (int z = 0; z < id.z; ++z)
                for (int y = 0; y < id.y; ++y)
                  for (int x = 0; x < id.x; ++x)
                    for (int c = 0; c < 2; ++c)
                    {
                      sub[((static_cast<std::size_t>(z) * id.y + y) * id.x + x) * 2 + c] =
                        in[(((z + ie[4]) * d.y + (y + ie[2])) * d.x + (x + ie[0])) * 2 + c];
                    }
              const Dims od{ int(oe[1] - oe[0] + 1), int(oe[3] - oe[2] + 1), int(oe[5] - oe[4] + 1) };
              std::vector<float> piece(od.count() * 2);
              voxx::ConvolutionRun r;
              r.threads = 2;
              const auto st = voxx::convolve<std::uint16_t, float>(s,
                voxx::ImageSpan<const std::uint16_t>{ sub.data(), ie, 2 }, whole,
                voxx::ImageSpan<float>{ piece.data(), oe, 2 }, r);
              ASSERT_TRUE(st.ok) << st.error;
              int bad = 0;
              for (int z = 0; z < od.z; ++z)
                for (int y = 0; y < od.y; ++y)
                  for (int x = 0; x < od.x; ++x)
                    for (int c = 0; c < 2; ++c)
                    {
                      const float a = piece[((static_cast<std::size_t>(z) * od.y + y) * od.x + x) * 2 + c];
                      const float w = full[(((z + oe[4]) * d.y + (y + oe[2])) * d.x + (x + oe[0])) * 2 + c];
                      if (a != w && bad++ < 3)
                      {
                        ADD_FAILURE() << voxx::kernel_type_name(t) << "/" << voxx::boundary_mode_name(b)
                                      << " piece " << px << py << pz << " of " << sp.parts[0]
                                      << sp.parts[1] << sp.parts[2] << ": " << a << " != " << w;
                      }
                    }
            }
      }
    }
  }
}

TEST(Convolution, ThreadCountDoesNotChangeTheResult)
{
  const Dims d{ 33, 20, 13 };
  const auto in = random_image<float>(d, 1, 5);
  for (KernelType t : kKernels)
  {
    const ConvolutionSettings s = settings_for(t, BoundaryMode::Mirror, 3);
    const auto a = run<float, float>(s, in, d, 1, 1);
    const auto b = run<float, float>(s, in, d, 1, 3);
    const auto c = run<float, float>(s, in, d, 1, 16); // more threads than slices
    EXPECT_EQ(a, b) << voxx::kernel_type_name(t);
    EXPECT_EQ(a, c) << voxx::kernel_type_name(t);
  }
}

// A separable custom kernel is detected and run separably, with the same result.
TEST(Convolution, SeparableCustomKernelsAreFactored)
{
  ConvolutionSettings s;
  s.kernel = KernelType::Custom;
  s.kernelSize = { 3, 3, 3 };
  const double a[3] = { 1, 2, 1 }, b[3] = { -1, 0, 1 }, c[3] = { 1, 4, 1 };
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
      {
        s.coefficients.push_back(a[i] * b[j] * c[k] / 24);
      }
  voxx::BuiltKernel built;
  ASSERT_EQ(voxx::build_kernel(s, { 10, 10, 10 }, built), "");
  EXPECT_TRUE(built.separable);
  const Dims d{ 10, 9, 8 };
  const auto in = random_image<std::int16_t>(d, 1, 12);
  for (BoundaryMode m : kModes)
  {
    s.boundary = m;
    expect_matches<std::int16_t, float>(s, in, d, 1, std::string("separable custom ") + voxx::boundary_mode_name(m));
  }
  s.coefficients[4] += 0.5; // no longer a product
  ASSERT_EQ(voxx::build_kernel(s, { 10, 10, 10 }, built), "");
  EXPECT_FALSE(built.separable);
}

// Derivatives in world units on analytic fields: a ramp's gradient magnitude is its slope and
// its Laplacian 0; a quadratic's Laplacian is constant (interior voxels, any spacing).
TEST(Convolution, DerivativesOnAnalyticFields)
{
  const Dims d{ 12, 10, 9 };
  const double h[3] = { 0.3, 0.5, 2.0 };
  std::vector<double> ramp(d.count()), quad(d.count());
  const double g[3] = { 3.0, -4.0, 1.5 };
  for (int z = 0; z < d.z; ++z)
    for (int y = 0; y < d.y; ++y)
      for (int x = 0; x < d.x; ++x)
      {
        const double X = x * h[0], Y = y * h[1], Z = z * h[2];
        const std::size_t i = (static_cast<std::size_t>(z) * d.y + y) * d.x + x;
        ramp[i] = g[0] * X + g[1] * Y + g[2] * Z;
        quad[i] = X * X + 2 * Y * Y - 0.5 * Z * Z; // Laplacian 2 + 4 - 1 = 5
      }
  ConvolutionSettings s;
  s.spacing = { h[0], h[1], h[2] };
  s.boundary = BoundaryMode::Clamp;
  s.kernel = KernelType::Sobel;
  const auto sob = run<double, double>(s, ramp, d, 1);
  s.kernel = KernelType::Laplacian;
  const auto lapR = run<double, double>(s, ramp, d, 1);
  const auto lapQ = run<double, double>(s, quad, d, 1);
  const double slope = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  for (int z = 1; z + 1 < d.z; ++z)
    for (int y = 1; y + 1 < d.y; ++y)
      for (int x = 1; x + 1 < d.x; ++x)
      {
        const std::size_t i = (static_cast<std::size_t>(z) * d.y + y) * d.x + x;
        ASSERT_NEAR(sob[i], slope, 1e-9);
        ASSERT_NEAR(lapR[i], 0.0, 1e-9);
        ASSERT_NEAR(lapQ[i], 5.0, 1e-9);
      }
}

TEST(Convolution, NaNAndClamping)
{
  const Dims d{ 5, 5, 5 };
  std::vector<float> in(d.count(), 10.0f);
  in[62] = std::numeric_limits<float>::quiet_NaN(); // the centre
  ConvolutionSettings s;
  s.kernel = KernelType::Median;
  s.boundary = BoundaryMode::Clamp;
  auto med = run<float, float>(s, in, d, 1);
  for (float v : med)
  {
    EXPECT_EQ(v, 10.0f); // NaN ignored by the median
  }
  s.kernel = KernelType::Box;
  auto box = run<float, float>(s, in, d, 1);
  EXPECT_TRUE(std::isnan(box[62]));
  EXPECT_TRUE(std::isnan(box[61]));
  EXPECT_EQ(box[0], 10.0f);
  std::vector<float> all(d.count(), std::numeric_limits<float>::quiet_NaN());
  s.kernel = KernelType::Median;
  for (float v : run<float, float>(s, all, d, 1))
  {
    EXPECT_TRUE(std::isnan(v));
  }
  // Sharpen overshoot into uint8 clamps at 0 and 255.
  std::vector<std::uint8_t> step(d.count());
  for (int i = 0; i < d.count(); ++i)
  {
    step[i] = (i % 5) < 2 ? 0 : 255;
  }
  s.kernel = KernelType::Sharpen;
  s.sharpenAmount = 3;
  s.standardDeviation = { 1, 1, 1 };
  s.radiusFactor = 2;
  const auto sh = run<std::uint8_t, std::uint8_t>(s, step, d, 1);
  const auto shf = run<std::uint8_t, float>(s, step, d, 1);
  bool over = false, under = false;
  for (int i = 0; i < d.count(); ++i)
  {
    over = over || shf[i] > 255.5f;
    under = under || shf[i] < -0.5f;
    const float want = std::min(255.0f, std::max(0.0f, std::floor(shf[i] + 0.5f)));
    EXPECT_NEAR(sh[i], want, 1.0f);
  }
  EXPECT_TRUE(over && under);
}

TEST(Convolution, BadInputIsAClearError)
{
  const Dims d{ 8, 8, 8 };
  const auto in = random_image<std::uint8_t>(d, 1, 3);
  auto error_of = [&](const ConvolutionSettings& s) {
    voxx::ConvolutionStatus st;
    run<std::uint8_t, std::uint8_t>(s, in, d, 1, 2, &st);
    EXPECT_FALSE(st.ok);
    EXPECT_FALSE(st.aborted);
    return st.error;
  };
  ConvolutionSettings s;
  s.kernel = KernelType::Box;
  s.kernelSize = { 4, 3, 3 };
  EXPECT_NE(error_of(s).find("odd"), std::string::npos);
  s.kernel = KernelType::Median;
  s.kernelSize = { 3, 0, 3 };
  EXPECT_NE(error_of(s).find("odd"), std::string::npos);
  s = ConvolutionSettings{};
  s.kernel = KernelType::Custom;
  EXPECT_NE(error_of(s).find("empty"), std::string::npos);
  s.coefficients.assign(26, 1.0);
  EXPECT_NE(error_of(s).find("27"), std::string::npos);
  s.coefficients.assign(27, 1.0);
  s.coefficients[5] = std::nan("");
  EXPECT_NE(error_of(s).find("finite"), std::string::npos);
  s = ConvolutionSettings{};
  s.standardDeviation = { 1, 0, 1 };
  EXPECT_NE(error_of(s).find("standard deviation along y"), std::string::npos);
  s.standardDeviation = { 1, -2, 1 };
  EXPECT_NE(error_of(s).find("standard deviation along y"), std::string::npos);
  s.standardDeviation = { 1, 1, 1 };
  s.radiusFactor = 0;
  EXPECT_NE(error_of(s).find("radius factor"), std::string::npos);
  s.radiusFactor = 3;
  s.standardDeviation = { 5, 1, 1 }; // 31 voxels > 8
  EXPECT_NE(error_of(s).find("only 8"), std::string::npos);
  s.standardDeviation = { 1e300, 1, 1 };
  EXPECT_NE(error_of(s).find("larger than the image"), std::string::npos);
  s = ConvolutionSettings{};
  s.kernel = KernelType::Box;
  s.kernelSize = { 9, 3, 3 };
  EXPECT_NE(error_of(s).find("only 8"), std::string::npos);
  s.kernelSize = { 3, 3, 3 };
  s.dimensionality = 4;
  EXPECT_NE(error_of(s).find("dimensionality"), std::string::npos);
  s.dimensionality = 3;
  s.spacing = { 1, 0, 1 };
  EXPECT_NE(error_of(s).find("spacing"), std::string::npos);
  // A 2D filter ignores the z size of box/median, but a custom kernel with depth is an error.
  s = ConvolutionSettings{};
  s.dimensionality = 2;
  s.kernel = KernelType::Custom;
  s.coefficients.assign(27, 1.0);
  EXPECT_NE(error_of(s).find("2D"), std::string::npos);
  // A single slice in 3D: the message points at dimensionality 2.
  const Dims flat{ 8, 8, 1 };
  std::vector<float> f(flat.count(), 1.0f);
  voxx::ConvolutionStatus st;
  ConvolutionSettings g3;
  run<float, float>(g3, f, flat, 1, 1, &st);
  EXPECT_NE(st.error.find("dimensionality 2"), std::string::npos) << st.error;
  g3.dimensionality = 2;
  run<float, float>(g3, f, flat, 1, 1, &st);
  EXPECT_TRUE(st.ok) << st.error;

  // An input that does not cover the kernel's reach.
  std::vector<std::uint8_t> out(d.count());
  const Extent6 whole = whole_of(d);
  const Extent6 half{ 0, 7, 0, 7, 0, 3 };
  const auto bad = voxx::convolve<std::uint8_t, std::uint8_t>(ConvolutionSettings{},
    voxx::ImageSpan<const std::uint8_t>{ in.data(), half, 1 }, whole,
    voxx::ImageSpan<std::uint8_t>{ out.data(), whole, 1 });
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.error.find("does not cover"), std::string::npos) << bad.error;
}

TEST(Convolution, ProgressAndAbort)
{
  const Dims d{ 64, 64, 64 };
  const auto in = random_image<std::uint16_t>(d, 1, 4);
  std::vector<std::uint16_t> out(in.size(), 0);
  ConvolutionSettings s;
  s.kernel = KernelType::Median;
  s.kernelSize = { 5, 5, 5 };
  voxx::ConvolutionRun r;
  r.threads = 2;
  std::vector<double> seen;
  r.progress = [&](double f) {
    seen.push_back(f);
    return true;
  };
  auto st = voxx::convolve<std::uint16_t, std::uint16_t>(s,
    voxx::ImageSpan<const std::uint16_t>{ in.data(), whole_of(d), 1 }, whole_of(d),
    voxx::ImageSpan<std::uint16_t>{ out.data(), whole_of(d), 1 }, r);
  ASSERT_TRUE(st.ok);
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_GE(seen.front(), 0.0);
  EXPECT_LE(seen.back(), 1.0);
  // Abort at the first report: the run stops early and says so.
  std::fill(out.begin(), out.end(), 0);
  int calls = 0;
  r.progress = [&](double) {
    ++calls;
    return false;
  };
  st = voxx::convolve<std::uint16_t, std::uint16_t>(s,
    voxx::ImageSpan<const std::uint16_t>{ in.data(), whole_of(d), 1 }, whole_of(d),
    voxx::ImageSpan<std::uint16_t>{ out.data(), whole_of(d), 1 }, r);
  EXPECT_FALSE(st.ok);
  EXPECT_TRUE(st.aborted);
  EXPECT_EQ(calls, 1);
  // Most of the output was never written (the workers stop at their next block of rows).
  const auto untouched = std::count(out.begin(), out.end(), std::uint16_t(0));
  EXPECT_GT(untouched, static_cast<long>(out.size() / 2));
}

TEST(Convolution, BoundaryIndex)
{
  using voxx::boundary_index;
  // n = 4: a b c d
  EXPECT_EQ(boundary_index(-1, 4, BoundaryMode::Zero), -1);
  EXPECT_EQ(boundary_index(4, 4, BoundaryMode::Clamp), 3);
  EXPECT_EQ(boundary_index(-2, 4, BoundaryMode::Clamp), 0);
  EXPECT_EQ(boundary_index(-1, 4, BoundaryMode::Mirror), 1);
  EXPECT_EQ(boundary_index(-3, 4, BoundaryMode::Mirror), 3);
  EXPECT_EQ(boundary_index(4, 4, BoundaryMode::Mirror), 2);
  EXPECT_EQ(boundary_index(-1, 4, BoundaryMode::Wrap), 3);
  EXPECT_EQ(boundary_index(9, 4, BoundaryMode::Wrap), 1);
  EXPECT_EQ(boundary_index(-5, 1, BoundaryMode::Mirror), 0);
  for (int i = -20; i < 24; ++i)
  {
    for (BoundaryMode b : kModes)
    {
      EXPECT_EQ(boundary_index(i, 4, b), ref_index(i, 4, b)) << i;
    }
  }
}
