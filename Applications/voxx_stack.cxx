// voxx-stack: read a microscopy TIFF stack (or generate the built-in sample), summarise it,
// write it as VTK XML image data, and render it offscreen with vtkVoxxRayCastMapper: one PNG per
// blend mode and an orbit movie (MP4 through the ffmpeg program when it is on PATH, else AVI).
#include "Phantom/NucleiPhantom.h"
#include "TiffStack.h"
#include "voxx_render.h"
#include "vtkVoxxCMapSegmenter.h"
#include "vtkVoxxConvolution.h"
#include "vtkVoxxTIFFStackReader.h"

#include "vtkDelimitedTextWriter.h"
#include "vtkTable.h"

#include "vtkDataArray.h"
#include "vtkErrorCode.h"
#include "vtkFieldData.h"
#include "vtkIdTypeArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkXMLImageDataWriter.h"

#include <tiffio.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace
{
void usage()
{
  std::cout
    << "usage: voxx-stack [STACK] [--out DIR] [--channels 0,2] [--resample fx,fy,fz]\n"
       "                  [--spacing x,y,z] [--time t]\n"
       "                  [--no-render] [--size N] [--frames N] [--fps N]\n"
       "                  [--blend composite|maximum|average|all] [--movie auto|mp4|avi|none]\n"
       "                  [--segment-channel C|none] [--threshold T] [--min-region N]\n"
       "                  [--no-split]\n"
       "Reads a TIFF stack (multipage TIFF or folder of TIFFs), prints a summary and writes\n"
       "DIR/summary.json and DIR/stack.vti (DIR defaults to ./out). Without STACK, generates\n"
       "the built-in sample stack DIR/sample_stack.tif first.\n"
       "Then renders the volume offscreen (needs an X display; xvfb-run -a works) with\n"
       "vtkVoxxRayCastMapper, one colour per channel with automatic contrast, into\n"
       "DIR/render_<blend>.png (N x N pixels, default 768) for each blend mode (default all three)\n"
       "and an orbit movie of N frames (default 72, a full turn; 0 = none) at --fps (default 24)\n"
       "in the first blend mode: DIR/orbit.mp4 (H.264) when the ffmpeg program is on PATH, else\n"
       "DIR/orbit.avi (Motion-JPEG, vtkFFMPEGWriter). --movie mp4|avi forces one, none skips it.\n"
       "Segmentation (before rendering): channel C (default 0) Gaussian-smoothed (sigma 1 voxel),\n"
       "then vtkVoxxCMapSegmenter by intensity difference with threshold T (default: 45% of\n"
       "the smoothed channel's range above its median) and regions of at least N voxels\n"
       "(default 100), regions that are no ellipsoid (objects in contact) split at the necks of\n"
       "their distance transform (SplitTouching; --no-split keeps them merged):\n"
       "DIR/regions.csv (the region table: size, intensity, ellipsoid fill, Euler characteristic,\n"
       "Betti numbers, parent) and DIR/regions.vti (RegionId). --segment-channel none skips it.\n"
       "--no-render stops after reading and segmenting.\n";
}

bool parse_list(const std::string& s, std::vector<double>& v)
{
  std::stringstream in(s);
  std::string item;
  v.clear();
  while (std::getline(in, item, ','))
  {
    char* end = nullptr;
    const double d = std::strtod(item.c_str(), &end);
    if (item.empty() || !end || *end)
      return false;
    v.push_back(d);
  }
  return !v.empty();
}

std::string json_escape(const std::string& s)
{
  std::string o;
  for (char c : s)
  {
    if (c == '"' || c == '\\')
      o += '\\';
    if (static_cast<unsigned char>(c) < 0x20)
    {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      o += buf;
      continue;
    }
    o += c;
  }
  return o;
}

// The built-in sample: two channels (nuclear stain, envelope) of a noisy nuclei phantom.
bool write_sample(const std::string& path, std::string& error)
{
  voxx::NucleiPhantomParams p;
  p.dims[0] = 256;
  p.dims[1] = 256;
  p.dims[2] = 64;
  p.spacing[0] = p.spacing[1] = 0.2;
  p.spacing[2] = 0.5;
  p.numberOfNuclei = 20;
  p.radiusMin = 3.0;
  p.radiusMax = 6.0;
  p.numberOfChannels = 2;
  p.generateLabels = false;
  p.seed = 2016;
  voxx::NucleiPhantom ph;
  if (!voxx::generate_nuclei_phantom(p, ph, error))
    return false;
  voxx::TiffWriteOptions o;
  o.type = voxx::SampleType::UInt16;
  o.width = p.dims[0];
  o.height = p.dims[1];
  o.compression = COMPRESSION_LZW;
  o.predictor = 2;
  o.xResolution = 1.0 / p.spacing[0];
  o.yResolution = 1.0 / p.spacing[1];
  std::ostringstream d;
  d << "ImageJ=1.54f\nimages=" << p.dims[2] * 2 << "\nchannels=2\nslices=" << p.dims[2]
    << "\nhyperstack=true\nmode=composite\nunit=micron\nspacing=" << p.spacing[2] << "\n";
  o.description = d.str();
  // ImageJ order: channel fastest, so page (z, c) holds channel c of slice z.
  const std::size_t plane = std::size_t(p.dims[0]) * p.dims[1];
  std::vector<uint16_t> pages(plane * p.dims[2] * 2);
  for (int z = 0; z < p.dims[2]; ++z)
    for (int c = 0; c < 2; ++c)
      for (std::size_t i = 0; i < plane; ++i)
        pages[(std::size_t(z) * 2 + c) * plane + i] = ph.intensities[(std::size_t(z) * plane + i) * 2 + c];
  return voxx::write_tiff(path, o, p.dims[2] * 2, pages.data(), error);
}
} // namespace

// Smooths one channel (Gaussian, sigma 1 voxel) and segments it on the topological map; writes
// DIR/regions.csv and DIR/regions.vti (through temporary names).
bool segment(vtkImageData* img, int channel, double threshold, int minimum, bool split, const std::string& outDir)
{
  vtkDataArray* s = img->GetPointData()->GetScalars();
  if (!s || channel >= s->GetNumberOfComponents())
  {
    std::cerr << "voxx-stack: cannot segment channel " << channel << ": the stack has "
              << (s ? s->GetNumberOfComponents() : 0) << " channel(s)\n";
    return false;
  }
  const auto t0 = std::chrono::steady_clock::now();
  // One channel as its own image.
  vtkNew<vtkImageData> one;
  one->CopyStructure(img);
  vtkSmartPointer<vtkDataArray> c = vtkSmartPointer<vtkDataArray>::Take(s->NewInstance());
  c->SetName("Channel");
  c->SetNumberOfTuples(s->GetNumberOfTuples());
  c->CopyComponent(0, s, channel);
  one->GetPointData()->SetScalars(c);
  vtkNew<vtkVoxxConvolution> smooth;
  smooth->SetInputData(one);
  smooth->SetKernelTypeToGaussian();
  const double* sp = img->GetSpacing();
  smooth->SetStandardDeviation(sp[0], sp[1], sp[2]); // one voxel
  smooth->SetOutputScalarType(vtkVoxxConvolution::OUTPUT_FLOAT);
  smooth->Update();
  vtkDataArray* sm = smooth->GetOutput()->GetPointData()->GetScalars();
  if (!sm)
  {
    std::cerr << "voxx-stack: smoothing channel " << channel << " failed\n";
    return false;
  }
  if (threshold <= 0)
  {
    // 45% of the range above the median: between a dark background and bright objects.
    std::vector<float> v(static_cast<std::size_t>(sm->GetNumberOfTuples()));
    for (vtkIdType i = 0; i < sm->GetNumberOfTuples(); ++i)
      v[std::size_t(i)] = float(sm->GetComponent(i, 0));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    const double median = v[v.size() / 2];
    double range[2];
    sm->GetRange(range, 0);
    threshold = 0.45 * (range[1] - median);
    if (!(threshold > 0))
      threshold = 1;
  }
  vtkNew<vtkVoxxCMapSegmenter> seg;
  seg->SetInputConnection(smooth->GetOutputPort());
  seg->SetMergeCriterionToIntensityDifference();
  seg->SetThreshold(threshold);
  seg->SetMinimumRegionSize(minimum);
  seg->SetSplitTouching(split);
  seg->SetGenerateMapGeometry(false);
  seg->Update();
  vtkTable* table = seg->GetRegionTable();
  if (!table || table->GetNumberOfRows() == 0)
  {
    std::cerr << "voxx-stack: segmentation of channel " << channel << " failed\n";
    return false;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Regions brighter than the threshold above the darkest region: the objects.
  double darkest = table->GetValueByName(0, "MeanIntensity").ToDouble();
  for (vtkIdType r = 1; r < table->GetNumberOfRows(); ++r)
    darkest = std::min(darkest, table->GetValueByName(r, "MeanIntensity").ToDouble());
  int objects = 0;
  for (vtkIdType r = 0; r < table->GetNumberOfRows(); ++r)
    objects += table->GetValueByName(r, "MeanIntensity").ToDouble() > darkest + threshold ? 1 : 0;
  std::error_code ec;
  const fs::path csv = fs::path(outDir) / "regions.csv";
  const fs::path rvti = fs::path(outDir) / "regions.vti";
  vtkNew<vtkDelimitedTextWriter> tw;
  const std::string tmpCsv = csv.string() + ".part";
  tw->SetFileName(tmpCsv.c_str());
  tw->SetInputData(table);
  tw->Write();
  if (tw->GetErrorCode() != vtkErrorCode::NoError || (fs::rename(tmpCsv, csv, ec), ec))
  {
    std::cerr << "voxx-stack: cannot write " << csv << "\n";
    fs::remove(tmpCsv, ec);
    return false;
  }
  vtkNew<vtkImageData> ids;
  ids->CopyStructure(img);
  ids->GetPointData()->SetScalars(seg->GetOutput()->GetPointData()->GetArray("RegionId"));
  vtkNew<vtkXMLImageDataWriter> w;
  const std::string tmpVti = rvti.string() + ".part.vti";
  w->SetFileName(tmpVti.c_str());
  w->SetInputData(ids);
  w->SetCompressorTypeToZLib();
  w->SetDataModeToBinary();
  if (!w->Write() || w->GetErrorCode() != vtkErrorCode::NoError || (fs::rename(tmpVti, rvti, ec), ec))
  {
    std::cerr << "voxx-stack: cannot write " << rvti << "\n";
    fs::remove(tmpVti, ec);
    return false;
  }
  vtkIdTypeArray* splits = vtkIdTypeArray::SafeDownCast(table->GetFieldData()->GetArray("Splits"));
  std::cout << "Segmented  channel " << channel << " (threshold " << threshold << ", regions of >= "
            << minimum << " voxels";
  if (splits && splits->GetNumberOfTuples() >= 3)
    std::cout << ", " << splits->GetValue(1) << " of " << splits->GetValue(0)
              << " non-ellipsoidal regions split";
  std::cout << "): " << table->GetNumberOfRows() << " regions, " << objects
            << " brighter than the background, in " << seconds << " s\n"
            << "Wrote      " << csv.string() << " and " << rvti.string() << "\n";
  return true;
}

int main(int argc, char* argv[])
{
  std::string input, outDir = "out";
  std::vector<double> channels, resample, spacing;
  double time = -1;
  bool render = true;
  int segmentChannel = 0;       // -1: no segmentation
  double segmentThreshold = 0; // 0: automatic
  int segmentMinimum = 100;
  bool segmentSplit = true;
  voxx_app::RenderOptions ro;
  std::string blend = "all";
  auto int_option = [](const std::string& v, int lo, int hi, int& out) {
    char* end = nullptr;
    const long n = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || !end || *end || n < lo || n > hi)
      return false;
    out = int(n);
    return true;
  };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc)
      {
        std::cerr << "voxx-stack: " << name << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "-h" || a == "--help")
    {
      usage();
      return 0;
    }
    else if (a == "--out")
      outDir = value("--out");
    else if (a == "--channels" && !parse_list(value("--channels"), channels))
    {
      std::cerr << "voxx-stack: --channels wants a comma-separated list of channel numbers\n";
      return 2;
    }
    else if (a == "--resample" && (!parse_list(value("--resample"), resample) || resample.size() != 3))
    {
      std::cerr << "voxx-stack: --resample wants fx,fy,fz\n";
      return 2;
    }
    else if (a == "--spacing" && (!parse_list(value("--spacing"), spacing) || spacing.size() != 3))
    {
      std::cerr << "voxx-stack: --spacing wants x,y,z\n";
      return 2;
    }
    else if (a == "--time")
      time = std::atof(value("--time").c_str());
    else if (a == "--no-render")
      render = false;
    else if (a == "--segment-channel")
    {
      const std::string v = value("--segment-channel");
      if (v == "none")
        segmentChannel = -1;
      else if (!int_option(v, 0, 63, segmentChannel))
      {
        std::cerr << "voxx-stack: --segment-channel wants a channel number or none\n";
        return 2;
      }
    }
    else if (a == "--threshold")
    {
      char* end = nullptr;
      const std::string v = value("--threshold");
      segmentThreshold = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(segmentThreshold > 0))
      {
        std::cerr << "voxx-stack: --threshold wants a number > 0\n";
        return 2;
      }
    }
    else if (a == "--no-split")
      segmentSplit = false;
    else if (a == "--min-region")
    {
      if (!int_option(value("--min-region"), 1, 1 << 30, segmentMinimum))
      {
        std::cerr << "voxx-stack: --min-region wants a whole number >= 1\n";
        return 2;
      }
    }
    else if (a == "--size")
    {
      if (!int_option(value("--size"), 16, 8192, ro.size))
      {
        std::cerr << "voxx-stack: --size wants a whole number of pixels from 16 to 8192\n";
        return 2;
      }
    }
    else if (a == "--frames")
    {
      if (!int_option(value("--frames"), 0, 100000, ro.frames))
      {
        std::cerr << "voxx-stack: --frames wants a whole number from 0 to 100000\n";
        return 2;
      }
    }
    else if (a == "--fps")
    {
      if (!int_option(value("--fps"), 1, 240, ro.fps))
      {
        std::cerr << "voxx-stack: --fps wants a whole number from 1 to 240\n";
        return 2;
      }
    }
    else if (a == "--blend")
    {
      blend = value("--blend");
      if (blend != "all" && blend != "composite" && blend != "maximum" && blend != "average")
      {
        std::cerr << "voxx-stack: --blend wants composite, maximum, average or all\n";
        return 2;
      }
    }
    else if (a == "--movie")
    {
      ro.movie = value("--movie");
      if (ro.movie != "auto" && ro.movie != "mp4" && ro.movie != "avi" && ro.movie != "none")
      {
        std::cerr << "voxx-stack: --movie wants auto, mp4, avi or none\n";
        return 2;
      }
    }
    else if (a == "--channels" || a == "--resample" || a == "--spacing")
      continue;
    else if (!a.empty() && a[0] == '-')
    {
      std::cerr << "voxx-stack: unknown option " << a << "\n";
      usage();
      return 2;
    }
    else if (input.empty())
      input = a;
    else
    {
      std::cerr << "voxx-stack: more than one input given\n";
      return 2;
    }
  }
  std::error_code ec;
  fs::create_directories(outDir, ec);
  if (ec)
  {
    std::cerr << "voxx-stack: cannot create " << outDir << ": " << ec.message() << "\n";
    return 1;
  }
  if (input.empty())
  {
    input = (fs::path(outDir) / "sample_stack.tif").string();
    std::string err;
    std::cout << "No input given: generating the built-in sample stack " << input << "\n";
    if (!write_sample(input, err))
    {
      std::cerr << "voxx-stack: " << err << "\n";
      return 1;
    }
  }

  vtkNew<vtkVoxxTIFFStackReader> reader;
  reader->SetFileName(input.c_str());
  if (!channels.empty())
  {
    reader->UpdateInformation();
    for (int c = 0; c < reader->GetNumberOfChannels(); ++c)
    {
      bool on = false;
      for (double k : channels)
        on = on || int(k) == c;
      reader->SetChannelEnabled(c, on);
    }
  }
  if (resample.size() == 3)
    reader->SetResampleFactors(int(resample[0]), int(resample[1]), int(resample[2]));
  if (spacing.size() == 3)
    reader->SetDataSpacing(spacing[0], spacing[1], spacing[2]);
  const auto t0 = std::chrono::steady_clock::now();
  if (time >= 0)
    reader->UpdateTimeStep(time);
  else
    reader->Update();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (reader->GetErrorCode() != vtkErrorCode::NoError || reader->GetOutput()->GetNumberOfPoints() == 0)
  {
    std::cerr << "voxx-stack: could not read " << input << " ("
              << vtkErrorCode::GetStringFromErrorCode(reader->GetErrorCode()) << ")\n";
    return 1;
  }
  vtkImageData* img = reader->GetOutput();
  vtkDataArray* s = img->GetPointData()->GetScalars();
  int dims[3];
  img->GetDimensions(dims);
  const double* sp = img->GetSpacing();
  const double mib = double(s->GetNumberOfValues()) * s->GetDataTypeSize() / (1 << 20);

  std::ostringstream js;
  js << "{\n  \"input\": \"" << json_escape(input) << "\",\n"
     << "  \"layout\": \"" << json_escape(reader->GetLayoutDescription()) << "\",\n"
     << "  \"dimensions\": [" << dims[0] << ", " << dims[1] << ", " << dims[2] << "],\n"
     << "  \"spacing\": [" << sp[0] << ", " << sp[1] << ", " << sp[2] << "],\n"
     << "  \"unit\": \"" << json_escape(reader->GetSpacingUnit()) << "\",\n"
     << "  \"type\": \"" << s->GetDataTypeAsString() << "\",\n"
     << "  \"channels_in_file\": " << reader->GetNumberOfChannels() << ",\n"
     << "  \"time_steps\": " << reader->GetNumberOfTimeSteps() << ",\n"
     << "  \"read_seconds\": " << seconds << ",\n"
     << "  \"mebibytes\": " << mib << ",\n  \"components\": [\n";
  std::cout << "Stack      " << input << " (" << reader->GetLayoutDescription() << ")\n"
            << "Dimensions " << dims[0] << " x " << dims[1] << " x " << dims[2] << ", "
            << s->GetNumberOfComponents() << " channel(s) of " << s->GetDataTypeAsString() << "\n"
            << "Spacing    " << sp[0] << " x " << sp[1] << " x " << sp[2] << " "
            << reader->GetSpacingUnit() << "\n"
            << "Time steps " << reader->GetNumberOfTimeSteps() << "\n"
            << "Read       " << mib << " MiB in " << seconds * 1000 << " ms\n";
  for (int c = 0; c < s->GetNumberOfComponents(); ++c)
  {
    double range[2];
    s->GetRange(range, c);
    double sum = 0;
    for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i)
      sum += s->GetComponent(i, c);
    const double mean = sum / double(s->GetNumberOfTuples());
    const char* name = s->GetComponentName(c);
    std::cout << "  " << (name ? name : "component") << ": min " << range[0] << ", max " << range[1]
              << ", mean " << mean << "\n";
    js << "    {\"name\": \"" << json_escape(name ? name : "") << "\", \"min\": " << range[0]
       << ", \"max\": " << range[1] << ", \"mean\": " << mean << "}"
       << (c + 1 < s->GetNumberOfComponents() ? "," : "") << "\n";
  }
  js << "  ]\n}\n";

  // Everything is written to a temporary name and renamed into place.
  const fs::path summary = fs::path(outDir) / "summary.json";
  const fs::path vti = fs::path(outDir) / "stack.vti";
  {
    const fs::path tmp = summary.string() + ".part";
    std::ofstream f(tmp);
    f << js.str();
    f.close();
    if (!f || (fs::rename(tmp, summary, ec), ec))
    {
      std::cerr << "voxx-stack: cannot write " << summary << "\n";
      return 1;
    }
  }
  vtkNew<vtkXMLImageDataWriter> writer;
  const std::string tmpVti = vti.string() + ".part.vti";
  writer->SetFileName(tmpVti.c_str());
  writer->SetInputData(img);
  writer->SetCompressorTypeToZLib();
  // Inline binary, not appended: Debian 12's libexpat (2.5.0+deb12u5, with reparse deferral)
  // makes VTK 9.2 fail to read appended data of large images back.
  writer->SetDataModeToBinary();
  if (!writer->Write() || writer->GetErrorCode() != vtkErrorCode::NoError)
  {
    std::cerr << "voxx-stack: cannot write " << vti << "\n";
    fs::remove(tmpVti, ec);
    return 1;
  }
  fs::rename(tmpVti, vti, ec);
  if (ec)
  {
    std::cerr << "voxx-stack: cannot rename into " << vti << ": " << ec.message() << "\n";
    return 1;
  }
  std::cout << "Wrote      " << summary.string() << " and " << vti.string() << "\n";
  if (segmentChannel >= 0 && !segment(img, segmentChannel, segmentThreshold, segmentMinimum, segmentSplit, outDir))
    return 1;
  if (!render)
    return 0;
  ro.outDir = outDir;
  if (blend == "all")
    ro.blends = { "composite", "maximum", "average" };
  else
    ro.blends = { blend };
  ro.movieBlend = ro.blends.front();
  std::cout.flush();
  return voxx_app::render_outputs(img, ro) ? 0 : 1;
}
