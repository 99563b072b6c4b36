// vtkVoxxRayCastMapper against VTK's vtkGPUVolumeRayCastMapper (Mesa llvmpipe under Xvfb) on
// the same perspective scene: a 64³ phantom of Gaussian blobs, composite and maximum intensity.
// Prints the difference of the two windows per channel (8-bit units) and fails only on a large
// one (mean > 10/255): the two mappers place samples and rays differently, so small
// differences are expected, a wrong transform or blend is not.
#include "vtkVoxxRayCastMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkGPUVolumeRayCastMapper.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

namespace
{
constexpr int Size = 128;

vtkNew<vtkImageData> make_phantom()
{
  const int n = 64;
  vtkNew<vtkImageData> img;
  img->SetDimensions(n, n, n);
  img->SetSpacing(1.0, 1.0, 1.5);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
  auto* p = static_cast<unsigned char*>(img->GetScalarPointer());
  const double blobs[5][5] = { { 20, 20, 20, 8, 250 }, { 44, 24, 40, 10, 180 },
    { 30, 44, 30, 6, 220 }, { 48, 48, 14, 7, 140 }, { 32, 32, 50, 12, 100 } };
  for (int z = 0; z < n; ++z)
  {
    for (int y = 0; y < n; ++y)
    {
      for (int x = 0; x < n; ++x)
      {
        double v = 10;
        for (const auto& b : blobs)
        {
          const double d2 = (x - b[0]) * (x - b[0]) + (y - b[1]) * (y - b[1]) +
            (z - b[2]) * (z - b[2]);
          v += b[4] * std::exp(-d2 / (2 * b[3] * b[3]));
        }
        p[(z * n + y) * n + x] = static_cast<unsigned char>(std::min(255.0, v));
      }
    }
  }
  return img;
}

std::vector<unsigned char> render(vtkVolumeMapper* mapper, vtkImageData* img, int blend)
{
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0.0, 0.0, 0.0);
  color->AddRGBPoint(60, 0.1, 0.4, 1.0);
  color->AddRGBPoint(160, 1.0, 0.6, 0.2);
  color->AddRGBPoint(255, 1.0, 1.0, 0.9);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0, 0.0);
  opacity->AddPoint(30, 0.0);
  opacity->AddPoint(255, blend == vtkVolumeMapper::COMPOSITE_BLEND ? 0.3 : 1.0);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(color);
  property->SetScalarOpacity(opacity);
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();
  property->SetScalarOpacityUnitDistance(1.0);

  mapper->SetInputData(img);
  mapper->SetBlendMode(blend);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);

  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(Size, Size);
  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(0, 0, 0);
  window->AddRenderer(renderer);
  renderer->AddVolume(volume);
  renderer->ResetCamera();
  renderer->GetActiveCamera()->Azimuth(30);
  renderer->GetActiveCamera()->Elevation(20);
  renderer->GetActiveCamera()->Zoom(1.3);
  renderer->ResetCameraClippingRange();
  window->Render();

  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->ShouldRerenderOff();
  grab->Update();
  auto* a = vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
  return std::vector<unsigned char>(a->GetPointer(0), a->GetPointer(0) + 3 * Size * Size);
}

void compare_with_gpu(int blend, const char* name)
{
  vtkNew<vtkImageData> img = make_phantom();
  vtkNew<vtkVoxxRayCastMapper> voxx;
  voxx->SetSampleDistance(0.5);
  voxx->AutoAdjustSampleDistancesOff();
  vtkNew<vtkGPUVolumeRayCastMapper> gpu;
  gpu->SetSampleDistance(0.5);
  gpu->AutoAdjustSampleDistancesOff();
  const std::vector<unsigned char> a = render(voxx, img, blend);
  const std::vector<unsigned char> b = render(gpu, img, blend);

  std::array<double, 3> mean{}, max{};
  std::array<double, 3> sumA{}, sumB{};
  for (int i = 0; i < Size * Size; ++i)
  {
    for (int c = 0; c < 3; ++c)
    {
      const double d = std::abs(int(a[3 * i + c]) - int(b[3 * i + c]));
      mean[c] += d;
      max[c] = std::max(max[c], d);
      sumA[c] += a[3 * i + c];
      sumB[c] += b[3 * i + c];
    }
  }
  for (int c = 0; c < 3; ++c)
  {
    mean[c] /= Size * Size;
    sumA[c] /= Size * Size;
    sumB[c] /= Size * Size;
  }
  std::printf("%s vs vtkGPUVolumeRayCastMapper (%dx%d, 8-bit units): mean |diff| R %.2f G %.2f "
              "B %.2f, max |diff| R %.0f G %.0f B %.0f; mean level voxx (%.1f %.1f %.1f) gpu "
              "(%.1f %.1f %.1f); voxx %.4f s\n",
    name, Size, Size, mean[0], mean[1], mean[2], max[0], max[1], max[2], sumA[0], sumA[1], sumA[2],
    sumB[0], sumB[1], sumB[2], voxx->GetLastRenderTimeInSeconds());
  // Both images must show the volume, and agree on average.
  EXPECT_GT(sumA[0] + sumA[1] + sumA[2], 10.0);
  EXPECT_GT(sumB[0] + sumB[1] + sumB[2], 10.0);
  for (int c = 0; c < 3; ++c)
  {
    EXPECT_LE(mean[c], 10.0) << name << " channel " << c;
  }
}

TEST(RayCastMapperVsGPU, Composite)
{
  compare_with_gpu(vtkVolumeMapper::COMPOSITE_BLEND, "Composite");
}

TEST(RayCastMapperVsGPU, MaximumIntensity)
{
  compare_with_gpu(vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND, "MaximumIntensity");
}

} // namespace
