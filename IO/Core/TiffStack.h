// TiffStack: VTK-free reader of microscopy TIFF stacks on libtiff.
//
// A stack is an ordered list of pages (IFDs) taken from one multipage TIFF or from a series of
// TIFF files. Pages are mapped to (channel, z, t) from ImageJ hyperstack or OME-XML metadata,
// else every page is one z slice of one channel. Samples per pixel (RGB, multi-sample) become
// channels too. Reading is streamed: only the pages, strips and tiles that intersect the
// requested extent are decoded, and only enabled channels are touched.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace voxx
{

enum class SampleType
{
  UInt8,
  Int8,
  UInt16,
  Int16,
  UInt32,
  Int32,
  Float32,
  Float64
};
std::size_t sample_size(SampleType t);
const char* sample_type_name(SampleType t);

// Why a call failed. The reader maps these onto vtkErrorCode values.
enum class StackError
{
  None,
  FileNotFound,      // a named file or folder does not exist
  CannotOpen,        // exists but cannot be opened / folder without TIFF files
  NotTiff,           // not a TIFF (bad magic, unreadable header)
  Unsupported,       // a valid TIFF layout we do not decode (e.g. 12-bit packed)
  Inconsistent,      // pages differ in size / type / samples, or metadata disagrees with pages
  Corrupt,           // truncated file or undecodable compressed data
  TooLarge,          // output would exceed the memory limit
  BadRequest,        // invalid extent, channel, time step or resample factor
  Aborted            // the progress callback asked to stop
};

enum class ResampleMode
{
  Mean,   // block mean, rounded to nearest for integer types
  Nearest // first voxel of each block
};

// How a physical length was obtained.
enum class SpacingSource
{
  Default,    // nothing in the file: 1 pixel
  Resolution, // X/YResolution with ResolutionUnit inch or centimetre
  ImageJ,     // ImageJ ImageDescription (spacing=, unit=, X/YResolution)
  OME         // OME-XML PhysicalSizeX/Y/Z
};
const char* spacing_source_name(SpacingSource s);

// Everything known about a stack without reading any pixel.
struct StackInfo
{
  int width = 0;  // pixels per row in the file
  int height = 0; // rows per page in the file
  int depth = 0;  // z slices per time step
  int channels = 0; // total channels = channel pages × samples per pixel (palette: 3)
  int timeSteps = 1;
  SampleType type = SampleType::UInt8;
  int bitsPerSample = 8; // as stored (1 for bilevel; 12-bit data in 16-bit containers says 16)
  bool palette = false;  // palette pages are expanded to RGB
  double spacing[3] = { 1.0, 1.0, 1.0 }; // micrometres (see `unit`) unless the file has no unit
  std::string unit = "pixel";           // "um" when a physical size was found, else "pixel"
  SpacingSource spacingSource = SpacingSource::Default;
  double timeInterval = 0.0;            // seconds between frames when known, else 0
  std::string layout;                   // human-readable: "ImageJ hyperstack", "OME-TIFF", ...
  std::string compression;              // of the first page
  std::vector<std::string> files;       // the files the stack reads, in order
  std::size_t pageCount = 0;            // pages in all files
};

struct ReadRequest
{
  // Output extent in output (resampled) index space, inclusive: x0,x1,y0,y1,z0,z1.
  // An empty vector means the whole output.
  std::vector<int> extent;
  int timeStep = 0;
  std::vector<bool> channelEnabled; // by channel index; missing entries count as enabled
  int resample[3] = { 1, 1, 1 };
  ResampleMode mode = ResampleMode::Mean;
  // Off (default): file row r is y = r, as vtkTIFFReader and numpy/tifffile order it.
  // On: rows are flipped so that the first row of a page is the top of the image (largest y),
  // which shows stacks upright, as ImageJ does, under VTK's default camera.
  bool flipY = false;
  // Progress in [0,1]; return false to abort.
  std::function<bool(double)> progress;
};

// libtiff messages and our own, with the file and page they came from.
struct StackMessage
{
  bool isError;
  std::string text;
};

class TiffStack
{
public:
  TiffStack();
  ~TiffStack();
  TiffStack(const TiffStack&) = delete;
  TiffStack& operator=(const TiffStack&) = delete;

  // Opens a multipage TIFF or a folder of TIFF files (sorted naturally: z2 before z10).
  bool open(const std::string& path);
  // Opens an explicit ordered list of files (used as given, not re-sorted).
  bool open(const std::vector<std::string>& files);

  const StackInfo& info() const { return this->Info; }

  // Output dimensions for given resample factors (ceil(n / f): a partial last block is kept).
  static void output_dimensions(const StackInfo& info, const int resample[3], int dims[3]);

  // Number of channels the output holds for `enabled` (missing entries = enabled).
  int enabled_channel_count(const std::vector<bool>& enabled) const;

  // Bytes one read of `request` produces.
  std::uint64_t output_bytes(const ReadRequest& request) const;

  // Reads into `out` (sized output_bytes(request)): x fastest, then y, then z, enabled
  // channels interleaved per voxel, in the file's sample type.
  bool read(const ReadRequest& request, void* out);

  // Largest output a read may produce (bytes). Default: 75% of physical memory.
  void set_memory_limit(std::uint64_t bytes) { this->MemoryLimit = bytes; }
  std::uint64_t memory_limit() const { return this->MemoryLimit; }

  StackError error_code() const { return this->ErrorCode; }
  const std::string& error() const { return this->ErrorText; }

  // Called for every warning (libtiff's included) as it happens; errors also go to error().
  void set_message_handler(std::function<void(const StackMessage&)> handler)
  {
    this->MessageHandler = std::move(handler);
  }

  // Natural ordering of names: digit runs compare by value ("z2" < "z10").
  static bool natural_less(const std::string& a, const std::string& b);

  static std::uint64_t default_memory_limit();

  struct Impl;

private:
  bool fail(StackError code, const std::string& text);
  bool open_files(const std::vector<std::string>& files);
  bool expand_contiguous_imagej(std::size_t images, const std::string& where);

  Impl* P;
  StackInfo Info;
  StackError ErrorCode = StackError::None;
  std::string ErrorText;
  std::uint64_t MemoryLimit;
  std::function<void(const StackMessage&)> MessageHandler;
};

// Writes test fixtures and sample stacks with libtiff. Not a general-purpose writer: it writes
// exactly the layout asked for, so readers can be checked against every layout.
struct TiffWriteOptions
{
  SampleType type = SampleType::UInt16;
  int width = 0, height = 0;
  int samplesPerPixel = 1;
  bool planarSeparate = false;
  std::uint16_t compression = 1; // libtiff COMPRESSION_* value
  std::uint16_t predictor = 1;   // 1 none, 2 horizontal, 3 floating point
  int rowsPerStrip = 0;          // 0 = libtiff default
  int tileWidth = 0, tileHeight = 0; // both > 0 = tiled
  bool bigTiff = false;
  int bitsPerSample = 0;         // 0 = from type; 1 = bilevel (data given as 0/1 uint8)
  std::uint16_t photometric = 0xFFFF; // default: MINISBLACK (RGB when 3 samples)
  std::string description;       // ImageDescription of the first page (ImageJ / OME-XML)
  double xResolution = 0, yResolution = 0; // pixels per unit; 0 = not written
  std::uint16_t resolutionUnit = 1;        // 1 none, 2 inch, 3 cm
  std::vector<std::uint16_t> colormap;     // 3 * 2^bits entries for palette images
};

// `pages` pages, each width*height*samplesPerPixel samples, contiguous per pixel (planar
// separation is done by the writer). Returns false with `error` set on failure.
bool write_tiff(const std::string& path, const TiffWriteOptions& options, int pages,
  const void* data, std::string& error);

} // namespace voxx
