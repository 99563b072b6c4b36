// voxx-stack's rendering step: still images per blend mode and an orbit movie of one volume,
// rendered offscreen with vtkVoxxRayCastMapper.
#ifndef voxx_render_h
#define voxx_render_h

#include <string>
#include <vector>

class vtkImageData;

namespace voxx_app
{
struct RenderOptions
{
  int size = 768;                  // window width and height, pixels
  int frames = 72;                 // orbit frames (a full turn); 0 = no movie
  int fps = 24;                    // movie frame rate
  std::vector<std::string> blends; // "composite", "maximum", "average": one PNG each
  std::string movieBlend;          // blend of the movie frames
  std::string movie = "auto";      // auto (MP4 through ffmpeg if on PATH, else AVI), mp4, avi, none
  std::string outDir;
};

// Renders `image` as asked; prints what it wrote. Returns false (after printing an error) on
// failure; nothing is left under a temporary name.
bool render_outputs(vtkImageData* image, const RenderOptions& options);

// The path of `program` found on PATH, or "" when it is not there.
std::string find_on_path(const std::string& program);
} // namespace voxx_app

#endif
