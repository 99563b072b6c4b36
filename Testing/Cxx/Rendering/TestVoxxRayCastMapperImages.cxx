// Regression images of vtkVoxxRayCastMapper (baselines in Testing/Data/Baseline/<Test>.png).
// Usage: TestVoxxRayCastMapperImages <case> -V <baseline.png> -T <temp dir>
// Cases: Composite, MaximumIntensity, Average, TwoChannels, Cropping, AnisotropicSpacing.
#include "vtkVoxxRayCastMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRegressionTestImage.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <string>

namespace
{
// Two channels of Gaussian blobs ("nuclei" and "membrane-like" shells), 64 × 64 × 48, uint16.
vtkNew<vtkImageData> make_phantom(int components, double sx, double sy, double sz)
{
  const int nx = 64, ny = 64, nz = 48;
  vtkNew<vtkImageData> img;
  img->SetDimensions(nx, ny, nz);
  img->SetSpacing(sx, sy, sz);
  img->AllocateScalars(VTK_UNSIGNED_SHORT, components);
  auto* p = static_cast<unsigned short*>(img->GetScalarPointer());
  const double blobs[6][4] = { { 18, 20, 14, 7 }, { 44, 22, 30, 9 }, { 30, 44, 24, 6 },
    { 50, 48, 12, 5 }, { 14, 48, 36, 8 }, { 34, 30, 40, 5 } };
  for (int z = 0; z < nz; ++z)
  {
    for (int y = 0; y < ny; ++y)
    {
      for (int x = 0; x < nx; ++x)
      {
        double a = 200, b = 200;
        for (const auto& bl : blobs)
        {
          const double r = std::sqrt((x - bl[0]) * (x - bl[0]) + (y - bl[1]) * (y - bl[1]) +
            (z - bl[2]) * (z - bl[2]));
          a += 3000 * std::exp(-r * r / (2 * bl[3] * bl[3] * 0.3));
          b += 2500 * std::exp(-(r - bl[3]) * (r - bl[3]) / 2.0);
        }
        unsigned short* v = p + ((static_cast<std::size_t>(z) * ny + y) * nx + x) * components;
        v[0] = static_cast<unsigned short>(std::min(65535.0, a));
        if (components > 1)
        {
          v[1] = static_cast<unsigned short>(std::min(65535.0, b));
        }
      }
    }
  }
  return img;
}

void set_channel(vtkVolumeProperty* property, int c, double r, double g, double b, double maxOpacity)
{
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, r, g, b);
  color->AddRGBPoint(3500, r, g, b);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(300, 0.0);
  opacity->AddPoint(3000, maxOpacity);
  property->SetColor(c, color);
  property->SetScalarOpacity(c, opacity);
}
} // namespace

int main(int argc, char* argv[])
{
  if (argc < 2)
  {
    std::cerr << "usage: " << argv[0] << " <case> -V <baseline> -T <dir>\n";
    return 2;
  }
  const std::string name = argv[1];
  const bool twoChannels = name == "TwoChannels";
  const bool anisotropic = name == "AnisotropicSpacing";
  vtkNew<vtkImageData> img =
    make_phantom(twoChannels ? 2 : 1, 1.0, anisotropic ? 0.6 : 1.0, anisotropic ? 2.0 : 1.0);

  vtkNew<vtkVoxxRayCastMapper> mapper;
  mapper->SetInputData(img);
  mapper->AutoAdjustSampleDistancesOff();
  mapper->SetSampleDistance(0.5);
  vtkNew<vtkVolumeProperty> property;
  property->SetInterpolationTypeToLinear();
  property->ShadeOff();
  if (twoChannels)
  {
    property->IndependentComponentsOn();
    set_channel(property, 0, 0.1, 0.4, 1.0, 0.25); // DAPI-like blue
    set_channel(property, 1, 1.0, 0.8, 0.1, 0.25); // yellow
  }
  else
  {
    vtkNew<vtkColorTransferFunction> color;
    color->AddRGBPoint(0, 0.0, 0.0, 0.0);
    color->AddRGBPoint(800, 0.2, 0.3, 1.0);
    color->AddRGBPoint(2000, 1.0, 0.5, 0.1);
    color->AddRGBPoint(3200, 1.0, 1.0, 0.8);
    vtkNew<vtkPiecewiseFunction> opacity;
    if (name == "Average")
    {
      // Ray means are low (mostly background): a ramp over 200–700 shows them.
      color->RemoveAllPoints();
      color->AddRGBPoint(200, 0.0, 0.0, 0.0);
      color->AddRGBPoint(400, 0.2, 0.5, 1.0);
      color->AddRGBPoint(700, 1.0, 0.9, 0.5);
      opacity->AddPoint(200, 0.0);
      opacity->AddPoint(700, 1.0);
    }
    else
    {
      opacity->AddPoint(300, 0.0);
      opacity->AddPoint(3200, name == "MaximumIntensity" ? 1.0 : 0.3);
    }
    property->SetColor(color);
    property->SetScalarOpacity(opacity);
  }
  if (name == "MaximumIntensity")
  {
    mapper->SetBlendModeToMaximumIntensity();
  }
  else if (name == "Average")
  {
    mapper->SetBlendModeToAverageIntensity();
  }
  else if (name == "Cropping")
  {
    double b[6];
    img->GetBounds(b);
    mapper->CroppingOn();
    // A sub-volume whose faces cut through several blobs (straight cut edges).
    mapper->SetCroppingRegionPlanes(b[0] + 16, b[1] - 12, b[2] + 18, b[3] - 14, b[4] + 10,
      b[5] - 10);
    mapper->SetCroppingRegionFlagsToSubVolume();
  }
  else if (name != "Composite" && !twoChannels && !anisotropic)
  {
    std::cerr << "unknown case " << name << "\n";
    return 2;
  }

  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);
  vtkNew<vtkRenderWindow> window;
  window->SetMultiSamples(0);
  window->SetSize(200, 200);
  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(0.1, 0.1, 0.15);
  window->AddRenderer(renderer);
  renderer->AddVolume(volume);
  renderer->ResetCamera();
  renderer->GetActiveCamera()->Azimuth(35);
  renderer->GetActiveCamera()->Elevation(25);
  renderer->GetActiveCamera()->Zoom(1.4);
  renderer->ResetCameraClippingRange();
  window->Render();

  const int result = vtkRegressionTestImageThreshold(window, 0.05);
  std::cout << name << ": " << mapper->GetLastSampleCount() << " samples, "
            << mapper->GetLastSkippedSampleCount() << " skipped, "
            << mapper->GetLastRenderTimeInSeconds() << " s\n";
  return result == vtkTesting::PASSED ? 0 : 1;
}
