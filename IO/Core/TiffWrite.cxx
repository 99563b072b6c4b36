// write_tiff: writes exactly the layout asked for (fixtures, the built-in sample stack).
#include "TiffStack.h"

#include <tiffio.h>

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <vector>

namespace voxx
{

namespace
{
struct WriteErrors
{
  std::string text;
};

int on_write_error(TIFF*, void* user, const char* module, const char* fmt, va_list ap)
{
  char buf[1024];
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  static_cast<WriteErrors*>(user)->text = std::string(module ? module : "libtiff") + ": " + buf;
  return 1;
}

int on_write_warning(TIFF*, void*, const char*, const char*, va_list)
{
  return 1;
}

uint16_t sample_format(SampleType t)
{
  switch (t)
  {
    case SampleType::Int8:
    case SampleType::Int16:
    case SampleType::Int32:
      return SAMPLEFORMAT_INT;
    case SampleType::Float32:
    case SampleType::Float64:
      return SAMPLEFORMAT_IEEEFP;
    default:
      return SAMPLEFORMAT_UINT;
  }
}
} // namespace

bool write_tiff(const std::string& path, const TiffWriteOptions& o, int pages, const void* data,
  std::string& error)
{
  if (o.width <= 0 || o.height <= 0 || pages <= 0 || o.samplesPerPixel <= 0)
  {
    error = path + ": invalid size for writing";
    return false;
  }
  const bool bilevel = o.bitsPerSample == 1;
  const std::size_t ss = bilevel ? 1 : sample_size(o.type);
  const int spp = o.samplesPerPixel;
  const int bps = bilevel ? 1 : int(ss * 8);
  const bool tiled = o.tileWidth > 0 && o.tileHeight > 0;
  const bool planar = o.planarSeparate && spp > 1;

  WriteErrors errs;
  TIFFOpenOptions* opts = TIFFOpenOptionsAlloc();
  TIFFOpenOptionsSetErrorHandlerExtR(opts, &on_write_error, &errs);
  TIFFOpenOptionsSetWarningHandlerExtR(opts, &on_write_warning, nullptr);
  // Written to a temporary name and renamed into place: a failure leaves no half-written file.
  const std::string tmp = path + ".part";
  TIFF* tif = TIFFOpenExt(tmp.c_str(), o.bigTiff ? "w8" : "w", opts);
  TIFFOpenOptionsFree(opts);
  if (!tif)
  {
    error = path + ": cannot create: " + errs.text;
    return false;
  }
  const auto* src = static_cast<const unsigned char*>(data);
  const std::size_t pageSamples = std::size_t(o.width) * o.height * spp;
  bool ok = true;
  for (int page = 0; page < pages && ok; ++page)
  {
    const unsigned char* pg = src + std::size_t(page) * pageSamples * ss;
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, uint32_t(o.width));
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, uint32_t(o.height));
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, uint16_t(spp));
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, uint16_t(bps));
    TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, bilevel ? uint16_t(SAMPLEFORMAT_UINT) : sample_format(o.type));
    uint16_t photometric = o.photometric;
    if (photometric == 0xFFFF)
      photometric = (spp == 3 && !bilevel) ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
    TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, photometric);
    if (spp > 1 && photometric != PHOTOMETRIC_RGB)
    {
      std::vector<uint16_t> extra(std::size_t(spp - 1), EXTRASAMPLE_UNSPECIFIED);
      TIFFSetField(tif, TIFFTAG_EXTRASAMPLES, uint16_t(extra.size()), extra.data());
    }
    else if (spp > 3)
    {
      std::vector<uint16_t> extra(std::size_t(spp - 3), EXTRASAMPLE_UNSPECIFIED);
      TIFFSetField(tif, TIFFTAG_EXTRASAMPLES, uint16_t(extra.size()), extra.data());
    }
    TIFFSetField(tif, TIFFTAG_PLANARCONFIG, planar ? PLANARCONFIG_SEPARATE : PLANARCONFIG_CONTIG);
    TIFFSetField(tif, TIFFTAG_COMPRESSION, o.compression);
    if (o.predictor > 1)
      TIFFSetField(tif, TIFFTAG_PREDICTOR, o.predictor);
    if (o.compression == COMPRESSION_JPEG)
    {
      TIFFSetField(tif, TIFFTAG_JPEGQUALITY, 95);
      if (photometric == PHOTOMETRIC_YCBCR)
        TIFFSetField(tif, TIFFTAG_JPEGCOLORMODE, JPEGCOLORMODE_RGB); // we hand libtiff RGB
    }
    if (o.compression == COMPRESSION_WEBP)
      TIFFSetField(tif, TIFFTAG_WEBP_LOSSLESS, 1);
    if (!o.colormap.empty())
    {
      const std::size_t n = o.colormap.size() / 3;
      TIFFSetField(tif, TIFFTAG_COLORMAP, o.colormap.data(), o.colormap.data() + n, o.colormap.data() + 2 * n);
    }
    if (page == 0 && !o.description.empty())
      TIFFSetField(tif, TIFFTAG_IMAGEDESCRIPTION, o.description.c_str());
    if (o.xResolution > 0 && o.yResolution > 0)
    {
      TIFFSetField(tif, TIFFTAG_XRESOLUTION, o.xResolution);
      TIFFSetField(tif, TIFFTAG_YRESOLUTION, o.yResolution);
      TIFFSetField(tif, TIFFTAG_RESOLUTIONUNIT, o.resolutionUnit);
    }
    if (pages > 1)
    {
      TIFFSetField(tif, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
      TIFFSetField(tif, TIFFTAG_PAGENUMBER, uint16_t(page), uint16_t(pages));
    }
    const int planes = planar ? spp : 1;
    const int unitSpp = planar ? 1 : spp;
    // One pixel row of one plane, packed as the file stores it.
    auto pack_row = [&](int row, int col0, int cols, int plane, unsigned char* outRow) {
      if (bilevel)
      {
        const std::size_t bytes = (std::size_t(cols) * unitSpp + 7) / 8;
        std::memset(outRow, 0, bytes);
        for (int c = 0; c < cols; ++c)
          for (int k = 0; k < unitSpp; ++k)
          {
            const int s = planar ? plane : k;
            const std::size_t bit = std::size_t(c) * unitSpp + k;
            if (pg[(std::size_t(row) * o.width + col0 + c) * spp + s])
              outRow[bit / 8] |= uint8_t(0x80 >> (bit % 8));
          }
        return;
      }
      for (int c = 0; c < cols; ++c)
        for (int k = 0; k < unitSpp; ++k)
        {
          const int s = planar ? plane : k;
          std::memcpy(outRow + (std::size_t(c) * unitSpp + k) * ss,
            pg + ((std::size_t(row) * o.width + col0 + c) * spp + s) * ss, ss);
        }
    };
    if (tiled)
    {
      TIFFSetField(tif, TIFFTAG_TILEWIDTH, uint32_t(o.tileWidth));
      TIFFSetField(tif, TIFFTAG_TILELENGTH, uint32_t(o.tileHeight));
      const std::size_t rowBytes = bilevel ? (std::size_t(o.tileWidth) * unitSpp + 7) / 8
                                           : std::size_t(o.tileWidth) * unitSpp * ss;
      std::vector<unsigned char> tile(rowBytes * o.tileHeight);
      for (int plane = 0; plane < planes && ok; ++plane)
        for (int ty = 0; ty < o.height && ok; ty += o.tileHeight)
          for (int tx = 0; tx < o.width && ok; tx += o.tileWidth)
          {
            std::fill(tile.begin(), tile.end(), 0);
            const int cols = std::min(o.tileWidth, o.width - tx);
            for (int r = 0; r < o.tileHeight && ty + r < o.height; ++r)
              pack_row(ty + r, tx, cols, plane, tile.data() + std::size_t(r) * rowBytes);
            ok = TIFFWriteTile(tif, tile.data(), uint32_t(tx), uint32_t(ty), 0, uint16_t(plane)) >= 0;
          }
    }
    else
    {
      TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP,
        o.rowsPerStrip > 0 ? uint32_t(o.rowsPerStrip) : TIFFDefaultStripSize(tif, 0));
      std::vector<unsigned char> row(std::size_t(TIFFScanlineSize64(tif)) + 16);
      for (int plane = 0; plane < planes && ok; ++plane)
        for (int r = 0; r < o.height && ok; ++r)
        {
          pack_row(r, 0, o.width, plane, row.data());
          ok = TIFFWriteScanline(tif, row.data(), uint32_t(r), uint16_t(plane)) >= 0;
        }
    }
    ok = ok && TIFFWriteDirectory(tif);
  }
  TIFFClose(tif);
  if (!ok)
  {
    error = path + ": write failed: " + errs.text;
    std::remove(tmp.c_str());
    return false;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
  {
    error = path + ": cannot rename " + tmp + " into place";
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

} // namespace voxx
