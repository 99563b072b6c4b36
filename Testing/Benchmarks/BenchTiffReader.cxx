// voxx-bench-reader: read throughput and peak memory of vtkVoxxTIFFStackReader against
// vtkTIFFReader on the same multipage TIFF stack (the reader benchmark of the issue).
//
//   voxx-bench-reader write <file> <none|lzw|lzw-nopred> [W H Z]
//       Writes a deterministic microscopy-like uint16 stack (default 512 x 512 x 500) with
//       voxx::write_tiff: smooth blobs ("cells") on a slowly varying background, plus
//       signal-dependent noise, so LZW gets a realistic (poor) ratio. Strips use libtiff's
//       default RowsPerStrip. "lzw" uses the horizontal-differencing predictor (2), as most
//       microscopy software writes LZW; "lzw-nopred" uses LZW without a predictor.
//
//   voxx-bench-reader read <voxx|vtk|core|libtiff|libtiff-nomap> <file> [repeats]
//       Reads the whole file `repeats` times (default 1) in this process and prints one JSON
//       object on stdout. voxx = vtkVoxxTIFFStackReader, vtk = vtkTIFFReader (both through
//       Update()); core = voxx::TiffStack::read into a malloc'd buffer (no VTK); libtiff = the
//       lower bound: TIFFReadEncodedStrip of every strip straight into the output buffer
//       (libtiff-nomap: the same with memory-mapping disabled, open mode "rm").
//       The first repeat also checksums the output (FNV-1a of the bytes and the sum of the
//       values), untimed. Peak memory is getrusage(RUSAGE_SELF).ru_maxrss of this process, so run one reader per
//       process to get per-reader numbers (run_reader_benchmark.py does).
#include "TiffStack.h"
#include "vtkVoxxTIFFStackReader.h"

#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkTIFFReader.h>
#include <vtkVersion.h>

#include <tiffio.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "BenchUtil.h"

using namespace voxx_bench;

namespace
{

// ---- memory ---------------------------------------------------------------------------------


// ---- checksum -------------------------------------------------------------------------------
struct Checksum
{
  std::uint64_t fnv = 1469598103934665603ull; // FNV-1a over the bytes, in memory order
  std::uint64_t sum = 0;                      // sum of the uint16 values (order independent)
};

Checksum checksum(const void* data, std::size_t bytes)
{
  Checksum c;
  const auto* b = static_cast<const unsigned char*>(data);
  // FNV-1a over 8-byte words (fast enough: ~1 GB/s) rather than bytes.
  std::size_t i = 0;
  for (; i + 8 <= bytes; i += 8)
  {
    std::uint64_t w;
    std::memcpy(&w, b + i, 8);
    c.fnv = (c.fnv ^ w) * 1099511628211ull;
    c.sum += (w & 0xFFFF) + ((w >> 16) & 0xFFFF) + ((w >> 32) & 0xFFFF) + (w >> 48);
  }
  for (; i < bytes; ++i)
    c.fnv = (c.fnv ^ b[i]) * 1099511628211ull;
  return c;
}

std::string hex(std::uint64_t v)
{
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}


// ---- synthetic stack --------------------------------------------------------------------------
// Deterministic: the same bytes on every machine (integer hash noise, fixed blob list).

std::vector<std::uint16_t> make_stack(int W, int H, int Z)
{
  struct Blob
  {
    double x, y, z, r, a;
  };
  std::vector<Blob> blobs;
  std::uint32_t s = 12345;
  auto urand = [&s]() {
    s = hash32(s + 0x9e3779b9U);
    return double(s) / 4294967296.0;
  };
  const int nblobs = std::max(1, int(std::lround(400.0 * W * H * double(Z) / (512.0 * 512 * 500))));
  for (int i = 0; i < nblobs; ++i)
    blobs.push_back({ urand() * W, urand() * H, urand() * Z, 6 + 14 * urand(), 800 + 2500 * urand() });

  std::vector<std::uint16_t> v(std::size_t(W) * H * Z);
  std::vector<float> signal(std::size_t(W) * H);
  for (int z = 0; z < Z; ++z)
  {
    // Background: slowly varying illumination.
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        signal[std::size_t(y) * W + x] =
          float(200 + 60 * std::sin(x * 0.011 + z * 0.004) * std::cos(y * 0.013 - z * 0.003));
    // Blobs: Gaussian "nuclei" within 3 radii of this slice.
    for (const Blob& b : blobs)
    {
      const double dz = z - b.z;
      if (std::fabs(dz) > 3 * b.r)
        continue;
      const double az = b.a * std::exp(-dz * dz / (2 * b.r * b.r));
      const int x0 = std::max(0, int(b.x - 3 * b.r)), x1 = std::min(W - 1, int(b.x + 3 * b.r));
      const int y0 = std::max(0, int(b.y - 3 * b.r)), y1 = std::min(H - 1, int(b.y + 3 * b.r));
      const double inv = 1.0 / (2 * b.r * b.r);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
        {
          const double dx = x - b.x, dy = y - b.y;
          signal[std::size_t(y) * W + x] += float(az * std::exp(-(dx * dx + dy * dy) * inv));
        }
    }
    // Shot-like noise: amplitude ~ sqrt(signal), from an integer hash (triangular distribution).
    std::uint16_t* out = v.data() + std::size_t(z) * W * H;
    for (std::size_t i = 0; i < signal.size(); ++i)
    {
      const std::uint32_t h = hash32(std::uint32_t(z) * 2654435761U ^ std::uint32_t(i) * 40503U);
      const double u = (double(h & 0xFFFF) + double(h >> 16)) / 65535.0 - 1.0; // [-1, 1]
      const double val = signal[i] + 2.0 * std::sqrt(signal[i]) * u;
      out[i] = std::uint16_t(std::clamp(std::lround(val), 0L, 65535L));
    }
  }
  return v;
}

int do_write(int argc, char** argv)
{
  if (argc < 4)
  {
    std::fprintf(stderr, "usage: %s write <file> <none|lzw|lzw-nopred> [W H Z]\n", argv[0]);
    return 2;
  }
  const std::string file = argv[2], comp = argv[3];
  int W = 512, H = 512, Z = 500;
  if (argc >= 7)
  {
    W = std::atoi(argv[4]);
    H = std::atoi(argv[5]);
    Z = std::atoi(argv[6]);
  }
  voxx::TiffWriteOptions o;
  o.type = voxx::SampleType::UInt16;
  o.width = W;
  o.height = H;
  if (comp == "none")
  {
    o.compression = COMPRESSION_NONE;
  }
  else if (comp == "lzw")
  {
    o.compression = COMPRESSION_LZW;
    o.predictor = PREDICTOR_HORIZONTAL;
  }
  else if (comp == "lzw-nopred")
  {
    o.compression = COMPRESSION_LZW;
    o.predictor = PREDICTOR_NONE;
  }
  else
  {
    std::fprintf(stderr, "unknown compression '%s'\n", comp.c_str());
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<std::uint16_t> data = make_stack(W, H, Z);
  const auto t1 = std::chrono::steady_clock::now();
  std::string error;
  if (!voxx::write_tiff(file, o, Z, data.data(), error))
  {
    std::fprintf(stderr, "write failed: %s\n", error.c_str());
    return 1;
  }
  const auto t2 = std::chrono::steady_clock::now();
  const Checksum c = checksum(data.data(), data.size() * 2);
  std::ifstream f(file, std::ios::binary | std::ios::ate);
  const long long fileBytes = static_cast<long long>(f.tellg());
  std::printf("{\"file\": \"%s\", \"compression\": \"%s\", \"predictor\": %d, \"dims\": [%d, %d, %d], "
              "\"rows_per_strip\": \"libtiff default\", \"raw_bytes\": %zu, \"file_bytes\": %lld, "
              "\"compression_ratio\": %.4f, \"fnv\": \"%s\", \"sum\": %llu, "
              "\"generate_s\": %.3f, \"write_s\": %.3f}\n",
    json_escape(file).c_str(), comp.c_str(), int(o.predictor), W, H, Z, data.size() * 2, fileBytes,
    double(data.size() * 2) / double(fileBytes), hex(c.fnv).c_str(),
    static_cast<unsigned long long>(c.sum), std::chrono::duration<double>(t1 - t0).count(),
    std::chrono::duration<double>(t2 - t1).count());
  return 0;
}

// ---- readers ------------------------------------------------------------------------------------
struct ReadResult
{
  bool ok = false;
  std::string error;
  int dims[3] = { 0, 0, 0 };
  std::size_t bytes = 0;
  Checksum sum;
  long rssAnonKiB = -1, rssFileKiB = -1; // just after the read, output still alive
  double checksumSeconds = 0;            // excluded from the read time
};

void finish(ReadResult& r, const void* data, std::size_t bytes, bool doChecksum)
{
  r.rssAnonKiB = status_kib("RssAnon");
  r.rssFileKiB = status_kib("RssFile");
  r.bytes = bytes;
  if (doChecksum)
  {
    const auto t0 = std::chrono::steady_clock::now();
    r.sum = checksum(data, bytes);
    r.checksumSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  r.ok = true;
}

template <typename Reader>
void finish_vtk(ReadResult& r, Reader* reader, bool doChecksum)
{
  vtkImageData* img = reader->GetOutput();
  vtkDataArray* a = img ? img->GetPointData()->GetScalars() : nullptr;
  if (!a || a->GetNumberOfTuples() == 0)
  {
    r.error = "empty output";
    return;
  }
  img->GetDimensions(r.dims);
  if (a->GetDataType() != VTK_UNSIGNED_SHORT)
  {
    r.error = std::string("output type is ") + a->GetDataTypeAsString() + ", not unsigned short";
    return;
  }
  finish(r, a->GetVoidPointer(0),
    std::size_t(a->GetNumberOfTuples()) * a->GetNumberOfComponents() * a->GetDataTypeSize(), doChecksum);
}

ReadResult read_voxx(const std::string& file, bool doChecksum)
{
  ReadResult r;
  vtkNew<vtkVoxxTIFFStackReader> reader;
  reader->SetFileName(file.c_str());
  reader->Update();
  finish_vtk(r, reader.Get(), doChecksum);
  return r;
}

ReadResult read_vtk(const std::string& file, bool doChecksum)
{
  ReadResult r;
  vtkNew<vtkTIFFReader> reader;
  // A multipage TIFF given by SetFileName is read as a volume (one z slice per page) by
  // ExecuteInformation; no SetFileDimensionality needed (checked: dims and checksum below).
  reader->SetFileName(file.c_str());
  reader->Update();
  finish_vtk(r, reader.Get(), doChecksum);
  return r;
}

ReadResult read_core(const std::string& file, bool doChecksum)
{
  ReadResult r;
  voxx::TiffStack stack;
  if (!stack.open(file))
  {
    r.error = stack.error();
    return r;
  }
  voxx::ReadRequest req;
  const std::uint64_t bytes = stack.output_bytes(req);
  void* out = std::malloc(bytes);
  if (!stack.read(req, out))
  {
    r.error = stack.error();
    std::free(out);
    return r;
  }
  r.dims[0] = stack.info().width;
  r.dims[1] = stack.info().height;
  r.dims[2] = stack.info().depth;
  finish(r, out, bytes, doChecksum);
  std::free(out);
  return r;
}

// The lower bound: every strip decoded by libtiff straight into its place in the output.
ReadResult read_libtiff(const std::string& file, bool doChecksum, bool map)
{
  ReadResult r;
  TIFF* tif = TIFFOpen(file.c_str(), map ? "r" : "rm");
  if (!tif)
  {
    r.error = "TIFFOpen failed";
    return r;
  }
  std::uint32_t W = 0, H = 0;
  TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &W);
  TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &H);
  const tdir_t pages = TIFFNumberOfDirectories(tif);
  const std::size_t pageBytes = std::size_t(W) * H * 2;
  const std::size_t bytes = pageBytes * pages;
  auto* out = static_cast<unsigned char*>(std::malloc(bytes));
  // Pages in file order with TIFFReadDirectory (TIFFSetDirectory(p) walks the IFD chain from
  // the start each time). TIFFNumberOfDirectories above left us at the last page: rewind.
  for (tdir_t p = 0; p < pages; ++p)
  {
    if (!(p == 0 ? TIFFSetDirectory(tif, 0) : TIFFReadDirectory(tif)))
    {
      r.error = "cannot read directory";
      break;
    }
    std::size_t off = 0;
    const std::uint32_t ns = TIFFNumberOfStrips(tif);
    for (std::uint32_t s = 0; s < ns && off < pageBytes; ++s)
    {
      const tmsize_t got = TIFFReadEncodedStrip(tif, s, out + p * pageBytes + off, tmsize_t(pageBytes - off));
      if (got < 0)
      {
        r.error = "TIFFReadEncodedStrip failed";
        break;
      }
      off += std::size_t(got);
    }
    if (!r.error.empty())
      break;
  }
  if (r.error.empty())
  {
    r.dims[0] = int(W);
    r.dims[1] = int(H);
    r.dims[2] = int(pages);
    finish(r, out, bytes, doChecksum);
  }
  TIFFClose(tif);
  std::free(out);
  return r;
}

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int do_read(int argc, char** argv)
{
  if (argc < 4)
  {
    std::fprintf(stderr, "usage: %s read <voxx|vtk|core|libtiff|libtiff-nomap> <file> [repeats]\n", argv[0]);
    return 2;
  }
  const std::string which = argv[2], file = argv[3];
  const int repeats = argc >= 5 ? std::max(1, std::atoi(argv[4])) : 1;
  if (which != "voxx" && which != "vtk" && which != "core" && which != "libtiff" && which != "libtiff-nomap")
  {
    std::fprintf(stderr, "unknown reader '%s'\n", which.c_str());
    return 2;
  }
  TIFFSetWarningHandler(nullptr); // keep stdout/stderr clean of libtiff's unknown-tag chatter

  const long rssBefore = status_kib("VmRSS");
  const long hwmBefore = status_kib("VmHWM");
  const long maxrssBefore = maxrss_kib();

  std::vector<double> seconds;
  ReadResult first;
  for (int i = 0; i < repeats; ++i)
  {
    // The checksum (first repeat only) is taken while the output is alive, so it adds no
    // memory; its time is subtracted. Reader construction, open, decode and destruction count.
    const bool doSum = i == 0;
    const auto t0 = std::chrono::steady_clock::now();
    ReadResult r;
    if (which == "voxx")
      r = read_voxx(file, doSum);
    else if (which == "vtk")
      r = read_vtk(file, doSum);
    else if (which == "core")
      r = read_core(file, doSum);
    else
      r = read_libtiff(file, doSum, which == "libtiff");
    const auto t1 = std::chrono::steady_clock::now();
    if (!r.ok)
    {
      std::printf("{\"reader\": \"%s\", \"file\": \"%s\", \"ok\": false, \"error\": \"%s\"}\n",
        which.c_str(), json_escape(file).c_str(), json_escape(r.error).c_str());
      return 1;
    }
    seconds.push_back(std::chrono::duration<double>(t1 - t0).count() - r.checksumSeconds);
    if (i == 0)
      first = r;
  }
  const long maxrss = maxrss_kib();

  const double tmin = *std::min_element(seconds.begin(), seconds.end());
  const double tmed = median(seconds);
  const double mb = double(first.bytes) / 1e6;
  std::ostringstream all;
  for (std::size_t i = 0; i < seconds.size(); ++i)
    all << (i ? ", " : "") << seconds[i];
  const double peakMinusBase = double(maxrss - rssBefore) * 1024.0;
  std::printf("{\"reader\": \"%s\", \"file\": \"%s\", \"ok\": true, \"dims\": [%d, %d, %d], "
              "\"repeats\": %d, \"seconds\": [%s], \"seconds_min\": %.6f, \"seconds_median\": %.6f, "
              "\"mb_per_s_min_time\": %.2f, \"mb_per_s_median_time\": %.2f, \"output_bytes\": %zu, "
              "\"rss_before_kib\": %ld, \"hwm_before_kib\": %ld, \"maxrss_before_kib\": %ld, "
              "\"peak_rss_kib\": %ld, \"peak_minus_baseline_bytes\": %.0f, "
              "\"peak_minus_baseline_over_output\": %.4f, \"peak_over_output\": %.4f, "
              "\"rss_anon_after_read_kib\": %ld, \"rss_file_after_read_kib\": %ld, "
              "\"fnv\": \"%s\", \"sum\": %llu}\n",
    which.c_str(), json_escape(file).c_str(), first.dims[0], first.dims[1], first.dims[2], repeats,
    all.str().c_str(), tmin, tmed, mb / tmin, mb / tmed, first.bytes, rssBefore, hwmBefore,
    maxrssBefore, maxrss, peakMinusBase, peakMinusBase / double(first.bytes),
    double(maxrss) * 1024.0 / double(first.bytes), first.rssAnonKiB, first.rssFileKiB,
    hex(first.sum.fnv).c_str(), static_cast<unsigned long long>(first.sum.sum));
  return 0;
}

} // namespace

int main(int argc, char** argv)
{
  if (argc >= 2 && std::string(argv[1]) == "write")
    return do_write(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "read")
    return do_read(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "versions")
  {
    std::printf("{\"vtk\": \"%s\", \"libtiff\": \"%s\"}\n", vtkVersion::GetVTKVersionFull(),
      json_escape(TIFFGetVersion()).c_str());
    return 0;
  }
  std::fprintf(stderr,
    "usage:\n  %s write <file> <none|lzw|lzw-nopred> [W H Z]\n"
    "  %s read <voxx|vtk|core|libtiff|libtiff-nomap> <file> [repeats]\n  %s versions\n",
    argv[0], argv[0], argv[0]);
  return 2;
}
