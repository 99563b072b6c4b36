// Unit tests of the VTK-free TIFF stack core: every layout written with libtiff and read back
// value by value; metadata; streaming; channel skip; resampling against brute force; bad input.
#include "StackMetadata.h"
#include "TiffStack.h"

#include <gtest/gtest.h>
#include <tiffio.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sys/stat.h>

namespace fs = std::filesystem;
using namespace voxx;

namespace
{
fs::path temp_dir(const std::string& name)
{
  const char* base = std::getenv("VOXX_TEST_TMP");
  fs::path d = fs::path(base ? base : fs::temp_directory_path().string()) / ("tiffstack_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<unsigned char> random_bytes(std::size_t n, unsigned seed, SampleType t)
{
  std::mt19937 rng(seed);
  std::vector<unsigned char> v(n * sample_size(t));
  if (t == SampleType::Float32)
  {
    std::uniform_real_distribution<float> d(-1000.f, 1000.f);
    for (std::size_t i = 0; i < n; ++i)
    {
      const float f = d(rng);
      std::memcpy(&v[i * 4], &f, 4);
    }
  }
  else if (t == SampleType::Float64)
  {
    std::uniform_real_distribution<double> d(-1e6, 1e6);
    for (std::size_t i = 0; i < n; ++i)
    {
      const double f = d(rng);
      std::memcpy(&v[i * 8], &f, 8);
    }
  }
  else
  {
    for (auto& b : v)
      b = static_cast<unsigned char>(rng());
  }
  return v;
}

// Reference reading of `data` (pages × H × W × spp, row-major as written) into the reader's
// output order for the whole stack: x fastest, y (flipped if asked), z, channels interleaved.
std::vector<unsigned char> expected_whole(const std::vector<unsigned char>& data, int W, int H,
  int Z, int spp, std::size_t ss, bool flip)
{
  std::vector<unsigned char> out(data.size());
  for (int z = 0; z < Z; ++z)
    for (int y = 0; y < H; ++y)
    {
      const int row = flip ? H - 1 - y : y;
      std::memcpy(&out[((std::size_t(z) * H + y) * W) * spp * ss],
        &data[((std::size_t(z) * H + row) * W) * spp * ss], std::size_t(W) * spp * ss);
    }
  return out;
}

std::vector<unsigned char> read_all(TiffStack& s, ReadRequest r = ReadRequest())
{
  std::vector<unsigned char> out(s.output_bytes(r));
  EXPECT_TRUE(s.read(r, out.data())) << s.error();
  return out;
}

struct Layout
{
  SampleType type;
  uint16_t compression;
  uint16_t predictor;
  bool tiled;
  bool planar;
  int spp;
  bool bigTiff;
};

std::string layout_name(const Layout& l)
{
  return std::string(sample_type_name(l.type)) + " comp" + std::to_string(l.compression) + " pred" +
    std::to_string(l.predictor) + (l.tiled ? " tiled" : " strips") + (l.planar ? " planar" : " contig") +
    " spp" + std::to_string(l.spp) + (l.bigTiff ? " BigTIFF" : "");
}
} // namespace

TEST(TiffStack, NaturalSort)
{
  std::vector<std::string> v = { "z10.tif", "z2.tif", "z1.tif", "z02.tif", "a.tif", "z100.tif", "Z3.tif" };
  std::sort(v.begin(), v.end(), TiffStack::natural_less);
  const std::vector<std::string> want = { "Z3.tif", "a.tif", "z1.tif", "z2.tif", "z02.tif", "z10.tif", "z100.tif" };
  EXPECT_EQ(v, want);
  // Digit runs longer than any integer type still compare by value.
  EXPECT_TRUE(TiffStack::natural_less("s99999999999999999999999", "s100000000000000000000000"));
  EXPECT_FALSE(TiffStack::natural_less("b", "a"));
  EXPECT_FALSE(TiffStack::natural_less("a1", "a1"));
}

// Every sample type, compression, predictor, strip/tile, contiguous/planar, classic/BigTIFF.
TEST(TiffStack, EveryLayoutRoundTrips)
{
  const fs::path dir = temp_dir("layouts");
  std::vector<Layout> layouts;
  const SampleType types[] = { SampleType::UInt8, SampleType::Int8, SampleType::UInt16,
    SampleType::Int16, SampleType::UInt32, SampleType::Int32, SampleType::Float32, SampleType::Float64 };
  const uint16_t lossless[] = { COMPRESSION_NONE, COMPRESSION_LZW, COMPRESSION_ADOBE_DEFLATE,
    COMPRESSION_PACKBITS, COMPRESSION_LZMA, COMPRESSION_ZSTD };
  for (SampleType t : types)
    for (uint16_t c : lossless)
    {
      if (!TIFFIsCODECConfigured(c))
        continue;
      const bool isFloat = t == SampleType::Float32 || t == SampleType::Float64;
      layouts.push_back({ t, c, 1, false, false, 1, false });
      if (c != COMPRESSION_NONE && c != COMPRESSION_PACKBITS)
        layouts.push_back({ t, c, uint16_t(isFloat ? 3 : 2), false, false, 1, false });
    }
  for (SampleType t : { SampleType::UInt8, SampleType::UInt16, SampleType::Float32 })
    for (bool tiled : { false, true })
      for (bool planar : { false, true })
        for (bool big : { false, true })
          layouts.push_back({ t, COMPRESSION_ADOBE_DEFLATE, 1, tiled, planar, 3, big });
  layouts.push_back({ SampleType::UInt16, COMPRESSION_LZW, 2, true, true, 4, true });
  layouts.push_back({ SampleType::UInt8, COMPRESSION_NONE, 1, true, false, 2, false });

  const int W = 37, H = 23, Z = 5; // odd sizes: partial strips and tiles
  int n = 0;
  for (const Layout& l : layouts)
  {
    SCOPED_TRACE(layout_name(l));
    TiffWriteOptions o;
    o.type = l.type;
    o.width = W;
    o.height = H;
    o.samplesPerPixel = l.spp;
    o.planarSeparate = l.planar;
    o.compression = l.compression;
    o.predictor = l.predictor;
    o.rowsPerStrip = 4;
    if (l.tiled)
      o.tileWidth = o.tileHeight = 16;
    o.bigTiff = l.bigTiff;
    const std::size_t ss = sample_size(l.type);
    auto data = random_bytes(std::size_t(W) * H * Z * l.spp, 100 + n, l.type);
    const std::string path = (dir / ("l" + std::to_string(n++) + ".tif")).string();
    std::string err;
    ASSERT_TRUE(write_tiff(path, o, Z, data.data(), err)) << err;

    TiffStack s;
    ASSERT_TRUE(s.open(path)) << s.error();
    EXPECT_EQ(s.info().width, W);
    EXPECT_EQ(s.info().height, H);
    EXPECT_EQ(s.info().depth, Z);
    EXPECT_EQ(s.info().channels, l.spp);
    EXPECT_EQ(s.info().type, l.type);
    for (bool flip : { true, false })
    {
      ReadRequest r;
      r.flipY = flip;
      EXPECT_EQ(read_all(s, r), expected_whole(data, W, H, Z, l.spp, ss, flip));
    }
  }
}

TEST(TiffStack, JpegAndWebPDecode)
{
  const fs::path dir = temp_dir("lossy");
  const int W = 32, H = 24, Z = 3;
  struct Case
  {
    uint16_t compression;
    int spp;
    uint16_t photometric;
    int tolerance;
  };
  // JPEG grey, JPEG RGB stored as YCbCr (the common RGB JPEG-in-TIFF), lossless WebP RGB.
  const Case cases[] = { { COMPRESSION_JPEG, 1, PHOTOMETRIC_MINISBLACK, 6 },
    { COMPRESSION_JPEG, 3, PHOTOMETRIC_YCBCR, 12 }, { COMPRESSION_WEBP, 3, PHOTOMETRIC_RGB, 0 } };
  int tested = 0;
  for (const Case& c : cases)
  {
    if (!TIFFIsCODECConfigured(c.compression))
    {
      std::cout << "codec " << c.compression << " not built into this libtiff\n";
      continue;
    }
    SCOPED_TRACE(c.compression);
    // A smooth image so that lossy coding stays close.
    std::vector<unsigned char> data(std::size_t(W) * H * Z * c.spp);
    for (int z = 0; z < Z; ++z)
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          for (int k = 0; k < c.spp; ++k)
            data[((std::size_t(z) * H + y) * W + x) * c.spp + k] = uint8_t(20 + 2 * x + 2 * y + 10 * z + 30 * k); // <= 208: no wrap-around
    TiffWriteOptions o;
    o.type = SampleType::UInt8;
    o.width = W;
    o.height = H;
    o.samplesPerPixel = c.spp;
    o.photometric = c.photometric;
    o.compression = c.compression;
    o.rowsPerStrip = 16; // JPEG with YCbCr subsampling needs multiples of 16
    const std::string path = (dir / ("c" + std::to_string(c.compression) + "_" + std::to_string(c.spp) + ".tif")).string();
    std::string err;
    ASSERT_TRUE(write_tiff(path, o, Z, data.data(), err)) << err;
    TiffStack s;
    ASSERT_TRUE(s.open(path)) << s.error();
    EXPECT_EQ(s.info().channels, c.spp);
    auto got = read_all(s);
    ASSERT_EQ(got.size(), data.size());
    int maxErr = 0;
    for (std::size_t i = 0; i < got.size(); ++i)
      maxErr = std::max(maxErr, std::abs(int(got[i]) - int(data[i])));
    EXPECT_LE(maxErr, c.tolerance);
    ++tested;
  }
  // Debian's libtiff has JPEG and WebP; this suite must not pass without exercising them.
  EXPECT_GE(tested, 2);
}

TEST(TiffStack, BilevelAndPalette)
{
  const fs::path dir = temp_dir("bilevel");
  const int W = 19, H = 7, Z = 2;
  std::vector<unsigned char> bits(std::size_t(W) * H * Z);
  std::mt19937 rng(5);
  for (auto& b : bits)
    b = rng() & 1;
  TiffWriteOptions o;
  o.type = SampleType::UInt8;
  o.width = W;
  o.height = H;
  o.bitsPerSample = 1;
  o.compression = COMPRESSION_PACKBITS;
  std::string err;
  const std::string p1 = (dir / "bits.tif").string();
  ASSERT_TRUE(write_tiff(p1, o, Z, bits.data(), err)) << err;
  TiffStack s;
  ASSERT_TRUE(s.open(p1)) << s.error();
  EXPECT_EQ(s.info().bitsPerSample, 1);
  EXPECT_EQ(s.info().type, SampleType::UInt8);
  ReadRequest r;
  r.flipY = false;
  EXPECT_EQ(read_all(s, r), bits);

  // Palette, 8-bit colour map style (entries are multiples of 257) and 16-bit style.
  for (bool eightBit : { true, false })
  {
    SCOPED_TRACE(eightBit);
    std::vector<unsigned char> idx(std::size_t(W) * H * Z);
    for (auto& v : idx)
      v = rng() & 0xFF;
    std::vector<uint16_t> cmap(3 * 256);
    for (int i = 0; i < 256; ++i)
    {
      cmap[i] = uint16_t(eightBit ? (255 - i) * 257 : i * 100 + 7);
      cmap[256 + i] = uint16_t(eightBit ? (i / 2) * 257 : 65535 - i * 3);
      cmap[512 + i] = uint16_t(eightBit ? ((i * 7) & 255) * 257 : i);
    }
    TiffWriteOptions po;
    po.type = SampleType::UInt8;
    po.width = W;
    po.height = H;
    po.photometric = PHOTOMETRIC_PALETTE;
    po.colormap = cmap;
    const std::string p2 = (dir / (eightBit ? "pal8.tif" : "pal16.tif")).string();
    ASSERT_TRUE(write_tiff(p2, po, Z, idx.data(), err)) << err;
    TiffStack ps;
    ASSERT_TRUE(ps.open(p2)) << ps.error();
    EXPECT_TRUE(ps.info().palette);
    EXPECT_EQ(ps.info().channels, 3);
    EXPECT_EQ(ps.info().type, eightBit ? SampleType::UInt8 : SampleType::UInt16);
    auto got = read_all(ps, r);
    const std::size_t ss = eightBit ? 1 : 2;
    ASSERT_EQ(got.size(), idx.size() * 3 * ss);
    for (std::size_t i = 0; i < idx.size(); ++i)
      for (int c = 0; c < 3; ++c)
      {
        const uint16_t want16 = cmap[c * 256 + idx[i]];
        uint16_t v;
        if (eightBit)
          v = got[i * 3 + c];
        else
          std::memcpy(&v, &got[(i * 3 + c) * 2], 2);
        ASSERT_EQ(v, eightBit ? want16 / 257 : want16) << "voxel " << i << " channel " << c;
      }
  }
}

TEST(TiffStack, ImageJHyperstack)
{
  const fs::path dir = temp_dir("imagej");
  const int W = 12, H = 10, C = 3, Z = 4, T = 2;
  // Page p = t*Z*C + z*C + c holds the value 1000*c + 100*z + 10*t + (x+y)%10.
  std::vector<uint16_t> data(std::size_t(W) * H * C * Z * T);
  for (int t = 0; t < T; ++t)
    for (int z = 0; z < Z; ++z)
      for (int c = 0; c < C; ++c)
        for (int y = 0; y < H; ++y)
          for (int x = 0; x < W; ++x)
          {
            const std::size_t page = std::size_t(t) * Z * C + z * C + c;
            data[(page * H + y) * W + x] = uint16_t(1000 * c + 100 * z + 10 * t + (x + y) % 10);
          }
  TiffWriteOptions o;
  o.type = SampleType::UInt16;
  o.width = W;
  o.height = H;
  o.description = "ImageJ=1.54f\nimages=24\nchannels=3\nslices=4\nframes=2\nhyperstack=true\n"
                  "mode=composite\nunit=\\u00B5m\nspacing=0.5\nfinterval=2.5\nloop=false\n";
  o.xResolution = 1.0 / 0.125; // pixels per micrometre
  o.yResolution = 1.0 / 0.25;
  o.resolutionUnit = RESUNIT_NONE;
  const std::string path = (dir / "hyper.tif").string();
  std::string err;
  ASSERT_TRUE(write_tiff(path, o, C * Z * T, data.data(), err)) << err;

  TiffStack s;
  ASSERT_TRUE(s.open(path)) << s.error();
  const StackInfo& info = s.info();
  EXPECT_EQ(info.layout, "ImageJ hyperstack");
  EXPECT_EQ(info.channels, C);
  EXPECT_EQ(info.depth, Z);
  EXPECT_EQ(info.timeSteps, T);
  EXPECT_EQ(info.unit, "um");
  EXPECT_EQ(info.spacingSource, SpacingSource::ImageJ);
  EXPECT_DOUBLE_EQ(info.spacing[0], 0.125);
  EXPECT_DOUBLE_EQ(info.spacing[1], 0.25);
  EXPECT_DOUBLE_EQ(info.spacing[2], 0.5);
  EXPECT_DOUBLE_EQ(info.timeInterval, 2.5);
  for (int t = 0; t < T; ++t)
  {
    ReadRequest r;
    r.timeStep = t;
    r.flipY = false;
    std::vector<uint16_t> out(s.output_bytes(r) / 2);
    ASSERT_TRUE(s.read(r, out.data())) << s.error();
    for (int z = 0; z < Z; ++z)
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          for (int c = 0; c < C; ++c)
            ASSERT_EQ(out[((std::size_t(z) * H + y) * W + x) * C + c],
              uint16_t(1000 * c + 100 * z + 10 * t + (x + y) % 10));
  }
  // Channel 1 skipped: components are channels 0 and 2.
  ReadRequest r;
  r.channelEnabled = { true, false, true };
  r.flipY = false;
  std::vector<uint16_t> out(s.output_bytes(r) / 2);
  ASSERT_EQ(out.size(), std::size_t(W) * H * Z * 2);
  ASSERT_TRUE(s.read(r, out.data())) << s.error();
  EXPECT_EQ(out[0], 0);
  EXPECT_EQ(out[1], 2000);
  ReadRequest bad;
  bad.timeStep = T;
  std::vector<uint16_t> none(1);
  EXPECT_FALSE(s.read(bad, none.data()));
  EXPECT_EQ(s.error_code(), StackError::BadRequest);
}

TEST(TiffStack, OmeTiffDimensionOrders)
{
  const fs::path dir = temp_dir("ome");
  const int W = 8, H = 6, C = 2, Z = 3, T = 2;
  for (const std::string order : { "XYZCT", "XYCZT", "XYTZC", "XYZTC" })
  {
    SCOPED_TRACE(order);
    // Page index for (c, z, t) in this order: first letter after XY varies fastest.
    auto page_of = [&](int c, int z, int t) {
      std::size_t idx = 0, stride = 1;
      for (int i = 2; i < 5; ++i)
      {
        const int v = order[i] == 'C' ? c : order[i] == 'Z' ? z : t;
        const int n = order[i] == 'C' ? C : order[i] == 'Z' ? Z : T;
        idx += v * stride;
        stride *= n;
      }
      return idx;
    };
    std::vector<float> data(std::size_t(W) * H * C * Z * T);
    for (int c = 0; c < C; ++c)
      for (int z = 0; z < Z; ++z)
        for (int t = 0; t < T; ++t)
          for (int i = 0; i < W * H; ++i)
            data[page_of(c, z, t) * W * H + i] = float(100 * c + 10 * z + t) + i * 0.001f;
    TiffWriteOptions o;
    o.type = SampleType::Float32;
    o.width = W;
    o.height = H;
    o.description = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                    "<OME xmlns=\"http://www.openmicroscopy.org/Schemas/OME/2016-06\">"
                    "<Image ID=\"Image:0\"><Pixels ID=\"Pixels:0\" DimensionOrder=\"" + order +
      "\" Type=\"float\" SizeX=\"8\" SizeY=\"6\" SizeZ=\"3\" SizeC=\"2\" SizeT=\"2\" "
      "PhysicalSizeX=\"0.65\" PhysicalSizeY=\"0.65\" PhysicalSizeZ=\"2000\" PhysicalSizeZUnit=\"nm\" "
      "TimeIncrement=\"500\" TimeIncrementUnit=\"ms\">"
      "<Channel ID=\"Channel:0:0\" SamplesPerPixel=\"1\"/><Channel ID=\"Channel:0:1\" SamplesPerPixel=\"1\"/>"
      "<TiffData/></Pixels></Image></OME>";
    const std::string path = (dir / ("o" + order + ".ome.tif")).string();
    std::string err;
    ASSERT_TRUE(write_tiff(path, o, C * Z * T, data.data(), err)) << err;
    TiffStack s;
    ASSERT_TRUE(s.open(path)) << s.error();
    EXPECT_EQ(s.info().layout, "OME-TIFF");
    EXPECT_EQ(s.info().channels, C);
    EXPECT_EQ(s.info().depth, Z);
    EXPECT_EQ(s.info().timeSteps, T);
    EXPECT_NEAR(s.info().spacing[0], 0.65, 1e-12);
    EXPECT_NEAR(s.info().spacing[2], 2.0, 1e-12);
    EXPECT_NEAR(s.info().timeInterval, 0.5, 1e-12);
    for (int t = 0; t < T; ++t)
    {
      ReadRequest r;
      r.timeStep = t;
      r.flipY = false;
      std::vector<float> out(s.output_bytes(r) / 4);
      ASSERT_TRUE(s.read(r, out.data())) << s.error();
      for (int z = 0; z < Z; ++z)
        for (int i = 0; i < W * H; ++i)
          for (int c = 0; c < C; ++c)
            ASSERT_EQ(out[(std::size_t(z) * W * H + i) * C + c], float(100 * c + 10 * z + t) + i * 0.001f);
    }
  }
}

TEST(TiffStack, ResolutionSpacing)
{
  const fs::path dir = temp_dir("resolution");
  std::vector<uint8_t> data(4 * 4 * 2, 7);
  TiffWriteOptions o;
  o.type = SampleType::UInt8;
  o.width = o.height = 4;
  o.xResolution = 10000; // pixels per cm → 1 µm
  o.yResolution = 5000;  // → 2 µm
  o.resolutionUnit = RESUNIT_CENTIMETER;
  std::string err;
  const std::string p = (dir / "cm.tif").string();
  ASSERT_TRUE(write_tiff(p, o, 2, data.data(), err)) << err;
  TiffStack s;
  std::vector<StackMessage> msgs;
  s.set_message_handler([&](const StackMessage& m) { msgs.push_back(m); });
  ASSERT_TRUE(s.open(p)) << s.error();
  EXPECT_EQ(s.info().spacingSource, SpacingSource::Resolution);
  EXPECT_NEAR(s.info().spacing[0], 1.0, 1e-9);
  EXPECT_NEAR(s.info().spacing[1], 2.0, 1e-9);
  EXPECT_EQ(s.info().unit, "um");
  // No z spacing in the file: the reader says what it assumed.
  EXPECT_TRUE(std::any_of(msgs.begin(), msgs.end(),
    [](const StackMessage& m) { return !m.isError && m.text.find("z spacing") != std::string::npos; }));

  o.resolutionUnit = RESUNIT_INCH;
  o.xResolution = o.yResolution = 254; // 100 µm
  const std::string p2 = (dir / "inch.tif").string();
  ASSERT_TRUE(write_tiff(p2, o, 2, data.data(), err)) << err;
  TiffStack s2;
  ASSERT_TRUE(s2.open(p2)) << s2.error();
  EXPECT_NEAR(s2.info().spacing[0], 100.0, 1e-9);

  o.resolutionUnit = RESUNIT_NONE;
  const std::string p3 = (dir / "none.tif").string();
  ASSERT_TRUE(write_tiff(p3, o, 2, data.data(), err)) << err;
  TiffStack s3;
  ASSERT_TRUE(s3.open(p3)) << s3.error();
  EXPECT_EQ(s3.info().spacingSource, SpacingSource::Default);
  EXPECT_EQ(s3.info().unit, "pixel");
  EXPECT_DOUBLE_EQ(s3.info().spacing[0], 1.0);
}

TEST(TiffStack, SeriesFolderSortsNaturally)
{
  const fs::path dir = temp_dir("series");
  const int W = 5, H = 4;
  std::string err;
  // Written in scrambled order; slice k holds the value k everywhere.
  for (int k : { 10, 2, 1, 0, 11, 3 })
  {
    std::vector<uint16_t> page(W * H, uint16_t(k));
    TiffWriteOptions o;
    o.type = SampleType::UInt16;
    o.width = W;
    o.height = H;
    ASSERT_TRUE(write_tiff((dir / ("slice_z" + std::to_string(k) + ".tif")).string(), o, 1, page.data(), err)) << err;
  }
  std::ofstream(dir / "notes.txt") << "not a tiff, ignored by extension";
  TiffStack s;
  ASSERT_TRUE(s.open(dir.string())) << s.error();
  EXPECT_EQ(s.info().depth, 6);
  EXPECT_EQ(s.info().layout, "TIFF series");
  std::vector<uint16_t> out(s.output_bytes(ReadRequest()) / 2);
  ASSERT_TRUE(s.read(ReadRequest(), out.data()));
  const int want[] = { 0, 1, 2, 3, 10, 11 };
  for (int z = 0; z < 6; ++z)
    EXPECT_EQ(out[std::size_t(z) * W * H], want[z]);

  // An explicit list is used in the order given.
  TiffStack e;
  ASSERT_TRUE(e.open(std::vector<std::string>{ (dir / "slice_z11.tif").string(), (dir / "slice_z0.tif").string() }));
  std::vector<uint16_t> out2(e.output_bytes(ReadRequest()) / 2);
  ASSERT_TRUE(e.read(ReadRequest(), out2.data()));
  EXPECT_EQ(out2[0], 11);
  EXPECT_EQ(out2[W * H], 0);
}

TEST(TiffStack, SubExtentEqualsWholeAndResamplingMatchesBruteForce)
{
  const fs::path dir = temp_dir("extent");
  const int W = 29, H = 17, Z = 7, C = 2;
  auto data = random_bytes(std::size_t(W) * H * Z * C, 9, SampleType::UInt16);
  TiffWriteOptions o;
  o.type = SampleType::UInt16;
  o.width = W;
  o.height = H;
  o.samplesPerPixel = C;
  o.tileWidth = o.tileHeight = 16;
  o.compression = COMPRESSION_LZW;
  std::string err;
  const std::string p = (dir / "e.tif").string();
  ASSERT_TRUE(write_tiff(p, o, Z, data.data(), err)) << err;
  TiffStack s;
  ASSERT_TRUE(s.open(p)) << s.error();
  for (bool flip : { true, false })
  {
    SCOPED_TRACE(flip);
    ReadRequest whole;
    whole.flipY = flip;
    auto all = read_all(s, whole);
    const int ext[6] = { 3, 20, 5, 16, 2, 4 };
    ReadRequest sub = whole;
    sub.extent.assign(ext, ext + 6);
    std::vector<uint16_t> part(s.output_bytes(sub) / 2);
    ASSERT_TRUE(s.read(sub, part.data())) << s.error();
    const auto* a = reinterpret_cast<const uint16_t*>(all.data());
    std::size_t i = 0;
    for (int z = ext[4]; z <= ext[5]; ++z)
      for (int y = ext[2]; y <= ext[3]; ++y)
        for (int x = ext[0]; x <= ext[1]; ++x)
          for (int c = 0; c < C; ++c)
            ASSERT_EQ(part[i++], a[((std::size_t(z) * H + y) * W + x) * C + c]);

    // Resampling, brute force from the full-resolution array (partial last blocks kept).
    const int f[3] = { 3, 2, 2 };
    for (ResampleMode mode : { ResampleMode::Mean, ResampleMode::Nearest })
    {
      ReadRequest rr = whole;
      std::copy(f, f + 3, rr.resample);
      rr.mode = mode;
      int dims[3];
      TiffStack::output_dimensions(s.info(), f, dims);
      ASSERT_EQ(dims[0], 10);
      ASSERT_EQ(dims[1], 9);
      ASSERT_EQ(dims[2], 4);
      std::vector<uint16_t> res(s.output_bytes(rr) / 2);
      ASSERT_EQ(res.size(), std::size_t(dims[0]) * dims[1] * dims[2] * C);
      ASSERT_TRUE(s.read(rr, res.data())) << s.error();
      for (int oz = 0; oz < dims[2]; ++oz)
        for (int oy = 0; oy < dims[1]; ++oy)
          for (int ox = 0; ox < dims[0]; ++ox)
            for (int c = 0; c < C; ++c)
            {
              double sum = 0;
              int n = 0;
              for (int z = oz * f[2]; z < std::min(Z, oz * f[2] + f[2]); ++z)
                for (int y = oy * f[1]; y < std::min(H, oy * f[1] + f[1]); ++y)
                  for (int x = ox * f[0]; x < std::min(W, ox * f[0] + f[0]); ++x)
                  {
                    const uint16_t v = a[((std::size_t(z) * H + y) * W + x) * C + c];
                    if (mode == ResampleMode::Nearest && n > 0)
                      continue;
                    sum += v;
                    ++n;
                  }
              const uint16_t want = uint16_t(std::nearbyint(sum / n));
              ASSERT_EQ(res[((std::size_t(oz) * dims[1] + oy) * dims[0] + ox) * C + c], want)
                << ox << "," << oy << "," << oz << " c" << c;
            }
    }
  }
}

// Whole-width requests of strip files decode strips straight into the output; strips cut by
// the request's first and last rows go through a buffer. Both must give the same voxels.
TEST(TiffStack, WholeRowRequestsAcrossPartialStrips)
{
  const fs::path dir = temp_dir("direct");
  const int W = 13, H = 23, Z = 4;
  // Uncompressed strips are copied from the file's memory map by the reader itself; deflated
  // ones are decoded by libtiff. Both paths must agree with what was written.
  for (uint16_t compression : { uint16_t(COMPRESSION_NONE), uint16_t(COMPRESSION_ADOBE_DEFLATE) })
  for (int spp : { 1, 3 })
  {
    SCOPED_TRACE(compression);
    auto data = random_bytes(std::size_t(W) * H * Z * spp, 21 + spp, SampleType::Int16);
    TiffWriteOptions o;
    o.type = SampleType::Int16;
    o.width = W;
    o.height = H;
    o.samplesPerPixel = spp;
    o.rowsPerStrip = 4;
    o.compression = compression;
    std::string err;
    const std::string p = (dir / ("d" + std::to_string(spp) + "_" + std::to_string(compression) + ".tif")).string();
    ASSERT_TRUE(write_tiff(p, o, Z, data.data(), err)) << err;
    TiffStack s;
    ASSERT_TRUE(s.open(p)) << s.error();
    for (int y0 : { 0, 3, 4, 9 })
      for (int y1 : { 3, 7, 17, 22 })
      {
        if (y1 < y0)
          continue;
        ReadRequest r;
        r.extent = { 0, W - 1, y0, y1, 1, 3 };
        std::vector<int16_t> out(s.output_bytes(r) / 2);
        ASSERT_TRUE(s.read(r, out.data())) << s.error();
        const auto* a = reinterpret_cast<const int16_t*>(data.data());
        std::size_t i = 0;
        for (int z = 1; z <= 3; ++z)
          for (int y = y0; y <= y1; ++y)
            for (int x = 0; x < W; ++x)
              for (int c = 0; c < spp; ++c)
                ASSERT_EQ(out[i++], a[((std::size_t(z) * H + y) * W + x) * spp + c]) << y0 << ".." << y1;
      }
  }
}

namespace
{
// Overwrites the stored bytes of strip/tile `unit` of page `page` with garbage.
void smash_unit(const std::string& path, int page, uint32_t unit)
{
  TIFF* tif = TIFFOpen(path.c_str(), "r");
  ASSERT_NE(tif, nullptr);
  ASSERT_TRUE(TIFFSetDirectory(tif, tdir_t(page)));
  const uint64_t off = TIFFGetStrileOffset(tif, unit);
  const uint64_t len = TIFFGetStrileByteCount(tif, unit);
  TIFFClose(tif);
  ASSERT_GT(len, 0u);
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(std::streamoff(off));
  std::vector<char> junk(std::size_t(len), char(0xA5));
  f.write(junk.data(), std::streamsize(junk.size()));
}
} // namespace

// Proof that only what is asked for is decoded: corrupt what is not asked for; reading still works.
TEST(TiffStack, ReadsOnlyRequestedStripsPagesAndChannels)
{
  const fs::path dir = temp_dir("onlyasked");
  const int W = 16, H = 32, Z = 4;
  auto data = random_bytes(std::size_t(W) * H * Z * 3, 3, SampleType::UInt8);
  TiffWriteOptions o;
  o.type = SampleType::UInt8;
  o.width = W;
  o.height = H;
  o.samplesPerPixel = 3;
  o.planarSeparate = true;
  o.rowsPerStrip = 8;
  o.compression = COMPRESSION_LZW;
  std::string err;
  const std::string p = (dir / "planar.tif").string();
  ASSERT_TRUE(write_tiff(p, o, Z, data.data(), err)) << err;
  // Planar: strips of sample s start at s * (H / 8). Smash channel 2 on every page, and on
  // page 3 the first strip of channel 0 (file rows 0..7 = top rows).
  for (int z = 0; z < Z; ++z)
    for (uint32_t k = 0; k < 4; ++k)
      smash_unit(p, z, 2 * 4 + k);
  smash_unit(p, 3, 0);

  TiffStack s;
  std::vector<StackMessage> msgs;
  s.set_message_handler([&](const StackMessage& m) { msgs.push_back(m); });
  ASSERT_TRUE(s.open(p)) << s.error();
  ReadRequest r;
  r.channelEnabled = { true, true, false };
  r.flipY = false;
  r.extent = { 0, W - 1, 8, H - 1, 0, Z - 1 }; // skips file rows 0..7
  std::vector<uint8_t> out(s.output_bytes(r));
  ASSERT_TRUE(s.read(r, out.data())) << s.error();
  std::size_t i = 0;
  for (int z = 0; z < Z; ++z)
    for (int y = 8; y < H; ++y)
      for (int x = 0; x < W; ++x)
        for (int c = 0; c < 2; ++c)
          ASSERT_EQ(out[i++], data[((std::size_t(z) * H + y) * W + x) * 3 + c]);

  // Asking for the smashed data fails clearly, naming file, page and strip.
  ReadRequest all;
  all.flipY = false;
  std::vector<uint8_t> whole(s.output_bytes(all));
  EXPECT_FALSE(s.read(all, whole.data()));
  EXPECT_EQ(s.error_code(), StackError::Corrupt);
  EXPECT_NE(s.error().find(p), std::string::npos) << s.error();
  EXPECT_NE(s.error().find("page"), std::string::npos) << s.error();
  EXPECT_NE(s.error().find("strip"), std::string::npos) << s.error();
  // libtiff's own message reached the handler.
  EXPECT_TRUE(std::any_of(msgs.begin(), msgs.end(),
    [](const StackMessage& m) { return m.text.find("libtiff") != std::string::npos; }));
}

TEST(TiffStack, BadInputGivesClearErrors)
{
  const fs::path dir = temp_dir("bad");
  std::string err;
  {
    TiffStack s;
    EXPECT_FALSE(s.open((dir / "missing.tif").string()));
    EXPECT_EQ(s.error_code(), StackError::FileNotFound);
    EXPECT_NE(s.error().find("missing.tif"), std::string::npos);
  }
  {
    fs::create_directories(dir / "empty");
    TiffStack s;
    EXPECT_FALSE(s.open((dir / "empty").string()));
    EXPECT_EQ(s.error_code(), StackError::CannotOpen);
    EXPECT_NE(s.error().find("no .tif"), std::string::npos);
  }
  {
    std::ofstream(dir / "text.tif") << "hello, I am not a TIFF at all";
    TiffStack s;
    EXPECT_FALSE(s.open((dir / "text.tif").string()));
    EXPECT_EQ(s.error_code(), StackError::NotTiff);
    std::ofstream(dir / "tiny.tif") << "II";
    EXPECT_FALSE(s.open((dir / "tiny.tif").string()));
    EXPECT_EQ(s.error_code(), StackError::NotTiff);
  }
  const int W = 64, H = 64, Z = 6;
  auto data = random_bytes(std::size_t(W) * H * Z, 4, SampleType::UInt16);
  TiffWriteOptions o;
  o.type = SampleType::UInt16;
  o.width = W;
  o.height = H;
  const std::string good = (dir / "good.tif").string();
  ASSERT_TRUE(write_tiff(good, o, Z, random_bytes(std::size_t(W) * H * Z, 4, SampleType::UInt16).data(), err));
  {
    // Truncated: pixel data of the later pages is cut off (IFDs sit after each page's data in
    // libtiff's files, so cutting also loses directories; both must give an error, not garbage).
    const auto size = fs::file_size(good);
    for (double frac : { 0.3, 0.6, 0.95 })
    {
      SCOPED_TRACE(frac);
      const fs::path cut = dir / "cut.tif";
      fs::copy_file(good, cut, fs::copy_options::overwrite_existing);
      fs::resize_file(cut, std::uintmax_t(size * frac));
      TiffStack s;
      bool ok = s.open(cut.string());
      if (ok)
      {
        std::vector<unsigned char> out(s.output_bytes(ReadRequest()));
        ok = s.read(ReadRequest(), out.data());
      }
      // Never a silently shorter or garbage stack.
      EXPECT_FALSE(ok);
      EXPECT_EQ(s.error_code(), StackError::Corrupt) << s.error();
      EXPECT_NE(s.error().find("cut.tif"), std::string::npos) << s.error();
    }
  }
  {
    // Corrupt compressed data.
    TiffWriteOptions lz = o;
    lz.compression = COMPRESSION_LZW;
    lz.rowsPerStrip = 16;
    const std::string p = (dir / "corrupt.tif").string();
    ASSERT_TRUE(write_tiff(p, lz, Z, data.data(), err));
    smash_unit(p, 2, 1);
    TiffStack s;
    ASSERT_TRUE(s.open(p));
    std::vector<unsigned char> out(s.output_bytes(ReadRequest()));
    EXPECT_FALSE(s.read(ReadRequest(), out.data()));
    EXPECT_EQ(s.error_code(), StackError::Corrupt);
    EXPECT_NE(s.error().find("page 2"), std::string::npos) << s.error();
  }
  {
    // Pages that differ in size and in type, within one file and across a series.
    const std::string a = (dir / "a.tif").string(), b = (dir / "b.tif").string(), c = (dir / "c.tif").string();
    ASSERT_TRUE(write_tiff(a, o, 1, data.data(), err));
    TiffWriteOptions small = o;
    small.width = 32;
    ASSERT_TRUE(write_tiff(b, small, 1, data.data(), err));
    TiffWriteOptions other = o;
    other.type = SampleType::Float32;
    ASSERT_TRUE(write_tiff(c, other, 1, data.data(), err));
    TiffStack s;
    EXPECT_FALSE(s.open(std::vector<std::string>{ a, b }));
    EXPECT_EQ(s.error_code(), StackError::Inconsistent);
    EXPECT_NE(s.error().find("b.tif"), std::string::npos) << s.error();
    EXPECT_NE(s.error().find("32x64"), std::string::npos) << s.error();
    EXPECT_FALSE(s.open(std::vector<std::string>{ a, c }));
    EXPECT_EQ(s.error_code(), StackError::Inconsistent);
    // Mixed pages inside one multipage file.
    const std::string mixed = (dir / "mixed.tif").string();
    {
      TIFF* tif = TIFFOpen(mixed.c_str(), "w");
      ASSERT_NE(tif, nullptr);
      for (int page = 0; page < 3; ++page)
      {
        const uint32_t w = page == 2 ? 8 : 16;
        TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, w);
        TIFFSetField(tif, TIFFTAG_IMAGELENGTH, 4u);
        TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 8);
        TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        std::vector<uint8_t> row(w, 1);
        for (uint32_t r = 0; r < 4; ++r)
          TIFFWriteScanline(tif, row.data(), r, 0);
        TIFFWriteDirectory(tif);
      }
      TIFFClose(tif);
    }
    // Pages after the first of one file are checked as they are read (opening stays cheap).
    bool ok = s.open(mixed);
    if (ok)
    {
      std::vector<unsigned char> out(s.output_bytes(ReadRequest()));
      ok = s.read(ReadRequest(), out.data());
    }
    EXPECT_FALSE(ok);
    EXPECT_EQ(s.error_code(), StackError::Inconsistent);
    EXPECT_NE(s.error().find("page 2"), std::string::npos) << s.error();
  }
  {
    // ImageJ metadata that lies about the page count.
    TiffWriteOptions ij = o;
    ij.description = "ImageJ=1.54f\nimages=10\nchannels=2\nslices=5\n";
    const std::string p = (dir / "lying.tif").string();
    ASSERT_TRUE(write_tiff(p, ij, Z, data.data(), err));
    TiffStack s;
    EXPECT_FALSE(s.open(p));
    EXPECT_EQ(s.error_code(), StackError::Inconsistent);
    EXPECT_NE(s.error().find("images=10"), std::string::npos) << s.error();
  }
  {
    // Over the memory limit: refused before any allocation.
    TiffStack s;
    s.set_memory_limit(W * H * 2 * 3); // three slices' worth
    ASSERT_TRUE(s.open(good));
    std::vector<unsigned char> out(16);
    EXPECT_FALSE(s.read(ReadRequest(), out.data()));
    EXPECT_EQ(s.error_code(), StackError::TooLarge);
    EXPECT_NE(s.error().find("memory limit"), std::string::npos);
    ReadRequest few;
    few.extent = { 0, W - 1, 0, H - 1, 0, 1 };
    std::vector<unsigned char> two(s.output_bytes(few));
    EXPECT_TRUE(s.read(few, two.data())) << s.error();
  }
  {
    // A lying header claiming a gigantic page: clear error, no huge allocation.
    const std::string p = (dir / "huge.tif").string();
    TIFF* tif = TIFFOpen(p.c_str(), "w");
    ASSERT_NE(tif, nullptr);
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, 1u << 20);
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, 1u << 20);
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, 16);
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, 1u << 20);
    TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    std::vector<uint8_t> tiny(64, 0);
    TIFFWriteRawStrip(tif, 0, tiny.data(), tmsize_t(tiny.size()));
    TIFFWriteDirectory(tif);
    TIFFClose(tif);
    TiffStack s;
    s.set_memory_limit(uint64_t(256) << 20);
    ASSERT_TRUE(s.open(p)) << s.error(); // the header itself is readable
    std::vector<unsigned char> out(16);
    EXPECT_FALSE(s.read(ReadRequest(), out.data()));
    EXPECT_EQ(s.error_code(), StackError::TooLarge);
  }
}

TEST(TiffStack, AbortStopsReading)
{
  const fs::path dir = temp_dir("abort");
  std::vector<uint8_t> data(16 * 16 * 10, 1);
  TiffWriteOptions o;
  o.type = SampleType::UInt8;
  o.width = o.height = 16;
  std::string err;
  const std::string p = (dir / "a.tif").string();
  ASSERT_TRUE(write_tiff(p, o, 10, data.data(), err));
  TiffStack s;
  ASSERT_TRUE(s.open(p));
  int calls = 0;
  double last = 0;
  ReadRequest r;
  r.progress = [&](double f) {
    EXPECT_GT(f, last);
    last = f;
    return ++calls < 3;
  };
  std::vector<uint8_t> out(s.output_bytes(r));
  EXPECT_FALSE(s.read(r, out.data()));
  EXPECT_EQ(s.error_code(), StackError::Aborted);
  EXPECT_EQ(calls, 3);
  ReadRequest full;
  int n = 0;
  full.progress = [&](double f) {
    ++n;
    last = f;
    return true;
  };
  EXPECT_TRUE(s.read(full, out.data()));
  EXPECT_EQ(n, 10);
  EXPECT_DOUBLE_EQ(last, 1.0);
}

TEST(TiffStack, ReadingNeverModifiesTheInput)
{
  const fs::path dir = temp_dir("readonly");
  auto data = random_bytes(20 * 20 * 3, 8, SampleType::UInt16);
  TiffWriteOptions o;
  o.type = SampleType::UInt16;
  o.width = o.height = 20;
  o.compression = COMPRESSION_ADOBE_DEFLATE;
  std::string err;
  const std::string p = (dir / "ro.tif").string();
  ASSERT_TRUE(write_tiff(p, o, 3, data.data(), err));
  auto slurp = [](const std::string& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string before = slurp(p);
  const auto mtime = fs::last_write_time(p);
  ASSERT_EQ(chmod(p.c_str(), 0444), 0);
  TiffStack s;
  ASSERT_TRUE(s.open(p)) << s.error();
  auto out = read_all(s);
  EXPECT_EQ(slurp(p), before);
  EXPECT_EQ(fs::last_write_time(p), mtime);
  chmod(p.c_str(), 0644);
}

TEST(StackMetadata, Units)
{
  double s = 0;
  EXPECT_TRUE(micrometres_per_unit("micron", s));
  EXPECT_DOUBLE_EQ(s, 1);
  EXPECT_TRUE(micrometres_per_unit("\\u00B5m", s));
  EXPECT_DOUBLE_EQ(s, 1);
  EXPECT_TRUE(micrometres_per_unit("\xC2\xB5m", s));
  EXPECT_DOUBLE_EQ(s, 1);
  EXPECT_TRUE(micrometres_per_unit("nm", s));
  EXPECT_DOUBLE_EQ(s, 1e-3);
  EXPECT_TRUE(micrometres_per_unit("mm", s));
  EXPECT_DOUBLE_EQ(s, 1e3);
  EXPECT_TRUE(micrometres_per_unit("\xC3\x85", s));
  EXPECT_DOUBLE_EQ(s, 1e-4);
  EXPECT_FALSE(micrometres_per_unit("pixel", s));
  EXPECT_FALSE(micrometres_per_unit("parsec", s));
}

TEST(StackMetadata, RejectsContradictions)
{
  StackLayout L;
  std::string err;
  EXPECT_FALSE(parse_stack_layout("ImageJ=1.5\nimages=12\nchannels=5\nslices=2\n", 12, 1, L, err));
  EXPECT_FALSE(parse_stack_layout("ImageJ=1.5\nimages=-3\n", 3, 1, L, err));
  EXPECT_FALSE(parse_stack_layout("ImageJ=1.5\nchannels=99999999999\n", 3, 1, L, err));
  EXPECT_TRUE(parse_stack_layout("ImageJ=1.5\nimages=12\nchannels=3\nslices=4\n", 12, 1, L, err)) << err;
  EXPECT_EQ(L.sizeC, 3);
  EXPECT_EQ(L.sizeZ, 4);
  const std::string ome = "<?xml version=\"1.0\"?><OME><Image><Pixels DimensionOrder=\"XYZCT\" "
                          "SizeX=\"4\" SizeY=\"4\" SizeZ=\"3\" SizeC=\"3\" SizeT=\"1\"/></Image></OME>";
  EXPECT_FALSE(parse_stack_layout(ome, 5, 1, L, err)); // fewer pages than planes
  EXPECT_TRUE(parse_stack_layout(ome, 9, 1, L, err)) << err;
  EXPECT_TRUE(parse_stack_layout(ome, 3, 3, L, err)) << err; // RGB pages: SizeC counts samples
  EXPECT_EQ(L.sizeC, 1);
  EXPECT_FALSE(parse_stack_layout(ome, 9, 2, L, err));       // 3 channels not a multiple of 2
  std::string bad = ome;
  bad.replace(bad.find("XYZCT"), 5, "XYZZT");
  EXPECT_FALSE(parse_stack_layout(bad, 9, 1, L, err));
  // Plain descriptions are not metadata.
  EXPECT_TRUE(parse_stack_layout("a scan of something", 9, 1, L, err));
  EXPECT_EQ(L.kind, StackLayout::Plain);
}
