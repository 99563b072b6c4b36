// Deterministic random sampling for the phantoms. The std:: distributions are not specified
// bit-for-bit across standard libraries, so uniform, normal and Poisson draws are implemented
// here on top of std::mt19937_64, whose output sequence the standard does fix.
#ifndef voxx_PhantomRandom_h
#define voxx_PhantomRandom_h

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

namespace voxx
{

// SplitMix64 finalizer: decorrelates seeds derived from (seed, stream index).
inline std::uint64_t splitmix64(std::uint64_t x)
{
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

class PhantomRandom
{
public:
  explicit PhantomRandom(std::uint64_t seed)
    : Engine(splitmix64(seed))
  {
  }
  PhantomRandom(std::uint64_t seed, std::uint64_t stream)
    : Engine(splitmix64(splitmix64(seed) ^ splitmix64(stream + 0x632BE59BD9B4E019ULL)))
  {
  }

  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(this->Engine() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * this->uniform(); }

  // Standard normal, Marsaglia's polar method (the spare value is kept for the next call).
  double normal()
  {
    if (this->HasSpare)
    {
      this->HasSpare = false;
      return this->Spare;
    }
    double u, v, s;
    do
    {
      u = 2.0 * this->uniform() - 1.0;
      v = 2.0 * this->uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    this->Spare = v * f;
    this->HasSpare = true;
    return u * f;
  }

  // Poisson(mean): inversion below 10, Hormann's PTRS (transformed rejection with
  // squeeze, as in NumPy) above; a normal approximation beyond 1e12 where counts are exact to
  // far better than a uint16 can show.
  double poisson(double mean)
  {
    if (!(mean > 0.0))
    {
      return 0.0;
    }
    if (mean < 10.0)
    {
      // Inversion of the cumulative distribution with one uniform draw. Background voxels
      // share one mean, so its table is kept until the mean changes.
      if (mean != this->SmallMean)
      {
        this->SmallMean = mean;
        double p = std::exp(-mean);
        double cdf = p;
        this->CdfSize = 0;
        this->Cdf[this->CdfSize++] = cdf;
        for (int k = 1; k < kCdfCapacity - 1 && 1.0 - cdf > 1e-17; ++k)
        {
          p *= mean / k;
          cdf += p;
          this->Cdf[this->CdfSize++] = cdf;
        }
        this->Cdf[this->CdfSize++] = 2.0; // sentinel: the search always ends
      }
      const double u = this->uniform();
      int k = 0;
      while (u >= this->Cdf[k])
      {
        ++k;
      }
      return static_cast<double>(k);
    }
    if (mean > 1e12)
    {
      return std::max(0.0, std::round(mean + std::sqrt(mean) * this->normal()));
    }
    // Voxels inside one nucleus share one mean: keep its constants.
    if (mean != this->LargeMean)
    {
      this->LargeMean = mean;
      this->LogMean = std::log(mean);
      this->B = 0.931 + 2.53 * std::sqrt(mean);
      this->A = -0.059 + 0.02483 * this->B;
      this->LogInvAlpha = std::log(1.1239 + 1.1328 / (this->B - 3.4));
      this->Vr = 0.9277 - 3.6224 / (this->B - 2.0);
    }
    const double loglam = this->LogMean, b = this->B, a = this->A, vr = this->Vr;
    for (;;)
    {
      const double u = this->uniform() - 0.5;
      const double v = this->uniform();
      const double us = 0.5 - std::fabs(u);
      const double k = std::floor((2.0 * a / us + b) * u + mean + 0.43);
      if (us >= 0.07 && v <= vr)
      {
        return k;
      }
      if (k < 0.0 || (us < 0.013 && v > us))
      {
        continue;
      }
      if (std::log(v) + this->LogInvAlpha - std::log(a / (us * us) + b) <=
        -mean + k * loglam - std::lgamma(k + 1.0))
      {
        return k;
      }
    }
  }

private:
  std::mt19937_64 Engine;
  bool HasSpare = false;
  double Spare = 0.0;
  static constexpr int kCdfCapacity = 64; // mean < 10: P(k >= 62) is far below 1e-17
  double SmallMean = -1.0;
  double Cdf[kCdfCapacity] = {};
  int CdfSize = 0;
  double LargeMean = -1.0, LogMean = 0.0, A = 0.0, B = 0.0, LogInvAlpha = 0.0, Vr = 0.0;
};

} // namespace voxx

#endif
