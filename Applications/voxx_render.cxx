// voxx-stack's rendering step (see voxx_render.h).
#include "voxx_render.h"

#include "vtkVoxxChannelTransferFunctions.h"
#include "vtkVoxxRayCastMapper.h"

#include "vtkCamera.h"
#include "vtkErrorCode.h"
#include "vtkFFMPEGWriter.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPNGWriter.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace fs = std::filesystem;

namespace voxx_app
{
namespace
{
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0)
{
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Degrees: the view tilt out of the stack's xy plane and the azimuth of the still images.
constexpr double kElevation = 25.0;
constexpr double kStillAzimuth = 30.0;
constexpr double kLowPercentile = 50.0;
constexpr double kMaxOpacity = 0.3;
constexpr double kDolly = 1.2; // closer than ResetCamera's bounding sphere

bool starts_with_at(const fs::path& p, std::size_t offset, const char* magic)
{
  std::ifstream f(p, std::ios::binary);
  std::string b(offset + std::strlen(magic), '\0');
  if (!f.read(&b[0], static_cast<std::streamsize>(b.size())))
    return false;
  return b.compare(offset, std::string::npos, magic) == 0;
}

struct Scene
{
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkVoxxRayCastMapper> mapper;
  vtkNew<vtkVolumeProperty> property;   // composite: semi-transparent ramps
  vtkNew<vtkVolumeProperty> projection; // maximum and average: ramps up to opacity 1
  vtkNew<vtkVolume> volume;
  vtkNew<vtkWindowToImageFilter> grab;
  double bounds[6];

  void SetBlend(const std::string& blend)
  {
    if (blend == "maximum")
      this->mapper->SetBlendModeToMaximumIntensity();
    else if (blend == "average")
      this->mapper->SetBlendModeToAverageIntensity();
    else
      this->mapper->SetBlendModeToComposite();
    this->volume->SetProperty(blend == "composite" ? this->property : this->projection);
  }

  // Camera at `azimuth` degrees around the screen's vertical axis (the stack's y axis), tilted by
  // kElevation out of the xy plane, framing the whole volume.
  void SetView(double azimuth)
  {
    const double a = azimuth * M_PI / 180.0, e = kElevation * M_PI / 180.0;
    const double c[3] = { 0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]),
      0.5 * (bounds[4] + bounds[5]) };
    const double d[3] = { std::cos(e) * std::sin(a), -std::sin(e), std::cos(e) * std::cos(a) };
    vtkCamera* cam = this->renderer->GetActiveCamera();
    cam->SetFocalPoint(c);
    cam->SetPosition(c[0] + d[0], c[1] + d[1], c[2] + d[2]);
    cam->SetViewUp(0, 1, 0);
    this->renderer->ResetCamera(this->bounds);
    cam->OrthogonalizeViewUp();
    cam->Dolly(kDolly);
    this->renderer->ResetCameraClippingRange(this->bounds);
  }

  // Renders and grabs the frame; returns the wall time of the render.
  double Render()
  {
    const auto t0 = Clock::now();
    this->window->Render();
    const double s = since(t0);
    this->grab->Modified();
    this->grab->Update();
    return s;
  }

  vtkUnsignedCharArray* Pixels()
  {
    return vtkUnsignedCharArray::SafeDownCast(this->grab->GetOutput()->GetPointData()->GetScalars());
  }
};

std::string fmt(double v, int precision = 2)
{
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

bool write_png(Scene& scene, const fs::path& path)
{
  const fs::path tmp = path.string() + ".part";
  vtkNew<vtkPNGWriter> w;
  w->SetInputConnection(scene.grab->GetOutputPort());
  w->SetFileName(tmp.string().c_str());
  w->Write();
  std::error_code ec;
  if (w->GetErrorCode() != vtkErrorCode::NoError || (fs::rename(tmp, path, ec), ec))
  {
    std::cerr << "voxx-stack: cannot write " << path.string() << "\n";
    fs::remove(tmp, ec);
    return false;
  }
  return true;
}

bool write_all(int fd, const unsigned char* p, std::size_t n)
{
  while (n > 0)
  {
    const ssize_t k = ::write(fd, p, n);
    if (k < 0 && errno == EINTR)
      continue;
    if (k <= 0)
      return false;
    p += k;
    n -= std::size_t(k);
  }
  return true;
}

struct MovieResult
{
  bool ok = false;
  double renderSeconds = 0; // sum over frames
  double totalSeconds = 0;
};

// MP4 (H.264) by piping raw RGB frames to the ffmpeg program.
MovieResult movie_mp4(Scene& scene, const RenderOptions& o, const std::string& ffmpeg,
  const fs::path& path)
{
  MovieResult r;
  const auto t0 = Clock::now();
  const fs::path tmp = path.string() + ".part";
  const std::string size = std::to_string(o.size) + "x" + std::to_string(o.size);
  const std::string fps = std::to_string(o.fps);
  // VTK's rows run bottom to top: flip; yuv420p wants even sizes: pad odd ones by a pixel.
  std::vector<std::string> args = { ffmpeg, "-hide_banner", "-loglevel", "error", "-y", "-f",
    "rawvideo", "-pix_fmt", "rgb24", "-s", size, "-framerate", fps, "-i", "-", "-vf",
    "vflip,pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-preset", "medium", "-crf", "18",
    "-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4", tmp.string() };
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(&a[0]);
  argv.push_back(nullptr);

  int fds[2];
  if (::pipe(fds) != 0)
    return r;
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = ::fork();
  if (pid < 0)
  {
    ::close(fds[0]);
    ::close(fds[1]);
    return r;
  }
  if (pid == 0)
  {
    ::dup2(fds[0], 0);
    ::close(fds[0]);
    ::close(fds[1]);
    ::dup2(2, 1); // ffmpeg's chatter goes to stderr
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  ::close(fds[0]);
  auto oldPipe = std::signal(SIGPIPE, SIG_IGN);
  bool written = true;
  for (int i = 0; i < o.frames && written; ++i)
  {
    scene.SetView(kStillAzimuth + 360.0 * i / o.frames);
    r.renderSeconds += scene.Render();
    vtkUnsignedCharArray* px = scene.Pixels();
    written = px && px->GetNumberOfComponents() == 3 &&
      px->GetNumberOfTuples() == vtkIdType(o.size) * o.size &&
      write_all(fds[1], px->GetPointer(0), std::size_t(px->GetNumberOfValues()));
  }
  ::close(fds[1]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR)
  {
  }
  std::signal(SIGPIPE, oldPipe);
  std::error_code ec;
  r.ok = written && WIFEXITED(status) && WEXITSTATUS(status) == 0 && starts_with_at(tmp, 4, "ftyp") &&
    (fs::rename(tmp, path, ec), !ec);
  if (!r.ok)
    fs::remove(tmp, ec);
  r.totalSeconds = since(t0);
  return r;
}

// Motion-JPEG AVI through vtkFFMPEGWriter (VTK's writer always writes AVI).
MovieResult movie_avi(Scene& scene, const RenderOptions& o, const fs::path& path)
{
  MovieResult r;
  const auto t0 = Clock::now();
  const fs::path tmp = path.string() + ".part";
  vtkNew<vtkFFMPEGWriter> w;
  w->SetInputConnection(scene.grab->GetOutputPort());
  w->SetFileName(tmp.string().c_str());
  w->SetRate(o.fps);
  w->SetQuality(2);
  for (int i = 0; i < o.frames; ++i)
  {
    scene.SetView(kStillAzimuth + 360.0 * i / o.frames);
    r.renderSeconds += scene.Render();
    if (i == 0)
      w->Start(); // needs the first frame's size
    w->Write();
    if (w->GetError())
      break;
  }
  w->End();
  std::error_code ec;
  r.ok = !w->GetError() && starts_with_at(tmp, 8, "AVI ") && (fs::rename(tmp, path, ec), !ec);
  if (!r.ok)
    fs::remove(tmp, ec);
  r.totalSeconds = since(t0);
  return r;
}
} // namespace

std::string find_on_path(const std::string& program)
{
  const char* path = std::getenv("PATH");
  std::stringstream in(path ? path : "");
  std::string dir;
  while (std::getline(in, dir, ':'))
  {
    if (dir.empty())
      dir = ".";
    const std::string p = dir + "/" + program;
    struct stat st;
    if (::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0)
      return p;
  }
  return "";
}

bool render_outputs(vtkImageData* image, const RenderOptions& o)
{
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display)
  {
    std::cerr << "voxx-stack: rendering needs an X display and DISPLAY is not set: run it under\n"
                 "  xvfb-run -a -s \"-screen 0 1024x768x24\" voxx-stack ...   (scripts/run.sh does)\n"
                 "or pass --no-render to only read the stack.\n";
    return false;
  }
  Scene scene;
  vtkNew<vtkVoxxChannelTransferFunctions> tf;
  // Opacity starts at the median: in a fluorescence stack most voxels are background, whose
  // noise would otherwise fog the composite image.
  tf->SetLowPercentile(kLowPercentile);
  // Projections (maximum, average) show the ramp's opacity as brightness: up to 1. Composite
  // uses semi-transparent ramps, which let the inner channel show through the outer one.
  tf->SetMaxOpacity(1.0);
  const int filled = tf->Fill(image, scene.projection);
  tf->SetMaxOpacity(kMaxOpacity);
  if (!filled || !tf->Fill(image, scene.property))
  {
    std::cerr << "voxx-stack: cannot build transfer functions for this image\n";
    return false;
  }
  for (vtkVolumeProperty* p : { scene.property.Get(), scene.projection.Get() })
  {
    p->SetInterpolationTypeToLinear();
    p->ShadeOff();
  }
  const double* sp = image->GetSpacing();
  scene.mapper->SetInputData(image);
  scene.mapper->SetSampleDistance(std::min({ sp[0], sp[1], sp[2] }));
  scene.mapper->AutoAdjustSampleDistancesOff();
  scene.mapper->SetImageSampleDistance(1.0);
  scene.volume->SetMapper(scene.mapper);
  scene.volume->SetProperty(scene.property);
  scene.renderer->AddVolume(scene.volume);
  scene.renderer->SetBackground(0, 0, 0);
  scene.window->SetOffScreenRendering(1);
  scene.window->SetMultiSamples(0);
  scene.window->SetSize(o.size, o.size);
  scene.window->AddRenderer(scene.renderer);
  scene.grab->SetInput(scene.window);
  scene.grab->SetInputBufferTypeToRGB();
  scene.grab->ReadFrontBufferOff();
  scene.grab->ShouldRerenderOff(); // Render() has just drawn the frame: grab it, do not draw it again
  scene.volume->GetBounds(scene.bounds);

  std::cout << "Rendering  " << o.size << " x " << o.size << " with vtkVoxxRayCastMapper ("
            << tf->GetNumberOfChannels() << " channel(s), sample distance "
            << scene.mapper->GetSampleDistance() << ")\n";
  for (int c = 0; c < tf->GetNumberOfChannels(); ++c)
  {
    double range[2], rgb[3];
    tf->GetChannelComputedRange(c, range);
    tf->GetChannelColor(c, tf->GetNumberOfChannels(), rgb);
    std::cout << "  channel " << c << ": contrast " << range[0] << " to " << range[1] << ", colour ("
              << fmt(rgb[0]) << ", " << fmt(rgb[1]) << ", " << fmt(rgb[2]) << ")\n";
  }

  for (const std::string& blend : o.blends)
  {
    scene.SetBlend(blend);
    scene.SetView(kStillAzimuth);
    const double s = scene.Render();
    const fs::path png = fs::path(o.outDir) / ("render_" + blend + ".png");
    if (!write_png(scene, png))
      return false;
    std::cout << "Image      " << png.string() << " (" << blend << "): " << fmt(s, 3)
              << " s per frame (ray casting " << fmt(scene.mapper->GetLastRenderTimeInSeconds(), 3)
              << " s)\n";
  }

  if (o.frames <= 0 || o.movie == "none")
    return true;
  scene.SetBlend(o.movieBlend);
  std::string ffmpeg;
  if (o.movie == "auto" || o.movie == "mp4")
    ffmpeg = find_on_path("ffmpeg");
  if (o.movie == "mp4" && ffmpeg.empty())
  {
    std::cerr << "voxx-stack: --movie mp4 needs the ffmpeg program on PATH (Debian: apt-get install "
                 "ffmpeg)\n";
    return false;
  }
  MovieResult r;
  fs::path movie;
  std::string how;
  if (!ffmpeg.empty())
  {
    movie = fs::path(o.outDir) / "orbit.mp4";
    how = "MP4, H.264 through " + ffmpeg;
    r = movie_mp4(scene, o, ffmpeg, movie);
    if (!r.ok)
    {
      std::cerr << "voxx-stack: " << ffmpeg << " could not write " << movie.string()
                << (o.movie == "auto" ? "; writing an AVI instead" : "") << "\n";
      if (o.movie != "auto")
        return false;
    }
  }
  if (!r.ok)
  {
    movie = fs::path(o.outDir) / "orbit.avi";
    how = "AVI, Motion-JPEG through vtkFFMPEGWriter";
    r = movie_avi(scene, o, movie);
    if (!r.ok)
    {
      std::cerr << "voxx-stack: cannot write " << movie.string() << "\n";
      return false;
    }
  }
  // One movie per folder: a previous run's movie in the other container would be stale.
  const fs::path other = fs::path(o.outDir) / (movie.extension() == ".mp4" ? "orbit.avi" : "orbit.mp4");
  std::error_code ec;
  if (fs::remove(other, ec))
    std::cout << "Removed    " << other.string() << " (an earlier run's movie)\n";
  std::cout << "Movie      " << movie.string() << " (" << how << "): " << o.frames << " frames, "
            << 360.0 / o.frames << " degrees apart, " << o.movieBlend << ", " << o.fps << " fps; "
            << fmt(r.renderSeconds / o.frames, 3) << " s per frame, " << fmt(r.totalSeconds, 1)
            << " s in all\n";
  return true;
}
} // namespace voxx_app
