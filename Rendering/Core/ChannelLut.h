// ChannelLut: colour and opacity tables for multichannel fluorescence volumes.
//
// Each channel (one component of the volume) is drawn in its dye's colour, with an opacity ramp
// between a low and a high value that come from the channel's histogram (automatic contrast:
// the low/high percentiles, 0.5 % and 99.8 % by default, as Fiji's "Auto" does roughly). Below
// the low value a channel is transparent; above the high value it has the maximum opacity.
#pragma once

#include "BlockMinMaxGrid.h" // ValueInterval
#include "VolumeView.h"

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace voxx
{

struct Rgb
{
  double r = 1.0, g = 1.0, b = 1.0;
};

// Dye presets. Colours are display colours (what a microscope viewer shows), not emission
// wavelengths converted to RGB, which would make far red invisible.
enum class Dye
{
  Grey,     // (1, 1, 1)
  DAPI,     // blue (0, 0.45, 1)
  Hoechst,  // blue, as DAPI
  GFP,      // green (0, 1, 0)
  Alexa488, // green, as GFP
  mCherry,  // red (1, 0, 0)
  Alexa568, // red, as mCherry
  Cy3,      // orange (1, 0.65, 0)
  Cy5,      // magenta (1, 0, 1): far red shown as magenta, which reads on black
  Alexa647, // magenta, as Cy5
  Cyan,     // (0, 1, 1)
  Yellow    // (1, 1, 0)
};
constexpr int DyeCount = 12;

Rgb dye_colour(Dye d);
const char* dye_name(Dye d);
// Case-insensitive; accepts the names dye_name() gives and common aliases ("Alexa Fluor 488",
// "AF488", "FITC", "EGFP", "RFP", "TexasRed", "Far red", "Gray", "Blue", "Green", "Red", "Magenta").
bool dye_from_name(const std::string& name, Dye& dye);
// The usual order of an n-channel acquisition: 1 grey; 2 green, magenta (colour-blind safe);
// 3 blue, green, red; 4 blue, green, red, magenta (far red). Channels past 4 repeat the 4-channel
// colours.
Dye default_dye(int channel, int channelCount);

// Percentiles of one component. The p-th percentile is the sorted sample at rank
// floor(p / 100 · (n − 1)) (0-based, nearest rank below), NaNs excluded. Exact for every type:
// 8/16-bit types by a full histogram, the others by histogram refinement.
struct PercentileResult
{
  bool ok = false;      // false: bad arguments, or no finite samples
  std::string error;    // why not ok
  std::vector<double> values; // one per requested percentile, in request order
  std::size_t sampleCount = 0; // samples counted (NaNs excluded)
};
PercentileResult compute_percentiles(
  const VolumeView& volume, int component, const std::vector<double>& percentiles);

struct ContrastRange
{
  bool ok = false;
  std::string error;
  double low = 0.0;
  double high = 0.0;
};
constexpr double DefaultLowPercentile = 0.5;
constexpr double DefaultHighPercentile = 99.8;
ContrastRange auto_contrast(const VolumeView& volume, int component,
  double lowPercentile = DefaultLowPercentile, double highPercentile = DefaultHighPercentile);

// How the colour varies along the ramp.
enum class ColourRamp
{
  Constant, // the dye colour everywhere: intensity is carried by opacity alone
  FromBlack // black at `low` to the dye colour at `high`
};

struct ChannelLutParams
{
  Rgb colour;
  double low = 0.0;  // opacity 0 at and below
  double high = 1.0; // maxOpacity at and above
  double maxOpacity = 1.0;
  double opacityGamma = 1.0; // opacity = maxOpacity · t^gamma, t = (v − low) / (high − low)
  ColourRamp colourRamp = ColourRamp::Constant;
};

// Position t in [0,1] of `value` on the ramp. A degenerate ramp (high <= low) is a step at low:
// 0 at and below low, 1 above.
double ramp_position(const ChannelLutParams& p, double value);
double opacity_at(const ChannelLutParams& p, double value);
Rgb colour_at(const ChannelLutParams& p, double value);

// Values where opacity_at() > 0 (for maxOpacity > 0: (low, +inf), given closed as [low, +inf]).
std::vector<ValueInterval> visible_intervals(const ChannelLutParams& p);

// A sampled table: entry i is at value rangeLow + i · (rangeHigh − rangeLow) / (size − 1).
struct ChannelTable
{
  double rangeLow = 0.0;
  double rangeHigh = 1.0;
  std::vector<float> rgb;     // 3 per entry
  std::vector<float> opacity; // 1 per entry
  int size() const { return static_cast<int>(this->opacity.size()); }
  double value_of(int i) const;
};
// `entries` >= 2 samples over [p.low, p.high] (or [p.low, p.low + 1] when degenerate).
ChannelTable build_channel_table(const ChannelLutParams& p, int entries = 256);

// Values where a sampled, linearly interpolated and end-clamped opacity table is > 0: each run
// of positive entries, widened to the neighbouring zero entries (interpolation is positive
// between them), and open to ±inf when the first/last entry is positive (clamping).
std::vector<ValueInterval> visible_intervals(const ChannelTable& table);

} // namespace voxx
