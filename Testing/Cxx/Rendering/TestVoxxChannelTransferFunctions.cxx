// vtkVoxxChannelTransferFunctions fills a vtkVolumeProperty: one colour function and one opacity
// ramp per component, ranges from exact percentiles (checked against a sort here).
#include "vtkVoxxChannelTransferFunctions.h"

#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkLongLongArray.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkSOADataArrayTemplate.h"
#include "vtkUnsignedShortArray.h"
#include "vtkVolumeProperty.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <vector>

namespace
{

using TF = vtkVoxxChannelTransferFunctions;

// Counts error events instead of printing them.
class ErrorCounter : public vtkCommand
{
public:
  static ErrorCounter* New() { return new ErrorCounter; }
  void Execute(vtkObject*, unsigned long, void* data) override
  {
    ++this->Count;
    this->Last = data ? static_cast<const char*>(data) : "";
  }
  int Count = 0;
  std::string Last;
};

double percentile_by_sort(vtkDataArray* a, int comp, double p)
{
  std::vector<double> v;
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
  {
    const double x = a->GetComponent(i, comp);
    if (!std::isnan(x))
    {
      v.push_back(x);
    }
  }
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::floor(p / 100.0 * (v.size() - 1)))];
}

vtkNew<vtkImageData> make_image(int comps, int nx, int ny, int nz, unsigned seed)
{
  vtkNew<vtkImageData> image;
  image->SetDimensions(nx, ny, nz);
  vtkNew<vtkUnsignedShortArray> a;
  a->SetName("channels");
  a->SetNumberOfComponents(comps);
  a->SetNumberOfTuples(static_cast<vtkIdType>(nx) * ny * nz);
  std::mt19937 rng(seed);
  for (int c = 0; c < comps; ++c)
  {
    // Channel c lives in [1000 c, 1000 c + 4000].
    std::uniform_int_distribution<int> d(1000 * c, 1000 * c + 4000);
    for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
    {
      a->SetTypedComponent(i, c, static_cast<unsigned short>(d(rng)));
    }
  }
  image->GetPointData()->SetScalars(a);
  return image;
}

void expect_colour(vtkColorTransferFunction* f, double x, double r, double g, double b)
{
  double rgb[3];
  f->GetColor(x, rgb);
  EXPECT_NEAR(rgb[0], r, 1e-9) << "at " << x;
  EXPECT_NEAR(rgb[1], g, 1e-9) << "at " << x;
  EXPECT_NEAR(rgb[2], b, 1e-9) << "at " << x;
}

TEST(ChannelTransferFunctions, DefaultsForThreeChannels)
{
  auto image = make_image(3, 21, 17, 9, 1);
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  vtkNew<vtkVolumeProperty> property;
  property->IndependentComponentsOff();
  vtkNew<TF> tf;
  EXPECT_DOUBLE_EQ(tf->GetLowPercentile(), 0.5);
  EXPECT_DOUBLE_EQ(tf->GetHighPercentile(), 99.8);
  EXPECT_DOUBLE_EQ(tf->GetMaxOpacity(), 1.0);
  ASSERT_EQ(tf->Fill(image, property), 1);
  EXPECT_EQ(property->GetIndependentComponents(), 1);
  EXPECT_EQ(tf->GetNumberOfChannels(), 3);

  // Blue, green, red.
  const double colours[3][3] = { { 0.0, 0.45, 1.0 }, { 0.0, 1.0, 0.0 }, { 1.0, 0.0, 0.0 } };
  for (int c = 0; c < 3; ++c)
  {
    const double low = percentile_by_sort(scalars, c, 0.5);
    const double high = percentile_by_sort(scalars, c, 99.8);
    double range[2];
    tf->GetChannelComputedRange(c, range);
    EXPECT_EQ(range[0], low) << "channel " << c;
    EXPECT_EQ(range[1], high) << "channel " << c;
    EXPECT_GT(high, low);

    vtkColorTransferFunction* colour = property->GetRGBTransferFunction(c);
    ASSERT_NE(colour, nullptr);
    expect_colour(colour, low, colours[c][0], colours[c][1], colours[c][2]);
    expect_colour(colour, 0.5 * (low + high), colours[c][0], colours[c][1], colours[c][2]);
    expect_colour(colour, high + 500, colours[c][0], colours[c][1], colours[c][2]);

    vtkPiecewiseFunction* opacity = property->GetScalarOpacity(c);
    ASSERT_NE(opacity, nullptr);
    EXPECT_EQ(opacity->GetSize(), 2);
    EXPECT_NEAR(opacity->GetValue(low - 100), 0.0, 1e-12);
    EXPECT_NEAR(opacity->GetValue(low), 0.0, 1e-12);
    EXPECT_NEAR(opacity->GetValue(0.5 * (low + high)), 0.5, 1e-9);
    EXPECT_NEAR(opacity->GetValue(high), 1.0, 1e-12);
    EXPECT_NEAR(opacity->GetValue(high + 100), 1.0, 1e-12);
    EXPECT_DOUBLE_EQ(property->GetComponentWeight(c), 1.0);
  }
}

TEST(ChannelTransferFunctions, PerChannelSettings)
{
  auto image = make_image(4, 16, 16, 8, 2);
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  vtkNew<vtkVolumeProperty> property;
  vtkNew<TF> tf;
  tf->SetMaxOpacity(0.6);
  tf->SetChannelDye(0, TF::DyeCy5);
  EXPECT_TRUE(tf->SetChannelDyeByName(1, "Alexa Fluor 568"));
  EXPECT_EQ(tf->GetChannelDye(1), TF::DyeAlexa568);
  EXPECT_FALSE(tf->SetChannelDyeByName(1, "no such dye"));
  EXPECT_EQ(tf->GetChannelDye(1), TF::DyeAlexa568);
  tf->SetChannelColor(2, 0.2, 0.4, 0.6);
  tf->SetChannelMaxOpacity(2, 0.3);
  tf->SetChannelRange(3, 2000.0, 3000.0);
  tf->SetChannelPercentiles(0, 5.0, 95.0);
  ASSERT_EQ(tf->Fill(image, property), 1);

  double range[2];
  tf->GetChannelComputedRange(0, range);
  EXPECT_EQ(range[0], percentile_by_sort(scalars, 0, 5.0));
  EXPECT_EQ(range[1], percentile_by_sort(scalars, 0, 95.0));
  expect_colour(property->GetRGBTransferFunction(0), range[1], 1.0, 0.0, 1.0);
  EXPECT_NEAR(property->GetScalarOpacity(0)->GetValue(range[1]), 0.6, 1e-12);

  tf->GetChannelComputedRange(1, range);
  expect_colour(property->GetRGBTransferFunction(1), range[0], 1.0, 0.0, 0.0);

  tf->GetChannelComputedRange(2, range);
  expect_colour(property->GetRGBTransferFunction(2), range[1], 0.2, 0.4, 0.6);
  EXPECT_NEAR(property->GetScalarOpacity(2)->GetValue(range[1] + 1), 0.3, 1e-12);

  tf->GetChannelComputedRange(3, range);
  EXPECT_EQ(range[0], 2000.0);
  EXPECT_EQ(range[1], 3000.0);
  // Channel 3 of 4 defaults to far red, shown magenta.
  expect_colour(property->GetRGBTransferFunction(3), 2500.0, 1.0, 0.0, 1.0);
  EXPECT_NEAR(property->GetScalarOpacity(3)->GetValue(2250.0), 0.15, 1e-9);

  // Removing the overrides goes back to the defaults.
  tf->RemoveChannelRange(3);
  tf->RemoveChannelColor(2);
  EXPECT_FALSE(tf->HasChannelColor(2));
  ASSERT_EQ(tf->Fill(image, property), 1);
  tf->GetChannelComputedRange(3, range);
  EXPECT_EQ(range[0], percentile_by_sort(scalars, 3, 0.5));
  double rgb[3];
  tf->GetChannelColor(2, 4, rgb);
  EXPECT_EQ(rgb[0], 1.0); // mCherry red, third of four channels
  EXPECT_EQ(rgb[1], 0.0);
}

TEST(ChannelTransferFunctions, OneFloatChannelGammaAndFromBlack)
{
  vtkNew<vtkImageData> image;
  image->SetDimensions(50, 40, 3);
  vtkNew<vtkFloatArray> a;
  a->SetNumberOfTuples(6000);
  for (vtkIdType i = 0; i < 6000; ++i)
  {
    a->SetValue(i, i % 97 == 0 ? std::numeric_limits<float>::quiet_NaN() : 0.001f * i);
  }
  image->GetPointData()->SetScalars(a);
  vtkNew<vtkVolumeProperty> property;
  vtkNew<TF> tf;
  tf->SetOpacityGamma(2.0);
  tf->SetColorRampToFromBlack();
  ASSERT_EQ(tf->Fill(image, property), 1);
  double range[2];
  tf->GetChannelComputedRange(0, range);
  EXPECT_EQ(range[0], percentile_by_sort(a, 0, 0.5));
  EXPECT_EQ(range[1], percentile_by_sort(a, 0, 99.8));
  // Grey, from black.
  expect_colour(property->GetRGBTransferFunction(0), range[0], 0.0, 0.0, 0.0);
  expect_colour(property->GetRGBTransferFunction(0), range[1], 1.0, 1.0, 1.0);
  vtkPiecewiseFunction* opacity = property->GetScalarOpacity(0);
  EXPECT_EQ(opacity->GetSize(), tf->GetOpacityCurveNodes());
  // t^2 sampled with 33 nodes: the midpoint is a node.
  EXPECT_NEAR(opacity->GetValue(0.5 * (range[0] + range[1])), 0.25, 1e-6);
}

TEST(ChannelTransferFunctions, ConvertsOtherArrays)
{
  // Struct-of-arrays and 64-bit integer arrays go through a double copy.
  vtkNew<vtkSOADataArrayTemplate<float>> soa;
  soa->SetNumberOfComponents(2);
  soa->SetNumberOfTuples(1000);
  vtkNew<vtkLongLongArray> ll;
  ll->SetNumberOfTuples(1000);
  for (vtkIdType i = 0; i < 1000; ++i)
  {
    soa->SetTypedComponent(i, 0, static_cast<float>(i));
    soa->SetTypedComponent(i, 1, static_cast<float>(2 * i));
    ll->SetValue(i, 3 * i);
  }
  vtkNew<vtkVolumeProperty> property;
  vtkNew<TF> tf;
  double range[2];
  ASSERT_EQ(tf->FillFromArray(soa, property), 1);
  tf->GetChannelComputedRange(1, range);
  EXPECT_EQ(range[0], 2.0 * std::floor(0.005 * 999));
  EXPECT_EQ(range[1], 2.0 * std::floor(0.998 * 999));
  ASSERT_EQ(tf->FillFromArray(ll, property), 1);
  EXPECT_EQ(tf->GetNumberOfChannels(), 1);
  tf->GetChannelComputedRange(0, range);
  EXPECT_EQ(range[1], 3.0 * std::floor(0.998 * 999));
}

TEST(ChannelTransferFunctions, ConstantChannelIsAStep)
{
  vtkNew<vtkImageData> image;
  image->SetDimensions(4, 4, 4);
  vtkNew<vtkUnsignedShortArray> a;
  a->SetNumberOfTuples(64);
  a->FillValue(7);
  image->GetPointData()->SetScalars(a);
  vtkNew<vtkVolumeProperty> property;
  vtkNew<TF> tf;
  ASSERT_EQ(tf->Fill(image, property), 1);
  EXPECT_NEAR(property->GetScalarOpacity(0)->GetValue(7.0), 0.0, 1e-12);
  EXPECT_NEAR(property->GetScalarOpacity(0)->GetValue(8.0), 1.0, 1e-12);
}

TEST(ChannelTransferFunctions, Errors)
{
  vtkNew<TF> tf;
  vtkNew<ErrorCounter> errors;
  tf->AddObserver(vtkCommand::ErrorEvent, errors);
  vtkNew<vtkVolumeProperty> property;

  auto image = make_image(1, 4, 4, 4, 3);
  vtkNew<vtkUnsignedShortArray> five;
  five->SetNumberOfComponents(5);
  five->SetNumberOfTuples(64);
  image->GetPointData()->SetScalars(five);
  EXPECT_EQ(tf->Fill(image, property), 0);
  EXPECT_EQ(errors->Count, 1);
  EXPECT_NE(errors->Last.find("5 components"), std::string::npos) << errors->Last;

  vtkNew<vtkImageData> bare;
  bare->SetDimensions(2, 2, 2);
  EXPECT_EQ(tf->Fill(bare, property), 0);
  EXPECT_EQ(tf->Fill(nullptr, property), 0);
  EXPECT_EQ(tf->Fill(make_image(1, 2, 2, 2, 4), nullptr), 0);
  tf->SetChannelDye(4, TF::DyeGFP);
  tf->SetChannelDye(0, 99);
  tf->SetChannelRange(0, 5.0, 1.0);
  EXPECT_EQ(errors->Count, 7);
  EXPECT_EQ(tf->GetChannelDye(0), TF::DyeAuto);
}

TEST(ChannelTransferFunctions, PrintSelfShowsEveryMember)
{
  vtkNew<TF> tf;
  tf->SetChannelColor(3, 0.1, 0.2, 0.3);
  std::ostringstream os;
  tf->Print(os);
  const std::string s = os.str();
  for (const char* key : { "LowPercentile: 0.5", "HighPercentile: 99.8", "MaxOpacity: 1",
         "OpacityGamma: 1", "OpacityCurveNodes: 33", "ColorRamp: Constant", "Channel 3:",
         "(0.1, 0.2, 0.3)", "Dye: Auto", "Range: (automatic)", "ComputedRange" })
  {
    EXPECT_NE(s.find(key), std::string::npos) << key << "\n" << s;
  }
}

} // namespace
