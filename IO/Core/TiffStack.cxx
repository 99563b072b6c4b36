#include "TiffStack.h"

#include "StackMetadata.h"

#include <tiffio.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <system_error>
#include <type_traits>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace voxx
{
namespace fs = std::filesystem;

std::size_t sample_size(SampleType t)
{
  switch (t)
  {
    case SampleType::UInt8:
    case SampleType::Int8:
      return 1;
    case SampleType::UInt16:
    case SampleType::Int16:
      return 2;
    case SampleType::UInt32:
    case SampleType::Int32:
    case SampleType::Float32:
      return 4;
    case SampleType::Float64:
      return 8;
  }
  return 1;
}

const char* sample_type_name(SampleType t)
{
  switch (t)
  {
    case SampleType::UInt8:
      return "uint8";
    case SampleType::Int8:
      return "int8";
    case SampleType::UInt16:
      return "uint16";
    case SampleType::Int16:
      return "int16";
    case SampleType::UInt32:
      return "uint32";
    case SampleType::Int32:
      return "int32";
    case SampleType::Float32:
      return "float32";
    case SampleType::Float64:
      return "float64";
  }
  return "?";
}

const char* spacing_source_name(SpacingSource s)
{
  switch (s)
  {
    case SpacingSource::Default:
      return "default";
    case SpacingSource::Resolution:
      return "resolution";
    case SpacingSource::ImageJ:
      return "ImageJ";
    case SpacingSource::OME:
      return "OME";
  }
  return "?";
}

namespace
{
const char* compression_name(uint16_t c)
{
  switch (c)
  {
    case COMPRESSION_NONE:
      return "none";
    case COMPRESSION_LZW:
      return "LZW";
    case COMPRESSION_ADOBE_DEFLATE:
    case COMPRESSION_DEFLATE:
      return "Deflate";
    case COMPRESSION_PACKBITS:
      return "PackBits";
    case COMPRESSION_JPEG:
      return "JPEG";
    case COMPRESSION_OJPEG:
      return "old JPEG";
    case COMPRESSION_LZMA:
      return "LZMA";
    case COMPRESSION_ZSTD:
      return "ZSTD";
    case COMPRESSION_WEBP:
      return "WebP";
    case COMPRESSION_CCITTRLE:
    case COMPRESSION_CCITTFAX3:
    case COMPRESSION_CCITTFAX4:
      return "CCITT";
    case COMPRESSION_JBIG:
      return "JBIG";
    case COMPRESSION_LERC:
      return "LERC";
    default:
      return "other";
  }
}

bool has_tiff_extension(const fs::path& p)
{
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".tif" || ext == ".tiff" || ext == ".btf" || ext == ".tf8";
}

// What one page (IFD) looks like; every page of a stack must agree with the first.
struct PageFormat
{
  uint32_t width = 0, height = 0;
  uint16_t spp = 1, bps = 1, format = SAMPLEFORMAT_UINT, photometric = PHOTOMETRIC_MINISBLACK;
  uint16_t planar = PLANARCONFIG_CONTIG, compression = COMPRESSION_NONE;
  bool tiled = false;
  uint32_t tileWidth = 0, tileHeight = 0, rowsPerStrip = 0;

  bool same_layout(const PageFormat& o) const
  {
    return width == o.width && height == o.height && spp == o.spp && bps == o.bps &&
      format == o.format && photometric == o.photometric;
  }
  std::string describe() const
  {
    std::ostringstream s;
    s << width << "x" << height << ", " << spp << " sample(s) of " << bps << " bit "
      << (format == SAMPLEFORMAT_IEEEFP ? "float" : format == SAMPLEFORMAT_INT ? "int" : "uint")
      << ", photometric " << photometric;
    return s.str();
  }
};

struct PageRef
{
  int file;
  uint64_t dirOffset;
  int pageInFile;
  // Non-zero for the images of an ImageJ contiguous file that have no directory of their own:
  // where their uncompressed data starts (they share the format of the directory at dirOffset).
  uint64_t rawOffset = 0;
};

struct IfdEntry
{
  uint64_t offset;
  bool reduced; // NewSubfileType says reduced-resolution (thumbnail, pyramid level)
};

// Walks the directory chain of the TIFF open on `fd` reading only each directory's entry count,
// its NewSubfileType entry and the next-directory offset. Detects loops, offsets outside the
// file and absurd entry counts.
bool walk_ifds(int fd, std::vector<IfdEntry>& out, std::string& error)
{
  struct stat st;
  if (::fstat(fd, &st) != 0)
  {
    error = "cannot stat file";
    return false;
  }
  const uint64_t size = uint64_t(st.st_size);
  auto pread_all = [fd](void* buf, std::size_t n, uint64_t off) {
    std::size_t done = 0;
    while (done < n)
    {
      const ssize_t r = ::pread(fd, static_cast<char*>(buf) + done, n - done, off_t(off + done));
      if (r < 0 && errno == EINTR)
        continue;
      if (r <= 0)
        return false;
      done += std::size_t(r);
    }
    return true;
  };
  unsigned char h[16];
  if (size < 8 || !pread_all(h, size >= 16 ? 16 : 8, 0))
  {
    error = "file too short for a TIFF header";
    return false;
  }
  const bool be = h[0] == 'M';
  auto u16 = [be](const unsigned char* b) { return be ? uint16_t(b[0] << 8 | b[1]) : uint16_t(b[1] << 8 | b[0]); };
  auto u32 = [be](const unsigned char* b) {
    return be ? uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 | uint32_t(b[2]) << 8 | b[3]
              : uint32_t(b[3]) << 24 | uint32_t(b[2]) << 16 | uint32_t(b[1]) << 8 | b[0];
  };
  auto u64 = [&](const unsigned char* b) {
    return be ? uint64_t(u32(b)) << 32 | u32(b + 4) : uint64_t(u32(b + 4)) << 32 | u32(b);
  };
  const bool big = u16(h + 2) == 43;
  uint64_t next = big ? (size >= 16 ? u64(h + 8) : 0) : u32(h + 4);
  const std::size_t countBytes = big ? 8 : 2, entryBytes = big ? 20 : 12, nextBytes = big ? 8 : 4;
  std::set<uint64_t> seen;
  std::vector<unsigned char> entries;
  while (next != 0)
  {
    if (next > size || size - next < countBytes)
    {
      error = "directory offset " + std::to_string(next) + " beyond the end of the file (" + std::to_string(size) + " bytes): truncated file?";
      return false;
    }
    if (!seen.insert(next).second)
    {
      error = "directory chain loops back to offset " + std::to_string(next);
      return false;
    }
    unsigned char cb[8];
    if (!pread_all(cb, countBytes, next))
    {
      error = "cannot read directory at offset " + std::to_string(next);
      return false;
    }
    const uint64_t count = big ? u64(cb) : u16(cb);
    const uint64_t bytes = count * entryBytes + nextBytes;
    if (count == 0 || count > 65535 || next + countBytes + bytes > size)
    {
      error = "directory at offset " + std::to_string(next) + " with " + std::to_string(count) + " entries does not fit in the file: truncated or corrupt";
      return false;
    }
    entries.resize(std::size_t(bytes));
    if (!pread_all(entries.data(), entries.size(), next + countBytes))
    {
      error = "cannot read directory at offset " + std::to_string(next);
      return false;
    }
    bool reduced = false;
    for (uint64_t e = 0; e < count; ++e)
    {
      const unsigned char* en = entries.data() + e * entryBytes;
      if (u16(en) == 254) // NewSubfileType
      {
        const uint16_t type = u16(en + 2);
        const unsigned char* value = en + (big ? 12 : 8);
        const uint64_t v = type == 3 ? u16(value) : u32(value);
        reduced = (v & 1) != 0;
        break;
      }
    }
    out.push_back({ next, reduced });
    next = big ? u64(entries.data() + count * entryBytes) : u32(entries.data() + count * entryBytes);
    if (out.size() > (std::size_t(1) << 24))
    {
      error = "more than 16 million directories";
      return false;
    }
  }
  return true;
}

} // namespace

struct TiffStack::Impl
{
  TiffStack* Owner = nullptr;
  std::vector<PageRef> Pages;
  PageFormat Format;
  std::vector<uint16_t> Colormap; // 3 × 2^bps when palette
  bool PaletteTo8Bit = false;

  // Page index = c * strideC + z * strideZ + t * strideT.
  std::size_t StrideC = 0, StrideZ = 1, StrideT = 0;
  int ChannelPages = 1; // channels stored as separate pages

  // The open file (one at a time; a series opens files as their pages are needed).
  TIFF* Tif = nullptr;
  int TifFile = -1;
  std::string Context; // "file X, page k" for messages
  std::string LastLibtiffError;
  std::set<std::string> WarningsSeen;

  ~Impl() { close(); }
  void close()
  {
    this->release_mapped_pages();
    if (this->Tif)
    {
      TIFFClose(this->Tif);
    }
    this->Tif = nullptr;
    this->TifFile = -1;
  }

  static int on_error(TIFF*, void* user, const char* module, const char* fmt, va_list ap)
  {
    auto* self = static_cast<Impl*>(user);
    char buf[1024];
    std::vsnprintf(buf, sizeof(buf), fmt, ap);
    self->LastLibtiffError = std::string(module ? module : "libtiff") + ": " + buf;
    if (self->Owner->MessageHandler)
    {
      self->Owner->MessageHandler({ true, self->Context + ": libtiff error: " + self->LastLibtiffError });
    }
    return 1; // handled: keep libtiff's global handler from printing to stderr
  }
  static int on_warning(TIFF*, void* user, const char* module, const char* fmt, va_list ap)
  {
    auto* self = static_cast<Impl*>(user);
    char buf[1024];
    std::vsnprintf(buf, sizeof(buf), fmt, ap);
    std::string text = std::string(module ? module : "libtiff") + ": " + buf;
    // Unknown private tags (ImageJ's 50838/50839, vendor tags) warn on every page: report each
    // distinct warning once per file instead of once per page.
    if (self->WarningsSeen.insert(text).second && self->Owner->MessageHandler)
    {
      self->Owner->MessageHandler({ false, self->Context + ": libtiff warning: " + text });
    }
    return 1;
  }

  // The open file's descriptor and memory map. libtiff maps the file for speed; the mapped
  // pages that decoding touches count in the process's resident memory, so release_mapped_pages
  // hands them back (to the page cache) after every page: reading then costs the output's memory
  // only, at the speed of a mapped read.
  struct FileHandle
  {
    int fd = -1;
    void* base = nullptr;
    std::size_t size = 0;
  };
  FileHandle File;

  static tmsize_t file_read(thandle_t h, void* buf, tmsize_t n)
  {
    auto* f = static_cast<FileHandle*>(h);
    tmsize_t done = 0;
    while (done < n)
    {
      const ssize_t r = ::read(f->fd, static_cast<char*>(buf) + done, std::size_t(n - done));
      if (r < 0 && errno == EINTR)
        continue;
      if (r <= 0)
        break;
      done += r;
    }
    return done;
  }
  static tmsize_t file_write(thandle_t, void*, tmsize_t) { return -1; } // never writes
  static toff_t file_seek(thandle_t h, toff_t off, int whence)
  {
    const off_t r = ::lseek(static_cast<FileHandle*>(h)->fd, off_t(off), whence);
    return r < 0 ? toff_t(-1) : toff_t(r);
  }
  static int file_close(thandle_t h)
  {
    auto* f = static_cast<FileHandle*>(h);
    const int r = f->fd >= 0 ? ::close(f->fd) : 0;
    f->fd = -1;
    return r;
  }
  static toff_t file_size(thandle_t h)
  {
    struct stat st;
    return ::fstat(static_cast<FileHandle*>(h)->fd, &st) == 0 ? toff_t(st.st_size) : 0;
  }
  static int file_map(thandle_t h, void** base, toff_t* size)
  {
    auto* f = static_cast<FileHandle*>(h);
    const toff_t n = file_size(h);
    if (n == 0 || n > toff_t(std::numeric_limits<std::size_t>::max()))
      return 0;
    void* m = ::mmap(nullptr, std::size_t(n), PROT_READ, MAP_PRIVATE, f->fd, 0);
    if (m == MAP_FAILED)
      return 0; // libtiff falls back to read()
    f->base = m;
    f->size = std::size_t(n);
    *base = m;
    *size = n;
    return 1;
  }
  static void file_unmap(thandle_t h, void* base, toff_t size)
  {
    auto* f = static_cast<FileHandle*>(h);
    ::munmap(base, std::size_t(size));
    f->base = nullptr;
    f->size = 0;
  }
  // The byte range of the current page's strips or tiles in the file (set by select_page).
  uint64_t PageBegin = 0, PageEnd = 0;
  void note_page_range(TIFF* tif, uint64_t dirOffset)
  {
    // The directory is touched too (libtiff parses it from the map).
    this->PageBegin = dirOffset;
    this->PageEnd = dirOffset + 1;
    const uint32_t n = TIFFIsTiled(tif) ? TIFFNumberOfTiles(tif) : TIFFNumberOfStrips(tif);
    for (uint32_t i = 0; i < n; ++i)
    {
      const uint64_t off = TIFFGetStrileOffset(tif, i), len = TIFFGetStrileByteCount(tif, i);
      this->PageBegin = std::min(this->PageBegin, off);
      this->PageEnd = std::max(this->PageEnd, off + len);
    }
  }
  void release_mapped_pages()
  {
    if (!this->File.base || this->PageEnd <= this->PageBegin)
      return;
    // The kernel maps file pages around each fault ("fault-around", 64 KiB by default): widen
    // the range to 64 KiB boundaries so that those pages go too.
    const uint64_t window = uint64_t(1) << 16;
    const uint64_t b = this->PageBegin / window * window;
    const uint64_t e = std::min<uint64_t>((this->PageEnd + window - 1) / window * window, this->File.size);
    if (e > b)
      ::madvise(static_cast<char*>(this->File.base) + b, std::size_t(e - b), MADV_DONTNEED);
    this->PageBegin = this->PageEnd = 0;
  }

  TIFF* open_tiff(const std::string& path, uint64_t maxAlloc)
  {
    this->File = FileHandle();
    // O_RDONLY: never modify what the user has.
    this->File.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (this->File.fd < 0)
    {
      this->LastLibtiffError = std::string("cannot open: ") + std::strerror(errno);
      return nullptr;
    }
    TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
    TIFFOpenOptionsSetErrorHandlerExtR(opts, &Impl::on_error, this);
    TIFFOpenOptionsSetWarningHandlerExtR(opts, &Impl::on_warning, this);
    if (maxAlloc > 0 && maxAlloc < uint64_t(std::numeric_limits<tmsize_t>::max()))
    {
      TIFFOpenOptionsSetMaxSingleMemAlloc(opts, tmsize_t(maxAlloc));
    }
    TIFF* tif = TIFFClientOpenExt(path.c_str(), "r", static_cast<thandle_t>(&this->File),
      &Impl::file_read, &Impl::file_write, &Impl::file_seek, &Impl::file_close, &Impl::file_size,
      &Impl::file_map, &Impl::file_unmap, opts);
    TIFFOpenOptionsFree(opts);
    if (!tif)
    {
      file_close(&this->File); // libtiff closes only handles it opened successfully
    }
    return tif;
  }
};

TiffStack::TiffStack()
  : P(new Impl)
  , MemoryLimit(default_memory_limit())
{
  this->P->Owner = this;
}

TiffStack::~TiffStack()
{
  delete this->P;
}

std::uint64_t TiffStack::default_memory_limit()
{
  long pages = sysconf(_SC_PHYS_PAGES);
  long pageSize = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || pageSize <= 0)
  {
    return uint64_t(8) << 30;
  }
  return uint64_t(double(pages) * double(pageSize) * 0.75);
}

bool TiffStack::fail(StackError code, const std::string& text)
{
  this->ErrorCode = code;
  this->ErrorText = text;
  if (this->MessageHandler)
  {
    this->MessageHandler({ true, text });
  }
  return false;
}

bool TiffStack::natural_less(const std::string& a, const std::string& b)
{
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size())
  {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db)
    {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie])))
        ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je])))
        ++je;
      // Compare the digit runs by value without overflow: strip leading zeros, then length.
      std::size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0')
        ++is;
      while (js + 1 < je && b[js] == '0')
        ++js;
      if (ie - is != je - js)
        return ie - is < je - js;
      int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0)
        return c < 0;
      if (ie - i != je - j) // equal value: fewer leading zeros first
        return ie - i < je - j;
      i = ie;
      j = je;
    }
    else
    {
      if (a[i] != b[j])
        return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

bool TiffStack::open(const std::string& path)
{
  this->ErrorCode = StackError::None;
  this->ErrorText.clear();
  std::error_code ec;
  if (path.empty())
  {
    return this->fail(StackError::FileNotFound, "no file name given");
  }
  if (!fs::exists(path, ec))
  {
    return this->fail(StackError::FileNotFound, path + ": no such file or folder");
  }
  if (fs::is_directory(path, ec))
  {
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(path, ec))
    {
      const std::string name = entry.path().filename().string();
      if (!name.empty() && name[0] != '.' && entry.is_regular_file(ec) &&
        has_tiff_extension(entry.path()))
      {
        files.push_back(entry.path().string());
      }
    }
    if (ec)
    {
      return this->fail(StackError::CannotOpen, path + ": cannot list folder: " + ec.message());
    }
    if (files.empty())
    {
      return this->fail(StackError::CannotOpen, path + ": folder holds no .tif/.tiff files");
    }
    std::sort(files.begin(), files.end(), natural_less);
    return this->open_files(files);
  }
  return this->open_files({ path });
}

bool TiffStack::open(const std::vector<std::string>& files)
{
  this->ErrorCode = StackError::None;
  this->ErrorText.clear();
  if (files.empty())
  {
    return this->fail(StackError::FileNotFound, "empty list of file names");
  }
  std::error_code ec;
  if (files.size() == 1 && fs::is_directory(files.front(), ec))
  {
    return this->open(files.front()); // a single folder: its TIFF series
  }
  for (const auto& f : files)
  {
    if (!fs::exists(f, ec))
    {
      return this->fail(StackError::FileNotFound, f + ": no such file");
    }
    if (fs::is_directory(f, ec))
    {
      return this->fail(StackError::CannotOpen, f + ": is a folder, expected a TIFF file");
    }
  }
  return this->open_files(files);
}

namespace
{
bool read_format(TIFF* tif, PageFormat& f)
{
  if (!TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &f.width) ||
    !TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &f.height))
  {
    return false;
  }
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &f.spp);
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &f.bps);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &f.format);
  if (!TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &f.photometric))
  {
    f.photometric = f.spp >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
  }
  TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &f.planar);
  TIFFGetFieldDefaulted(tif, TIFFTAG_COMPRESSION, &f.compression);
  f.tiled = TIFFIsTiled(tif) != 0;
  if (f.tiled)
  {
    TIFFGetField(tif, TIFFTAG_TILEWIDTH, &f.tileWidth);
    TIFFGetField(tif, TIFFTAG_TILELENGTH, &f.tileHeight);
  }
  else
  {
    TIFFGetFieldDefaulted(tif, TIFFTAG_ROWSPERSTRIP, &f.rowsPerStrip);
  }
  if (f.compression == COMPRESSION_JPEG && f.photometric == PHOTOMETRIC_YCBCR)
  {
    // libtiff converts YCbCr JPEG to RGB for us; the page is then RGB.
    TIFFSetField(tif, TIFFTAG_JPEGCOLORMODE, JPEGCOLORMODE_RGB);
    f.photometric = PHOTOMETRIC_RGB;
  }
  return true;
}

} // namespace

bool TiffStack::open_files(const std::vector<std::string>& files)
{
  Impl& p = *this->P;
  p.close();
  p.Pages.clear();
  p.Colormap.clear();
  p.WarningsSeen.clear();
  this->Info = StackInfo();
  this->Info.files = files;

  std::string description;
  double xres = 0, yres = 0;
  uint16_t resUnit = RESUNIT_NONE;
  bool first = true;
  for (int fi = 0; fi < int(files.size()); ++fi)
  {
    const std::string& path = files[fi];
    p.Context = path;
    p.LastLibtiffError.clear();
    // Look at the magic bytes first so "not a TIFF" is told apart from "broken TIFF".
    {
      FILE* fp = std::fopen(path.c_str(), "rb");
      if (!fp)
      {
        return this->fail(StackError::CannotOpen, path + ": cannot open: " + std::strerror(errno));
      }
      unsigned char magic[4] = { 0, 0, 0, 0 };
      const std::size_t n = std::fread(magic, 1, 4, fp);
      std::fclose(fp);
      const bool ok = n == 4 &&
        ((magic[0] == 'I' && magic[1] == 'I' && (magic[2] == 42 || magic[2] == 43) && magic[3] == 0) ||
          (magic[0] == 'M' && magic[1] == 'M' && magic[2] == 0 && (magic[3] == 42 || magic[3] == 43)));
      if (!ok)
      {
        return this->fail(StackError::NotTiff,
          path + ": not a TIFF file (" + (n < 4 ? "shorter than a TIFF header" : "bad magic bytes") + ")");
      }
    }
    TIFF* tif = p.open_tiff(path, this->MemoryLimit);
    if (!tif)
    {
      return this->fail(StackError::Corrupt,
        path + ": cannot read TIFF header" + (p.LastLibtiffError.empty() ? "" : ": " + p.LastLibtiffError));
    }
    // The page list comes from a light walk of the directory chain (offsets and the
    // reduced-image flag only), so that opening a stack of thousands of pages stays cheap.
    // libtiff parses the first page of every file fully here (format, metadata: a series is
    // checked file by file); the other pages of a multipage file are checked against the first
    // when they are read.
    std::vector<IfdEntry> ifds;
    std::string walkError;
    if (!walk_ifds(p.File.fd, ifds, walkError))
    {
      TIFFClose(tif);
      return this->fail(StackError::Corrupt, path + ", page " + std::to_string(ifds.size()) + ": " + walkError);
    }
    std::size_t firstPage = 0;
    while (firstPage < ifds.size() && ifds[firstPage].reduced)
      ++firstPage; // thumbnails / pyramid levels are not slices
    if (firstPage == ifds.size())
    {
      TIFFClose(tif);
      return this->fail(StackError::Corrupt, path + ": no full-resolution image page");
    }
    p.Context = path + ", page " + std::to_string(firstPage);
    if (TIFFCurrentDirOffset(tif) != ifds[firstPage].offset && !TIFFSetSubDirectory(tif, ifds[firstPage].offset))
    {
      TIFFClose(tif);
      return this->fail(StackError::Corrupt, p.Context + ": cannot read directory: " + p.LastLibtiffError);
    }
    PageFormat f;
    if (!read_format(tif, f))
    {
      TIFFClose(tif);
      return this->fail(StackError::Corrupt, p.Context + ": missing image width or length");
    }
    if (first)
    {
      p.Format = f;
      char* desc = nullptr;
      if (TIFFGetField(tif, TIFFTAG_IMAGEDESCRIPTION, &desc) && desc)
      {
        description = desc;
      }
      // libtiff hands rationals out as float.
      float fx = 0, fy = 0;
      if (TIFFGetField(tif, TIFFTAG_XRESOLUTION, &fx))
        xres = fx;
      if (TIFFGetField(tif, TIFFTAG_YRESOLUTION, &fy))
        yres = fy;
      TIFFGetFieldDefaulted(tif, TIFFTAG_RESOLUTIONUNIT, &resUnit);
      if (f.photometric == PHOTOMETRIC_PALETTE)
      {
        uint16_t *r = nullptr, *g = nullptr, *b = nullptr;
        if (!TIFFGetField(tif, TIFFTAG_COLORMAP, &r, &g, &b) || f.bps > 16)
        {
          TIFFClose(tif);
          return this->fail(StackError::Corrupt, p.Context + ": palette image without a colour map");
        }
        const std::size_t n = std::size_t(1) << f.bps;
        p.Colormap.resize(3 * n);
        std::copy(r, r + n, p.Colormap.begin());
        std::copy(g, g + n, p.Colormap.begin() + n);
        std::copy(b, b + n, p.Colormap.begin() + 2 * n);
      }
      first = false;
    }
    else if (!f.same_layout(p.Format))
    {
      TIFFClose(tif);
      return this->fail(StackError::Inconsistent,
        p.Context + ": page differs from the first page (" + f.describe() + " against " +
          p.Format.describe() + ")");
    }
    for (std::size_t k = firstPage; k < ifds.size(); ++k)
    {
      if (!ifds[k].reduced)
        p.Pages.push_back({ fi, ifds[k].offset, int(k), 0 });
    }
    TIFFClose(tif);
  }
  if (p.Pages.empty())
  {
    return this->fail(StackError::Corrupt, files.front() + ": no image pages");
  }
  StackInfo& info = this->Info;
  const PageFormat& f = p.Format;
  info.pageCount = p.Pages.size();
  info.width = int(f.width);
  info.height = int(f.height);
  info.bitsPerSample = f.bps;
  info.compression = compression_name(f.compression);
  const std::string where = files.front();
  if (f.width == 0 || f.height == 0 || f.width > (1u << 30) || f.height > (1u << 30))
  {
    return this->fail(StackError::Corrupt,
      where + ": implausible page size " + std::to_string(f.width) + "x" + std::to_string(f.height));
  }
  if (f.spp == 0 || f.spp > 64)
  {
    return this->fail(StackError::Unsupported, where + ": " + std::to_string(f.spp) + " samples per pixel");
  }
  // Sample type.
  if (f.photometric == PHOTOMETRIC_PALETTE)
  {
    if (f.spp != 1 || (f.bps != 1 && f.bps != 2 && f.bps != 4 && f.bps != 8 && f.bps != 16))
    {
      return this->fail(StackError::Unsupported, where + ": palette image with " + f.describe());
    }
    info.palette = true;
    // Colour maps are 16 bit; those written from 8-bit colours hold multiples of 257.
    p.PaletteTo8Bit = std::all_of(p.Colormap.begin(), p.Colormap.end(), [](uint16_t v) { return v % 257 == 0; });
    info.type = p.PaletteTo8Bit ? SampleType::UInt8 : SampleType::UInt16;
  }
  else if (f.bps == 1 || f.bps == 2 || f.bps == 4)
  {
    if (f.format != SAMPLEFORMAT_UINT && f.format != SAMPLEFORMAT_VOID)
    {
      return this->fail(StackError::Unsupported, where + ": " + f.describe());
    }
    info.type = SampleType::UInt8; // bilevel: 0/1; 2/4 bit: values as stored
  }
  else
  {
    const bool isInt = f.format == SAMPLEFORMAT_INT;
    const bool isFloat = f.format == SAMPLEFORMAT_IEEEFP;
    const bool isUInt = f.format == SAMPLEFORMAT_UINT || f.format == SAMPLEFORMAT_VOID;
    if (isFloat && f.bps == 32)
      info.type = SampleType::Float32;
    else if (isFloat && f.bps == 64)
      info.type = SampleType::Float64;
    else if (isUInt && f.bps == 8)
      info.type = SampleType::UInt8;
    else if (isInt && f.bps == 8)
      info.type = SampleType::Int8;
    else if (isUInt && f.bps == 16)
      info.type = SampleType::UInt16;
    else if (isInt && f.bps == 16)
      info.type = SampleType::Int16;
    else if (isUInt && f.bps == 32)
      info.type = SampleType::UInt32;
    else if (isInt && f.bps == 32)
      info.type = SampleType::Int32;
    else
    {
      return this->fail(StackError::Unsupported,
        where + ": unsupported sample layout (" + f.describe() + "); supported: 1/2/4/8/16/32-bit integers, 32/64-bit float");
    }
  }
  if (f.photometric == PHOTOMETRIC_YCBCR)
  {
    return this->fail(StackError::Unsupported, where + ": YCbCr pages without JPEG compression are not supported");
  }
  if (f.compression != COMPRESSION_NONE && !TIFFIsCODECConfigured(f.compression))
  {
    return this->fail(StackError::Unsupported,
      where + ": compression " + std::to_string(f.compression) + " (" + compression_name(f.compression) +
        ") is not built into this libtiff");
  }
  const int samples = info.palette ? 3 : int(f.spp);

  // Page order from metadata.
  StackLayout layout;
  std::string metaError;
  const std::size_t pages = p.Pages.size();
  if (!parse_stack_layout(description, pages, samples, layout, metaError))
  {
    return this->fail(StackError::Inconsistent, where + ": " + metaError);
  }
  if (layout.contiguousImages > 1 && !expand_contiguous_imagej(layout.contiguousImages, where))
  {
    return false;
  }
  if (this->MessageHandler)
  {
    for (const std::string& w : layout.warnings)
      this->MessageHandler({ false, where + ": " + w });
  }
  if (layout.kind == StackLayout::Plain)
  {
    layout.sizeC = 1;
    layout.sizeZ = int(pages);
    layout.sizeT = 1;
    layout.strideC = 0;
    layout.strideZ = 1;
    layout.strideT = 0;
  }
  p.ChannelPages = layout.sizeC;
  p.StrideC = layout.strideC;
  p.StrideZ = layout.strideZ;
  p.StrideT = layout.strideT;
  info.depth = layout.sizeZ;
  info.timeSteps = layout.sizeT;
  info.channels = layout.sizeC * samples;
  info.timeInterval = layout.timeInterval;
  info.layout = layout.kind == StackLayout::ImageJ ? "ImageJ hyperstack"
    : layout.kind == StackLayout::OME              ? "OME-TIFF"
    : files.size() > 1                             ? "TIFF series"
                                                   : "multipage TIFF";
  if (layout.kind == StackLayout::OME && (layout.sizeX != info.width || layout.sizeY != info.height))
  {
    return this->fail(StackError::Inconsistent,
      where + ": OME-XML says " + std::to_string(layout.sizeX) + "x" + std::to_string(layout.sizeY) +
        " but the pages are " + std::to_string(info.width) + "x" + std::to_string(info.height));
  }

  // Spacing, in micrometres when a unit is known.
  if (layout.hasPhysicalSize)
  {
    for (int a = 0; a < 3; ++a)
      info.spacing[a] = layout.spacing[a];
    info.unit = layout.unit;
    info.spacingSource = layout.kind == StackLayout::OME ? SpacingSource::OME : SpacingSource::ImageJ;
    if (layout.kind == StackLayout::ImageJ)
    {
      // ImageJ keeps x/y pixel size as 1/X/YResolution in its own unit.
      const double toUnit = layout.unitScale;
      if (xres > 0)
        info.spacing[0] = toUnit / xres;
      if (yres > 0)
        info.spacing[1] = toUnit / yres;
    }
  }
  else if ((resUnit == RESUNIT_INCH || resUnit == RESUNIT_CENTIMETER) && xres > 0 && yres > 0)
  {
    const double perUnit = resUnit == RESUNIT_INCH ? 25400.0 : 10000.0;
    info.spacing[0] = perUnit / xres;
    info.spacing[1] = perUnit / yres;
    info.spacing[2] = info.spacing[0];
    info.unit = "um";
    info.spacingSource = SpacingSource::Resolution;
    if (info.depth > 1 && this->MessageHandler)
    {
      this->MessageHandler({ false,
        where + ": the file gives no z spacing; z spacing assumed equal to x (" +
          std::to_string(info.spacing[0]) + " um). Set DataSpacing to override." });
    }
  }
  for (int a = 0; a < 3; ++a)
  {
    if (!(info.spacing[a] > 0) || !std::isfinite(info.spacing[a]))
    {
      if (this->MessageHandler)
        this->MessageHandler({ false, where + ": invalid spacing in metadata, using 1" });
      info.spacing[a] = 1.0;
    }
  }
  return true;
}

bool TiffStack::expand_contiguous_imagej(std::size_t images, const std::string& where)
{
  Impl& p = *this->P;
  const PageFormat& f = p.Format;
  const std::string why = where + ": ImageJ metadata says images=" + std::to_string(images) +
    " but the file holds 1 page";
  if (f.compression != COMPRESSION_NONE || f.tiled || (f.planar == PLANARCONFIG_SEPARATE && f.spp > 1) ||
    f.bps % 8 != 0 || f.photometric == PHOTOMETRIC_PALETTE)
  {
    return this->fail(StackError::Inconsistent, why + " whose data is not an uncompressed contiguous block");
  }
  TIFF* tif = p.open_tiff(where, this->MemoryLimit);
  if (!tif)
  {
    return this->fail(StackError::Corrupt, where + ": cannot reopen: " + p.LastLibtiffError);
  }
  // The first image's strips must be one contiguous block; the others follow it.
  const uint64_t pageBytes = uint64_t(f.width) * f.height * f.spp * (f.bps / 8);
  const uint32_t strips = TIFFNumberOfStrips(tif);
  const uint64_t start = TIFFGetStrileOffset(tif, 0);
  uint64_t expect = start, total = 0;
  bool contiguous = strips > 0;
  for (uint32_t i = 0; i < strips && contiguous; ++i)
  {
    contiguous = TIFFGetStrileOffset(tif, i) == expect;
    expect += TIFFGetStrileByteCount(tif, i);
    total += TIFFGetStrileByteCount(tif, i);
  }
  struct stat st;
  const bool statOk = ::fstat(p.File.fd, &st) == 0;
  TIFFClose(tif);
  if (!contiguous || total != pageBytes)
  {
    return this->fail(StackError::Inconsistent, why + " whose strips are not one contiguous block");
  }
  if (!statOk || uint64_t(st.st_size) < start || (uint64_t(st.st_size) - start) / pageBytes < images)
  {
    return this->fail(StackError::Corrupt,
      why + "; the file ends before image " + std::to_string(statOk && uint64_t(st.st_size) > start
        ? (uint64_t(st.st_size) - start) / pageBytes : 0) + ": truncated file?");
  }
  const PageRef first = p.Pages.front();
  for (std::size_t k = 1; k < images; ++k)
  {
    p.Pages.push_back({ first.file, first.dirOffset, int(k), start + k * pageBytes });
  }
  return true;
}

void TiffStack::output_dimensions(const StackInfo& info, const int resample[3], int dims[3])
{
  const int in[3] = { info.width, info.height, info.depth };
  for (int a = 0; a < 3; ++a)
  {
    const int f = std::max(1, resample[a]);
    dims[a] = (in[a] + f - 1) / f;
  }
}

int TiffStack::enabled_channel_count(const std::vector<bool>& enabled) const
{
  int n = 0;
  for (int c = 0; c < this->Info.channels; ++c)
  {
    if (c >= int(enabled.size()) || enabled[c])
      ++n;
  }
  return n;
}

std::uint64_t TiffStack::output_bytes(const ReadRequest& r) const
{
  int dims[3];
  output_dimensions(this->Info, r.resample, dims);
  int ext[6] = { 0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1 };
  if (r.extent.size() == 6)
    std::copy(r.extent.begin(), r.extent.end(), ext);
  uint64_t n = 1;
  for (int a = 0; a < 3; ++a)
    n *= uint64_t(std::max(0, ext[2 * a + 1] - ext[2 * a] + 1));
  return n * uint64_t(this->enabled_channel_count(r.channelEnabled)) * sample_size(this->Info.type);
}

namespace
{
// Decoded samples of one page region: rows [row0, row0+rows), columns [col0, col0+cols), the
// wanted samples `want` interleaved per pixel, in the stack's sample type.
struct RegionBuffer
{
  std::vector<unsigned char> data;
  int row0 = 0, rows = 0, col0 = 0, cols = 0, ns = 0;
  std::size_t ss = 1;
  unsigned char* at(int row, int col, int k)
  {
    return data.data() + ((std::size_t(row - row0) * cols + (col - col0)) * ns + k) * ss;
  }
};

template <typename T>
void accumulate(const RegionBuffer& rb, std::size_t index, double& acc)
{
  T v;
  std::memcpy(&v, rb.data.data() + index * sizeof(T), sizeof(T));
  acc += double(v);
}

template <typename T>
T round_to(double v)
{
  if constexpr (std::is_floating_point<T>::value)
  {
    return T(v);
  }
  else
  {
    const double r = std::nearbyint(v);
    if (r <= double(std::numeric_limits<T>::lowest()))
      return std::numeric_limits<T>::lowest();
    if (r >= double(std::numeric_limits<T>::max()))
      return std::numeric_limits<T>::max();
    return T(r);
  }
}

template <typename Fn>
void dispatch(SampleType t, Fn&& fn)
{
  switch (t)
  {
    case SampleType::UInt8:
      fn(uint8_t());
      break;
    case SampleType::Int8:
      fn(int8_t());
      break;
    case SampleType::UInt16:
      fn(uint16_t());
      break;
    case SampleType::Int16:
      fn(int16_t());
      break;
    case SampleType::UInt32:
      fn(uint32_t());
      break;
    case SampleType::Int32:
      fn(int32_t());
      break;
    case SampleType::Float32:
      fn(float());
      break;
    case SampleType::Float64:
      fn(double());
      break;
  }
}
} // namespace

// Decodes the region of the page at `pageIndex` for samples `want` (indices into the page's
// samples; for palette pages 0..2 are R,G,B).
// Makes page `pageIndex` the current directory (opening its file when needed); `f` gets the
// page's own format (compression, strips/tiles and planar configuration may vary by page).
static TIFF* select_page(TiffStack::Impl& p, const StackInfo& info, std::size_t pageIndex,
  uint64_t memoryLimit, PageFormat& f, std::string& error, StackError& code)
{
  const PageRef& ref = p.Pages[pageIndex];
  const std::string& path = info.files[ref.file];
  p.Context = path + ", page " + std::to_string(ref.pageInFile);
  p.release_mapped_pages(); // the previous page's file data leaves our resident memory
  if (p.TifFile != ref.file)
  {
    p.close();
    p.LastLibtiffError.clear();
    p.Tif = p.open_tiff(path, memoryLimit);
    if (!p.Tif)
    {
      error = path + ": cannot reopen: " + p.LastLibtiffError;
      code = StackError::Corrupt;
      return nullptr;
    }
    p.TifFile = ref.file;
  }
  TIFF* tif = p.Tif;
  p.LastLibtiffError.clear();
  if (!TIFFSetSubDirectory(tif, ref.dirOffset))
  {
    error = p.Context + ": cannot read directory: " + p.LastLibtiffError;
    code = StackError::Corrupt;
    return nullptr;
  }
  read_format(tif, f); // re-applies JPEGCOLORMODE for this directory
  if (!f.same_layout(p.Format))
  {
    // Pages after a file's first are checked here, as they are read (opening stays cheap).
    error = p.Context + " is " + f.describe() + ", unlike the stack's first page (" +
      p.Format.describe() + "): every page must have the same size and sample format";
    code = StackError::Inconsistent;
    return nullptr;
  }
  p.note_page_range(tif, ref.dirOffset);
  return tif;
}

// Fast path: rows [row0, row0 + rows) of a strip-organised, contiguous page, all samples, whole
// width, decoded straight into `dst` (rows of width × spp samples). Strips that lie wholly
// inside the range are decoded in place (no copy; for uncompressed data libtiff reads the file
// into `dst`); partial strips at either end go through one strip buffer.
static bool decode_rows_direct(TiffStack::Impl& p, TIFF* tif, const PageFormat& f, int row0,
  int rows, unsigned char* dst, uint64_t memoryLimit, std::string& error, StackError& code)
{
  const int H = int(f.height);
  const int rps = int(std::min<uint32_t>(f.rowsPerStrip == 0 ? f.height : f.rowsPerStrip, f.height));
  const std::size_t rowBytes = std::size_t(f.width) * f.spp * (f.bps / 8);
  // Uncompressed strips of a mapped file in native byte order are copied from the map row by
  // row (what libtiff's scanline path does): on the machines measured, one large memcpy per
  // strip that page-faults as it goes was ~15% slower than row-sized ones.
  const bool fromMap = f.compression == COMPRESSION_NONE && p.File.base && !TIFFIsByteSwapped(tif);
  std::vector<unsigned char> strip;
  for (int sr = (row0 / rps) * rps; sr < row0 + rows; sr += rps)
  {
    const uint32_t index = TIFFComputeStrip(tif, uint32_t(sr), 0);
    const int rowsHere = std::min(rps, H - sr);
    const tmsize_t need = tmsize_t(rowBytes * rowsHere);
    if (fromMap)
    {
      const uint64_t off = TIFFGetStrileOffset(tif, index), len = TIFFGetStrileByteCount(tif, index);
      if (len >= uint64_t(need) && off <= p.File.size && p.File.size - off >= uint64_t(need))
      {
        const int a = std::max(sr, row0), b = std::min(sr + rowsHere, row0 + rows);
        const unsigned char* src = static_cast<const unsigned char*>(p.File.base) + off;
        for (int row = a; row < b; ++row)
          std::memcpy(dst + std::size_t(row - row0) * rowBytes, src + std::size_t(row - sr) * rowBytes, rowBytes);
        continue;
      }
      // A short or out-of-file strip: libtiff reads it below and says what is wrong.
    }
    const bool inside = sr >= row0 && sr + rowsHere <= row0 + rows;
    // (Only formed when inside: a strip starting above row0 would point before dst, which is
    // undefined even unused; UBSan found it.)
    unsigned char* target = inside ? dst + std::size_t(sr - row0) * rowBytes : nullptr;
    if (!inside)
    {
      if (uint64_t(need) > memoryLimit)
      {
        error = p.Context + ": strip of " + std::to_string(need) + " bytes is over the memory limit";
        code = StackError::TooLarge;
        return false;
      }
      strip.resize(std::size_t(need));
      target = strip.data();
    }
    const tmsize_t got = TIFFReadEncodedStrip(tif, index, target, need);
    if (got < need)
    {
      error = p.Context + ", strip " + std::to_string(index) + ": " +
        (got < 0 ? "cannot decode" : "truncated (" + std::to_string(got) + " of " + std::to_string(need) + " bytes)") +
        (p.LastLibtiffError.empty() ? "" : ": " + p.LastLibtiffError);
      code = StackError::Corrupt;
      return false;
    }
    if (!inside)
    {
      const int a = std::max(sr, row0), b = std::min(sr + rowsHere, row0 + rows);
      std::memcpy(dst + std::size_t(a - row0) * rowBytes, strip.data() + std::size_t(a - sr) * rowBytes,
        std::size_t(b - a) * rowBytes);
    }
  }
  return true;
}

// Decodes the region of the page at `pageIndex` for samples `want` (indices into the page's
// samples; for palette pages 0..2 are R,G,B).
static bool decode_region(TiffStack::Impl& p, const StackInfo& info, std::size_t pageIndex,
  const std::vector<int>& want, RegionBuffer& rb, uint64_t memoryLimit, std::string& error,
  StackError& code)
{
  PageFormat f;
  TIFF* tif = select_page(p, info, pageIndex, memoryLimit, f, error, code);
  if (!tif)
  {
    return false;
  }
  const int spp = int(f.spp);
  const int bps = int(f.bps);
  const bool planar = f.planar == PLANARCONFIG_SEPARATE && spp > 1;
  const bool palette = info.palette;
  const std::size_t ss = sample_size(info.type);
  const int ns = int(want.size());
  rb.ns = ns;
  rb.ss = ss;
  rb.data.assign(std::size_t(rb.rows) * rb.cols * ns * ss, 0);

  // A decoded unit (strip or tile): `unitRows` rows of `unitCols` pixels starting at
  // (unitRow0, unitCol0); samples per pixel in the unit: spp (contiguous) or 1 (planar).
  const uint64_t unitBytes = f.tiled ? uint64_t(TIFFTileSize64(tif)) : uint64_t(TIFFStripSize64(tif));
  if (unitBytes == 0 || unitBytes > memoryLimit)
  {
    error = p.Context + ": strip or tile size " + std::to_string(unitBytes) + " bytes is invalid or over the memory limit";
    code = unitBytes == 0 ? StackError::Corrupt : StackError::TooLarge;
    return false;
  }
  std::vector<unsigned char> unit(unitBytes);
  const PageRef& ref = p.Pages[pageIndex];
  const std::size_t palN = std::size_t(1) << (palette ? bps : 0);

  auto copy_unit = [&](int unitRow0, int unitRows, int unitCol0, int unitCols, int sampleIdx,
                     std::size_t rowStride) {
    // sampleIdx >= 0: a planar unit holding only that page sample; -1: contiguous unit.
    const int r0 = std::max(rb.row0, unitRow0);
    const int r1 = std::min(rb.row0 + rb.rows, unitRow0 + unitRows);
    const int c0 = std::max(rb.col0, unitCol0);
    const int c1 = std::min(rb.col0 + rb.cols, unitCol0 + unitCols);
    const int unitSpp = sampleIdx >= 0 ? 1 : spp;
    for (int r = r0; r < r1; ++r)
    {
      const unsigned char* row = unit.data() + std::size_t(r - unitRow0) * rowStride;
      if (bps >= 8 && !palette && sampleIdx < 0 && ns == spp)
      {
        bool identity = true;
        for (int k = 0; k < ns; ++k)
          identity = identity && want[k] == k;
        if (identity)
        {
          std::memcpy(rb.at(r, c0, 0), row + std::size_t(c0 - unitCol0) * spp * ss,
            std::size_t(c1 - c0) * spp * ss);
          continue;
        }
      }
      for (int c = c0; c < c1; ++c)
      {
        const std::size_t px = std::size_t(c - unitCol0);
        for (int k = 0; k < ns; ++k)
        {
          int s = want[k];
          if (palette)
          {
            // Expand the index through the colour map; s is the colour component.
            unsigned idx;
            if (bps == 16)
            {
              uint16_t v16;
              std::memcpy(&v16, row + px * 2, 2);
              idx = v16;
            }
            else if (bps == 8)
            {
              idx = row[px];
            }
            else
            {
              const std::size_t bit = px * bps;
              idx = unsigned(row[bit / 8] >> (8 - bps - bit % 8)) & ((1u << bps) - 1);
            }
            const uint16_t v = p.Colormap[std::size_t(s) * palN + idx];
            if (p.PaletteTo8Bit)
              *rb.at(r, c, k) = uint8_t(v / 257);
            else
              std::memcpy(rb.at(r, c, k), &v, 2);
            continue;
          }
          if (sampleIdx >= 0)
          {
            if (s != sampleIdx)
              continue;
            s = 0;
          }
          if (bps < 8)
          {
            const std::size_t bit = (px * unitSpp + s) * bps;
            *rb.at(r, c, k) = uint8_t((row[bit / 8] >> (8 - bps - bit % 8)) & ((1u << bps) - 1));
          }
          else
          {
            std::memcpy(rb.at(r, c, k), row + (px * unitSpp + s) * ss, ss);
          }
        }
      }
    }
  };

  // Which page samples must be decoded (planar pages decode only those planes).
  std::vector<int> planes;
  if (planar)
  {
    planes = want;
    std::sort(planes.begin(), planes.end());
    planes.erase(std::unique(planes.begin(), planes.end()), planes.end());
  }
  else
  {
    planes.push_back(-1);
  }

  const int W = int(f.width), H = int(f.height);
  if (ref.rawOffset)
  {
    // An image without a directory: read its rows straight from the file.
    const std::size_t rowBytes = std::size_t(W) * spp * ss;
    unit.resize(rowBytes * rb.rows);
    const uint64_t off = ref.rawOffset + uint64_t(rb.row0) * rowBytes;
    std::size_t done = 0;
    while (done < unit.size())
    {
      const ssize_t r = ::pread(p.File.fd, unit.data() + done, unit.size() - done, off_t(off + done));
      if (r < 0 && errno == EINTR)
        continue;
      if (r <= 0)
      {
        error = p.Context + ": cannot read image data at offset " + std::to_string(off + done) + ": truncated file?";
        code = StackError::Corrupt;
        return false;
      }
      done += std::size_t(r);
    }
    if (TIFFIsByteSwapped(tif) && ss > 1)
    {
      for (std::size_t i = 0; i < unit.size(); i += ss)
        std::reverse(unit.begin() + i, unit.begin() + i + ss);
    }
    copy_unit(rb.row0, rb.rows, 0, W, -1, rowBytes);
    return true;
  }
  for (int plane : planes)
  {
    const uint16_t s = uint16_t(plane < 0 ? 0 : plane);
    const int unitSpp = plane >= 0 ? 1 : spp;
    if (f.tiled)
    {
      const int tw = int(f.tileWidth), th = int(f.tileHeight);
      if (tw <= 0 || th <= 0)
      {
        error = p.Context + ": invalid tile size";
        code = StackError::Corrupt;
        return false;
      }
      const std::size_t rowStride = (std::size_t(tw) * unitSpp * bps + 7) / 8;
      for (int ty = (rb.row0 / th) * th; ty < rb.row0 + rb.rows; ty += th)
      {
        for (int tx = (rb.col0 / tw) * tw; tx < rb.col0 + rb.cols; tx += tw)
        {
          const uint32_t tile = TIFFComputeTile(tif, uint32_t(tx), uint32_t(ty), 0, s);
          if (TIFFReadEncodedTile(tif, tile, unit.data(), tmsize_t(unit.size())) < 0)
          {
            error = p.Context + ", tile " + std::to_string(tile) + ": cannot decode" +
              (p.LastLibtiffError.empty() ? "" : ": " + p.LastLibtiffError);
            code = StackError::Corrupt;
            return false;
          }
          copy_unit(ty, std::min(th, H - ty), tx, std::min(tw, W - tx), plane, rowStride);
        }
      }
    }
    else
    {
      const int rps = int(std::min<uint32_t>(f.rowsPerStrip == 0 ? f.height : f.rowsPerStrip, f.height));
      const std::size_t rowStride = (std::size_t(W) * unitSpp * bps + 7) / 8;
      for (int sr = (rb.row0 / rps) * rps; sr < rb.row0 + rb.rows; sr += rps)
      {
        const uint32_t strip = TIFFComputeStrip(tif, uint32_t(sr), s);
        const int rowsHere = std::min(rps, H - sr);
        const tmsize_t need = tmsize_t(rowStride * rowsHere);
        const tmsize_t got = TIFFReadEncodedStrip(tif, strip, unit.data(), need);
        if (got < need)
        {
          error = p.Context + ", strip " + std::to_string(strip) + ": " +
            (got < 0 ? "cannot decode" : "truncated (" + std::to_string(got) + " of " + std::to_string(need) + " bytes)") +
            (p.LastLibtiffError.empty() ? "" : ": " + p.LastLibtiffError);
          code = StackError::Corrupt;
          return false;
        }
        copy_unit(sr, rowsHere, 0, W, plane, rowStride);
      }
    }
  }
  return true;
}

bool TiffStack::read(const ReadRequest& r, void* out)
{
  this->ErrorCode = StackError::None;
  this->ErrorText.clear();
  Impl& p = *this->P;
  const StackInfo& info = this->Info;
  if (p.Pages.empty())
  {
    return this->fail(StackError::BadRequest, "read before a successful open");
  }
  const std::string where = info.files.front();
  for (int a = 0; a < 3; ++a)
  {
    if (r.resample[a] < 1 || r.resample[a] > (1 << 20))
      return this->fail(StackError::BadRequest, where + ": resample factors must be at least 1");
  }
  if (r.timeStep < 0 || r.timeStep >= info.timeSteps)
  {
    return this->fail(StackError::BadRequest,
      where + ": time step " + std::to_string(r.timeStep) + " outside 0.." + std::to_string(info.timeSteps - 1));
  }
  int dims[3];
  output_dimensions(info, r.resample, dims);
  int ext[6] = { 0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1 };
  if (!r.extent.empty())
  {
    if (r.extent.size() != 6)
      return this->fail(StackError::BadRequest, where + ": extent needs 6 values");
    std::copy(r.extent.begin(), r.extent.end(), ext);
    for (int a = 0; a < 3; ++a)
    {
      if (ext[2 * a] < 0 || ext[2 * a + 1] >= dims[a] || ext[2 * a] > ext[2 * a + 1])
        return this->fail(StackError::BadRequest, where + ": requested extent outside the stack");
    }
  }
  // Channels: output channel k ← (channel page cp, page sample s).
  const int samples = info.palette ? 3 : int(p.Format.spp);
  std::vector<int> enabled;
  for (int c = 0; c < info.channels; ++c)
  {
    if (c >= int(r.channelEnabled.size()) || r.channelEnabled[c])
      enabled.push_back(c);
  }
  if (enabled.empty())
  {
    return this->fail(StackError::BadRequest, where + ": no channel enabled");
  }
  const uint64_t bytes = this->output_bytes(r);
  if (bytes > this->MemoryLimit)
  {
    return this->fail(StackError::TooLarge,
      where + ": output of " + std::to_string(bytes >> 20) + " MiB exceeds the memory limit of " +
        std::to_string(this->MemoryLimit >> 20) + " MiB (raise MemoryLimit, resample, or skip channels)");
  }
  const int nc = int(enabled.size());
  const std::size_t ss = sample_size(info.type);
  const int nx = ext[1] - ext[0] + 1, ny = ext[3] - ext[2] + 1, nz = ext[5] - ext[4] + 1;
  const int fx = r.resample[0], fy = r.resample[1], fz = r.resample[2];
  const int W = info.width, H = info.height;
  const bool mean = r.mode == ResampleMode::Mean && (fx > 1 || fy > 1 || fz > 1);

  // Input region of a page: columns [col0, col1), "display rows" (flipped if asked) [dr0, dr1).
  const int col0 = ext[0] * fx, col1 = std::min(W, (ext[1] + 1) * fx);
  const int dr0 = ext[2] * fy, dr1 = std::min(H, (ext[3] + 1) * fy);
  // File rows covering those display rows.
  const int row0 = r.flipY ? H - dr1 : dr0;
  const int row1 = r.flipY ? H - dr0 : dr1;
  auto file_row = [&](int dr) { return r.flipY ? H - 1 - dr : dr; };

  // Group the enabled channels by channel page.
  struct Group
  {
    int cpage;
    std::vector<int> samples; // page samples to decode
    std::vector<int> outK;    // output component for each
  };
  std::vector<Group> groups;
  for (int k = 0; k < nc; ++k)
  {
    const int cp = enabled[k] / samples, s = enabled[k] % samples;
    if (groups.empty() || groups.back().cpage != cp)
      groups.push_back({ cp, {}, {} });
    groups.back().samples.push_back(s);
    groups.back().outK.push_back(k);
  }

  auto* dst = static_cast<unsigned char*>(out);
  const std::size_t sliceVoxels = std::size_t(nx) * ny;
  std::vector<double> acc;
  std::vector<uint32_t> cnt;
  if (mean)
  {
    acc.resize(sliceVoxels * nc);
    cnt.resize(sliceVoxels);
  }
  // Whole rows, all samples in file order, no resampling or flipping: strips can be decoded
  // straight into the output (checked per page: layouts may differ between pages).
  bool direct = fx == 1 && fy == 1 && fz == 1 && !r.flipY && col0 == 0 && col1 == W &&
    groups.size() == 1 && nc == samples && !info.palette && p.Format.bps >= 8;
  for (int k = 0; k < nc && direct; ++k)
    direct = groups[0].samples[k] == k;
  // The file is closed when the read ends, whatever the outcome: no handle or buffer outlives it.
  struct CloseAtEnd
  {
    TiffStack::Impl& impl;
    ~CloseAtEnd() { impl.close(); }
  } closeAtEnd{ p };
  RegionBuffer rb;
  rb.row0 = row0;
  rb.rows = row1 - row0;
  rb.col0 = col0;
  rb.cols = col1 - col0;
  std::string error;
  StackError code = StackError::None;

  for (int oz = ext[4]; oz <= ext[5]; ++oz)
  {
    unsigned char* slice = dst + std::size_t(oz - ext[4]) * sliceVoxels * nc * ss;
    const int zb = oz * fz;
    const int ze = mean ? std::min(info.depth, zb + fz) : zb + 1;
    if (mean)
    {
      std::fill(acc.begin(), acc.end(), 0.0);
      std::fill(cnt.begin(), cnt.end(), 0u);
    }
    for (int z = zb; z < ze; ++z)
    {
      for (const Group& g : groups)
      {
        const std::size_t page = std::size_t(g.cpage) * p.StrideC + std::size_t(z) * p.StrideZ +
          std::size_t(r.timeStep) * p.StrideT;
        if (page >= p.Pages.size())
        {
          return this->fail(StackError::Inconsistent, where + ": page " + std::to_string(page) + " missing");
        }
        const int gn = int(g.samples.size());
        if (direct && !p.Pages[page].rawOffset)
        {
          PageFormat f;
          TIFF* tif = select_page(p, info, page, this->MemoryLimit, f, error, code);
          if (!tif)
            return this->fail(code, error);
          const bool planar = f.planar == PLANARCONFIG_SEPARATE && f.spp > 1;
          if (!f.tiled && !planar)
          {
            if (!decode_rows_direct(p, tif, f, row0, row1 - row0, slice, this->MemoryLimit, error, code))
              return this->fail(code, error);
            continue;
          }
        }
        if (!decode_region(p, info, page, g.samples, rb, this->MemoryLimit, error, code))
        {
          return this->fail(code, error);
        }
        if (!mean)
        {
          bool wholeRows = fx == 1 && gn == nc;
          for (int j = 0; j < gn && wholeRows; ++j)
            wholeRows = g.outK[j] == j;
          for (int oy = 0; oy < ny; ++oy)
          {
            const int fr = file_row((ext[2] + oy) * fy);
            if (wholeRows)
            {
              std::memcpy(slice + std::size_t(oy) * nx * nc * ss, rb.at(fr, ext[0], 0),
                std::size_t(nx) * nc * ss);
              continue;
            }
            for (int ox = 0; ox < nx; ++ox)
            {
              const int cx = (ext[0] + ox) * fx;
              const unsigned char* src = rb.at(fr, cx, 0);
              unsigned char* d = slice + (std::size_t(oy) * nx + ox) * nc * ss;
              for (int j = 0; j < gn; ++j)
                std::memcpy(d + std::size_t(g.outK[j]) * ss, src + std::size_t(j) * ss, ss);
            }
          }
          continue;
        }
        dispatch(info.type, [&](auto tag) {
          using T = decltype(tag);
          for (int oy = 0; oy < ny; ++oy)
          {
            const int dyb = (ext[2] + oy) * fy, dye = std::min(H, dyb + fy);
            for (int ox = 0; ox < nx; ++ox)
            {
              const int xb = (ext[0] + ox) * fx, xe = std::min(W, xb + fx);
              const std::size_t v = std::size_t(oy) * nx + ox;
              for (int dy = dyb; dy < dye; ++dy)
              {
                const int fr = file_row(dy);
                for (int x = xb; x < xe; ++x)
                {
                  const std::size_t base = (std::size_t(fr - rb.row0) * rb.cols + (x - rb.col0)) * gn;
                  for (int j = 0; j < gn; ++j)
                    accumulate<T>(rb, base + j, acc[v * nc + g.outK[j]]);
                  if (&g == &groups.front())
                    ++cnt[v];
                }
              }
            }
          }
        });
      }
    }
    if (mean)
    {
      dispatch(info.type, [&](auto tag) {
        using T = decltype(tag);
        for (std::size_t v = 0; v < sliceVoxels; ++v)
        {
          const double inv = cnt[v] ? 1.0 / cnt[v] : 0.0;
          for (int k = 0; k < nc; ++k)
          {
            const T val = round_to<T>(acc[v * nc + k] * inv);
            std::memcpy(slice + (v * nc + k) * ss, &val, ss);
          }
        }
      });
    }
    if (r.progress && !r.progress(double(oz - ext[4] + 1) / nz))
    {
      return this->fail(StackError::Aborted, where + ": reading aborted");
    }
  }
  return true;
}

} // namespace voxx
