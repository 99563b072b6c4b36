// voxx-bench-raycast: frame times and image error of vtkVoxxRayCastMapper against VTK's
// vtkFixedPointVolumeRayCastMapper and vtkGPUVolumeRayCastMapper (Mesa's software OpenGL under
// Xvfb here) on the same scene, transfer functions, camera and sample distance (the ray-cast
// benchmark of the issue). One case per process; driven by
// Documentation/benchmarks/raycast/run_raycast_benchmark.py.
//
//   voxx-bench-raycast versions
//       Prints {"vtk": ..., "opengl_renderer": ...} (opens a 16x16 offscreen window).
//
//   voxx-bench-raycast render --scene sparse|ct|dense --mapper voxx|fixedpoint|gpu
//       --blend composite|maximum|average [--size 512] [--sample-distance 1] [--frames 8]
//       [--ct-file matrix.dat --ct-dims 256 256 108 --ct-spacing 0.957 0.957 1.5]
//       [--brute-force] [--save-image out.rgb] [--ref NAME=ref.rgb]... [--frame-limit 60]
//       [--threads 0]
//     Scenes (built in this process, deterministic):
//       sparse  256³ uint8: ~120 Gaussian "nuclei" (radius 3–9 voxels) over a dim noisy
//               background that the transfer function hides (fluorescence-like, ~5% visible).
//       ct      the invesalius-examples head CT, int16 HU, read raw (little endian, x fastest).
//       dense   512³ uint16: smooth structure everywhere visible (low opacity, so composite rays
//               cross most of the volume) plus noise: the worst case for empty-space skipping.
//     The sample distance is given in voxels (× the smallest spacing = world units) and set on
//     every mapper with automatic sample-distance adjustment off and one ray per pixel.
//     Offscreen window of size × size, perspective camera; frame 0 is a warm-up (uploads,
//     tables, grids), then `frames` frames, each after Azimuth(360/frames). Frame time =
//     wall time of vtkRenderWindow::Render() + WaitForCompletion() (glFinish): the whole frame,
//     display of the image included. The image for the error is the warm-up frame (the
//     initial camera), read back with vtkWindowToImageFilter (RGB, 8 bit).
//     --brute-force (voxx only): no early ray termination, no empty-space skipping.
//     --no-early-termination (voxx only): no early ray termination (empty-space skipping, which
//       only passes over blocks of zero opacity, stays on): the converged reference.
//     --ref NAME=FILE: error against a raw RGB image of the same size: mean |difference| per
//       channel in 8-bit units over all pixels, their mean, and the maximum.
//     A frame slower than --frame-limit seconds stops the case: status "timeout".
//     Prints one JSON object on stdout.
#include "vtkVoxxRayCastMapper.h"

#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkGPUVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVersion.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "BenchUtil.h"
#include "RayCastScenes.h"

using namespace voxx_bench;

namespace
{

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0)
{
  return std::chrono::duration<double>(Clock::now() - t0).count();
}




// ---- scenes -----------------------------------------------------------------------------------
vtkSmartPointer<vtkImageData> make_sparse()
{
  const int n = 256;
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(n, n, n);
  img->SetSpacing(1, 1, 1);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
  const std::vector<std::uint8_t> v = sparse_nuclei(n);
  std::copy(v.begin(), v.end(), static_cast<std::uint8_t*>(img->GetScalarPointer()));
  return img;
}

vtkSmartPointer<vtkImageData> make_dense()
{
  const int n = 512;
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(n, n, n);
  img->SetSpacing(1, 1, 1);
  img->AllocateScalars(VTK_UNSIGNED_SHORT, 1);
  const std::vector<std::uint16_t> v = voxx_bench::dense_phantom(n);
  std::copy(v.begin(), v.end(), static_cast<std::uint16_t*>(img->GetScalarPointer()));
  return img;
}

vtkSmartPointer<vtkImageData> load_ct(
  const std::string& file, const int dims[3], const double spacing[3], std::string& error)
{
  const std::size_t count = std::size_t(dims[0]) * dims[1] * dims[2];
  std::ifstream in(file, std::ios::binary);
  if (!in)
  {
    error = "cannot open " + file;
    return nullptr;
  }
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(dims[0], dims[1], dims[2]);
  img->SetSpacing(spacing[0], spacing[1], spacing[2]);
  img->AllocateScalars(VTK_SHORT, 1);
  in.read(static_cast<char*>(img->GetScalarPointer()), std::streamsize(count * 2));
  if (std::size_t(in.gcount()) != count * 2)
  {
    error = "short read of " + file;
    return nullptr;
  }
  return img; // little endian on this machine, x fastest (z, y, x order)
}

// ---- transfer functions (identical for all mappers) ----------------------------------------------
void set_transfer(const std::string& scene, const std::string& blend, vtkVolumeProperty* prop)
{
  vtkNew<vtkColorTransferFunction> color;
  vtkNew<vtkPiecewiseFunction> opacity;
  const bool composite = blend == "composite";
  if (scene == "sparse")
  {
    // fluorescence-like ramp: black -> green -> yellow-white above a background threshold
    color->AddRGBPoint(0, 0.0, 0.0, 0.0);
    color->AddRGBPoint(30, 0.0, 0.15, 0.0);
    color->AddRGBPoint(120, 0.1, 0.8, 0.2);
    color->AddRGBPoint(255, 1.0, 1.0, 0.7);
    opacity->AddPoint(0, 0.0);
    opacity->AddPoint(30, 0.0);
    opacity->AddPoint(255, composite ? 0.4 : 1.0);
  }
  else if (scene == "ct")
  {
    // soft tissue (skin-coloured, faint) and bone (white, denser); air invisible
    color->AddRGBPoint(-1024, 0.0, 0.0, 0.0);
    color->AddRGBPoint(-200, 0.55, 0.25, 0.15);
    color->AddRGBPoint(100, 0.9, 0.6, 0.45);
    color->AddRGBPoint(300, 1.0, 0.95, 0.85);
    color->AddRGBPoint(3033, 1.0, 1.0, 1.0);
    opacity->AddPoint(-1024, 0.0);
    opacity->AddPoint(-300, 0.0);
    opacity->AddPoint(-100, composite ? 0.02 : 0.15);
    opacity->AddPoint(150, composite ? 0.04 : 0.25);
    opacity->AddPoint(300, composite ? 0.3 : 0.8);
    opacity->AddPoint(3033, composite ? 0.6 : 1.0);
  }
  else // dense
  {
    color->AddRGBPoint(0, 0.0, 0.0, 0.2);
    color->AddRGBPoint(20000, 0.1, 0.3, 0.9);
    color->AddRGBPoint(36000, 0.9, 0.5, 0.2);
    color->AddRGBPoint(65535, 1.0, 1.0, 0.9);
    opacity->AddPoint(0, composite ? 0.001 : 0.3);
    opacity->AddPoint(30000, composite ? 0.004 : 0.6);
    opacity->AddPoint(65535, composite ? 0.03 : 1.0);
  }
  prop->SetColor(color);
  prop->SetScalarOpacity(opacity);
  prop->SetInterpolationTypeToLinear();
  prop->ShadeOff();
}

// ---- images ---------------------------------------------------------------------------------
std::vector<unsigned char> grab(vtkRenderWindow* win)
{
  vtkNew<vtkWindowToImageFilter> g;
  g->SetInput(win);
  g->SetInputBufferTypeToRGB();
  g->ReadFrontBufferOff();
  g->ShouldRerenderOff();
  g->Update();
  auto* a = vtkUnsignedCharArray::SafeDownCast(g->GetOutput()->GetPointData()->GetScalars());
  return std::vector<unsigned char>(a->GetPointer(0), a->GetPointer(0) + a->GetNumberOfValues());
}

struct ImageError
{
  std::array<double, 3> mean{};
  double meanAll = 0, max = 0;
  bool ok = false;
  std::string error;
};

ImageError compare(const std::vector<unsigned char>& img, const std::string& refFile)
{
  ImageError e;
  std::ifstream in(refFile, std::ios::binary);
  std::vector<unsigned char> ref(img.size());
  if (!in)
  {
    e.error = "cannot open " + refFile;
    return e;
  }
  in.read(reinterpret_cast<char*>(ref.data()), std::streamsize(ref.size()));
  if (std::size_t(in.gcount()) != ref.size() || in.peek() != EOF)
  {
    e.error = "size mismatch with " + refFile;
    return e;
  }
  const std::size_t px = img.size() / 3;
  for (std::size_t i = 0; i < px; ++i)
    for (int c = 0; c < 3; ++c)
    {
      const double d = std::abs(int(img[3 * i + c]) - int(ref[3 * i + c]));
      e.mean[c] += d;
      e.max = std::max(e.max, d);
    }
  for (int c = 0; c < 3; ++c)
    e.mean[c] /= double(px);
  e.meanAll = (e.mean[0] + e.mean[1] + e.mean[2]) / 3;
  e.ok = true;
  return e;
}

int do_versions()
{
  vtkNew<vtkRenderWindow> win;
  win->SetOffScreenRendering(1);
  win->SetSize(16, 16);
  vtkNew<vtkRenderer> ren;
  win->AddRenderer(ren);
  win->Render();
  std::string gl = "unknown";
  if (auto* ogl = vtkOpenGLRenderWindow::SafeDownCast(win))
  {
    gl = ogl->ReportCapabilities();
  }
  std::string renderer, version;
  std::istringstream ss(gl);
  std::string line;
  while (std::getline(ss, line))
  {
    if (line.rfind("OpenGL renderer string:", 0) == 0)
      renderer = line.substr(24);
    if (line.rfind("OpenGL version string:", 0) == 0)
      version = line.substr(23);
  }
  std::printf("{\"vtk\": \"%s\", \"opengl_renderer\": \"%s\", \"opengl_version\": \"%s\"}\n",
    vtkVersion::GetVTKVersionFull(), json_escape(renderer).c_str(), json_escape(version).c_str());
  return 0;
}

int usage(const char* argv0)
{
  std::fprintf(stderr,
    "usage: %s versions\n"
    "       %s render --scene sparse|ct|dense --mapper voxx|fixedpoint|gpu\n"
    "          --blend composite|maximum|average [--size 512] [--sample-distance 1] [--frames 8]\n"
    "          [--ct-file F --ct-dims X Y Z --ct-spacing SX SY SZ] [--brute-force]\n"
    "          [--no-early-termination] [--block-size N (voxx: skipping grid block, default the mapper's)]\n"
    "          [--save-image F] [--ref NAME=F]... [--frame-limit 60] [--threads 0]\n",
    argv0, argv0);
  return 2;
}

int do_render(int argc, char** argv)
{
  std::string scene = "sparse", mapperName = "voxx", blend = "composite", ctFile, saveImage;
  int size = 512, frames = 8, threads = 0, blockSize = 0;
  double sd = 1.0, frameLimit = 60.0;
  int ctDims[3] = { 256, 256, 108 };
  double ctSpacing[3] = { 0.9570312, 0.9570312, 1.5 };
  bool brute = false, noEt = false;
  std::vector<std::pair<std::string, std::string>> refs;
  for (int i = 2; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc)
      {
        std::fprintf(stderr, "missing value after %s\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scene")
      scene = next();
    else if (a == "--mapper")
      mapperName = next();
    else if (a == "--blend")
      blend = next();
    else if (a == "--size")
      size = std::atoi(next());
    else if (a == "--sample-distance")
      sd = std::atof(next());
    else if (a == "--frames")
      frames = std::atoi(next());
    else if (a == "--threads")
      threads = std::atoi(next());
    else if (a == "--frame-limit")
      frameLimit = std::atof(next());
    else if (a == "--ct-file")
      ctFile = next();
    else if (a == "--ct-dims")
      for (int k = 0; k < 3; ++k)
        ctDims[k] = std::atoi(next());
    else if (a == "--ct-spacing")
      for (int k = 0; k < 3; ++k)
        ctSpacing[k] = std::atof(next());
    else if (a == "--brute-force")
      brute = true;
    else if (a == "--no-early-termination")
      noEt = true;
    else if (a == "--block-size")
      blockSize = std::atoi(next());
    else if (a == "--save-image")
      saveImage = next();
    else if (a == "--ref")
    {
      const std::string r = next();
      const auto eq = r.find('=');
      if (eq == std::string::npos)
        return usage(argv[0]);
      refs.emplace_back(r.substr(0, eq), r.substr(eq + 1));
    }
    else
      return usage(argv[0]);
  }
  if (size <= 0 || frames < 0 || !(sd > 0))
    return usage(argv[0]);

  std::ostringstream js;
  js << "{\"scene\": \"" << scene << "\", \"mapper\": \"" << mapperName << "\", \"blend\": \""
     << blend << "\", \"size\": " << size << ", \"sample_distance_voxels\": " << sd
     << ", \"frames_requested\": " << frames << ", \"brute_force\": " << (brute ? "true" : "false")
     << ", \"no_early_termination\": " << (brute || noEt ? "true" : "false");
  auto finish = [&](const std::string& status, const std::string& detail) {
    js << ", \"status\": \"" << status << "\"";
    if (!detail.empty())
      js << ", \"detail\": \"" << json_escape(detail) << "\"";
    js << ", \"peak_rss_kib\": " << maxrss_kib() << "}";
    std::printf("%s\n", js.str().c_str());
    std::fflush(stdout);
    return 0;
  };

  int vtkBlend = vtkVolumeMapper::COMPOSITE_BLEND;
  if (blend == "maximum")
    vtkBlend = vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND;
  else if (blend == "average")
    vtkBlend = vtkVolumeMapper::AVERAGE_INTENSITY_BLEND;
  else if (blend != "composite")
    return usage(argv[0]);
  // vtkFixedPointVolumeRayCastMapper (VTK 9.2) renders composite, maximum and minimum only.
  if (mapperName == "fixedpoint" && blend == "average")
    return finish("unsupported",
      "vtkFixedPointVolumeRayCastMapper has no AVERAGE_INTENSITY_BLEND in VTK 9.2");

  // scene
  auto t0 = Clock::now();
  vtkSmartPointer<vtkImageData> img;
  std::string err;
  if (scene == "sparse")
    img = make_sparse();
  else if (scene == "dense")
    img = make_dense();
  else if (scene == "ct")
    img = load_ct(ctFile, ctDims, ctSpacing, err);
  else
    return usage(argv[0]);
  if (!img)
    return finish("failed", err);
  const double sceneSeconds = seconds_since(t0);
  double* sp = img->GetSpacing();
  const double minSpacing = std::min({ sp[0], sp[1], sp[2] });
  const double worldSd = sd * minSpacing;
  int* dims = img->GetDimensions();
  js << ", \"dims\": [" << dims[0] << ", " << dims[1] << ", " << dims[2] << "], \"spacing\": ["
     << sp[0] << ", " << sp[1] << ", " << sp[2] << "], \"scalar_type\": \""
     << img->GetScalarTypeAsString() << "\", \"sample_distance_world\": " << worldSd
     << ", \"scene_seconds\": " << sceneSeconds;

  // mapper
  vtkSmartPointer<vtkVolumeMapper> mapper;
  vtkVoxxRayCastMapper* voxx = nullptr;
  if (mapperName == "voxx")
  {
    auto m = vtkSmartPointer<vtkVoxxRayCastMapper>::New();
    m->SetSampleDistance(worldSd);
    m->AutoAdjustSampleDistancesOff();
    m->SetImageSampleDistance(1.0);
    m->SetNumberOfThreads(threads);
    if (brute || noEt)
      m->SetEarlyTerminationOpacity(1.0);
    if (brute)
      m->EmptySpaceSkippingOff();
    if (blockSize > 0)
      m->SetEmptySpaceBlockSize(blockSize);
    voxx = m;
    mapper = m;
  }
  else if (mapperName == "fixedpoint")
  {
    auto m = vtkSmartPointer<vtkFixedPointVolumeRayCastMapper>::New();
    m->SetSampleDistance(float(worldSd));
    m->AutoAdjustSampleDistancesOff();
    m->LockSampleDistanceToInputSpacingOff();
    m->SetImageSampleDistance(1.0f);
    if (threads > 0)
      m->SetNumberOfThreads(threads);
    mapper = m;
  }
  else if (mapperName == "gpu")
  {
    auto m = vtkSmartPointer<vtkGPUVolumeRayCastMapper>::New();
    m->SetSampleDistance(float(worldSd));
    m->AutoAdjustSampleDistancesOff();
    m->LockSampleDistanceToInputSpacingOff();
    m->SetImageSampleDistance(1.0f);
    mapper = m;
  }
  else
    return usage(argv[0]);
  if ((brute || noEt) && !voxx)
    return finish("failed", "--brute-force / --no-early-termination are for the voxx mapper only");
  mapper->SetInputData(img);
  mapper->SetBlendMode(vtkBlend);

  vtkNew<vtkVolumeProperty> prop;
  set_transfer(scene, blend, prop);
  prop->SetScalarOpacityUnitDistance(minSpacing);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(prop);

  vtkNew<vtkRenderWindow> win;
  win->SetOffScreenRendering(1);
  win->SetMultiSamples(0);
  win->SetSize(size, size);
  vtkNew<vtkRenderer> ren;
  ren->SetBackground(0, 0, 0);
  win->AddRenderer(ren);
  ren->AddVolume(volume);
  ren->ResetCamera();
  vtkCamera* cam = ren->GetActiveCamera();
  cam->Elevation(20);
  cam->OrthogonalizeViewUp();
  cam->Zoom(1.4);
  ren->ResetCameraClippingRange();

  auto render_frame = [&]() {
    const auto t = Clock::now();
    win->Render();
    win->WaitForCompletion();
    return seconds_since(t);
  };

  // warm-up frame at the initial camera: its image is the one compared
  const double warm = render_frame();
  std::vector<unsigned char> image = grab(win);
  js << ", \"warmup_ms\": " << warm * 1e3;
  std::uint64_t warmSamples = voxx ? voxx->GetLastSampleCount() : 0;
  if (voxx)
    js << ", \"voxx_block_size\": " << voxx->GetLastEmptySpaceBlockSize()
       << ", \"voxx_warmup_samples\": " << warmSamples
       << ", \"voxx_warmup_skipped\": " << voxx->GetLastSkippedSampleCount()
       << ", \"voxx_warmup_rays\": " << voxx->GetLastRayCount()
       << ", \"voxx_warmup_cast_ms\": " << voxx->GetLastRenderTimeInSeconds() * 1e3;
  {
    double sum = 0;
    for (unsigned char v : image)
      sum += v;
    js << ", \"image_mean_level\": " << sum / double(image.size());
  }
  if (!saveImage.empty())
  {
    std::ofstream out(saveImage, std::ios::binary);
    out.write(reinterpret_cast<const char*>(image.data()), std::streamsize(image.size()));
  }
  js << ", \"errors\": {";
  for (std::size_t r = 0; r < refs.size(); ++r)
  {
    const ImageError e = compare(image, refs[r].second);
    js << (r ? ", " : "") << "\"" << refs[r].first << "\": ";
    if (!e.ok)
      js << "{\"error\": \"" << json_escape(e.error) << "\"}";
    else
      js << "{\"mean\": " << e.meanAll << ", \"mean_rgb\": [" << e.mean[0] << ", " << e.mean[1]
         << ", " << e.mean[2] << "], \"max\": " << e.max << "}";
  }
  js << "}";
  if (warm > frameLimit)
    return finish("timeout", "warm-up frame took longer than --frame-limit");

  std::vector<double> ms;
  std::vector<double> castMs;
  std::vector<std::uint64_t> samples;
  bool timeout = false;
  for (int f = 0; f < frames; ++f)
  {
    cam->Azimuth(360.0 / frames);
    ren->ResetCameraClippingRange();
    const double s = render_frame();
    ms.push_back(s * 1e3);
    if (voxx)
    {
      castMs.push_back(voxx->GetLastRenderTimeInSeconds() * 1e3);
      samples.push_back(voxx->GetLastSampleCount());
    }
    if (s > frameLimit)
    {
      timeout = true;
      break;
    }
  }
  auto list = [&](const char* name, const auto& v) {
    js << ", \"" << name << "\": [";
    for (std::size_t i = 0; i < v.size(); ++i)
      js << (i ? ", " : "") << v[i];
    js << "]";
  };
  auto median = [](std::vector<double> v) {
    if (v.empty())
      return 0.0;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  list("frame_ms", ms);
  js << ", \"median_ms\": " << median(ms);
  if (voxx)
  {
    list("voxx_cast_ms", castMs);
    list("voxx_samples", samples);
    js << ", \"voxx_median_cast_ms\": " << median(castMs);
  }
  return finish(timeout ? "timeout" : "ok", timeout ? "a frame took longer than --frame-limit" : "");
}

} // namespace

int main(int argc, char** argv)
{
  if (argc >= 2 && std::strcmp(argv[1], "versions") == 0)
    return do_versions();
  if (argc >= 2 && std::strcmp(argv[1], "render") == 0)
    return do_render(argc, argv);
  return usage(argv[0]);
}
