// VTK-level tests of vtkVoxxTIFFStackReader: pipeline information, streaming pieces, time
// steps, spacing override, channel skip, errors with empty output, progress and abort, and a
// cross-check against VTK's own vtkTIFFReader on layouts both read.
#include "TiffStack.h"
#include "vtkVoxxTIFFStackReader.h"

#include "vtkCallbackCommand.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkErrorCode.h"
#include "vtkExtentTranslator.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkOutputWindow.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"
#include "vtkTIFFReader.h"

#include <gtest/gtest.h>
#include <tiffio.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>

namespace fs = std::filesystem;

namespace
{
fs::path temp_dir(const std::string& name)
{
  const char* base = std::getenv("VOXX_TEST_TMP");
  fs::path d = fs::path(base ? base : fs::temp_directory_path().string()) / ("reader_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Collects VTK's error and warning output instead of printing it.
class CaptureOutput : public vtkOutputWindow
{
public:
  static CaptureOutput* New();
  vtkTypeMacro(CaptureOutput, vtkOutputWindow);
  void DisplayText(const char* t) override { this->Text += t ? t : ""; }
  std::string Text;
};
} // namespace
vtkStandardNewMacro(CaptureOutput);
namespace
{

struct Capture
{
  vtkNew<CaptureOutput> out;
  vtkOutputWindow* previous;
  Capture()
  {
    previous = vtkOutputWindow::GetInstance();
    previous->Register(nullptr);
    vtkOutputWindow::SetInstance(out);
  }
  ~Capture()
  {
    vtkOutputWindow::SetInstance(previous);
    previous->UnRegister(nullptr);
  }
};

std::string write_stack(const fs::path& dir, const std::string& name, int W, int H, int Z, int C,
  std::vector<uint16_t>& data, const std::string& description = "")
{
  data.resize(std::size_t(W) * H * Z * C);
  std::mt19937 rng(42);
  for (auto& v : data)
    v = uint16_t(rng());
  voxx::TiffWriteOptions o;
  o.type = voxx::SampleType::UInt16;
  o.width = W;
  o.height = H;
  o.samplesPerPixel = C;
  o.rowsPerStrip = 3;
  o.compression = COMPRESSION_LZW;
  o.description = description;
  std::string err;
  const std::string p = (dir / name).string();
  EXPECT_TRUE(voxx::write_tiff(p, o, Z, data.data(), err)) << err;
  return p;
}
} // namespace

TEST(vtkVoxxTIFFStackReader, InformationWithoutPixelsThenData)
{
  const fs::path dir = temp_dir("info");
  std::vector<uint16_t> data;
  const std::string p = write_stack(dir, "s.tif", 21, 13, 6, 2, data,
    "ImageJ=1.54f\nimages=6\nslices=6\nunit=micron\nspacing=0.8\n");
  vtkNew<vtkVoxxTIFFStackReader> r;
  r->SetFileName(p.c_str());
  r->UpdateInformation();
  vtkInformation* oi = r->GetOutputInformation(0);
  int whole[6];
  oi->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  EXPECT_EQ(whole[1], 20);
  EXPECT_EQ(whole[3], 12);
  EXPECT_EQ(whole[5], 5);
  double sp[3];
  oi->Get(vtkDataObject::SPACING(), sp);
  EXPECT_DOUBLE_EQ(sp[2], 0.8);
  EXPECT_EQ(r->GetNumberOfChannels(), 2);
  EXPECT_STREQ(r->GetSpacingUnit(), "um");

  r->Update();
  vtkImageData* img = r->GetOutput();
  ASSERT_EQ(img->GetNumberOfPoints(), 21 * 13 * 6);
  vtkDataArray* s = img->GetPointData()->GetScalars();
  ASSERT_NE(s, nullptr);
  EXPECT_STREQ(s->GetName(), "Intensity");
  EXPECT_EQ(s->GetDataType(), VTK_UNSIGNED_SHORT);
  EXPECT_EQ(s->GetNumberOfComponents(), 2);
  EXPECT_EQ(r->GetErrorCode(), vtkErrorCode::NoError);
  // Default orientation: file row r is y = r (as vtkTIFFReader and numpy).
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 13; ++y)
      for (int x = 0; x < 21; ++x)
        for (int c = 0; c < 2; ++c)
        {
          const int ijk[3] = { x, y, z };
          const vtkIdType id = img->ComputePointId(const_cast<int*>(ijk));
          ASSERT_EQ(s->GetComponent(id, c), data[((std::size_t(z) * 13 + y) * 21 + x) * 2 + c]);
        }
  auto* unit = vtkStringArray::SafeDownCast(img->GetFieldData()->GetAbstractArray("SpacingUnit"));
  ASSERT_NE(unit, nullptr);
  EXPECT_EQ(unit->GetValue(0), "um");

  // Spacing override wins; channel skip leaves one component.
  r->SetDataSpacing(2, 0, 3);
  r->SetChannelEnabled(0, false);
  r->Update();
  img = r->GetOutput();
  EXPECT_DOUBLE_EQ(img->GetSpacing()[0], 2.0);
  EXPECT_DOUBLE_EQ(img->GetSpacing()[1], 1.0); // ImageJ without XResolution: 1 µm
  EXPECT_DOUBLE_EQ(img->GetSpacing()[2], 3.0);
  ASSERT_EQ(img->GetPointData()->GetScalars()->GetNumberOfComponents(), 1);
  EXPECT_EQ(img->GetPointData()->GetScalars()->GetComponent(0, 0), data[1]);
}

TEST(vtkVoxxTIFFStackReader, PiecesEqualTheWhole)
{
  const fs::path dir = temp_dir("pieces");
  std::vector<uint16_t> data;
  const std::string p = write_stack(dir, "s.tif", 17, 19, 9, 1, data);
  vtkNew<vtkVoxxTIFFStackReader> whole;
  whole->SetFileName(p.c_str());
  whole->Update();
  vtkImageData* w = whole->GetOutput();
  for (int pieces : { 2, 3, 4 })
  {
    // Point-extent pieces may share boundary layers; together they must cover every voxel.
    std::vector<char> covered(std::size_t(w->GetNumberOfPoints()), 0);
    for (int piece = 0; piece < pieces; ++piece)
    {
      vtkNew<vtkVoxxTIFFStackReader> r;
      r->SetFileName(p.c_str());
      r->UpdatePiece(piece, pieces, 0);
      vtkImageData* part = r->GetOutput();
      int ext[6];
      part->GetExtent(ext);
      EXPECT_LT(part->GetNumberOfPoints(), w->GetNumberOfPoints()) << "a piece read everything";
      for (int z = ext[4]; z <= ext[5]; ++z)
        for (int y = ext[2]; y <= ext[3]; ++y)
          for (int x = ext[0]; x <= ext[1]; ++x)
          {
            ASSERT_EQ(part->GetScalarComponentAsDouble(x, y, z, 0), w->GetScalarComponentAsDouble(x, y, z, 0));
            int ijk[3] = { x, y, z };
            covered[std::size_t(w->ComputePointId(ijk))] = 1;
          }
    }
    EXPECT_EQ(std::count(covered.begin(), covered.end(), 1), w->GetNumberOfPoints()) << pieces << " pieces";
  }
}

TEST(vtkVoxxTIFFStackReader, TimeSteps)
{
  const fs::path dir = temp_dir("time");
  std::vector<uint16_t> data;
  const std::string p = write_stack(dir, "t.tif", 8, 8, 6, 1, data,
    "ImageJ=1.54f\nimages=6\nslices=2\nframes=3\nfinterval=4\n");
  vtkNew<vtkVoxxTIFFStackReader> r;
  r->SetFileName(p.c_str());
  r->UpdateInformation();
  vtkInformation* oi = r->GetOutputInformation(0);
  ASSERT_TRUE(oi->Has(vtkStreamingDemandDrivenPipeline::TIME_STEPS()));
  ASSERT_EQ(oi->Length(vtkStreamingDemandDrivenPipeline::TIME_STEPS()), 3);
  EXPECT_DOUBLE_EQ(oi->Get(vtkStreamingDemandDrivenPipeline::TIME_STEPS())[2], 8.0);
  r->UpdateTimeStep(8.0);
  vtkImageData* img = r->GetOutput();
  ASSERT_EQ(img->GetDimensions()[2], 2);
  // Frame 2, slice 0 is page 4.
  EXPECT_EQ(img->GetScalarComponentAsDouble(0, 0, 0, 0), data[std::size_t(4) * 64]);
  EXPECT_EQ(img->GetScalarComponentAsDouble(3, 5, 1, 0), data[std::size_t(5) * 64 + 5 * 8 + 3]);
  // FlipY puts the first row of the page on top.
  r->FlipYOn();
  r->UpdateTimeStep(8.0);
  EXPECT_EQ(r->GetOutput()->GetScalarComponentAsDouble(0, 7, 0, 0), data[std::size_t(4) * 64]);
  EXPECT_DOUBLE_EQ(img->GetInformation()->Get(vtkDataObject::DATA_TIME_STEP()), 8.0);
}

TEST(vtkVoxxTIFFStackReader, ErrorsLeaveEmptyOutputAndSetCodes)
{
  const fs::path dir = temp_dir("errors");
  Capture cap;
  vtkNew<vtkVoxxTIFFStackReader> r;
  r->SetFileName((dir / "nope.tif").string().c_str());
  r->Update();
  EXPECT_EQ(r->GetErrorCode(), vtkErrorCode::FileNotFoundError);
  EXPECT_EQ(r->GetOutput()->GetNumberOfPoints(), 0);
  EXPECT_NE(cap.out->Text.find("nope.tif"), std::string::npos) << cap.out->Text;

  // A good read followed by a bad one must not leave the old data behind.
  std::vector<uint16_t> data;
  const std::string p = write_stack(dir, "ok.tif", 8, 8, 2, 1, data);
  r->SetFileName(p.c_str());
  r->Update();
  EXPECT_EQ(r->GetOutput()->GetNumberOfPoints(), 128);
  r->SetMemoryLimitMiB(0);
  r->SetResampleFactors(0, 1, 1);
  r->Update();
  EXPECT_EQ(r->GetErrorCode(), unsigned(vtkVoxxTIFFStackReader::BadRequestError));
  EXPECT_EQ(r->GetOutput()->GetNumberOfPoints(), 0);
  r->SetResampleFactors(1, 1, 1);

  fs::path text = dir / "text.tif";
  FILE* f = std::fopen(text.string().c_str(), "w");
  std::fputs("not a tiff", f);
  std::fclose(f);
  r->SetFileName(text.string().c_str());
  r->Update();
  EXPECT_EQ(r->GetErrorCode(), vtkErrorCode::UnrecognizedFileTypeError);
  EXPECT_EQ(r->GetOutput()->GetNumberOfPoints(), 0);
  EXPECT_EQ(vtkVoxxTIFFStackReader::CanReadFile(text.string().c_str()), 0);
  EXPECT_EQ(vtkVoxxTIFFStackReader::CanReadFile(p.c_str()), 1);
}

TEST(vtkVoxxTIFFStackReader, ProgressAndAbort)
{
  const fs::path dir = temp_dir("abort");
  std::vector<uint16_t> data;
  const std::string p = write_stack(dir, "a.tif", 16, 16, 20, 1, data);
  vtkNew<vtkVoxxTIFFStackReader> r;
  r->SetFileName(p.c_str());
  struct State
  {
    int events = 0;
    double last = 0;
  } st;
  vtkNew<vtkCallbackCommand> cb;
  cb->SetClientData(&st);
  cb->SetCallback([](vtkObject* caller, unsigned long, void* cd, void* call) {
    auto* s = static_cast<State*>(cd);
    s->events++;
    s->last = *static_cast<double*>(call);
    if (s->events == 5)
    {
      static_cast<vtkAlgorithm*>(caller)->SetAbortExecute(1);
    }
  });
  r->AddObserver(vtkCommand::ProgressEvent, cb);
  Capture cap;
  r->Update();
  EXPECT_EQ(r->GetErrorCode(), unsigned(vtkVoxxTIFFStackReader::AbortedError));
  EXPECT_EQ(r->GetOutput()->GetNumberOfPoints(), 0);
  EXPECT_LT(st.events, 10);
}

// vtkTIFFReader reads single-channel uint16 multipage files too: same voxels, same orientation.
TEST(vtkVoxxTIFFStackReader, AgreesWithVTKTIFFReader)
{
  const fs::path dir = temp_dir("vtktiff");
  std::vector<uint16_t> data;
  voxx::TiffWriteOptions o;
  const std::string p = write_stack(dir, "v.tif", 31, 27, 5, 1, data);
  vtkNew<vtkVoxxTIFFStackReader> ours;
  ours->SetFileName(p.c_str());
  ours->Update();
  vtkNew<vtkTIFFReader> theirs;
  theirs->SetFileName(p.c_str());
  theirs->Update();
  vtkImageData* a = ours->GetOutput();
  vtkImageData* b = theirs->GetOutput();
  ASSERT_EQ(a->GetNumberOfPoints(), b->GetNumberOfPoints());
  int ea[6], eb[6];
  a->GetExtent(ea);
  b->GetExtent(eb);
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(ea[i], eb[i]);
  vtkDataArray* sa = a->GetPointData()->GetScalars();
  vtkDataArray* sb = b->GetPointData()->GetScalars();
  ASSERT_EQ(sb->GetNumberOfComponents(), 1);
  for (vtkIdType i = 0; i < sa->GetNumberOfTuples(); ++i)
    ASSERT_EQ(sa->GetComponent(i, 0), sb->GetComponent(i, 0)) << "voxel " << i;
}
