#include "Phantom/NucleiPhantom.h"

#include "Phantom/PhantomRandom.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <new>
#include <sstream>
#include <thread>

namespace voxx
{
namespace
{

constexpr double kPi = 3.14159265358979323846;
// Channel 2 keeps a faint nucleoplasm signal under its spots; channel 3's halo is dimmer than
// the stains (fractions of peakIntensity).
constexpr double kPunctaNucleoplasm = 0.1;
constexpr double kCytoplasmLevel = 0.3;
constexpr int kMaxNuclei = 100000;
constexpr int kMaxPuncta = 1000;
// Placement gets this share of the progress range, the slices the rest.
constexpr double kPlacementShare = 0.05;

bool finite(double v)
{
  return std::isfinite(v);
}

// M = R diag((a + inflate)^2) R^T: the inverse of the ellipsoid's quadratic form.
void ellipsoid_inverse_form(const Nucleus& n, double inflate, double m[9])
{
  const double* r = n.rotation.data();
  double a2[3];
  for (int k = 0; k < 3; ++k)
  {
    const double a = n.semiAxes[k] + inflate;
    a2[k] = a * a;
  }
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      m[3 * i + j] =
        r[3 * i + 0] * a2[0] * r[3 * j + 0] + r[3 * i + 1] * a2[1] * r[3 * j + 1] +
        r[3 * i + 2] * a2[2] * r[3 * j + 2];
    }
  }
}

// r^T C^{-1} r for symmetric positive definite C (Cramer's rule).
double quadratic_inverse(const double c[9], const double r[3])
{
  const double c00 = c[4] * c[8] - c[5] * c[7];
  const double c01 = c[5] * c[6] - c[3] * c[8];
  const double c02 = c[3] * c[7] - c[4] * c[6];
  const double det = c[0] * c00 + c[1] * c01 + c[2] * c02;
  if (!(det > 0.0))
  {
    return std::numeric_limits<double>::infinity();
  }
  double inv[9];
  inv[0] = c00;
  inv[1] = c[2] * c[7] - c[1] * c[8];
  inv[2] = c[1] * c[5] - c[2] * c[4];
  inv[3] = c01;
  inv[4] = c[0] * c[8] - c[2] * c[6];
  inv[5] = c[2] * c[3] - c[0] * c[5];
  inv[6] = c02;
  inv[7] = c[1] * c[6] - c[0] * c[7];
  inv[8] = c[0] * c[4] - c[1] * c[3];
  double s = 0.0;
  for (int i = 0; i < 3; ++i)
  {
    s += r[i] * (inv[3 * i + 0] * r[0] + inv[3 * i + 1] * r[1] + inv[3 * i + 2] * r[2]);
  }
  return s / det;
}

double max_axis(const Nucleus& n)
{
  return std::max({ n.semiAxes[0], n.semiAxes[1], n.semiAxes[2] });
}

double min_axis(const Nucleus& n)
{
  return std::min({ n.semiAxes[0], n.semiAxes[1], n.semiAxes[2] });
}

// Half-widths of the nucleus's axis-aligned bounding box.
std::array<double, 3> half_extents(const Nucleus& n)
{
  std::array<double, 3> h{};
  for (int k = 0; k < 3; ++k)
  {
    double s = 0.0;
    for (int j = 0; j < 3; ++j)
    {
      const double v = n.rotation[3 * k + j] * n.semiAxes[j];
      s += v * v;
    }
    h[k] = std::sqrt(s);
  }
  return h;
}

// Uniformly random rotation from a uniformly random unit quaternion (Shoemake).
std::array<double, 9> random_rotation(PhantomRandom& rng)
{
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double s1 = std::sqrt(1.0 - u1), s2 = std::sqrt(u1);
  const double x = s1 * std::sin(2 * kPi * u2), y = s1 * std::cos(2 * kPi * u2);
  const double z = s2 * std::sin(2 * kPi * u3), w = s2 * std::cos(2 * kPi * u3);
  return { 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
    2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
    2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y) };
}

std::uint64_t checked_voxels(const int dims[3])
{
  std::uint64_t n = 1;
  for (int k = 0; k < 3; ++k)
  {
    if (dims[k] < 1)
    {
      return 0;
    }
    const auto d = static_cast<std::uint64_t>(dims[k]);
    if (n > std::numeric_limits<std::uint64_t>::max() / d)
    {
      return 0;
    }
    n *= d;
  }
  return n;
}

// Uniform grid over nucleus centres so that placement checks only nearby nuclei.
class PlacementGrid
{
public:
  PlacementGrid(const double length[3], double reach)
  {
    this->Cell = std::max(reach, 1e-9);
    for (;;)
    {
      double cells = 1.0;
      for (int k = 0; k < 3; ++k)
      {
        this->Dims[k] = static_cast<int>(std::min(length[k] / this->Cell, 1e6)) + 1;
        cells *= this->Dims[k];
      }
      if (cells <= double(1 << 21))
      {
        break;
      }
      this->Cell *= std::cbrt(cells / double(1 << 21)) * 1.01;
    }
    this->Cells.resize(static_cast<std::size_t>(this->Dims[0]) * this->Dims[1] * this->Dims[2]);
  }

  void insert(const std::array<double, 3>& c, int index) { this->Cells[this->cell_of(c)].push_back(index); }

  // Calls f(index) for every stored nucleus in the 27 cells around c; stops when f is true.
  template <typename F>
  bool any_near(const std::array<double, 3>& c, F&& f) const
  {
    int ijk[3];
    for (int k = 0; k < 3; ++k)
    {
      ijk[k] = this->coord(c[k], k);
    }
    for (int dz = -1; dz <= 1; ++dz)
    {
      const int z = ijk[2] + dz;
      if (z < 0 || z >= this->Dims[2])
        continue;
      for (int dy = -1; dy <= 1; ++dy)
      {
        const int y = ijk[1] + dy;
        if (y < 0 || y >= this->Dims[1])
          continue;
        for (int dx = -1; dx <= 1; ++dx)
        {
          const int x = ijk[0] + dx;
          if (x < 0 || x >= this->Dims[0])
            continue;
          const auto& cell =
            this->Cells[(static_cast<std::size_t>(z) * this->Dims[1] + y) * this->Dims[0] + x];
          for (int index : cell)
          {
            if (f(index))
            {
              return true;
            }
          }
        }
      }
    }
    return false;
  }

private:
  int coord(double v, int k) const
  {
    const double c = std::floor(v / this->Cell);
    return static_cast<int>(std::clamp(c, 0.0, double(this->Dims[k] - 1)));
  }
  std::size_t cell_of(const std::array<double, 3>& c) const
  {
    return (static_cast<std::size_t>(this->coord(c[2], 2)) * this->Dims[1] + this->coord(c[1], 1)) *
      this->Dims[0] +
      this->coord(c[0], 0);
  }

  double Cell = 1.0;
  int Dims[3] = { 1, 1, 1 };
  std::vector<std::vector<int>> Cells;
};

// Rejection sampling of non-overlapping (unless allowTouching) ellipsoids.
// Returns false only when aborted.
bool place_nuclei(const NucleiPhantomParams& p, std::vector<Nucleus>& nuclei, std::string& warning,
  const PhantomProgress& progress)
{
  PhantomRandom rng(p.seed, 0);
  double length[3];
  for (int k = 0; k < 3; ++k)
  {
    length[k] = (p.dims[k] - 1) * p.spacing[k];
  }
  const double inflate = 0.5 * p.minimumGap;
  PlacementGrid grid(length, 2.0 * (p.radiusMax + inflate));
  nuclei.clear();
  nuclei.reserve(static_cast<std::size_t>(p.numberOfNuclei));

  for (int n = 0; n < p.numberOfNuclei; ++n)
  {
    if (progress && !progress(kPlacementShare * n / p.numberOfNuclei))
    {
      return false;
    }
    bool placed = false;
    Nucleus candidate;
    for (int attempt = 0; attempt < p.maxPlacementAttempts && !placed; ++attempt)
    {
      for (int k = 0; k < 3; ++k)
      {
        candidate.semiAxes[k] = rng.uniform(p.radiusMin, p.radiusMax);
      }
      if (p.randomOrientation)
      {
        candidate.rotation = random_rotation(rng);
      }
      const std::array<double, 3> h = half_extents(candidate);
      bool fits = true;
      for (int k = 0; k < 3; ++k)
      {
        const double lo = p.requireInside ? h[k] : 0.0;
        const double hi = p.requireInside ? length[k] - h[k] : length[k];
        if (hi < lo)
        {
          fits = false;
          break;
        }
        candidate.center[k] = rng.uniform(lo, hi);
      }
      if (!fits)
      {
        continue;
      }
      if (!p.allowTouching &&
        grid.any_near(candidate.center,
          [&](int other) { return nuclei_overlap(candidate, nuclei[other], inflate); }))
      {
        continue;
      }
      placed = true;
    }
    if (!placed)
    {
      // Later nuclei would face the same crowding: stop here instead of burning attempts.
      break;
    }
    candidate.label = static_cast<std::int32_t>(nuclei.size() + 1);
    for (int c = 0; c < 4; ++c)
    {
      candidate.brightness[c] = 1.0 - p.brightnessVariation * rng.uniform();
    }
    candidate.puncta.clear();
    for (int s = 0; s < p.punctaPerNucleus; ++s)
    {
      // Uniform in the ball of normalized radius 0.7, then mapped into the ellipsoid.
      double u[3], u2;
      do
      {
        for (double& v : u)
        {
          v = rng.uniform(-1.0, 1.0);
        }
        u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
      } while (u2 > 1.0);
      std::array<double, 3> world = candidate.center;
      for (int i = 0; i < 3; ++i)
      {
        for (int j = 0; j < 3; ++j)
        {
          world[i] += candidate.rotation[3 * i + j] * 0.7 * u[j] * candidate.semiAxes[j];
        }
      }
      candidate.puncta.push_back(world);
    }
    grid.insert(candidate.center, static_cast<int>(nuclei.size()));
    nuclei.push_back(candidate);
  }
  if (static_cast<int>(nuclei.size()) < p.numberOfNuclei)
  {
    std::ostringstream msg;
    msg << "placed " << nuclei.size() << " of " << p.numberOfNuclei << " nuclei: no room for more after "
        << p.maxPlacementAttempts << " attempts"
        << (p.requireInside ? " (nuclei must lie wholly inside the volume)" : "");
    warning = msg.str();
  }
  return true;
}

// A nucleus prepared for rasterization: inverse rotation, reciprocal axes, voxel box.
struct Prepared
{
  const Nucleus* nucleus = nullptr;
  double rt[9] = {};   // rotation transpose: local = rt * (p - c)
  double invA[3] = {}; // 1 / a
  double invA2[3] = {}; // 1 / a^2
  double minAxis = 0.0;
  int lo[3] = {}, hi[3] = {}; // inclusive voxel box; empty when lo > hi
};

class SliceRenderer
{
public:
  SliceRenderer(const NucleiPhantomParams& p, const std::vector<Nucleus>& nuclei)
    : P(p)
  {
    this->Nx = p.dims[0];
    this->Ny = p.dims[1];
    this->Nc = p.numberOfChannels;
    this->EdgeWidth = p.edgeWidth;
    // The envelope is the Gaussian shell blurred by the same edge as the stain
    // (erfc(d/w) is a Gaussian blur of sigma w/sqrt(2)).
    const double sigmaShell = p.envelopeThickness / (2.0 * std::sqrt(2.0 * std::log(2.0)));
    const double sigmaEnv = std::sqrt(sigmaShell * sigmaShell + 0.5 * p.edgeWidth * p.edgeWidth);
    this->InvTwoSigmaEnv2 = 1.0 / (2.0 * sigmaEnv * sigmaEnv);
    this->InvTwoSigmaPuncta2 = 1.0 / (2.0 * p.punctaSigma * p.punctaSigma);
    this->PunctaReach2 = 16.0 * p.punctaSigma * p.punctaSigma;
    this->Cytoplasm = this->Nc >= 4 && p.cytoplasmThickness > 0.0;
    this->CytoWidth = std::max(p.edgeWidth, 0.25 * p.cytoplasmThickness);
    this->InnerMargin = 3.0 * p.edgeWidth;
    if (this->Nc >= 2)
    {
      this->InnerMargin = std::max(this->InnerMargin, 4.0 * sigmaEnv);
    }
    this->OuterMargin =
      this->Cytoplasm ? p.cytoplasmThickness + 3.0 * this->CytoWidth : this->InnerMargin;
    this->Noisy = p.peakPhotons > 0.0;
    this->Gain = this->Noisy ? p.peakIntensity / p.peakPhotons : 1.0;
    if (!(this->Gain > 0.0))
    {
      this->Noisy = false; // peakIntensity 0: no signal to count photons of
    }

    for (const Nucleus& n : nuclei)
    {
      Prepared q;
      q.nucleus = &n;
      for (int i = 0; i < 3; ++i)
      {
        for (int j = 0; j < 3; ++j)
        {
          q.rt[3 * i + j] = n.rotation[3 * j + i];
        }
        q.invA[i] = 1.0 / n.semiAxes[i];
        q.invA2[i] = q.invA[i] * q.invA[i];
      }
      q.minAxis = min_axis(n);
      // The distance estimate below falls short of the true distance away from the axes:
      // give the box some slack so the halo is not cut.
      const std::array<double, 3> h = half_extents(n);
      for (int k = 0; k < 3; ++k)
      {
        const double reach = h[k] + 1.25 * this->OuterMargin;
        const double lo = std::ceil((n.center[k] - reach) / p.spacing[k]);
        const double hi = std::floor((n.center[k] + reach) / p.spacing[k]);
        q.lo[k] = static_cast<int>(std::clamp(lo, 0.0, double(p.dims[k])));
        q.hi[k] = static_cast<int>(std::clamp(hi, -1.0, double(p.dims[k] - 1)));
      }
      this->Nuclei.push_back(q);
    }
  }

  struct Scratch
  {
    std::vector<float> channel[4];
    std::vector<float> mask;   // max stain edge value, to keep cytoplasm out of nuclei
    std::vector<double> best; // smallest normalized radius^2 seen, for labels
  };

  void render(int k, Scratch& s, std::uint16_t* out, std::int32_t* labels) const
  {
    const std::size_t npix = static_cast<std::size_t>(this->Nx) * this->Ny;
    for (int c = 0; c < this->Nc; ++c)
    {
      s.channel[c].assign(npix, 0.0f);
    }
    if (this->Cytoplasm)
    {
      s.mask.assign(npix, 0.0f);
    }
    if (labels)
    {
      s.best.assign(npix, 1.0);
      std::fill(labels, labels + npix, 0);
    }
    const double sx = this->P.spacing[0], sy = this->P.spacing[1];
    const double z = k * this->P.spacing[2];
    for (const Prepared& q : this->Nuclei)
    {
      if (k < q.lo[2] || k > q.hi[2])
      {
        continue;
      }
      const Nucleus& n = *q.nucleus;
      const double dz = z - n.center[2];
      for (int j = q.lo[1]; j <= q.hi[1]; ++j)
      {
        const double dy = j * sy - n.center[1];
        double base[3];
        for (int a = 0; a < 3; ++a)
        {
          base[a] = q.rt[3 * a + 1] * dy + q.rt[3 * a + 2] * dz;
        }
        for (int i = q.lo[0]; i <= q.hi[0]; ++i)
        {
          const double dx = i * sx - n.center[0];
          double r2 = 0.0, g2 = 0.0;
          for (int a = 0; a < 3; ++a)
          {
            const double l = q.rt[3 * a] * dx + base[a];
            const double u = l * q.invA[a];
            const double v = l * q.invA2[a];
            r2 += u * u;
            g2 += v * v;
          }
          // Signed distance to the surface, to first order: (r - 1) / |grad r|, exact on the
          // axes, with |grad r| = |l / a^2| / r.
          const double r = std::sqrt(r2);
          const double d = g2 > 1e-24 ? (r - 1.0) * r / std::sqrt(g2) : -q.minAxis;
          if (d > this->OuterMargin)
          {
            continue;
          }
          const std::size_t idx = static_cast<std::size_t>(j) * this->Nx + i;
          if (labels && r2 < s.best[idx])
          {
            s.best[idx] = r2;
            labels[idx] = n.label;
          }
          if (d <= this->InnerMargin)
          {
            const double e = this->edge(d);
            this->raise(s.channel[0][idx], n.brightness[0] * e);
            if (this->Cytoplasm)
            {
              this->raise(s.mask[idx], e);
            }
            if (this->Nc >= 2)
            {
              this->raise(s.channel[1][idx], n.brightness[1] * std::exp(-d * d * this->InvTwoSigmaEnv2));
            }
            if (this->Nc >= 3)
            {
              double spots = kPunctaNucleoplasm * e;
              const double px = i * sx, py = j * sy;
              for (const auto& c : n.puncta)
              {
                const double ex = px - c[0], ey = py - c[1], ez = z - c[2];
                const double dist2 = ex * ex + ey * ey + ez * ez;
                if (dist2 < this->PunctaReach2)
                {
                  spots += std::exp(-dist2 * this->InvTwoSigmaPuncta2);
                }
              }
              this->raise(s.channel[2][idx], n.brightness[2] * std::min(1.0, spots));
            }
          }
          if (this->Cytoplasm)
          {
            const double halo = kCytoplasmLevel * n.brightness[3] * 0.5 *
              std::erfc((d - this->P.cytoplasmThickness) / this->CytoWidth);
            this->raise(s.channel[3][idx], halo);
          }
        }
      }
    }
    if (this->Cytoplasm)
    {
      for (std::size_t idx = 0; idx < npix; ++idx)
      {
        s.channel[3][idx] *= 1.0f - s.mask[idx];
      }
    }

    // Each slice has its own random stream: the bytes do not depend on the thread count.
    PhantomRandom rng(this->P.seed, static_cast<std::uint64_t>(k) + 1);
    const double bg = this->P.background, peak = this->P.peakIntensity;
    const double readNoise = this->P.readNoise;
    std::uint16_t* o = out;
    for (std::size_t idx = 0; idx < npix; ++idx)
    {
      for (int c = 0; c < this->Nc; ++c)
      {
        double v = bg + peak * static_cast<double>(s.channel[c][idx]);
        if (this->Noisy)
        {
          v = this->Gain * rng.poisson(v / this->Gain);
          if (readNoise > 0.0)
          {
            v += readNoise * rng.normal();
          }
        }
        v = std::clamp(std::round(v), 0.0, 65535.0);
        *o++ = static_cast<std::uint16_t>(v);
      }
    }
  }

private:
  double edge(double d) const
  {
    if (this->EdgeWidth <= 0.0)
    {
      return d < 0.0 ? 1.0 : 0.0;
    }
    return 0.5 * std::erfc(d / this->EdgeWidth);
  }
  static void raise(float& slot, double v)
  {
    if (v > slot)
    {
      slot = static_cast<float>(v);
    }
  }

  const NucleiPhantomParams& P;
  int Nx = 0, Ny = 0, Nc = 0;
  double EdgeWidth = 0.0;
  double InvTwoSigmaEnv2 = 0.0;
  double InvTwoSigmaPuncta2 = 0.0;
  double PunctaReach2 = 0.0;
  bool Cytoplasm = false;
  double CytoWidth = 1.0;
  double InnerMargin = 0.0;
  double OuterMargin = 0.0;
  bool Noisy = false;
  double Gain = 1.0;
  std::vector<Prepared> Nuclei;
};

} // namespace

std::uint64_t nuclei_phantom_output_bytes(const NucleiPhantomParams& p)
{
  const std::uint64_t voxels = checked_voxels(p.dims);
  if (voxels == 0 || p.numberOfChannels < 1 || p.numberOfChannels > 4)
  {
    return 0;
  }
  const std::uint64_t perVoxel =
    2 * static_cast<std::uint64_t>(p.numberOfChannels) + (p.generateLabels ? 4 : 0);
  if (voxels > std::numeric_limits<std::uint64_t>::max() / perVoxel)
  {
    return 0;
  }
  return voxels * perVoxel;
}

bool validate_nuclei_phantom_params(const NucleiPhantomParams& p, std::string& error)
{
  std::ostringstream msg;
  const char* axis = "xyz";
  for (int k = 0; k < 3; ++k)
  {
    if (p.dims[k] < 1)
    {
      msg << "dims[" << k << "] (" << axis[k] << ") is " << p.dims[k] << ": must be >= 1";
      error = msg.str();
      return false;
    }
    if (!finite(p.spacing[k]) || !(p.spacing[k] > 0.0))
    {
      msg << "spacing[" << k << "] (" << axis[k] << ") is " << p.spacing[k]
          << ": must be finite and > 0";
      error = msg.str();
      return false;
    }
  }
  auto fail = [&](const std::string& text) {
    error = text;
    return false;
  };
  if (p.numberOfChannels < 1 || p.numberOfChannels > 4)
  {
    return fail("numberOfChannels is " + std::to_string(p.numberOfChannels) + ": must be 1..4");
  }
  if (p.numberOfNuclei < 0 || p.numberOfNuclei > kMaxNuclei)
  {
    return fail("numberOfNuclei is " + std::to_string(p.numberOfNuclei) + ": must be 0.." +
      std::to_string(kMaxNuclei));
  }
  if (!finite(p.radiusMin) || !finite(p.radiusMax) || !(p.radiusMin > 0.0) ||
    p.radiusMax < p.radiusMin)
  {
    msg << "radius range [" << p.radiusMin << ", " << p.radiusMax
        << "] is invalid: need 0 < radiusMin <= radiusMax, both finite";
    return fail(msg.str());
  }
  if (p.maxPlacementAttempts < 1)
  {
    return fail("maxPlacementAttempts must be >= 1");
  }
  struct Check
  {
    const char* name;
    double value;
    bool allowZero;
  };
  const Check nonNegative[] = { { "minimumGap", p.minimumGap, true },
    { "peakIntensity", p.peakIntensity, true }, { "readNoise", p.readNoise, true },
    { "background", p.background, true }, { "edgeWidth", p.edgeWidth, true },
    { "envelopeThickness", p.envelopeThickness, false }, { "punctaSigma", p.punctaSigma, false },
    { "cytoplasmThickness", p.cytoplasmThickness, true } };
  for (const Check& c : nonNegative)
  {
    if (!finite(c.value) || c.value < 0.0 || (!c.allowZero && c.value == 0.0))
    {
      msg << c.name << " is " << c.value << ": must be finite and " << (c.allowZero ? ">= 0" : "> 0");
      return fail(msg.str());
    }
  }
  if (std::isnan(p.peakPhotons) || p.peakPhotons == std::numeric_limits<double>::infinity())
  {
    return fail("peakPhotons must be finite (<= 0 for a noiseless image)");
  }
  if (!(p.brightnessVariation >= 0.0 && p.brightnessVariation <= 1.0))
  {
    return fail("brightnessVariation must be in [0, 1]");
  }
  if (p.punctaPerNucleus < 0 || p.punctaPerNucleus > kMaxPuncta)
  {
    return fail("punctaPerNucleus must be 0.." + std::to_string(kMaxPuncta));
  }
  if (p.numberOfThreads < 0)
  {
    return fail("numberOfThreads must be >= 0 (0: one per core)");
  }
  const std::uint64_t bytes = nuclei_phantom_output_bytes(p);
  if (bytes == 0 || bytes > p.maxOutputBytes)
  {
    msg << "a " << p.dims[0] << " x " << p.dims[1] << " x " << p.dims[2] << " volume with "
        << p.numberOfChannels << " channel(s)" << (p.generateLabels ? " and labels" : "")
        << " needs " << (bytes == 0 ? std::string("more than 2^64") : std::to_string(bytes))
        << " bytes of output, more than maxOutputBytes (" << p.maxOutputBytes << ")";
    return fail(msg.str());
  }
  return true;
}

double nucleus_volume(const Nucleus& n)
{
  return 4.0 / 3.0 * kPi * n.semiAxes[0] * n.semiAxes[1] * n.semiAxes[2];
}

double nucleus_radius2(const Nucleus& n, const double point[3])
{
  const double d[3] = { point[0] - n.center[0], point[1] - n.center[1], point[2] - n.center[2] };
  double r2 = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    // local_a = (column a of R) . d
    const double l = n.rotation[a] * d[0] + n.rotation[3 + a] * d[1] + n.rotation[6 + a] * d[2];
    r2 += (l / n.semiAxes[a]) * (l / n.semiAxes[a]);
  }
  return r2;
}

bool nuclei_overlap(const Nucleus& a, const Nucleus& b, double inflate)
{
  const double r[3] = { b.center[0] - a.center[0], b.center[1] - a.center[1],
    b.center[2] - a.center[2] };
  const double dist2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  const double outer = max_axis(a) + max_axis(b) + 2.0 * inflate;
  if (dist2 >= outer * outer)
  {
    return false;
  }
  const double inner = min_axis(a) + min_axis(b) + 2.0 * inflate;
  if (dist2 < inner * inner)
  {
    return true;
  }
  // Perram & Wertheim (1985): the ellipsoids are disjoint iff
  //   max_{l in [0,1]} l (1 - l) r^T [(1 - l) A^-1 + l B^-1]^-1 r  >=  1,
  // and the function is concave in l: golden-section search for its maximum.
  double ma[9], mb[9];
  ellipsoid_inverse_form(a, inflate, ma);
  ellipsoid_inverse_form(b, inflate, mb);
  auto contact = [&](double l) {
    double c[9];
    for (int i = 0; i < 9; ++i)
    {
      c[i] = (1.0 - l) * ma[i] + l * mb[i];
    }
    return l * (1.0 - l) * quadratic_inverse(c, r);
  };
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = 0.0, hi = 1.0;
  double x1 = hi - phi * (hi - lo), x2 = lo + phi * (hi - lo);
  double f1 = contact(x1), f2 = contact(x2);
  for (int it = 0; it < 60 && hi - lo > 1e-10; ++it)
  {
    if (f1 >= 1.0 || f2 >= 1.0)
    {
      return false;
    }
    if (f1 < f2)
    {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + phi * (hi - lo);
      f2 = contact(x2);
    }
    else
    {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - phi * (hi - lo);
      f1 = contact(x1);
    }
  }
  return std::max(f1, f2) < 1.0;
}

bool generate_nuclei_phantom_into(const NucleiPhantomParams& p, std::uint16_t* intensities,
  std::int32_t* labels, std::vector<Nucleus>& nuclei, std::string& warning, std::string& error,
  const PhantomProgress& progress)
{
  nuclei.clear();
  warning.clear();
  if (!validate_nuclei_phantom_params(p, error))
  {
    return false;
  }
  if (!intensities)
  {
    error = "no intensity buffer given";
    return false;
  }
  try
  {
    if (!place_nuclei(p, nuclei, warning, progress))
    {
      nuclei.clear();
      error = "aborted";
      return false;
    }
    const SliceRenderer renderer(p, nuclei);
    const int nz = p.dims[2];
    const std::size_t slicePixels = static_cast<std::size_t>(p.dims[0]) * p.dims[1];
    const std::size_t sliceValues = slicePixels * p.numberOfChannels;

    int threads = p.numberOfThreads;
    if (threads == 0)
    {
      threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    }
    threads = std::max(1, std::min({ threads, nz, 64 }));

    std::atomic<int> next{ 0 };
    std::atomic<int> done{ 0 };
    std::atomic<bool> stop{ false };
    std::mutex failureMutex;
    std::string failure;
    auto work = [&](bool reportProgress) {
      try
      {
        SliceRenderer::Scratch scratch;
        while (!stop.load())
        {
          const int k = next.fetch_add(1);
          if (k >= nz)
          {
            break;
          }
          renderer.render(k, scratch, intensities + k * sliceValues,
            labels ? labels + k * slicePixels : nullptr);
          const int finished = done.fetch_add(1) + 1;
          if (reportProgress && progress &&
            !progress(kPlacementShare + (1.0 - kPlacementShare) * finished / nz))
          {
            std::lock_guard<std::mutex> lock(failureMutex);
            if (failure.empty())
            {
              failure = "aborted";
            }
            stop = true;
          }
        }
      }
      catch (const std::bad_alloc&)
      {
        std::lock_guard<std::mutex> lock(failureMutex);
        failure = "out of memory while rendering the phantom";
        stop = true;
      }
      catch (const std::exception& e)
      {
        std::lock_guard<std::mutex> lock(failureMutex);
        failure = e.what();
        stop = true;
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t)
    {
      pool.emplace_back(work, false);
    }
    work(true); // the calling thread also reports progress and sees aborts
    for (std::thread& t : pool)
    {
      t.join();
    }
    if (!failure.empty())
    {
      nuclei.clear();
      warning.clear();
      error = failure;
      return false;
    }
  }
  catch (const std::bad_alloc&)
  {
    nuclei.clear();
    error = "out of memory while generating the phantom";
    return false;
  }
  if (progress)
  {
    progress(1.0);
  }
  return true;
}

bool generate_nuclei_phantom(const NucleiPhantomParams& p, NucleiPhantom& out, std::string& error,
  const PhantomProgress& progress)
{
  out = NucleiPhantom();
  if (!validate_nuclei_phantom_params(p, error))
  {
    return false;
  }
  const std::size_t voxels = static_cast<std::size_t>(checked_voxels(p.dims));
  try
  {
    out.intensities.resize(voxels * p.numberOfChannels);
    if (p.generateLabels)
    {
      out.labels.resize(voxels);
    }
  }
  catch (const std::bad_alloc&)
  {
    out = NucleiPhantom();
    error = "out of memory allocating " + std::to_string(nuclei_phantom_output_bytes(p)) +
      " bytes for the phantom";
    return false;
  }
  if (!generate_nuclei_phantom_into(p, out.intensities.data(),
        p.generateLabels ? out.labels.data() : nullptr, out.nuclei, out.warning, error, progress))
  {
    out = NucleiPhantom();
    return false;
  }
  for (int k = 0; k < 3; ++k)
  {
    out.dims[k] = p.dims[k];
    out.spacing[k] = p.spacing[k];
  }
  out.numberOfChannels = p.numberOfChannels;
  return true;
}

} // namespace voxx
