// voxx-fuzz-seeds DIR: writes the seed corpus of voxx-fuzz-tiff, small TIFFs covering the layouts
// the reader tests use (sample types, codecs and predictors, strips and tiles, planar
// configuration, BigTIFF, bilevel, palette, RGB, ImageJ hyperstacks, OME-XML, X/YResolution),
// each a few kilobytes so that mutations stay fast.
#include "TiffStack.h"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace
{
int written = 0;

void seed(const std::string& dir, const std::string& name, voxx::TiffWriteOptions o, int pages)
{
  const std::size_t samples =
    static_cast<std::size_t>(o.width) * o.height * o.samplesPerPixel * pages;
  std::vector<std::uint8_t> data(samples * voxx::sample_size(o.type));
  for (std::size_t i = 0; i < data.size(); ++i)
  {
    data[i] = static_cast<std::uint8_t>((i * 37u) ^ (i >> 5));
  }
  if (o.bitsPerSample == 1)
  {
    for (auto& v : data)
    {
      v &= 1;
    }
  }
  std::string error;
  if (!voxx::write_tiff(dir + "/" + name, o, pages, data.data(), error))
  {
    std::fprintf(stderr, "voxx-fuzz-seeds: %s: %s\n", name.c_str(), error.c_str());
    std::exit(1);
  }
  ++written;
}
} // namespace

int main(int argc, char** argv)
{
  if (argc != 2)
  {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  std::filesystem::create_directories(dir);
  using voxx::SampleType;
  voxx::TiffWriteOptions base;
  base.width = 13;
  base.height = 9;

  for (SampleType t : { SampleType::UInt8, SampleType::Int8, SampleType::UInt16, SampleType::Int16,
         SampleType::UInt32, SampleType::Int32, SampleType::Float32, SampleType::Float64 })
  {
    voxx::TiffWriteOptions o = base;
    o.type = t;
    seed(dir, "type_" + std::to_string(static_cast<int>(t)) + ".tif", o, 3);
  }
  // Codecs (libtiff COMPRESSION_*): LZW 5, JPEG 7, Deflate 8, PackBits 32773, LZMA 34925, ZSTD 50000.
  for (int c : { 5, 8, 32773, 34925, 50000 })
  {
    voxx::TiffWriteOptions o = base;
    o.compression = static_cast<std::uint16_t>(c);
    o.predictor = 2;
    o.rowsPerStrip = 4;
    seed(dir, "codec_" + std::to_string(c) + ".tif", o, 2);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.type = SampleType::Float32;
    o.compression = 8;
    o.predictor = 3;
    seed(dir, "float_predictor.tif", o, 2);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.type = SampleType::UInt8;
    o.width = 16;
    o.height = 16;
    o.compression = 7;
    seed(dir, "jpeg.tif", o, 1);
    o.samplesPerPixel = 3;
    seed(dir, "jpeg_rgb.tif", o, 1);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.tileWidth = 16;
    o.tileHeight = 16;
    o.width = 20;
    o.height = 18;
    seed(dir, "tiled.tif", o, 2);
    o.compression = 5;
    seed(dir, "tiled_lzw.tif", o, 2);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.type = SampleType::UInt8;
    o.samplesPerPixel = 3;
    seed(dir, "rgb.tif", o, 2);
    o.planarSeparate = true;
    seed(dir, "rgb_planar.tif", o, 2);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.bigTiff = true;
    seed(dir, "bigtiff.tif", o, 2);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.type = SampleType::UInt8;
    o.bitsPerSample = 1;
    o.photometric = 1;
    seed(dir, "bilevel.tif", o, 2);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.type = SampleType::UInt8;
    o.photometric = 3; // palette
    o.colormap.resize(3 * 256);
    for (std::size_t i = 0; i < o.colormap.size(); ++i)
    {
      o.colormap[i] = static_cast<std::uint16_t>(i * 97);
    }
    seed(dir, "palette.tif", o, 1);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.description = "ImageJ=1.54f\nimages=12\nchannels=2\nslices=3\nframes=2\nhyperstack=true\n"
                    "mode=composite\nunit=micron\nspacing=0.5\nfinterval=2\nloop=false\n";
    o.xResolution = 5;
    o.yResolution = 5;
    seed(dir, "imagej_hyperstack.tif", o, 12);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.description =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?><OME xmlns=\"http://www.openmicroscopy.org/Schemas/OME/2016-06\">"
      "<Image ID=\"Image:0\"><Pixels ID=\"Pixels:0\" DimensionOrder=\"XYZCT\" Type=\"uint16\" SizeX=\"13\" "
      "SizeY=\"9\" SizeZ=\"2\" SizeC=\"2\" SizeT=\"1\" PhysicalSizeX=\"0.2\" PhysicalSizeY=\"0.2\" "
      "PhysicalSizeZ=\"1\" PhysicalSizeXUnit=\"µm\"><TiffData/></Pixels></Image></OME>";
    seed(dir, "ome.tif", o, 4);
  }
  {
    voxx::TiffWriteOptions o = base;
    o.xResolution = 2.5;
    o.yResolution = 2.5;
    o.resolutionUnit = 3; // cm
    seed(dir, "resolution_cm.tif", o, 2);
  }
  std::printf("voxx-fuzz-seeds: %d seeds in %s\n", written, dir.c_str());
  return 0;
}
