#include "vtkVoxxChannelTransferFunctions.h"

#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkVolumeProperty.h"

#include "ChannelLut.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace
{
static_assert(static_cast<int>(voxx::Dye::Yellow) + 1 == voxx::DyeCount, "dye list changed");
static_assert(vtkVoxxChannelTransferFunctions::NumberOfDyes == voxx::DyeCount,
  "vtkVoxxChannelTransferFunctions::Dyes must mirror voxx::Dye");
static_assert(vtkVoxxChannelTransferFunctions::DyeAlexa647 ==
    static_cast<int>(voxx::Dye::Alexa647),
  "vtkVoxxChannelTransferFunctions::Dyes must mirror voxx::Dye");

struct ChannelSettings
{
  int Dye = vtkVoxxChannelTransferFunctions::DyeAuto;
  bool HasColor = false;
  double Color[3] = { 1.0, 1.0, 1.0 };
  bool HasPercentiles = false;
  double Percentiles[2] = { voxx::DefaultLowPercentile, voxx::DefaultHighPercentile };
  bool HasMaxOpacity = false;
  double MaxOpacity = 1.0;
  bool HasRange = false;
  double Range[2] = { 0.0, 1.0 };
  // Result of the last Fill().
  double ComputedRange[2] = { 0.0, 0.0 };
};

// A view of `array` for the core, or false when it must be converted first.
bool make_view(vtkDataArray* array, voxx::VolumeView& view)
{
  if (!array->HasStandardMemoryLayout())
  {
    return false;
  }
  switch (array->GetDataType())
  {
    case VTK_UNSIGNED_CHAR:
      view.type = voxx::ScalarType::UInt8;
      break;
    case VTK_SIGNED_CHAR:
      view.type = voxx::ScalarType::Int8;
      break;
    case VTK_CHAR:
      view.type = std::numeric_limits<char>::is_signed ? voxx::ScalarType::Int8
                                                        : voxx::ScalarType::UInt8;
      break;
    case VTK_UNSIGNED_SHORT:
      view.type = voxx::ScalarType::UInt16;
      break;
    case VTK_SHORT:
      view.type = voxx::ScalarType::Int16;
      break;
    case VTK_UNSIGNED_INT:
      view.type = voxx::ScalarType::UInt32;
      break;
    case VTK_INT:
      view.type = voxx::ScalarType::Int32;
      break;
    case VTK_FLOAT:
      view.type = voxx::ScalarType::Float32;
      break;
    case VTK_DOUBLE:
      view.type = voxx::ScalarType::Float64;
      break;
    default:
      return false; // 64-bit integers and others: converted to double
  }
  view.data = array->GetVoidPointer(0);
  view.dims = { { static_cast<int>(array->GetNumberOfTuples()), 1, 1 } };
  view.components = array->GetNumberOfComponents();
  return true;
}
} // namespace

class vtkVoxxChannelTransferFunctions::vtkInternals
{
public:
  ChannelSettings Channels[vtkVoxxChannelTransferFunctions::MaximumNumberOfChannels];
  int FilledChannels = 0;
};

vtkStandardNewMacro(vtkVoxxChannelTransferFunctions);

vtkVoxxChannelTransferFunctions::vtkVoxxChannelTransferFunctions()
  : LowPercentile(voxx::DefaultLowPercentile)
  , HighPercentile(voxx::DefaultHighPercentile)
  , MaxOpacity(1.0)
  , OpacityGamma(1.0)
  , OpacityCurveNodes(33)
  , ColorRamp(ColorRampConstant)
  , Internals(new vtkInternals)
{
}

vtkVoxxChannelTransferFunctions::~vtkVoxxChannelTransferFunctions()
{
  delete this->Internals;
}

bool vtkVoxxChannelTransferFunctions::CheckChannel(int channel, const char* method)
{
  if (channel < 0 || channel >= MaximumNumberOfChannels)
  {
    vtkErrorMacro(<< method << ": channel " << channel << " outside 0.."
                  << MaximumNumberOfChannels - 1);
    return false;
  }
  return true;
}

void vtkVoxxChannelTransferFunctions::SetChannelDye(int channel, int dye)
{
  if (!this->CheckChannel(channel, "SetChannelDye"))
  {
    return;
  }
  if (dye < DyeAuto || dye >= NumberOfDyes)
  {
    vtkErrorMacro(<< "SetChannelDye: unknown dye " << dye);
    return;
  }
  if (this->Internals->Channels[channel].Dye != dye)
  {
    this->Internals->Channels[channel].Dye = dye;
    this->Modified();
  }
}

int vtkVoxxChannelTransferFunctions::GetChannelDye(int channel)
{
  return this->CheckChannel(channel, "GetChannelDye") ? this->Internals->Channels[channel].Dye
                                                      : DyeAuto;
}

bool vtkVoxxChannelTransferFunctions::SetChannelDyeByName(int channel, const char* name)
{
  voxx::Dye dye;
  if (!name || !this->CheckChannel(channel, "SetChannelDyeByName") ||
    !voxx::dye_from_name(name, dye))
  {
    return false;
  }
  this->SetChannelDye(channel, static_cast<int>(dye));
  return true;
}

const char* vtkVoxxChannelTransferFunctions::GetDyeName(int dye)
{
  if (dye == DyeAuto)
  {
    return "Auto";
  }
  if (dye < 0 || dye >= NumberOfDyes)
  {
    return "Unknown";
  }
  return voxx::dye_name(static_cast<voxx::Dye>(dye));
}

void vtkVoxxChannelTransferFunctions::SetChannelColor(int channel, double r, double g, double b)
{
  if (!this->CheckChannel(channel, "SetChannelColor"))
  {
    return;
  }
  ChannelSettings& c = this->Internals->Channels[channel];
  c.HasColor = true;
  c.Color[0] = r;
  c.Color[1] = g;
  c.Color[2] = b;
  this->Modified();
}

void vtkVoxxChannelTransferFunctions::RemoveChannelColor(int channel)
{
  if (this->CheckChannel(channel, "RemoveChannelColor") &&
    this->Internals->Channels[channel].HasColor)
  {
    this->Internals->Channels[channel].HasColor = false;
    this->Modified();
  }
}

bool vtkVoxxChannelTransferFunctions::HasChannelColor(int channel)
{
  return this->CheckChannel(channel, "HasChannelColor") &&
    this->Internals->Channels[channel].HasColor;
}

void vtkVoxxChannelTransferFunctions::GetChannelColor(
  int channel, int numberOfChannels, double rgb[3])
{
  rgb[0] = rgb[1] = rgb[2] = 1.0;
  if (!this->CheckChannel(channel, "GetChannelColor"))
  {
    return;
  }
  const ChannelSettings& c = this->Internals->Channels[channel];
  if (c.HasColor)
  {
    rgb[0] = c.Color[0];
    rgb[1] = c.Color[1];
    rgb[2] = c.Color[2];
    return;
  }
  const voxx::Dye dye = c.Dye == DyeAuto ? voxx::default_dye(channel, numberOfChannels)
                                         : static_cast<voxx::Dye>(c.Dye);
  const voxx::Rgb colour = voxx::dye_colour(dye);
  rgb[0] = colour.r;
  rgb[1] = colour.g;
  rgb[2] = colour.b;
}

void vtkVoxxChannelTransferFunctions::SetChannelPercentiles(int channel, double low, double high)
{
  if (!this->CheckChannel(channel, "SetChannelPercentiles"))
  {
    return;
  }
  if (!(low >= 0.0 && high <= 100.0 && low <= high))
  {
    vtkErrorMacro(<< "SetChannelPercentiles: need 0 <= low <= high <= 100, got " << low << ", "
                  << high);
    return;
  }
  ChannelSettings& c = this->Internals->Channels[channel];
  c.HasPercentiles = true;
  c.Percentiles[0] = low;
  c.Percentiles[1] = high;
  this->Modified();
}

void vtkVoxxChannelTransferFunctions::RemoveChannelPercentiles(int channel)
{
  if (this->CheckChannel(channel, "RemoveChannelPercentiles") &&
    this->Internals->Channels[channel].HasPercentiles)
  {
    this->Internals->Channels[channel].HasPercentiles = false;
    this->Modified();
  }
}

void vtkVoxxChannelTransferFunctions::SetChannelMaxOpacity(int channel, double opacity)
{
  if (!this->CheckChannel(channel, "SetChannelMaxOpacity"))
  {
    return;
  }
  ChannelSettings& c = this->Internals->Channels[channel];
  c.HasMaxOpacity = true;
  c.MaxOpacity = opacity < 0.0 ? 0.0 : (opacity > 1.0 ? 1.0 : opacity);
  this->Modified();
}

void vtkVoxxChannelTransferFunctions::RemoveChannelMaxOpacity(int channel)
{
  if (this->CheckChannel(channel, "RemoveChannelMaxOpacity") &&
    this->Internals->Channels[channel].HasMaxOpacity)
  {
    this->Internals->Channels[channel].HasMaxOpacity = false;
    this->Modified();
  }
}

void vtkVoxxChannelTransferFunctions::SetChannelRange(int channel, double low, double high)
{
  if (!this->CheckChannel(channel, "SetChannelRange"))
  {
    return;
  }
  if (!(low <= high))
  {
    vtkErrorMacro(<< "SetChannelRange: low " << low << " above high " << high);
    return;
  }
  ChannelSettings& c = this->Internals->Channels[channel];
  c.HasRange = true;
  c.Range[0] = low;
  c.Range[1] = high;
  this->Modified();
}

void vtkVoxxChannelTransferFunctions::RemoveChannelRange(int channel)
{
  if (this->CheckChannel(channel, "RemoveChannelRange") &&
    this->Internals->Channels[channel].HasRange)
  {
    this->Internals->Channels[channel].HasRange = false;
    this->Modified();
  }
}

int vtkVoxxChannelTransferFunctions::GetNumberOfChannels()
{
  return this->Internals->FilledChannels;
}

void vtkVoxxChannelTransferFunctions::GetChannelComputedRange(int channel, double range[2])
{
  range[0] = range[1] = 0.0;
  if (this->CheckChannel(channel, "GetChannelComputedRange") &&
    channel < this->Internals->FilledChannels)
  {
    range[0] = this->Internals->Channels[channel].ComputedRange[0];
    range[1] = this->Internals->Channels[channel].ComputedRange[1];
  }
}

int vtkVoxxChannelTransferFunctions::Fill(vtkImageData* image, vtkVolumeProperty* property)
{
  if (!image)
  {
    vtkErrorMacro(<< "Fill: no image");
    return 0;
  }
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  if (!scalars)
  {
    vtkErrorMacro(<< "Fill: the image has no active point scalars");
    return 0;
  }
  return this->FillFromArray(scalars, property);
}

int vtkVoxxChannelTransferFunctions::FillFromArray(
  vtkDataArray* scalars, vtkVolumeProperty* property)
{
  if (!scalars || !property)
  {
    vtkErrorMacro(<< "FillFromArray: " << (scalars ? "no volume property" : "no scalars"));
    return 0;
  }
  const int channels = scalars->GetNumberOfComponents();
  if (channels < 1 || channels > MaximumNumberOfChannels)
  {
    vtkErrorMacro(<< "FillFromArray: " << channels << " components in array '"
                  << (scalars->GetName() ? scalars->GetName() : "") << "'; 1 to "
                  << static_cast<int>(MaximumNumberOfChannels) << " supported");
    return 0;
  }
  if (scalars->GetNumberOfTuples() > std::numeric_limits<int>::max())
  {
    vtkErrorMacro(<< "FillFromArray: more than 2^31 tuples not supported");
    return 0;
  }

  voxx::VolumeView view;
  vtkNew<vtkDoubleArray> converted;
  if (!make_view(scalars, view))
  {
    converted->DeepCopy(scalars);
    make_view(converted, view);
  }

  // Compute every range first, so a failure leaves the property untouched.
  voxx::ChannelLutParams params[MaximumNumberOfChannels];
  for (int c = 0; c < channels; ++c)
  {
    const ChannelSettings& s = this->Internals->Channels[c];
    voxx::ChannelLutParams& p = params[c];
    if (s.HasRange)
    {
      p.low = s.Range[0];
      p.high = s.Range[1];
    }
    else if (scalars->GetNumberOfTuples() == 0)
    {
      vtkWarningMacro(<< "FillFromArray: empty array; channel " << c << " gets the range [0, 1]");
      p.low = 0.0;
      p.high = 1.0;
    }
    else
    {
      const double lowP = s.HasPercentiles ? s.Percentiles[0] : this->LowPercentile;
      const double highP = s.HasPercentiles ? s.Percentiles[1] : this->HighPercentile;
      const voxx::ContrastRange range =
        voxx::auto_contrast(view, c, std::min(lowP, highP), std::max(lowP, highP));
      if (!range.ok)
      {
        vtkWarningMacro(<< "FillFromArray: channel " << c << ": " << range.error
                        << "; using the range [0, 1]");
        p.low = 0.0;
        p.high = 1.0;
      }
      else
      {
        p.low = range.low;
        p.high = range.high;
      }
    }
    double rgb[3];
    this->GetChannelColor(c, channels, rgb);
    p.colour = { rgb[0], rgb[1], rgb[2] };
    p.maxOpacity = s.HasMaxOpacity ? s.MaxOpacity : this->MaxOpacity;
    p.opacityGamma = this->OpacityGamma;
    p.colourRamp = this->ColorRamp == ColorRampFromBlack ? voxx::ColourRamp::FromBlack
                                                         : voxx::ColourRamp::Constant;
  }

  property->IndependentComponentsOn();
  for (int c = 0; c < channels; ++c)
  {
    const voxx::ChannelLutParams& p = params[c];
    // A constant channel gives low == high: the core's ramp is then a step just above low.
    const double high = p.high > p.low
      ? p.high
      : std::nextafter(p.low, std::numeric_limits<double>::infinity());

    vtkNew<vtkColorTransferFunction> color;
    color->SetColorSpaceToRGB();
    const voxx::Rgb atLow = voxx::colour_at(p, p.low);
    color->AddRGBPoint(p.low, atLow.r, atLow.g, atLow.b);
    color->AddRGBPoint(high, p.colour.r, p.colour.g, p.colour.b);

    vtkNew<vtkPiecewiseFunction> opacity;
    if (p.opacityGamma == 1.0 || !(p.high > p.low))
    {
      opacity->AddPoint(p.low, 0.0);
      opacity->AddPoint(high, voxx::opacity_at(p, high));
    }
    else
    {
      const voxx::ChannelTable table = voxx::build_channel_table(p, this->OpacityCurveNodes);
      for (int i = 0; i < table.size(); ++i)
      {
        opacity->AddPoint(table.value_of(i), voxx::opacity_at(p, table.value_of(i)));
      }
    }

    property->SetColor(c, color);
    property->SetScalarOpacity(c, opacity);
    property->SetComponentWeight(c, 1.0);
    this->Internals->Channels[c].ComputedRange[0] = p.low;
    this->Internals->Channels[c].ComputedRange[1] = p.high;
  }
  this->Internals->FilledChannels = channels;
  return 1;
}

void vtkVoxxChannelTransferFunctions::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "LowPercentile: " << this->LowPercentile << "\n";
  os << indent << "HighPercentile: " << this->HighPercentile << "\n";
  os << indent << "MaxOpacity: " << this->MaxOpacity << "\n";
  os << indent << "OpacityGamma: " << this->OpacityGamma << "\n";
  os << indent << "OpacityCurveNodes: " << this->OpacityCurveNodes << "\n";
  os << indent << "ColorRamp: "
     << (this->ColorRamp == ColorRampFromBlack ? "FromBlack" : "Constant") << "\n";
  os << indent << "NumberOfChannels (last Fill): " << this->Internals->FilledChannels << "\n";
  for (int c = 0; c < MaximumNumberOfChannels; ++c)
  {
    const ChannelSettings& s = this->Internals->Channels[c];
    os << indent << "Channel " << c << ":\n";
    const vtkIndent next = indent.GetNextIndent();
    os << next << "Dye: " << GetDyeName(s.Dye) << "\n";
    os << next << "Color: ";
    if (s.HasColor)
    {
      os << "(" << s.Color[0] << ", " << s.Color[1] << ", " << s.Color[2] << ")\n";
    }
    else
    {
      os << "(from dye)\n";
    }
    os << next << "Percentiles: ";
    if (s.HasPercentiles)
    {
      os << s.Percentiles[0] << ", " << s.Percentiles[1] << "\n";
    }
    else
    {
      os << "(LowPercentile, HighPercentile)\n";
    }
    os << next << "MaxOpacity: ";
    if (s.HasMaxOpacity)
    {
      os << s.MaxOpacity << "\n";
    }
    else
    {
      os << "(MaxOpacity)\n";
    }
    os << next << "Range: ";
    if (s.HasRange)
    {
      os << s.Range[0] << ", " << s.Range[1] << "\n";
    }
    else
    {
      os << "(automatic)\n";
    }
    os << next << "ComputedRange: " << s.ComputedRange[0] << ", " << s.ComputedRange[1] << "\n";
  }
}
