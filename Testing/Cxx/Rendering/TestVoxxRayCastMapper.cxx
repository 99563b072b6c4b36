// vtkVoxxRayCastMapper against brute force: a parallel camera looks down −z at a 32 × 32 × N
// volume with one ray per voxel column, the window is read back and compared with the column
// maximum / mean / front-to-back composite mapped through the same transfer functions. Also
// geometry intermixing (in front, inside, behind) and edge cases that must not crash.
//
// Where the rays are: the display helper draws the ray image as a texture whose first and last
// texel centres sit on the viewport edges, so ray x of W lies at NDC −1 + 2x/(W−1). A parallel
// scale of (H−1)/2 · spacing therefore puts ray (x, y) on voxel column (x, y) exactly, and each
// screen pixel shows the bilinear blend of the two nearest rays, which the expected image below
// reproduces (Expected::Displayed).
#include "vtkVoxxRayCastMapper.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneSource.h"
#include "vtkPointData.h"
#include "vtkCellData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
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
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace
{
constexpr int W = 32;
constexpr int H = 32;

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

struct Rgba
{
  double r = 0, g = 0, b = 0, a = 0;
};

// Random columns with structure: a few bright voxels per column, different in every column.
vtkNew<vtkImageData> make_volume(int nz, double spacing, double spacingZ, unsigned seed)
{
  vtkNew<vtkImageData> img;
  img->SetDimensions(W, H, nz);
  img->SetSpacing(spacing, spacing, spacingZ);
  img->SetOrigin(0, 0, 0);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(0, 255);
  auto* p = static_cast<unsigned char*>(img->GetScalarPointer());
  for (int i = 0; i < W * H * nz; ++i)
  {
    p[i] = static_cast<unsigned char>(u(rng) * u(rng) / 255);
  }
  return img;
}

struct Functions
{
  vtkNew<vtkColorTransferFunction> color;
  vtkNew<vtkPiecewiseFunction> opacity;
  Functions(double maxOpacity)
  {
    // Colour varies with value on every channel differently, so a wrong value shows.
    this->color->AddRGBPoint(0, 0.0, 0.2, 1.0);
    this->color->AddRGBPoint(128, 1.0, 0.5, 0.5);
    this->color->AddRGBPoint(255, 1.0, 1.0, 0.0);
    this->opacity->AddPoint(0, 0.0);
    this->opacity->AddPoint(255, maxOpacity);
  }
  Rgba premultiplied(double v) const
  {
    double c[3];
    this->color->GetColor(v, c);
    const double a = this->opacity->GetValue(v);
    return { c[0] * a, c[1] * a, c[2] * a, a };
  }
};

struct Scene
{
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkVoxxRayCastMapper> mapper;
  vtkNew<vtkVolume> volume;
  vtkNew<vtkVolumeProperty> property;

  Scene(vtkImageData* img, Functions& f, int blend)
  {
    this->window->SetOffScreenRendering(1);
    this->window->SetMultiSamples(0);
    this->window->SetSize(W, H);
    this->window->AddRenderer(this->renderer);
    this->renderer->SetBackground(0, 0, 0);
    this->mapper->SetInputData(img);
    this->mapper->SetBlendMode(blend);
    this->mapper->AutoAdjustSampleDistancesOff();
    this->mapper->SetImageSampleDistance(1.0);
    this->property->SetColor(f.color);
    this->property->SetScalarOpacity(f.opacity);
    this->property->SetInterpolationTypeToLinear();
    this->property->ShadeOff();
    this->volume->SetMapper(this->mapper);
    this->volume->SetProperty(this->property);
    this->renderer->AddVolume(this->volume);
    this->look_down_z(img);
  }

  // Parallel camera above the volume looking down −z; ray (x, y) on voxel column (x, y).
  void look_down_z(vtkImageData* img)
  {
    double b[6];
    img->GetBounds(b);
    const double* s = img->GetSpacing();
    vtkCamera* cam = this->renderer->GetActiveCamera();
    cam->ParallelProjectionOn();
    const double cx = 0.5 * (b[0] + b[1]), cy = 0.5 * (b[2] + b[3]);
    cam->SetFocalPoint(cx, cy, 0.5 * (b[4] + b[5]));
    cam->SetPosition(cx, cy, b[5] + 10.0 * (b[5] - b[4] + 1));
    cam->SetViewUp(0, 1, 0);
    // The edge rays lie on the volume's boundary faces; shrinking the view by 1e-6 keeps
    // rounding from putting them a hair outside (a ray on a face is a degenerate case).
    cam->SetParallelScale(0.5 * (H - 1) * s[1] * (1.0 - 1e-6));
    this->renderer->ResetCameraClippingRange();
  }

  std::vector<unsigned char> render()
  {
    this->window->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(this->window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->ShouldRerenderOff();
    grab->Update();
    auto* a = vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
    std::vector<unsigned char> rgb(a->GetPointer(0), a->GetPointer(0) + 3 * W * H);
    return rgb;
  }
};

// Expected ray image (W × H, premultiplied) → what the window shows over a background.
struct Expected
{
  std::vector<Rgba> ray = std::vector<Rgba>(W * H);
  Rgba& at(int x, int y) { return this->ray[y * W + x]; }

  // The display helper's texture lookup: pixel p reads texel coordinate 0.5 + (p+0.5)(W−1)/W.
  std::vector<double> displayed(const std::function<Rgba(int, int)>& background = nullptr) const
  {
    std::vector<double> out(3 * W * H);
    auto tex = [](int p, int n, int& i0, double& f) {
      const double u = (p + 0.5) * (n - 1) / n; // texel-centre coordinates
      i0 = std::min(static_cast<int>(std::floor(u)), n - 2);
      f = u - i0;
    };
    for (int y = 0; y < H; ++y)
    {
      int j0;
      double fy;
      tex(y, H, j0, fy);
      for (int x = 0; x < W; ++x)
      {
        int i0;
        double fx;
        tex(x, W, i0, fx);
        Rgba s;
        for (int dy = 0; dy < 2; ++dy)
        {
          for (int dx = 0; dx < 2; ++dx)
          {
            const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
            const Rgba& t = this->ray[(j0 + dy) * W + i0 + dx];
            s.r += w * t.r;
            s.g += w * t.g;
            s.b += w * t.b;
            s.a += w * t.a;
          }
        }
        Rgba bg = background ? background(x, y) : Rgba{};
        out[3 * (y * W + x) + 0] = 255.0 * std::min(1.0, s.r + (1 - s.a) * bg.r);
        out[3 * (y * W + x) + 1] = 255.0 * std::min(1.0, s.g + (1 - s.a) * bg.g);
        out[3 * (y * W + x) + 2] = 255.0 * std::min(1.0, s.b + (1 - s.a) * bg.b);
      }
    }
    return out;
  }
};

struct Diff
{
  double mean = 0, max = 0;
  int maxX = 0, maxY = 0;
};

Diff compare(const std::vector<unsigned char>& got, const std::vector<double>& want,
  const std::function<bool(int, int)>& use = nullptr)
{
  Diff d;
  int n = 0;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      if (use && !use(x, y))
      {
        continue;
      }
      for (int c = 0; c < 3; ++c)
      {
        const double e = std::abs(got[3 * (y * W + x) + c] - want[3 * (y * W + x) + c]);
        d.mean += e;
        ++n;
        if (e > d.max)
        {
          d.max = e;
          d.maxX = x;
          d.maxY = y;
        }
      }
    }
  }
  d.mean /= std::max(n, 1);
  return d;
}

// Tolerance in 8-bit units: 1/255 for the image's quantisation, plus the texture filter's
// fixed-point weights and the transfer tables (1024 entries).
constexpr double MaxTolerance = 2.0;
constexpr double MeanTolerance = 0.5;

#define EXPECT_IMAGE_NEAR(d)                                                                      \
  do                                                                                              \
  {                                                                                               \
    EXPECT_LE((d).max, MaxTolerance) << "worst pixel (" << (d).maxX << ", " << (d).maxY << ")";  \
    EXPECT_LE((d).mean, MeanTolerance);                                                           \
  } while (false)

unsigned char voxel(vtkImageData* img, int x, int y, int z)
{
  return *static_cast<unsigned char*>(img->GetScalarPointer(x, y, z));
}

TEST(RayCastMapper, MaximumIntensityMatchesColumnMaximum)
{
  const int nz = 24;
  vtkNew<vtkImageData> img = make_volume(nz, 1.0, 1.0, 1);
  Functions f(0.9);
  Scene scene(img, f, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND);
  scene.mapper->SetSampleDistance(1.0);
  const std::vector<unsigned char> got = scene.render();
  Expected e;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      int m = 0;
      for (int z = 0; z < nz; ++z)
      {
        m = std::max<int>(m, voxel(img, x, y, z));
      }
      e.at(x, y) = f.premultiplied(m);
    }
  }
  const Diff d = compare(got, e.displayed());
  EXPECT_IMAGE_NEAR(d);
  EXPECT_GT(scene.mapper->GetLastSampleCount(), 0u);
  EXPECT_EQ(scene.mapper->GetLastRayCount(), static_cast<vtkTypeUInt64>(W * H));
  std::cout << "MIP: mean " << d.mean << " max " << d.max << " (8-bit units), "
            << scene.mapper->GetLastSampleCount() << " samples, "
            << scene.mapper->GetLastSkippedSampleCount() << " skipped\n";
}

TEST(RayCastMapper, MaximumIntensityWithOffsetExtentAndAnisotropicSpacing)
{
  // Extent not starting at 0 and a z spacing of 2.5: the same columns must come out.
  const int nz = 16;
  vtkNew<vtkImageData> base = make_volume(nz, 0.5, 2.5, 7);
  vtkNew<vtkImageData> img;
  img->DeepCopy(base);
  img->SetExtent(10, 10 + W - 1, -5, -5 + H - 1, 3, 3 + nz - 1);
  img->SetOrigin(-3.0, 4.0, 1.0);
  Functions f(0.9);
  Scene scene(img, f, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND);
  scene.mapper->SetSampleDistance(2.5);
  const std::vector<unsigned char> got = scene.render();
  Expected e;
  const auto* p = static_cast<unsigned char*>(base->GetScalarPointer());
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      int m = 0;
      for (int z = 0; z < nz; ++z)
      {
        m = std::max<int>(m, p[(z * H + y) * W + x]);
      }
      e.at(x, y) = f.premultiplied(m);
    }
  }
  EXPECT_IMAGE_NEAR(compare(got, e.displayed()));
}

TEST(RayCastMapper, AverageMatchesColumnMean)
{
  const int nz = 20;
  vtkNew<vtkImageData> img = make_volume(nz, 1.0, 1.0, 2);
  Functions f(1.0);
  Scene scene(img, f, vtkVolumeMapper::AVERAGE_INTENSITY_BLEND);
  scene.mapper->SetSampleDistance(1.0);
  const std::vector<unsigned char> got = scene.render();
  Expected e;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      double s = 0;
      for (int z = 0; z < nz; ++z)
      {
        s += voxel(img, x, y, z);
      }
      e.at(x, y) = f.premultiplied(s / nz);
    }
  }
  const Diff d = compare(got, e.displayed());
  EXPECT_IMAGE_NEAR(d);
  std::cout << "Mean: mean " << d.mean << " max " << d.max << "\n";
}

// Front-to-back compositing of the voxels of column (x, y) from z = nz−1 down to zStop
// (opacity corrected for sampleDistance / unitDistance, no early termination reached).
Rgba composite_column(vtkImageData* img, Functions& f, int x, int y, int nz, int zStop,
  double stepOverUnit)
{
  Rgba acc;
  for (int z = nz - 1; z >= zStop; --z)
  {
    const double v = voxel(img, x, y, z);
    double c[3];
    f.color->GetColor(v, c);
    const double a = 1.0 - std::pow(1.0 - f.opacity->GetValue(v), stepOverUnit);
    const double w = (1 - acc.a) * a;
    acc.r += w * c[0];
    acc.g += w * c[1];
    acc.b += w * c[2];
    acc.a += w;
  }
  return acc;
}

TEST(RayCastMapper, CompositeMatchesFrontToBack)
{
  const int nz = 12;
  vtkNew<vtkImageData> img = make_volume(nz, 1.0, 1.0, 3);
  Functions f(0.2); // keeps every ray below the early-termination opacity
  Scene scene(img, f, vtkVolumeMapper::COMPOSITE_BLEND);
  scene.mapper->SetSampleDistance(1.0);
  scene.property->SetScalarOpacityUnitDistance(2.0);
  const std::vector<unsigned char> got = scene.render();
  Expected e;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      e.at(x, y) = composite_column(img, f, x, y, nz, 0, 1.0 / 2.0);
    }
  }
  const Diff d = compare(got, e.displayed());
  EXPECT_IMAGE_NEAR(d);
  std::cout << "Composite: mean " << d.mean << " max " << d.max << "\n";
  // Empty-space skipping must not change the image, whatever its block size (automatic: 4 for
  // a volume this small); the size asked for is rounded down to a power of two in [2, 64].
  EXPECT_EQ(scene.mapper->GetLastEmptySpaceBlockSize(), 4);
  for (int asked : { 2, 3, 8, 16, 100 })
  {
    scene.mapper->SetEmptySpaceBlockSize(asked);
    const int expected = asked == 3 ? 2 : (asked == 100 ? 64 : asked);
    EXPECT_EQ(scene.mapper->GetEmptySpaceBlockSize(), expected);
    EXPECT_EQ(scene.render(), got) << "block size " << asked;
    EXPECT_EQ(scene.mapper->GetLastEmptySpaceBlockSize(), expected);
  }
  scene.mapper->SetEmptySpaceBlockSize(0);
  EXPECT_EQ(scene.mapper->GetEmptySpaceBlockSize(), 0);
  scene.mapper->EmptySpaceSkippingOff();
  const std::vector<unsigned char> noSkip = scene.render();
  EXPECT_EQ(noSkip, got);
  EXPECT_EQ(scene.mapper->GetLastEmptySpaceBlockSize(), 0);
}

// An opaque, unlit square at height z covering x in [x0, x1] of the world.
vtkNew<vtkActor> make_square(double x0, double x1, double y0, double y1, double z, double r,
  double g, double b)
{
  vtkNew<vtkPlaneSource> plane;
  plane->SetOrigin(x0, y0, z);
  plane->SetPoint1(x1, y0, z);
  plane->SetPoint2(x0, y1, z);
  vtkNew<vtkPolyDataMapper> m;
  m->SetInputConnection(plane->GetOutputPort());
  vtkNew<vtkActor> actor;
  actor->SetMapper(m);
  actor->GetProperty()->SetColor(r, g, b);
  actor->GetProperty()->SetAmbient(1.0);
  actor->GetProperty()->SetDiffuse(0.0);
  actor->GetProperty()->SetSpecular(0.0);
  actor->GetProperty()->LightingOff();
  return actor;
}

TEST(RayCastMapper, OpaqueGeometryInFrontHidesTheVolume)
{
  const int nz = 16;
  vtkNew<vtkImageData> img = make_volume(nz, 1.0, 1.0, 4);
  Functions f(0.9);
  Scene scene(img, f, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND);
  // Covers the left half of the view (world x < 15.5 − 0.5 ... up to the middle), above the volume.
  vtkNew<vtkActor> square = make_square(-20, 15.0, -20, 50, nz + 2.0, 0.0, 1.0, 0.0);
  scene.renderer->AddActor(square);
  scene.look_down_z(img);
  const std::vector<unsigned char> got = scene.render();
  Expected e;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      int m = 0;
      for (int z = 0; z < nz; ++z)
      {
        m = std::max<int>(m, voxel(img, x, y, z));
      }
      e.at(x, y) = f.premultiplied(m);
    }
  }
  const std::vector<double> want = e.displayed();
  // Left of the square's edge: exactly the square's colour.
  int hidden = 0;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < 14; ++x)
    {
      const unsigned char* p = &got[3 * (y * W + x)];
      hidden += p[0] == 0 && p[1] == 255 && p[2] == 0;
    }
  }
  EXPECT_EQ(hidden, 14 * H) << "the square must hide the volume everywhere in front of it";
  // Right of it (a column of margin for the filter): the volume as without geometry.
  EXPECT_IMAGE_NEAR(compare(got, want, [](int x, int) { return x >= 17; }));
}

TEST(RayCastMapper, GeometryInsideAndBehindTheVolume)
{
  const int nz = 16;
  vtkNew<vtkImageData> img = make_volume(nz, 1.0, 1.0, 5);
  Functions f(0.2);
  Scene scene(img, f, vtkVolumeMapper::COMPOSITE_BLEND);
  scene.mapper->SetSampleDistance(1.0);
  // Left half: a red square inside the volume at z = 7.5 (rays stop there, between voxels 7
  // and 8); right half: a blue square behind the volume. The volume composites over both.
  vtkNew<vtkActor> inside = make_square(-20, 15.5, -20, 50, 7.5, 1.0, 0.0, 0.0);
  vtkNew<vtkActor> behind = make_square(15.5, 50, -20, 50, -3.0, 0.0, 0.0, 1.0);
  scene.renderer->AddActor(inside);
  scene.renderer->AddActor(behind);
  scene.look_down_z(img);
  const std::vector<unsigned char> got = scene.render();
  Expected e;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      e.at(x, y) = composite_column(img, f, x, y, nz, x < 16 ? 8 : 0, 1.0);
    }
  }
  const std::vector<double> want =
    e.displayed([](int x, int) { return x < 16 ? Rgba{ 1, 0, 0, 1 } : Rgba{ 0, 0, 1, 1 }; });
  const Diff d = compare(got, want, [](int x, int) { return x < 15 || x > 16; });
  // One more unit: the window's blending quantises the volume image and the geometry.
  EXPECT_LE(d.max, MaxTolerance + 1.0) << "worst pixel (" << d.maxX << ", " << d.maxY << ")";
  EXPECT_LE(d.mean, MeanTolerance);
  std::cout << "Geometry inside/behind: mean " << d.mean << " max " << d.max << "\n";
}

// Column maximum over z in [z0, z1] for the rays where keep(x, y), black elsewhere.
Expected column_max(vtkImageData* img, Functions& f, int z0, int z1,
  const std::function<bool(int, int)>& keep)
{
  Expected e;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      if (!keep(x, y))
      {
        continue;
      }
      int m = 0;
      for (int z = z0; z <= z1; ++z)
      {
        m = std::max<int>(m, voxel(img, x, y, z));
      }
      e.at(x, y) = f.premultiplied(m);
    }
  }
  return e;
}

TEST(RayCastMapper, CroppingPlanesInDataCoordinates)
{
  const int nz = 16;
  vtkNew<vtkImageData> img = make_volume(nz, 1.0, 1.0, 11);
  img->SetOrigin(2.0, -1.0, 0.5);
  Functions f(0.9);
  Scene scene(img, f, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND);
  scene.look_down_z(img);
  scene.mapper->CroppingOn();
  // Index planes x 7.5..20.5, y 4.5..25.5, z 3.5..12.5 (between rays and between samples).
  scene.mapper->SetCroppingRegionPlanes(2.0 + 7.5, 2.0 + 20.5, -1.0 + 4.5, -1.0 + 25.5, 0.5 + 3.5,
    0.5 + 12.5);
  scene.mapper->SetCroppingRegionFlagsToSubVolume();
  const std::vector<unsigned char> sub = scene.render();
  Expected e = column_max(img, f, 4, 12, [](int x, int y) { return x >= 8 && x <= 20 && y >= 5 && y <= 25; });
  const Diff d = compare(sub, e.displayed());
  EXPECT_IMAGE_NEAR(d);
  // Inverted: everything but the centre region (flags of all 27 regions except 13).
  scene.mapper->SetCroppingRegionFlags(0x7ffffff & ~(1 << 13));
  const std::vector<unsigned char> inv = scene.render();
  Expected ei;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      const bool centre = x >= 8 && x <= 20 && y >= 5 && y <= 25;
      int m = 0;
      for (int z = 0; z < nz; ++z)
      {
        if (!centre || z < 4 || z > 12)
        {
          m = std::max<int>(m, voxel(img, x, y, z));
        }
      }
      ei.at(x, y) = f.premultiplied(m);
    }
  }
  EXPECT_IMAGE_NEAR(compare(inv, ei.displayed()));
}

TEST(RayCastMapper, ClippingPlanesKeepTheSideTheNormalPointsTo)
{
  const int nz = 16;
  vtkNew<vtkImageData> img = make_volume(nz, 1.0, 1.0, 12);
  img->SetOrigin(2.0, 0.0, 0.0);
  Functions f(0.9);
  Scene scene(img, f, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND);
  scene.look_down_z(img);
  vtkNew<vtkPlane> left; // keeps world x <= 18.5, index x <= 16.5
  left->SetOrigin(18.5, 0, 0);
  left->SetNormal(-1, 0, 0);
  vtkNew<vtkPlane> top; // keeps z >= 5.5
  top->SetOrigin(0, 0, 5.5);
  top->SetNormal(0, 0, 1);
  scene.mapper->AddClippingPlane(left);
  scene.mapper->AddClippingPlane(top);
  const std::vector<unsigned char> got = scene.render();
  Expected e = column_max(img, f, 6, nz - 1, [](int x, int) { return x <= 16; });
  EXPECT_IMAGE_NEAR(compare(got, e.displayed()));
}

// ---- Edge cases: render without crashing ---------------------------------------------------------

struct Quiet
{
  vtkNew<ErrorCounter> errors, warnings;
  explicit Quiet(vtkObject* o)
  {
    o->AddObserver(vtkCommand::ErrorEvent, this->errors);
    o->AddObserver(vtkCommand::WarningEvent, this->warnings);
  }
};

TEST(RayCastMapper, SingleVoxelVolume)
{
  vtkNew<vtkImageData> img;
  img->SetDimensions(1, 1, 1);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
  *static_cast<unsigned char*>(img->GetScalarPointer()) = 255;
  Functions f(1.0);
  for (int blend : { vtkVolumeMapper::COMPOSITE_BLEND, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND,
         vtkVolumeMapper::AVERAGE_INTENSITY_BLEND })
  {
    Scene scene(img, f, blend);
    Quiet q(scene.mapper);
    scene.renderer->ResetCamera();
    scene.render();
    EXPECT_EQ(q.errors->Count, 0) << q.errors->Last;
  }
}

TEST(RayCastMapper, EmptyExtentRendersNothing)
{
  vtkNew<vtkImageData> img;
  img->SetExtent(0, -1, 0, -1, 0, -1);
  Functions f(1.0);
  Scene scene(img, f, vtkVolumeMapper::COMPOSITE_BLEND);
  Quiet q(scene.mapper);
  const std::vector<unsigned char> got = scene.render();
  EXPECT_TRUE(std::all_of(got.begin(), got.end(), [](unsigned char c) { return c == 0; }));
  EXPECT_EQ(q.errors->Count, 0) << q.errors->Last;
}

TEST(RayCastMapper, ZeroOpacityIsBlack)
{
  vtkNew<vtkImageData> img = make_volume(8, 1.0, 1.0, 6);
  Functions f(0.0);
  for (int blend : { vtkVolumeMapper::COMPOSITE_BLEND, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND })
  {
    Scene scene(img, f, blend);
    const std::vector<unsigned char> got = scene.render();
    EXPECT_TRUE(std::all_of(got.begin(), got.end(), [](unsigned char c) { return c == 0; }));
  }
}

TEST(RayCastMapper, NaNVoxelsAreIgnoredByMaximum)
{
  const int nz = 8;
  vtkNew<vtkImageData> img;
  img->SetDimensions(W, H, nz);
  img->AllocateScalars(VTK_FLOAT, 1);
  auto* p = static_cast<float*>(img->GetScalarPointer());
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.f, 255.f);
  for (int i = 0; i < W * H * nz; ++i)
  {
    p[i] = (i % 3 == 0) ? std::numeric_limits<float>::quiet_NaN() : u(rng);
  }
  Functions f(1.0);
  Scene scene(img, f, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND);
  scene.property->SetInterpolationTypeToNearest();
  const std::vector<unsigned char> got = scene.render();
  Expected e;
  for (int y = 0; y < H; ++y)
  {
    for (int x = 0; x < W; ++x)
    {
      double m = -1;
      for (int z = 0; z < nz; ++z)
      {
        const float v = p[(z * H + y) * W + x];
        if (!std::isnan(v))
        {
          m = std::max<double>(m, v);
        }
      }
      e.at(x, y) = m < 0 ? Rgba{} : f.premultiplied(m);
    }
  }
  EXPECT_IMAGE_NEAR(compare(got, e.displayed()));
  // Composite and linear interpolation over NaNs: no crash.
  scene.mapper->SetBlendModeToComposite();
  scene.property->SetInterpolationTypeToLinear();
  scene.render();
}

TEST(RayCastMapper, CameraInsideTheVolume)
{
  vtkNew<vtkImageData> img = make_volume(32, 1.0, 1.0, 8);
  Functions f(0.1);
  Scene scene(img, f, vtkVolumeMapper::COMPOSITE_BLEND);
  Quiet q(scene.mapper);
  vtkCamera* cam = scene.renderer->GetActiveCamera();
  cam->ParallelProjectionOff();
  cam->SetPosition(15.5, 15.5, 15.5);
  cam->SetFocalPoint(15.5, 15.5, 0);
  cam->SetClippingRange(0.1, 100);
  const std::vector<unsigned char> got = scene.render();
  EXPECT_TRUE(std::any_of(got.begin(), got.end(), [](unsigned char c) { return c > 0; }))
    << "the half of the volume in front of the camera must show";
  EXPECT_EQ(q.errors->Count, 0) << q.errors->Last;
}

TEST(RayCastMapper, BadSampleDistancesAndCellData)
{
  vtkNew<vtkImageData> img = make_volume(8, 0.5, 0.5, 10);
  Functions f(0.5);
  Scene scene(img, f, vtkVolumeMapper::COMPOSITE_BLEND);
  Quiet q(scene.mapper);
  scene.mapper->SetSampleDistance(0.0);
  scene.render();
  EXPECT_GE(q.warnings->Count, 1);
  scene.mapper->SetSampleDistance(-1.0);
  scene.render();
  scene.mapper->SetSampleDistance(1e30);
  scene.render();
  // A tiny positive distance is raised to 1/64 of the spacing (without that, ~10^12 samples a
  // ray: the render would hang until the test's timeout).
  const int warned = q.warnings->Count;
  scene.mapper->SetSampleDistance(1e-12);
  scene.render();
  EXPECT_GT(q.warnings->Count, warned);
  EXPECT_EQ(q.errors->Count, 0) << q.errors->Last;

  // Cell scalars: an error, nothing drawn.
  vtkNew<vtkImageData> cells;
  cells->SetDimensions(4, 4, 4);
  vtkNew<vtkFloatArray> a;
  a->SetNumberOfTuples(27);
  a->Fill(100.f);
  a->SetName("cells");
  cells->GetCellData()->SetScalars(a);
  scene.mapper->SetInputData(cells);
  scene.mapper->SetScalarModeToUseCellData();
  const std::vector<unsigned char> got = scene.render();
  EXPECT_GE(q.errors->Count, 1);
  EXPECT_TRUE(std::all_of(got.begin(), got.end(), [](unsigned char c) { return c == 0; }));
}

TEST(RayCastMapper, AutoAdjustSampleDistancesFollowsTheDesiredUpdateRate)
{
  vtkNew<vtkImageData> img = make_volume(32, 1.0, 1.0, 13);
  Functions f(0.1);
  Scene scene(img, f, vtkVolumeMapper::COMPOSITE_BLEND);
  scene.window->SetSize(256, 256);
  scene.mapper->AutoAdjustSampleDistancesOn();
  scene.renderer->ResetCamera();
  // Interactive: 0.05 ms per frame cannot be met, so the image gets coarser, up to the maximum.
  scene.window->SetDesiredUpdateRate(20000.0);
  for (int i = 0; i < 4; ++i)
  {
    scene.window->Render();
  }
  EXPECT_GT(scene.mapper->GetLastImageSampleDistance(), 1.0);
  EXPECT_LE(scene.mapper->GetLastImageSampleDistance(), 4.0);
  // Still: full resolution again.
  scene.window->SetDesiredUpdateRate(0.0001);
  scene.window->Render();
  EXPECT_EQ(scene.mapper->GetLastImageSampleDistance(), 1.0);
}

// Backend: CPU renders on the CPU; CUDA renders on the GPU when there is one, else warns once and
// renders the same frame on the CPU; Auto takes CUDA only when a device is present (no warning
// otherwise). Whichever backend draws, the image is the CPU core's (the CUDA test program checks
// the GPU's against it to 1/255; here the 8-bit window may differ by one step more).
TEST(RayCastMapper, BackendSelectionAndCPUFallback)
{
  const int nz = 20;
  vtkNew<vtkImageData> img = make_volume(nz, 1.0, 1.0, 4);
  Functions f(0.8);
  Scene scene(img, f, vtkVolumeMapper::COMPOSITE_BLEND);
  Quiet q(scene.mapper);
  EXPECT_EQ(scene.mapper->GetBackend(), vtkVoxxRayCastMapper::BACKEND_AUTO); // the default
  EXPECT_EQ(scene.mapper->GetLastBackend(), vtkVoxxRayCastMapper::BACKEND_AUTO);
  EXPECT_STREQ(scene.mapper->GetBackendAsString(), "Auto");
  const bool gpu = vtkVoxxRayCastMapper::IsCUDAAvailable();
  std::cout << "CUDA: " << (gpu ? "available, " : "not available, ")
            << vtkVoxxRayCastMapper::GetCUDADeviceDescription() << "\n";
  EXPECT_FALSE(vtkVoxxRayCastMapper::GetCUDADeviceDescription().empty());

  scene.mapper->SetBackendToCPU();
  EXPECT_STREQ(scene.mapper->GetBackendAsString(), "CPU");
  const std::vector<unsigned char> cpu = scene.render();
  EXPECT_EQ(scene.mapper->GetLastBackend(), vtkVoxxRayCastMapper::BACKEND_CPU);
  EXPECT_EQ(q.warnings->Count, 0);

  scene.mapper->SetBackendToCUDA();
  EXPECT_STREQ(scene.mapper->GetBackendAsString(), "CUDA");
  const std::vector<unsigned char> cuda = scene.render();
  int worst = 0;
  for (std::size_t i = 0; i < cpu.size(); ++i)
  {
    worst = std::max(worst, std::abs(int(cpu[i]) - int(cuda[i])));
  }
  if (gpu)
  {
    EXPECT_EQ(scene.mapper->GetLastBackend(), vtkVoxxRayCastMapper::BACKEND_CUDA);
    EXPECT_LE(worst, 2);
    EXPECT_EQ(q.warnings->Count, 0) << q.warnings->Last;
  }
  else
  {
    EXPECT_EQ(scene.mapper->GetLastBackend(), vtkVoxxRayCastMapper::BACKEND_CPU);
    EXPECT_EQ(worst, 0) << "the fallback is the CPU core itself";
    EXPECT_EQ(q.warnings->Count, 1);
    EXPECT_NE(q.warnings->Last.find("rendering on the CPU"), std::string::npos) << q.warnings->Last;
    scene.render(); // the same reason is not repeated every frame
    EXPECT_EQ(q.warnings->Count, 1);
  }

  scene.mapper->SetBackendToAuto();
  const int before = q.warnings->Count;
  scene.render();
  EXPECT_EQ(scene.mapper->GetLastBackend(),
    gpu ? vtkVoxxRayCastMapper::BACKEND_CUDA : vtkVoxxRayCastMapper::BACKEND_CPU);
  EXPECT_EQ(q.warnings->Count, before) << "Auto without a device is the CPU, silently";
  EXPECT_EQ(q.errors->Count, 0) << q.errors->Last;
  EXPECT_EQ(scene.mapper->GetCUDADownsampleFactor(), gpu ? 1 : 0);
}

TEST(RayCastMapper, PrintSelfAndDefaults)
{
  vtkNew<vtkVoxxRayCastMapper> m;
  EXPECT_EQ(m->GetSampleDistance(), 1.0);
  EXPECT_EQ(m->GetImageSampleDistance(), 1.0);
  EXPECT_EQ(m->GetMinimumImageSampleDistance(), 1.0);
  EXPECT_EQ(m->GetMaximumImageSampleDistance(), 4.0);
  EXPECT_TRUE(m->GetAutoAdjustSampleDistances());
  EXPECT_EQ(m->GetEarlyTerminationOpacity(), 0.99);
  EXPECT_TRUE(m->GetEmptySpaceSkipping());
  EXPECT_EQ(m->GetEmptySpaceBlockSize(), 0);
  EXPECT_EQ(m->GetNumberOfThreads(), 0);
  std::ostringstream os;
  m->Print(os);
  for (const char* key : { "SampleDistance", "ImageSampleDistance", "AutoAdjustSampleDistances",
         "EarlyTerminationOpacity", "EmptySpaceSkipping", "EmptySpaceBlockSize", "NumberOfThreads", "Backend: Auto",
         "LastBackend", "CUDAFiltering: Float", "LastSampleCount",
         "LastRenderTimeInSeconds", "DisplayHelper: vtkOpenGLRayCastImageDisplayHelper" })
  {
    EXPECT_NE(os.str().find(key), std::string::npos) << key;
  }
}

} // namespace
