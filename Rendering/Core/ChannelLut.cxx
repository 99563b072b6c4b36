#include "ChannelLut.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace voxx
{

namespace
{

struct DyeInfo
{
  Dye dye;
  const char* name;
  Rgb colour;
};

const DyeInfo Dyes[DyeCount] = {
  { Dye::Grey, "Grey", { 1.0, 1.0, 1.0 } },
  { Dye::DAPI, "DAPI", { 0.0, 0.45, 1.0 } },
  { Dye::Hoechst, "Hoechst", { 0.0, 0.45, 1.0 } },
  { Dye::GFP, "GFP", { 0.0, 1.0, 0.0 } },
  { Dye::Alexa488, "Alexa488", { 0.0, 1.0, 0.0 } },
  { Dye::mCherry, "mCherry", { 1.0, 0.0, 0.0 } },
  { Dye::Alexa568, "Alexa568", { 1.0, 0.0, 0.0 } },
  { Dye::Cy3, "Cy3", { 1.0, 0.65, 0.0 } },
  { Dye::Cy5, "Cy5", { 1.0, 0.0, 1.0 } },
  { Dye::Alexa647, "Alexa647", { 1.0, 0.0, 1.0 } },
  { Dye::Cyan, "Cyan", { 0.0, 1.0, 1.0 } },
  { Dye::Yellow, "Yellow", { 1.0, 1.0, 0.0 } },
};

const DyeInfo& dye_info(Dye d)
{
  const int i = static_cast<int>(d);
  return Dyes[(i >= 0 && i < DyeCount) ? i : 0];
}

// Lower case, spaces, '-' and '_' removed: "Alexa Fluor-488" → "alexafluor488".
std::string normalise(const std::string& s)
{
  std::string out;
  for (char ch : s)
  {
    if (ch == ' ' || ch == '-' || ch == '_')
    {
      continue;
    }
    out += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  }
  return out;
}

template <typename T>
constexpr bool is_small_integer()
{
  return std::is_integral<T>::value && sizeof(T) <= 2;
}

// Exact percentiles of an 8/16-bit component from its full histogram.
template <typename T>
void small_integer_percentiles(const T* data, std::size_t n, int stride,
  const std::vector<std::size_t>& ranks, std::vector<double>& out)
{
  constexpr long long offset = -static_cast<long long>(std::numeric_limits<T>::lowest());
  constexpr std::size_t bins = std::size_t(1) << (8 * sizeof(T));
  std::vector<std::size_t> hist(bins, 0);
  for (std::size_t i = 0; i < n; ++i)
  {
    ++hist[static_cast<std::size_t>(static_cast<long long>(data[i * stride]) + offset)];
  }
  for (std::size_t k = 0; k < ranks.size(); ++k)
  {
    std::size_t cum = 0;
    for (std::size_t b = 0; b < bins; ++b)
    {
      cum += hist[b];
      if (cum > ranks[k])
      {
        out[k] = static_cast<double>(static_cast<long long>(b) - offset);
        break;
      }
    }
  }
}

// The sample of 0-based rank `rank` among the finite samples in [lo, hi] (all finite samples lie
// there), found by histogram refinement: each round keeps only the bin holding the rank, so the
// range shrinks by the bin count per round; a bin of few or identical values ends it.
template <typename T>
double select_finite_rank(
  const T* data, std::size_t n, int stride, double lo, double hi, std::size_t rank)
{
  constexpr int Bins = 4096;
  constexpr std::size_t CollectLimit = 1 << 16;
  std::vector<std::size_t> hist(Bins);
  for (int round = 0; round < 64; ++round)
  {
    if (!(lo < hi))
    {
      return lo;
    }
    // Halves keep hi − lo finite for ranges near ±DBL_MAX.
    const double halfLo = 0.5 * lo;
    const double scale = Bins / (0.5 * hi - halfLo);
    auto bin_of = [&](double v) {
      const double t = (0.5 * v - halfLo) * scale;
      return t <= 0.0 ? 0 : (t >= Bins - 1 ? Bins - 1 : static_cast<int>(t));
    };
    std::fill(hist.begin(), hist.end(), 0);
    std::size_t inRange = 0;
    for (std::size_t i = 0; i < n; ++i)
    {
      const double v = static_cast<double>(data[i * stride]);
      if (v >= lo && v <= hi)
      {
        ++hist[bin_of(v)];
        ++inRange;
      }
    }
    int b = 0;
    std::size_t below = 0;
    for (; b < Bins - 1 && below + hist[b] <= rank; ++b)
    {
      below += hist[b];
    }
    rank -= below;
    const std::size_t inBin = hist[b];
    double bMin = std::numeric_limits<double>::infinity();
    double bMax = -std::numeric_limits<double>::infinity();
    const bool collect = inBin <= CollectLimit || round == 63;
    std::vector<double> values;
    if (collect)
    {
      values.reserve(inBin);
    }
    for (std::size_t i = 0; i < n; ++i)
    {
      const double v = static_cast<double>(data[i * stride]);
      if (v >= lo && v <= hi && bin_of(v) == b)
      {
        bMin = std::min(bMin, v);
        bMax = std::max(bMax, v);
        if (collect)
        {
          values.push_back(v);
        }
      }
    }
    if (bMin == bMax)
    {
      return bMin;
    }
    if (collect || (bMin == lo && bMax == hi && inBin == inRange))
    {
      if (!collect)
      {
        for (std::size_t i = 0; i < n; ++i)
        {
          const double v = static_cast<double>(data[i * stride]);
          if (v >= lo && v <= hi)
          {
            values.push_back(v);
          }
        }
      }
      std::nth_element(values.begin(), values.begin() + rank, values.end());
      return values[rank];
    }
    lo = bMin;
    hi = bMax;
  }
  return lo; // not reached: round 63 collects
}

template <typename T>
void general_percentiles(const T* data, std::size_t n, int stride,
  const std::vector<std::size_t>& ranks, std::size_t negInf, std::size_t finite, double lo,
  double hi, std::vector<double>& out)
{
  for (std::size_t k = 0; k < ranks.size(); ++k)
  {
    std::size_t r = ranks[k];
    if (r < negInf)
    {
      out[k] = -std::numeric_limits<double>::infinity();
    }
    else if (r - negInf >= finite)
    {
      out[k] = std::numeric_limits<double>::infinity();
    }
    else
    {
      out[k] = select_finite_rank(data, n, stride, lo, hi, r - negInf);
    }
  }
}

} // namespace

Rgb dye_colour(Dye d)
{
  return dye_info(d).colour;
}

const char* dye_name(Dye d)
{
  return dye_info(d).name;
}

bool dye_from_name(const std::string& name, Dye& dye)
{
  const std::string n = normalise(name);
  for (const DyeInfo& info : Dyes)
  {
    if (n == normalise(info.name))
    {
      dye = info.dye;
      return true;
    }
  }
  struct Alias
  {
    const char* name;
    Dye dye;
  };
  static const Alias aliases[] = {
    { "gray", Dye::Grey },
    { "white", Dye::Grey },
    { "blue", Dye::DAPI },
    { "hoechst33342", Dye::Hoechst },
    { "green", Dye::GFP },
    { "egfp", Dye::GFP },
    { "fitc", Dye::Alexa488 },
    { "af488", Dye::Alexa488 },
    { "alexafluor488", Dye::Alexa488 },
    { "red", Dye::mCherry },
    { "rfp", Dye::mCherry },
    { "texasred", Dye::Alexa568 },
    { "af568", Dye::Alexa568 },
    { "alexafluor568", Dye::Alexa568 },
    { "orange", Dye::Cy3 },
    { "tritc", Dye::Cy3 },
    { "magenta", Dye::Cy5 },
    { "farred", Dye::Cy5 },
    { "af647", Dye::Alexa647 },
    { "alexafluor647", Dye::Alexa647 },
  };
  for (const Alias& a : aliases)
  {
    if (n == a.name)
    {
      dye = a.dye;
      return true;
    }
  }
  return false;
}

Dye default_dye(int channel, int channelCount)
{
  if (channelCount <= 1)
  {
    return Dye::Grey;
  }
  if (channelCount == 2)
  {
    return channel % 2 == 0 ? Dye::GFP : Dye::Cy5;
  }
  static const Dye order[4] = { Dye::DAPI, Dye::GFP, Dye::mCherry, Dye::Cy5 };
  if (channelCount == 3)
  {
    return order[(channel % 3 + 3) % 3];
  }
  return order[(channel % 4 + 4) % 4];
}

PercentileResult compute_percentiles(
  const VolumeView& volume, int component, const std::vector<double>& percentiles)
{
  PercentileResult result;
  if (!volume.data || volume.voxel_count() == 0)
  {
    result.error = "compute_percentiles: empty volume";
    return result;
  }
  if (volume.components < 1 || component < 0 || component >= volume.components)
  {
    result.error = "compute_percentiles: component " + std::to_string(component) +
      " outside 0.." + std::to_string(volume.components - 1);
    return result;
  }
  for (double p : percentiles)
  {
    if (!(p >= 0.0 && p <= 100.0))
    {
      result.error = "compute_percentiles: percentile " + std::to_string(p) + " outside [0, 100]";
      return result;
    }
  }
  const std::size_t n = volume.voxel_count();
  const int stride = volume.components;

  dispatch_scalar_type(volume.type, [&](auto sample) {
    using T = decltype(sample);
    const T* data = static_cast<const T*>(volume.data) + component;
    // Counts first: NaNs are excluded, infinities are ranked at the ends.
    std::size_t negInf = 0, posInf = 0, finite = 0;
    double lo = std::numeric_limits<double>::infinity();
    double hi = -std::numeric_limits<double>::infinity();
    if (is_small_integer<T>())
    {
      finite = n;
    }
    else
    {
      for (std::size_t i = 0; i < n; ++i)
      {
        const double v = static_cast<double>(data[i * stride]);
        if (std::isnan(v))
        {
          continue;
        }
        if (std::isinf(v))
        {
          ++(v < 0 ? negInf : posInf);
          continue;
        }
        ++finite;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    result.sampleCount = negInf + posInf + finite;
    if (result.sampleCount == 0)
    {
      result.error = "compute_percentiles: no samples (all NaN)";
      return;
    }
    std::vector<std::size_t> ranks;
    for (double p : percentiles)
    {
      const double r = std::floor(p / 100.0 * static_cast<double>(result.sampleCount - 1));
      ranks.push_back(std::min(static_cast<std::size_t>(r), result.sampleCount - 1));
    }
    result.values.assign(percentiles.size(), 0.0);
    if constexpr (is_small_integer<T>())
    {
      small_integer_percentiles(data, n, stride, ranks, result.values);
    }
    else
    {
      general_percentiles(data, n, stride, ranks, negInf, finite, lo, hi, result.values);
    }
    result.ok = true;
  });
  return result;
}

ContrastRange auto_contrast(
  const VolumeView& volume, int component, double lowPercentile, double highPercentile)
{
  ContrastRange range;
  if (!(lowPercentile <= highPercentile))
  {
    range.error = "auto_contrast: low percentile above high percentile";
    return range;
  }
  PercentileResult p = compute_percentiles(volume, component, { lowPercentile, highPercentile });
  if (!p.ok)
  {
    range.error = p.error;
    return range;
  }
  range.ok = true;
  range.low = p.values[0];
  range.high = p.values[1];
  return range;
}

double ramp_position(const ChannelLutParams& p, double value)
{
  if (!(p.high > p.low))
  {
    return value > p.low ? 1.0 : 0.0;
  }
  const double t = (value - p.low) / (p.high - p.low);
  return t <= 0.0 ? 0.0 : (t >= 1.0 ? 1.0 : t);
}

double opacity_at(const ChannelLutParams& p, double value)
{
  const double t = ramp_position(p, value);
  const double shaped = (p.opacityGamma == 1.0 || t == 0.0) ? t : std::pow(t, p.opacityGamma);
  return std::max(0.0, std::min(1.0, p.maxOpacity)) * shaped;
}

Rgb colour_at(const ChannelLutParams& p, double value)
{
  if (p.colourRamp == ColourRamp::Constant)
  {
    return p.colour;
  }
  const double t = ramp_position(p, value);
  return { p.colour.r * t, p.colour.g * t, p.colour.b * t };
}

std::vector<ValueInterval> visible_intervals(const ChannelLutParams& p)
{
  if (!(p.maxOpacity > 0.0))
  {
    return {};
  }
  ValueInterval iv;
  iv.low = p.low;
  return { iv };
}

double ChannelTable::value_of(int i) const
{
  const int n = this->size();
  if (n < 2)
  {
    return this->rangeLow;
  }
  return this->rangeLow + (this->rangeHigh - this->rangeLow) * i / (n - 1);
}

ChannelTable build_channel_table(const ChannelLutParams& p, int entries)
{
  ChannelTable table;
  entries = std::max(2, entries);
  table.rangeLow = p.low;
  table.rangeHigh = p.high > p.low ? p.high : p.low + 1.0;
  table.rgb.resize(3 * static_cast<std::size_t>(entries));
  table.opacity.resize(entries);
  for (int i = 0; i < entries; ++i)
  {
    const double v = table.value_of(i);
    const Rgb c = colour_at(p, v);
    table.rgb[3 * i + 0] = static_cast<float>(c.r);
    table.rgb[3 * i + 1] = static_cast<float>(c.g);
    table.rgb[3 * i + 2] = static_cast<float>(c.b);
    table.opacity[i] = static_cast<float>(opacity_at(p, v));
  }
  return table;
}

std::vector<ValueInterval> visible_intervals(const ChannelTable& table)
{
  std::vector<ValueInterval> out;
  const int n = table.size();
  const double inf = std::numeric_limits<double>::infinity();
  int i = 0;
  while (i < n)
  {
    if (!(table.opacity[i] > 0.0f))
    {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 < n && table.opacity[j + 1] > 0.0f)
    {
      ++j;
    }
    ValueInterval iv;
    iv.low = i == 0 ? -inf : table.value_of(i - 1);
    iv.high = j == n - 1 ? inf : table.value_of(j + 1);
    out.push_back(iv);
    i = j + 1;
  }
  return out;
}

} // namespace voxx
