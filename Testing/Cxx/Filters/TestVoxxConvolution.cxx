// VTK-level tests of vtkVoxxConvolution: against VTK's own filters (vtkImageGaussianSmooth,
// vtkImageMedian3D) on the interior, streamed pieces through a real pipeline against the whole,
// the selected array, kernel images, output types, errors, progress and abort.
#include "vtkVoxxConvolution.h"
#include "vtkVoxxPhantomSource.h"

#include "VoxxTestEvents.h"

#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkImageCast.h"
#include "vtkImageData.h"
#include "vtkImageGaussianSmooth.h"
#include "vtkImageMedian3D.h"
#include "vtkInformation.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkRTAnalyticSource.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnsignedShortArray.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using voxx_test::EventLog;

namespace
{
double At(vtkImageData* im, int x, int y, int z, int c = 0)
{
  return im->GetScalarComponentAsDouble(x, y, z, c);
}
} // namespace

TEST(vtkVoxxConvolution, GaussianMatchesVTKGaussianSmoothInside)
{
  vtkNew<vtkRTAnalyticSource> wavelet; // float, extent -10..10
  vtkNew<vtkImageCast> cast;
  cast->SetInputConnection(wavelet->GetOutputPort());
  cast->SetOutputScalarTypeToDouble();
  // vtkImageGaussianSmooth cuts at floor(sigma * factor) voxels, ours at ceil: sigmas and factors
  // where both give radii 3, 3, 4.
  vtkNew<vtkImageGaussianSmooth> vtkGauss;
  vtkGauss->SetInputConnection(cast->GetOutputPort());
  vtkGauss->SetDimensionality(3);
  vtkGauss->SetStandardDeviations(1.5, 1.5, 2.0); // voxels (spacing 1)
  vtkGauss->SetRadiusFactors(2, 2, 2);
  vtkGauss->Update();
  vtkNew<vtkVoxxConvolution> ours;
  ours->SetInputConnection(cast->GetOutputPort());
  ours->SetKernelTypeToGaussian();
  ours->SetStandardDeviation(1.5, 1.5, 2.0);
  ours->SetRadiusFactor(2);
  EventLog log;
  log.Watch(ours);
  ours->Update();
  ASSERT_EQ(log.errors, 0) << log.lastError;
  vtkImageData* a = ours->GetOutput();
  vtkImageData* b = vtkGauss->GetOutput();
  EXPECT_EQ(a->GetScalarType(), VTK_DOUBLE);
  double worst = 0;
  for (int z = -6; z <= 6; ++z)
    for (int y = -7; y <= 7; ++y)
      for (int x = -7; x <= 7; ++x)
      {
        worst = std::max(worst, std::abs(At(a, x, y, z) - At(b, x, y, z)));
      }
  EXPECT_LT(worst, 1e-9); // both in double, same kernel: only summation order differs
  EXPECT_FALSE(log.progress.empty());
}

TEST(vtkVoxxConvolution, MedianMatchesVTKMedian3DInside)
{
  vtkNew<vtkVoxxPhantomSource> phantom;
  phantom->SetDimensions(40, 36, 20);
  phantom->SetNumberOfChannels(1);
  phantom->SetGenerateLabels(false);
  vtkNew<vtkImageMedian3D> vtkMedian;
  vtkMedian->SetInputConnection(phantom->GetOutputPort());
  vtkMedian->SetKernelSize(3, 5, 3);
  vtkMedian->Update();
  vtkNew<vtkVoxxConvolution> ours;
  ours->SetInputConnection(phantom->GetOutputPort());
  ours->SetKernelTypeToMedian();
  ours->SetKernelSize(3, 5, 3);
  ours->Update();
  vtkImageData* a = ours->GetOutput();
  vtkImageData* b = vtkMedian->GetOutput();
  ASSERT_EQ(a->GetScalarType(), VTK_UNSIGNED_SHORT);
  int differ = 0;
  for (int z = 1; z < 19; ++z)
    for (int y = 2; y < 34; ++y)
      for (int x = 1; x < 39; ++x)
      {
        differ += At(a, x, y, z) != At(b, x, y, z);
      }
  EXPECT_EQ(differ, 0);
}

// Streamed pieces: the wavelet makes only the extent asked for, so each piece sees exactly the
// grown extent the filter requested; the pieces must equal the whole output.
TEST(vtkVoxxConvolution, StreamedPiecesEqualTheWhole)
{
  for (int mode : { vtkVoxxConvolution::BOUNDARY_ZERO, vtkVoxxConvolution::BOUNDARY_CLAMP,
         vtkVoxxConvolution::BOUNDARY_MIRROR, vtkVoxxConvolution::BOUNDARY_WRAP })
  {
    for (int kernel : { vtkVoxxConvolution::GAUSSIAN, vtkVoxxConvolution::SOBEL,
           vtkVoxxConvolution::MEDIAN })
    {
      vtkNew<vtkRTAnalyticSource> wavelet;
      vtkNew<vtkVoxxConvolution> whole;
      whole->SetInputConnection(wavelet->GetOutputPort());
      whole->SetKernelType(kernel);
      whole->SetBoundaryMode(mode);
      whole->SetStandardDeviation(1.2, 0.8, 1.5);
      whole->Update();
      vtkNew<vtkImageData> ref;
      ref->DeepCopy(whole->GetOutput());

      // A source of its own: the whole run's source already holds every voxel.
      vtkNew<vtkRTAnalyticSource> wavelet2;
      vtkNew<vtkVoxxConvolution> piece;
      piece->SetInputConnection(wavelet2->GetOutputPort());
      piece->SetKernelType(kernel);
      piece->SetBoundaryMode(mode);
      piece->SetStandardDeviation(1.2, 0.8, 1.5);
      const int pieces[3][6] = { { -10, 10, -10, 10, -10, -4 }, { -10, 10, -10, 10, -3, 5 },
        { -10, 2, -10, 10, 6, 10 } };
      for (const auto& ext : pieces)
      {
        piece->UpdateExtent(ext);
        vtkImageData* out = piece->GetOutput();
        int got[6];
        out->GetExtent(got);
        for (int i = 0; i < 6; ++i)
        {
          ASSERT_EQ(got[i], ext[i]);
        }
        // The filter asked its source for exactly the grown extent, clamped to the whole (for
        // Wrap, the whole axis where the grown piece leaves the image).
        const int r[3] = { kernel == vtkVoxxConvolution::GAUSSIAN ? 4 : 1,
          kernel == vtkVoxxConvolution::GAUSSIAN ? 3 : 1, kernel == vtkVoxxConvolution::GAUSSIAN ? 5 : 1 };
        int asked[6];
        wavelet2->GetOutputInformation(0)->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), asked);
        for (int a = 0; a < 3; ++a)
        {
          int lo = ext[2 * a] - r[a], hi = ext[2 * a + 1] + r[a];
          if (mode == vtkVoxxConvolution::BOUNDARY_WRAP && (lo < -10 || hi > 10))
          {
            lo = -10;
            hi = 10;
          }
          EXPECT_EQ(asked[2 * a], std::max(lo, -10)) << "axis " << a;
          EXPECT_EQ(asked[2 * a + 1], std::min(hi, 10)) << "axis " << a;
        }
        int bad = 0;
        for (int z = ext[4]; z <= ext[5]; ++z)
          for (int y = ext[2]; y <= ext[3]; ++y)
            for (int x = ext[0]; x <= ext[1]; ++x)
            {
              bad += At(out, x, y, z) != At(ref, x, y, z);
            }
        EXPECT_EQ(bad, 0) << "kernel " << kernel << " boundary " << mode << " piece z " << ext[4]
                          << ".." << ext[5];
      }
    }
  }
}

TEST(vtkVoxxConvolution, SelectedArrayComponentsAndFieldData)
{
  vtkNew<vtkVoxxPhantomSource> phantom;
  phantom->SetDimensions(24, 20, 10);
  phantom->SetNumberOfChannels(3);
  vtkNew<vtkVoxxConvolution> conv;
  conv->SetInputConnection(phantom->GetOutputPort());
  conv->SetKernelTypeToBox();
  conv->SetOutputScalarTypeToFloat();
  conv->Update();
  vtkImageData* out = conv->GetOutput();
  vtkDataArray* s = out->GetPointData()->GetScalars();
  ASSERT_NE(s, nullptr);
  EXPECT_STREQ(s->GetName(), "Intensity");
  EXPECT_EQ(s->GetNumberOfComponents(), 3);
  EXPECT_EQ(s->GetDataType(), VTK_FLOAT);
  EXPECT_NE(out->GetFieldData()->GetAbstractArray("SpacingUnit"), nullptr);
  // Component 1 filtered alone equals component 1 of the 3-component result.
  vtkImageData* in = phantom->GetOutput();
  const int x = 7, y = 9, z = 4;
  double mean = 0;
  for (int k = -1; k <= 1; ++k)
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i)
      {
        mean += At(in, x + i, y + j, z + k, 1) / 27;
      }
  EXPECT_NEAR(At(out, x, y, z, 1), mean, 1e-3);

  // The "Labels" array instead of the active scalars, by name.
  conv->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "Labels");
  conv->SetKernelTypeToMedian();
  conv->SetOutputScalarTypeToInputType();
  conv->Update();
  s = conv->GetOutput()->GetPointData()->GetScalars();
  ASSERT_NE(s, nullptr);
  EXPECT_STREQ(s->GetName(), "Labels");
  EXPECT_EQ(s->GetDataType(), VTK_INT);
  EXPECT_EQ(s->GetNumberOfComponents(), 1);
}

TEST(vtkVoxxConvolution, OutputTypes)
{
  vtkNew<vtkVoxxPhantomSource> phantom;
  phantom->SetDimensions(16, 16, 8);
  phantom->SetRadiusRange(0.5, 0.6);
  phantom->SetNumberOfChannels(1);
  vtkNew<vtkVoxxConvolution> conv;
  conv->SetInputConnection(phantom->GetOutputPort());
  conv->SetStandardDeviation(0.2, 0.2, 0.5); // one voxel
  conv->SetKernelTypeToLaplacian();
  conv->Update();
  EXPECT_EQ(conv->GetOutput()->GetScalarType(), VTK_FLOAT); // Auto: derivatives in float
  conv->SetKernelTypeToSobel();
  conv->Update();
  EXPECT_EQ(conv->GetOutput()->GetScalarType(), VTK_FLOAT);
  conv->SetKernelTypeToSharpen();
  conv->Update();
  EXPECT_EQ(conv->GetOutput()->GetScalarType(), VTK_UNSIGNED_SHORT);
  conv->SetKernelTypeToLaplacian();
  conv->SetOutputScalarTypeToInputType();
  conv->Update();
  EXPECT_EQ(conv->GetOutput()->GetScalarType(), VTK_UNSIGNED_SHORT);
}

TEST(vtkVoxxConvolution, CustomKernelFromCoefficientsAndFromAnImage)
{
  vtkNew<vtkRTAnalyticSource> wavelet;
  wavelet->SetWholeExtent(0, 15, 0, 11, 0, 7);
  std::vector<double> k(27);
  for (int i = 0; i < 27; ++i)
  {
    k[i] = std::sin(1.0 + i) / 27; // not separable, not symmetric
  }
  vtkNew<vtkVoxxConvolution> a;
  a->SetInputConnection(wavelet->GetOutputPort());
  a->SetKernelTypeToCustom();
  a->SetBoundaryModeToZero();
  a->SetKernel(3, 3, 3, k);
  a->Update();

  vtkNew<vtkVoxxConvolution> b; // the same, coefficient by coefficient (ParaView's way)
  b->SetInputConnection(wavelet->GetOutputPort());
  b->SetKernelTypeToCustom();
  b->SetBoundaryModeToZero();
  b->RemoveAllKernelCoefficients();
  for (double v : k)
  {
    b->AddKernelCoefficient(v);
  }
  b->Update();

  vtkNew<vtkImageData> kimage; // and as a kernel image on port 1
  kimage->SetDimensions(3, 3, 3);
  kimage->AllocateScalars(VTK_DOUBLE, 1);
  for (int i = 0; i < 27; ++i)
  {
    kimage->GetPointData()->GetScalars()->SetComponent(i, 0, k[i]);
  }
  vtkNew<vtkVoxxConvolution> c;
  c->SetInputConnection(wavelet->GetOutputPort());
  c->SetKernelTypeToCustom();
  c->SetBoundaryModeToZero();
  c->SetKernelSize(1, 1, 1); // overridden by the image
  c->SetKernelData(kimage);
  c->Update();

  vtkImageData* in = wavelet->GetOutput();
  for (vtkImageData* out : { a->GetOutput(), b->GetOutput(), c->GetOutput() })
  {
    ASSERT_EQ(out->GetNumberOfPoints(), in->GetNumberOfPoints());
    // A brute-force true convolution at a few voxels, interior and border.
    const int pts[3][3] = { { 5, 5, 3 }, { 0, 0, 0 }, { 15, 11, 7 } };
    for (const auto& p : pts)
    {
      double want = 0;
      for (int kz = 0; kz < 3; ++kz)
        for (int ky = 0; ky < 3; ++ky)
          for (int kx = 0; kx < 3; ++kx)
          {
            const int x = p[0] - (kx - 1), y = p[1] - (ky - 1), z = p[2] - (kz - 1);
            if (x < 0 || y < 0 || z < 0 || x > 15 || y > 11 || z > 7)
            {
              continue;
            }
            want += k[(kz * 3 + ky) * 3 + kx] * At(in, x, y, z);
          }
      EXPECT_NEAR(At(out, p[0], p[1], p[2]), want, 1e-3);
    }
  }
}

TEST(vtkVoxxConvolution, BadSettingsGiveAClearErrorAndAnEmptyOutput)
{
  vtkNew<vtkRTAnalyticSource> wavelet;
  vtkNew<vtkVoxxConvolution> conv;
  conv->SetInputConnection(wavelet->GetOutputPort());
  EventLog log;
  log.Watch(conv);
  conv->Update();
  ASSERT_EQ(log.errors, 0);
  ASSERT_GT(conv->GetOutput()->GetNumberOfPoints(), 0);

  conv->SetKernelTypeToBox();
  conv->SetKernelSize(4, 3, 3);
  conv->Update();
  EXPECT_GE(log.errors, 1);
  EXPECT_NE(log.allErrors.find("odd"), std::string::npos) << log.allErrors;
  EXPECT_EQ(conv->GetOutput()->GetNumberOfPoints(), 0);

  log.errors = 0;
  conv->SetKernelTypeToCustom();
  conv->SetKernelSize(3, 3, 3);
  conv->RemoveAllKernelCoefficients();
  conv->Update();
  EXPECT_NE(log.allErrors.find("empty"), std::string::npos) << log.allErrors;
  conv->AddKernelCoefficient(std::nan(""));
  conv->SetKernelSize(1, 1, 1);
  conv->Update();
  EXPECT_NE(log.allErrors.find("finite"), std::string::npos) << log.allErrors;

  conv->SetKernelTypeToGaussian();
  conv->SetStandardDeviation(0, 1, 1);
  conv->Update();
  EXPECT_NE(log.allErrors.find("standard deviation along x"), std::string::npos) << log.allErrors;
  conv->SetStandardDeviation(1, 1, 100);
  conv->Update();
  EXPECT_NE(log.allErrors.find("only 21"), std::string::npos) << log.allErrors;
  EXPECT_EQ(conv->GetOutput()->GetNumberOfPoints(), 0);

  // Back to good settings: a normal output again.
  log.errors = 0;
  conv->SetStandardDeviation(1, 1, 1);
  conv->Update();
  EXPECT_EQ(log.errors, 0) << log.allErrors;
  EXPECT_EQ(conv->GetOutput()->GetNumberOfPoints(), 21 * 21 * 21);

  // No scalars at all.
  vtkNew<vtkImageData> bare;
  bare->SetDimensions(4, 4, 4);
  conv->SetInputData(bare);
  conv->Update();
  EXPECT_NE(log.allErrors.find("no point-data array"), std::string::npos) << log.allErrors;
}

TEST(vtkVoxxConvolution, ProgressAndAbort)
{
  vtkNew<vtkVoxxPhantomSource> phantom;
  phantom->SetDimensions(96, 96, 48);
  phantom->SetNumberOfChannels(1);
  phantom->Update();
  vtkNew<vtkVoxxConvolution> conv;
  conv->SetInputConnection(phantom->GetOutputPort());
  conv->SetKernelTypeToMedian();
  conv->SetKernelSize(5, 5, 5);
  EventLog log;
  log.Watch(conv);
  conv->Update();
  ASSERT_EQ(log.errors, 0) << log.lastError;
  ASSERT_GE(log.progress.size(), 2u);
  EXPECT_DOUBLE_EQ(log.progress.back(), 1.0);
  EXPECT_GT(conv->GetOutput()->GetNumberOfPoints(), 0);

  EventLog abortLog;
  abortLog.abortAt = 0.0; // abort at the first progress report
  vtkNew<vtkVoxxConvolution> conv2;
  conv2->SetInputConnection(phantom->GetOutputPort());
  conv2->SetKernelTypeToMedian();
  conv2->SetKernelSize(5, 5, 5);
  abortLog.Watch(conv2);
  conv2->Update();
  EXPECT_EQ(abortLog.errors, 0) << abortLog.lastError;
  EXPECT_EQ(conv2->GetOutput()->GetNumberOfPoints(), 0); // aborted: empty output
}
