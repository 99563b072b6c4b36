// Kernel construction and validation for voxx::convolve (see Convolution.h).
#include "Convolution/Convolution.h"
#include "Convolution/ConvolutionArithmetic.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace voxx
{

const char* kernel_type_name(KernelType t)
{
  switch (t)
  {
    case KernelType::Gaussian:
      return "Gaussian";
    case KernelType::Box:
      return "Box";
    case KernelType::Laplacian:
      return "Laplacian";
    case KernelType::Sharpen:
      return "Sharpen";
    case KernelType::Sobel:
      return "Sobel";
    case KernelType::Median:
      return "Median";
    case KernelType::Custom:
      return "Custom";
  }
  return "unknown";
}

const char* boundary_mode_name(BoundaryMode b)
{
  switch (b)
  {
    case BoundaryMode::Zero:
      return "Zero";
    case BoundaryMode::Clamp:
      return "Clamp";
    case BoundaryMode::Mirror:
      return "Mirror";
    case BoundaryMode::Wrap:
      return "Wrap";
  }
  return "unknown";
}

std::int64_t boundary_index(std::int64_t i, std::int64_t n, BoundaryMode b)
{
  static_assert(int(BoundaryMode::Zero) == conv::PolicyZero && int(BoundaryMode::Clamp) == conv::PolicyClamp &&
      int(BoundaryMode::Mirror) == conv::PolicyMirror && int(BoundaryMode::Wrap) == conv::PolicyWrap,
    "the shared policy numbers follow BoundaryMode");
  return conv::boundary_map(i, n, static_cast<int>(b)); // shared with the CUDA twin
}

Extent6 required_input_extent(
  const std::array<int, 3>& radius, BoundaryMode b, const Extent6& whole, const Extent6& outExtent)
{
  Extent6 e = outExtent;
  for (int a = 0; a < 3; ++a)
  {
    const std::int64_t lo = outExtent[2 * a] - radius[a];
    const std::int64_t hi = outExtent[2 * a + 1] + radius[a];
    const bool leaves = lo < whole[2 * a] || hi > whole[2 * a + 1];
    if (b == BoundaryMode::Wrap && leaves)
    {
      e[2 * a] = whole[2 * a];
      e[2 * a + 1] = whole[2 * a + 1];
    }
    else
    {
      e[2 * a] = std::max(lo, whole[2 * a]);
      e[2 * a + 1] = std::min(hi, whole[2 * a + 1]);
    }
  }
  return e;
}

namespace
{
const char* const kAxis[3] = { "x", "y", "z" };

std::vector<double> gaussian_weights(double sigmaVoxels, int radius)
{
  std::vector<double> w(2 * radius + 1);
  double sum = 0;
  for (int k = -radius; k <= radius; ++k)
  {
    const double v = std::exp(-0.5 * (k * k) / (sigmaVoxels * sigmaVoxels));
    w[k + radius] = v;
    sum += v;
  }
  for (double& v : w)
  {
    v /= sum;
  }
  return w;
}

// Tries to write K (sizes n[3], x fastest) as a(x) b(y) c(z); true when it factors to within
// a relative 1e-12 of its largest coefficient.
bool factor_kernel(const std::vector<double>& K, const std::array<int, 3>& n,
  std::array<std::vector<double>, 3>& f)
{
  std::size_t best = 0;
  for (std::size_t i = 1; i < K.size(); ++i)
  {
    if (std::abs(K[i]) > std::abs(K[best]))
    {
      best = i;
    }
  }
  const double peak = K[best];
  if (peak == 0)
  {
    return false; // all zero: nothing to gain, the general path handles it
  }
  const int i0 = static_cast<int>(best % n[0]);
  const int j0 = static_cast<int>((best / n[0]) % n[1]);
  const int k0 = static_cast<int>(best / (static_cast<std::size_t>(n[0]) * n[1]));
  auto at = [&](int i, int j, int k) { return K[(static_cast<std::size_t>(k) * n[1] + j) * n[0] + i]; };
  f[0].assign(n[0], 0);
  f[1].assign(n[1], 0);
  f[2].assign(n[2], 0);
  for (int i = 0; i < n[0]; ++i)
  {
    f[0][i] = at(i, j0, k0); // carries the scale
  }
  for (int j = 0; j < n[1]; ++j)
  {
    f[1][j] = at(i0, j, k0) / peak;
  }
  for (int k = 0; k < n[2]; ++k)
  {
    f[2][k] = at(i0, j0, k) / peak;
  }
  const double tol = 1e-12 * std::abs(peak);
  for (int k = 0; k < n[2]; ++k)
  {
    for (int j = 0; j < n[1]; ++j)
    {
      for (int i = 0; i < n[0]; ++i)
      {
        if (std::abs(at(i, j, k) - f[0][i] * f[1][j] * f[2][k]) > tol)
        {
          return false;
        }
      }
    }
  }
  return true;
}

bool finite_positive(double v)
{
  return std::isfinite(v) && v > 0;
}
} // namespace

std::string build_kernel(
  const ConvolutionSettings& s, const std::array<std::int64_t, 3>& wholeDims, BuiltKernel& out)
{
  out = BuiltKernel{};
  out.type = s.kernel;
  std::ostringstream err;
  if (s.dimensionality != 2 && s.dimensionality != 3)
  {
    err << "dimensionality must be 2 (per slice) or 3, not " << s.dimensionality;
    return err.str();
  }
  const int axes = s.dimensionality; // axes the kernel extends along
  for (int a = 0; a < 3; ++a)
  {
    if (wholeDims[a] < 1)
    {
      return "the image is empty";
    }
    if (!finite_positive(s.spacing[a]))
    {
      err << "the image spacing along " << kAxis[a] << " is " << s.spacing[a]
          << "; it must be finite and > 0";
      return err.str();
    }
  }

  std::array<int, 3> size{ 1, 1, 1 }; // kernel size per axis (2 r + 1)
  switch (s.kernel)
  {
    case KernelType::Gaussian:
    case KernelType::Sharpen:
    {
      if (!finite_positive(s.radiusFactor))
      {
        err << "the radius factor is " << s.radiusFactor << "; it must be finite and > 0";
        return err.str();
      }
      if (s.kernel == KernelType::Sharpen && !std::isfinite(s.sharpenAmount))
      {
        return "the sharpen amount must be finite";
      }
      out.separable = true;
      for (int a = 0; a < 3; ++a)
      {
        if (a >= axes)
        {
          out.factors[a] = { 1.0 };
          continue;
        }
        const double sigma = s.standardDeviation[a];
        if (!finite_positive(sigma))
        {
          err << "the standard deviation along " << kAxis[a] << " is " << sigma
              << "; it must be finite and > 0 (world units)";
          return err.str();
        }
        const double sv = sigma / s.spacing[a];
        const double r = std::ceil(s.radiusFactor * sv);
        if (r > 1e6)
        {
          err << "the Gaussian along " << kAxis[a] << " would be " << r
              << " voxels wide: far larger than the image";
          return err.str();
        }
        out.radius[a] = static_cast<int>(r);
        out.factors[a] = gaussian_weights(sv, out.radius[a]);
      }
      out.sharpenAmount = s.kernel == KernelType::Sharpen ? s.sharpenAmount : 0.0;
      break;
    }
    case KernelType::Box:
    case KernelType::Median:
    case KernelType::Custom:
    {
      for (int a = 0; a < axes; ++a)
      {
        const int n = s.kernelSize[a];
        if (n < 1 || n % 2 == 0)
        {
          err << "the kernel size along " << kAxis[a] << " is " << n
              << "; it must be odd and >= 1 (the kernel needs a centre voxel)";
          return err.str();
        }
        size[a] = n;
        out.radius[a] = (n - 1) / 2;
      }
      if (s.kernel == KernelType::Custom && axes == 2 && s.kernelSize[2] != 1)
      {
        err << "a custom kernel of size " << s.kernelSize[0] << " x " << s.kernelSize[1]
            << " x " << s.kernelSize[2] << " is 3D, but the filter is 2D (per slice)";
        return err.str();
      }
      if (s.kernel == KernelType::Box)
      {
        out.separable = true;
        for (int a = 0; a < 3; ++a)
        {
          out.factors[a].assign(size[a], 1.0 / size[a]);
        }
      }
      else if (s.kernel == KernelType::Custom)
      {
        const std::size_t count = static_cast<std::size_t>(size[0]) * size[1] * size[2];
        if (s.coefficients.empty())
        {
          return "the custom kernel is empty: give its coefficients";
        }
        if (s.coefficients.size() != count)
        {
          err << "the custom kernel has " << s.coefficients.size() << " coefficients, but its size "
              << size[0] << " x " << size[1] << " x " << size[2] << " needs " << count;
          return err.str();
        }
        for (std::size_t i = 0; i < count; ++i)
        {
          if (!std::isfinite(s.coefficients[i]))
          {
            err << "custom kernel coefficient " << i << " is " << s.coefficients[i]
                << "; all must be finite";
            return err.str();
          }
        }
        out.separable = factor_kernel(s.coefficients, size, out.factors);
        if (!out.separable)
        {
          out.full = { s.coefficients };
        }
      }
      break;
    }
    case KernelType::Laplacian:
    case KernelType::Sobel:
    {
      for (int a = 0; a < axes; ++a)
      {
        size[a] = 3;
        out.radius[a] = 1;
      }
      auto idx = [&](int i, int j, int k) { return (k * size[1] + j) * size[0] + i; };
      const std::size_t count = static_cast<std::size_t>(size[0]) * size[1] * size[2];
      if (s.kernel == KernelType::Laplacian)
      {
        std::vector<double> K(count, 0.0);
        const int c[3] = { out.radius[0], out.radius[1], out.radius[2] };
        for (int a = 0; a < axes; ++a)
        {
          const double w = 1.0 / (s.spacing[a] * s.spacing[a]);
          int lo[3] = { c[0], c[1], c[2] };
          int hi[3] = { c[0], c[1], c[2] };
          lo[a] -= 1;
          hi[a] += 1;
          K[idx(lo[0], lo[1], lo[2])] += w;
          K[idx(hi[0], hi[1], hi[2])] += w;
          K[idx(c[0], c[1], c[2])] -= 2 * w;
        }
        out.full = { K };
      }
      else
      {
        // Gradient along axis a: out = (in(x + e_a) - in(x - e_a)) / (2 h_a), smoothed across.
        // As a convolution (out(x) = sum K(k) in(x - k)), the +e_a sample is at k = -1.
        for (int a = 0; a < axes; ++a)
        {
          std::vector<double> K(count, 0.0);
          for (int k = 0; k < size[2]; ++k)
          {
            for (int j = 0; j < size[1]; ++j)
            {
              for (int i = 0; i < size[0]; ++i)
              {
                const int pos[3] = { i, j, k };
                double w = 1.0;
                for (int b = 0; b < axes; ++b)
                {
                  if (b == a)
                  {
                    w *= pos[b] == 0 ? 1.0 / (2 * s.spacing[a]) : pos[b] == 2 ? -1.0 / (2 * s.spacing[a]) : 0.0;
                  }
                  else
                  {
                    w *= pos[b] == 1 ? 0.5 : 0.25;
                  }
                }
                K[idx(i, j, k)] = w;
              }
            }
          }
          out.full.push_back(K);
        }
      }
      break;
    }
    default:
      return "unknown kernel type";
  }

  for (int a = 0; a < 3; ++a)
  {
    const std::int64_t width = 2 * static_cast<std::int64_t>(out.radius[a]) + 1;
    if (width > wholeDims[a])
    {
      err << "the " << kernel_type_name(s.kernel) << " kernel is " << width << " voxels along "
          << kAxis[a] << " but the image has only " << wholeDims[a];
      if (a == 2 && axes == 3)
      {
        err << " (for a single slice or a thin stack use dimensionality 2)";
      }
      else if (s.kernel == KernelType::Gaussian || s.kernel == KernelType::Sharpen)
      {
        err << " (reduce the standard deviation or the radius factor)";
      }
      return err.str();
    }
  }
  return std::string();
}

} // namespace voxx
