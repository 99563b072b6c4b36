// VTK-level tests of vtkVoxxPhantomSource: pipeline metadata, arrays, errors, progress, abort.
#include "vtkVoxxPhantomSource.h"

#include "Phantom/NucleiPhantom.h"

#include "vtkCallbackCommand.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkDataSetAttributes.h"
#include "vtkExecutive.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"
#include "vtkTypeInt32Array.h"
#include "vtkUnsignedShortArray.h"

#include <gtest/gtest.h>

#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "VoxxTestEvents.h"

using voxx_test::EventLog;

TEST(vtkVoxxPhantomSource, DefaultOutputMatchesTheCore)
{
  vtkNew<vtkVoxxPhantomSource> source;
  EventLog log;
  log.Watch(source);
  source->Update();
  EXPECT_EQ(log.errors, 0) << log.lastError;
  vtkImageData* image = source->GetOutput();

  int extent[6];
  image->GetExtent(extent);
  const int expectedExtent[6] = { 0, 127, 0, 127, 0, 47 };
  for (int i = 0; i < 6; ++i)
  {
    EXPECT_EQ(extent[i], expectedExtent[i]) << "extent[" << i << "]";
  }
  double spacing[3], origin[3];
  image->GetSpacing(spacing);
  image->GetOrigin(origin);
  EXPECT_DOUBLE_EQ(spacing[0], 0.2);
  EXPECT_DOUBLE_EQ(spacing[1], 0.2);
  EXPECT_DOUBLE_EQ(spacing[2], 0.5);
  for (double o : origin)
  {
    EXPECT_EQ(o, 0.0);
  }

  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  ASSERT_NE(scalars, nullptr);
  EXPECT_STREQ(scalars->GetName(), "Intensity");
  EXPECT_EQ(scalars->GetDataType(), VTK_UNSIGNED_SHORT);
  EXPECT_EQ(scalars->GetNumberOfComponents(), 2);
  EXPECT_EQ(scalars->GetNumberOfTuples(), 128 * 128 * 48);

  vtkDataArray* labels = image->GetPointData()->GetArray("Labels");
  ASSERT_NE(labels, nullptr);
  EXPECT_EQ(labels->GetDataType(), VTK_TYPE_INT32);
  EXPECT_EQ(labels->GetNumberOfComponents(), 1);
  EXPECT_EQ(labels->GetNumberOfTuples(), 128 * 128 * 48);
  double range[2];
  labels->GetRange(range, 0);
  EXPECT_EQ(range[0], 0.0);
  EXPECT_EQ(range[1], 12.0);
  EXPECT_EQ(source->GetNumberOfPlacedNuclei(), 12);

  auto* unit = vtkStringArray::SafeDownCast(image->GetFieldData()->GetAbstractArray("SpacingUnit"));
  ASSERT_NE(unit, nullptr);
  ASSERT_EQ(unit->GetNumberOfValues(), 1);
  EXPECT_EQ(unit->GetValue(0), "um");
  vtkDataArray* centers = image->GetFieldData()->GetArray("NucleusCenter");
  ASSERT_NE(centers, nullptr);
  EXPECT_EQ(centers->GetNumberOfTuples(), 12);
  EXPECT_EQ(centers->GetNumberOfComponents(), 3);

  // Same bytes as the core with the same parameters.
  voxx::NucleiPhantomParams params;
  voxx::NucleiPhantom reference;
  std::string error;
  ASSERT_TRUE(voxx::generate_nuclei_phantom(params, reference, error)) << error;
  auto* values = vtkUnsignedShortArray::SafeDownCast(scalars);
  ASSERT_NE(values, nullptr);
  EXPECT_EQ(0, std::memcmp(values->GetPointer(0), reference.intensities.data(),
                 reference.intensities.size() * sizeof(std::uint16_t)));
  auto* ids = vtkTypeInt32Array::SafeDownCast(labels);
  ASSERT_NE(ids, nullptr);
  EXPECT_EQ(0, std::memcmp(ids->GetPointer(0), reference.labels.data(),
                 reference.labels.size() * sizeof(std::int32_t)));
  double c[3];
  centers->GetTuple(0, c);
  for (int k = 0; k < 3; ++k)
  {
    EXPECT_DOUBLE_EQ(c[k], reference.nuclei[0].center[k]);
  }
}

TEST(vtkVoxxPhantomSource, InformationWithoutData)
{
  vtkNew<vtkVoxxPhantomSource> source;
  source->SetDimensions(40, 30, 10);
  source->SetSpacing(0.1, 0.15, 0.4);
  source->SetNumberOfChannels(3);
  source->UpdateInformation();
  vtkInformation* info = source->GetOutputInformation(0);
  int extent[6];
  info->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent);
  EXPECT_EQ(extent[1], 39);
  EXPECT_EQ(extent[3], 29);
  EXPECT_EQ(extent[5], 9);
  double spacing[3];
  info->Get(vtkDataObject::SPACING(), spacing);
  EXPECT_DOUBLE_EQ(spacing[1], 0.15);
  vtkInformation* scalarInfo = vtkDataObject::GetActiveFieldInformation(
    info, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
  ASSERT_NE(scalarInfo, nullptr);
  EXPECT_EQ(scalarInfo->Get(vtkDataObject::FIELD_ARRAY_TYPE()), VTK_UNSIGNED_SHORT);
  EXPECT_EQ(scalarInfo->Get(vtkDataObject::FIELD_NUMBER_OF_COMPONENTS()), 3);
}

TEST(vtkVoxxPhantomSource, PropertiesReachTheOutput)
{
  vtkNew<vtkVoxxPhantomSource> source;
  source->SetDimensions(64, 48, 16);
  source->SetNumberOfChannels(4);
  source->SetNumberOfNuclei(3);
  source->SetRadiusRange(1.0, 2.0);
  source->GenerateLabelsOff();
  source->SetPeakPhotons(0.0); // noiseless
  source->SetBackground(123.0);
  source->Update();
  vtkImageData* image = source->GetOutput();
  EXPECT_EQ(image->GetNumberOfPoints(), 64 * 48 * 16);
  EXPECT_EQ(image->GetPointData()->GetArray("Labels"), nullptr);
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  ASSERT_NE(scalars, nullptr);
  EXPECT_EQ(scalars->GetNumberOfComponents(), 4);
  double range[2];
  scalars->GetRange(range, 0);
  EXPECT_EQ(range[0], 123.0) << "noiseless background";
  EXPECT_GT(range[1], 123.0 + 500.0) << "nuclei are bright";
  EXPECT_EQ(source->GetNumberOfPlacedNuclei(), 3);

  // Clamped setters.
  source->SetNumberOfChannels(9);
  EXPECT_EQ(source->GetNumberOfChannels(), 4);
  source->SetNumberOfChannels(0);
  EXPECT_EQ(source->GetNumberOfChannels(), 1);
}

TEST(vtkVoxxPhantomSource, SeedControlsTheOutput)
{
  auto generate = [](vtkTypeUInt64 seed) {
    vtkNew<vtkVoxxPhantomSource> source;
    source->SetDimensions(48, 48, 12);
    source->SetSeed(seed);
    source->Update();
    auto* values =
      vtkUnsignedShortArray::SafeDownCast(source->GetOutput()->GetPointData()->GetScalars());
    std::vector<unsigned short> copy;
    if (values)
    {
      copy.assign(values->GetPointer(0), values->GetPointer(0) + values->GetNumberOfValues());
    }
    return copy;
  };
  const auto a = generate(5), b = generate(5), c = generate(6);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(vtkVoxxPhantomSource, InvalidParametersReportErrorsAndEmptyOutput)
{
  vtkNew<vtkVoxxPhantomSource> source;
  source->SetDimensions(16, 16, 4);
  source->SetNumberOfNuclei(0);
  source->Update();
  ASSERT_EQ(source->GetOutput()->GetNumberOfPoints(), 16 * 16 * 4);

  EventLog log;
  log.Watch(source);
  source->SetRadiusRange(5.0, 1.0);
  source->Update();
  EXPECT_GE(log.errors, 1);
  EXPECT_EQ(source->GetOutput()->GetNumberOfPoints(), 0) << "no stale image after an error";

  source->SetRadiusRange(1.0, 2.0);
  source->SetDimensions(0, 16, 4);
  source->Update();
  EXPECT_GE(log.errors, 2);
  EXPECT_EQ(source->GetOutput()->GetNumberOfPoints(), 0);

  // Far too large: refused up front, nothing allocated.
  source->SetDimensions(100000, 100000, 100000);
  source->Update();
  EXPECT_GE(log.errors, 3);
  EXPECT_EQ(source->GetOutput()->GetNumberOfPoints(), 0);

  // Fewer nuclei than asked fit: a warning, not an error.
  const int errorsBefore = log.errors;
  source->SetDimensions(32, 32, 8);
  source->SetNumberOfNuclei(50);
  source->SetRadiusRange(2.0, 3.0);
  source->Update();
  EXPECT_EQ(log.errors, errorsBefore) << log.lastError;
  EXPECT_GE(log.warnings, 1);
  EXPECT_LT(source->GetNumberOfPlacedNuclei(), 50);
  EXPECT_EQ(source->GetOutput()->GetNumberOfPoints(), 32 * 32 * 8);
}

TEST(vtkVoxxPhantomSource, ProgressAndAbort)
{
  vtkNew<vtkVoxxPhantomSource> source;
  EventLog log;
  log.Watch(source);
  source->Update();
  ASSERT_FALSE(log.progress.empty());
  EXPECT_DOUBLE_EQ(log.progress.back(), 1.0);

  EventLog aborting;
  vtkNew<vtkVoxxPhantomSource> aborted;
  aborting.abortAt = 0.3;
  aborting.Watch(aborted);
  aborted->Update();
  EXPECT_EQ(aborting.errors, 0) << "an abort is not an error: " << aborting.lastError;
  EXPECT_EQ(aborted->GetOutput()->GetNumberOfPoints(), 0);
  // The executive reports 1.0 when RequestData returns, so look at the reports before it.
  ASSERT_GE(aborting.progress.size(), 2u);
  EXPECT_LT(aborting.progress[aborting.progress.size() - 2], 0.9) << "stopped soon after the request";
  EXPECT_LT(aborting.progress.size(), log.progress.size());

  aborting.abortAt = 2.0;
  aborted->SetAbortExecute(0);
  aborted->Modified();
  aborted->Update();
  EXPECT_EQ(aborted->GetOutput()->GetNumberOfPoints(), 128 * 128 * 48);
}

TEST(vtkVoxxPhantomSource, PrintSelfListsEveryProperty)
{
  vtkNew<vtkVoxxPhantomSource> source;
  std::ostringstream os;
  source->Print(os);
  for (const char* name : { "Dimensions", "Spacing", "NumberOfNuclei", "NumberOfPlacedNuclei",
         "RadiusRange", "NumberOfChannels", "PeakIntensity", "PeakPhotons", "ReadNoise",
         "Background", "EdgeWidth", "Seed", "AllowTouching", "RandomOrientation",
         "GenerateLabels", "MaximumOutputBytes" })
  {
    EXPECT_NE(os.str().find(std::string(name) + ":"), std::string::npos) << name;
  }
}
