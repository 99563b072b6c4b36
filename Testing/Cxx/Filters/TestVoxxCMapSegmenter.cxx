// VTK-level tests of vtkVoxxCMapSegmenter and vtkVoxxRegionSelector: outputs against the
// independent topology oracle (Testing/Unit/Filters/TopologyOracle.h) and direct counts, bad
// input, limits, abort, and selection by id and by seed.
#include "vtkVoxxCMapSegmenter.h"
#include "vtkVoxxRegionSelector.h"

#include "VoxxTestEvents.h"
#include "../../Unit/Filters/TopologyOracle.h"

#include "vtkCellData.h"
#include "vtkFloatArray.h"
#include "vtkIdTypeArray.h"
#include "vtkImageData.h"
#include "vtkIntArray.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkPolyData.h"
#include "vtkShortArray.h"
#include "vtkStringArray.h"
#include "vtkTable.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnsignedShortArray.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using voxx_test::EventLog;

namespace
{

// Labels in a 20 x 18 x 16 image (spacing 0.5, 0.5, 1; extent starting at (3, -2, 5)):
// a hollow box (label 5) around a small cube (label 7), a solid torus (label 5 again: a second
// region of the same label), and two voxels of label 9 touching only along an edge.
vtkSmartPointer<vtkImageData> Scene(std::vector<int>& labels)
{
  const int nx = 20, ny = 18, nz = 16;
  labels.assign(std::size_t(nx * ny * nz), 0);
  auto at = [&](int x, int y, int z) -> int& { return labels[std::size_t(x + nx * (y + ny * z))]; };
  for (int z = 2; z <= 8; ++z)
    for (int y = 2; y <= 8; ++y)
      for (int x = 2; x <= 8; ++x)
        at(x, y, z) = (x == 2 || x == 8 || y == 2 || y == 8 || z == 2 || z == 8) ? 5 : 0;
  for (int z = 4; z <= 6; ++z)
    for (int y = 4; y <= 6; ++y)
      for (int x = 4; x <= 6; ++x)
        at(x, y, z) = 7;
  for (int y = 11; y <= 15; ++y)
    for (int x = 11; x <= 15; ++x)
      if (!(x >= 12 && x <= 14 && y >= 12 && y <= 14))
        at(x, y, 12) = 5;
  at(16, 2, 12) = 9;
  at(17, 3, 12) = 9;
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetExtent(3, 3 + nx - 1, -2, -2 + ny - 1, 5, 5 + nz - 1);
  img->SetSpacing(0.5, 0.5, 1.0);
  img->SetOrigin(1, 2, 3);
  vtkNew<vtkShortArray> a;
  a->SetName("labels");
  a->SetNumberOfTuples(vtkIdType(labels.size()));
  for (std::size_t i = 0; i < labels.size(); ++i)
    a->SetValue(vtkIdType(i), short(labels[i]));
  img->GetPointData()->SetScalars(a);
  return img;
}

int Column(vtkTable* t, const char* name, vtkIdType row)
{
  return t->GetValueByName(row, name).ToInt();
}

} // namespace

TEST(VoxxCMapSegmenter, TableAgainstOracle)
{
  std::vector<int> labels;
  auto img = Scene(labels);
  vtkNew<vtkVoxxCMapSegmenter> seg;
  EventLog log;
  log.Watch(seg);
  seg->SetInputData(img);
  seg->Update();
  ASSERT_EQ(log.errors, 0) << log.allErrors;
  const std::vector<std::int32_t> oracle = voxx_test::oracle_regions(labels, 20, 18, 16);
  vtkImageData* out = seg->GetOutput();
  vtkIntArray* ids = vtkIntArray::SafeDownCast(out->GetPointData()->GetArray("RegionId"));
  ASSERT_NE(ids, nullptr);
  EXPECT_EQ(out->GetPointData()->GetScalars(), ids);
  EXPECT_NE(out->GetPointData()->GetArray("labels"), nullptr); // passed through
  for (std::size_t i = 0; i < oracle.size(); ++i)
    ASSERT_EQ(ids->GetValue(vtkIdType(i)), oracle[i]);
  vtkTable* t = seg->GetRegionTable();
  const auto topo = voxx_test::oracle_all_region_topology(oracle, 20, 18, 16);
  ASSERT_EQ(t->GetNumberOfRows(), vtkIdType(topo.size()));
  EXPECT_EQ(seg->GetNumberOfRegions(), int(topo.size()));
  for (const auto& [r, o] : topo)
  {
    const vtkIdType row = r - 1;
    SCOPED_TRACE("region " + std::to_string(r));
    EXPECT_EQ(Column(t, "RegionId", row), r);
    EXPECT_EQ(Column(t, "VoxelCount", row), o.voxels);
    EXPECT_EQ(Column(t, "EulerCharacteristic", row), o.chi);
    EXPECT_EQ(Column(t, "Betti0", row), o.b0);
    EXPECT_EQ(Column(t, "Betti1", row), o.b1);
    EXPECT_EQ(Column(t, "Betti2", row), o.b2);
    EXPECT_DOUBLE_EQ(t->GetValueByName(row, "Volume").ToDouble(), 0.25 * double(o.voxels));
  }
  // The named pieces: find their regions by a voxel.
  auto regionAt = [&](int x, int y, int z) { return oracle[std::size_t(x + 20 * (y + 18 * z))]; };
  const int shell = regionAt(2, 2, 2), core = regionAt(5, 5, 5), torus = regionAt(11, 11, 12),
            inside = regionAt(3, 3, 3), e1 = regionAt(16, 2, 12), e2 = regionAt(17, 3, 12);
  EXPECT_NE(shell, torus); // one label, two regions
  EXPECT_NE(e1, e2);       // edge contact: two regions
  EXPECT_EQ(Column(t, "Label", shell - 1), 5);
  EXPECT_EQ(Column(t, "Label", torus - 1), 5);
  EXPECT_EQ(Column(t, "Betti2", shell - 1), 1);
  EXPECT_EQ(Column(t, "Betti1", torus - 1), 1);
  EXPECT_EQ(Column(t, "ParentRegionId", inside - 1), shell);
  EXPECT_EQ(Column(t, "ParentRegionId", core - 1), inside);
  EXPECT_EQ(Column(t, "ParentRegionId", torus - 1), Column(t, "ParentRegionId", e1 - 1));
  EXPECT_EQ(Column(t, "TouchesBorder", core - 1), 0);
  EXPECT_EQ(Column(t, "NumberOfAdjacentRegions", core - 1), 1);
  EXPECT_EQ(t->GetValueByName(core - 1, "AdjacentRegions").ToString(), std::to_string(inside));
  // Core: 3x3x3 voxels of 0.5 x 0.5 x 1; surface 2 (9 * 0.25) + 4 (9 * 0.5).
  EXPECT_DOUBLE_EQ(t->GetValueByName(core - 1, "SurfaceArea").ToDouble(), 2 * 9 * 0.25 + 4 * 9 * 0.5);
  // Centroid of the core: index (5, 5, 5) + extent start (3, -2, 5), world = origin + spacing * ijk.
  EXPECT_DOUBLE_EQ(t->GetValueByName(core - 1, "CentroidX").ToDouble(), 1 + 0.5 * 8);
  EXPECT_DOUBLE_EQ(t->GetValueByName(core - 1, "CentroidY").ToDouble(), 2 + 0.5 * 3);
  EXPECT_DOUBLE_EQ(t->GetValueByName(core - 1, "CentroidZ").ToDouble(), 3 + 1.0 * 10);
  EXPECT_EQ(Column(t, "XMin", core - 1), 4 + 3);
  // Intensity statistics of the processed array (the labels themselves here).
  EXPECT_DOUBLE_EQ(t->GetValueByName(core - 1, "MeanIntensity").ToDouble(), 7.0);
  // Field data: the map's darts per level; level 0 = 24 per voxel.
  vtkIdTypeArray* darts = vtkIdTypeArray::SafeDownCast(t->GetFieldData()->GetArray("DartsPerLevel"));
  ASSERT_NE(darts, nullptr);
  EXPECT_EQ(darts->GetValue(0), 24 * 20 * 18 * 16);
  EXPECT_LT(darts->GetValue(3), darts->GetValue(2));
  EXPECT_LT(darts->GetValue(2), darts->GetValue(1));
  // Geometry: one quad per boundary surfel, each with two different regions.
  vtkPolyData* g = seg->GetMapGeometry();
  ASSERT_GT(g->GetNumberOfPolys(), 0);
  vtkIntArray* ra = vtkIntArray::SafeDownCast(g->GetCellData()->GetArray("RegionIdA"));
  vtkIntArray* rb = vtkIntArray::SafeDownCast(g->GetCellData()->GetArray("RegionIdB"));
  ASSERT_TRUE(ra && rb);
  const vtkIdType first = g->GetNumberOfVerts() + g->GetNumberOfLines();
  for (vtkIdType c = first; c < g->GetNumberOfCells(); ++c)
    ASSERT_NE(ra->GetValue(c), rb->GetValue(c));
  // Surfels counted directly: label changes between neighbours (outside = a label of its own).
  long long surfels = 0;
  for (int z = -1; z < 16; ++z)
    for (int y = -1; y < 18; ++y)
      for (int x = -1; x < 20; ++x)
      {
        auto l = [&](int i, int j, int k) {
          return (i < 0 || j < 0 || k < 0 || i >= 20 || j >= 18 || k >= 16) ? -1
                                                                           : oracle[std::size_t(i + 20 * (j + 18 * k))];
        };
        surfels += (l(x, y, z) != l(x + 1, y, z)) + (l(x, y, z) != l(x, y + 1, z)) + (l(x, y, z) != l(x, y, z + 1));
      }
  EXPECT_EQ(g->GetNumberOfPolys(), surfels);
}

TEST(VoxxCMapSegmenter, BadInput)
{
  {
    // Non-integer labels in label mode.
    vtkNew<vtkImageData> img;
    img->SetDimensions(3, 3, 3);
    vtkNew<vtkFloatArray> a;
    a->SetName("f");
    a->SetNumberOfTuples(27);
    for (int i = 0; i < 27; ++i)
      a->SetValue(i, i == 13 ? 2.5f : 1.0f);
    img->GetPointData()->SetScalars(a);
    vtkNew<vtkVoxxCMapSegmenter> seg;
    EventLog log;
    log.Watch(seg);
    seg->SetInputData(img);
    seg->Update();
    EXPECT_GE(log.errors, 1);
    EXPECT_NE(log.allErrors.find("voxel 13"), std::string::npos) << log.allErrors;
    EXPECT_NE(log.allErrors.find("2.5"), std::string::npos);
    EXPECT_EQ(seg->GetRegionTable()->GetNumberOfRows(), 0);
    // Integral floats are fine.
    a->SetValue(13, 2.0f);
    a->Modified();
    EventLog ok;
    ok.Watch(seg);
    seg->Update();
    EXPECT_EQ(ok.errors, 0) << ok.allErrors;
    EXPECT_EQ(seg->GetNumberOfRegions(), 2);
  }
  {
    // No scalars.
    vtkNew<vtkImageData> img;
    img->SetDimensions(2, 2, 2);
    vtkNew<vtkVoxxCMapSegmenter> seg;
    EventLog log;
    log.Watch(seg);
    seg->SetInputData(img);
    seg->Update();
    EXPECT_GE(log.errors, 1);
    EXPECT_NE(log.allErrors.find("no point-data array"), std::string::npos) << log.allErrors;
  }
  {
    // Beyond the dart limit: refused with a clear error, nothing output.
    vtkNew<vtkImageData> img;
    img->SetDimensions(16, 16, 16);
    vtkNew<vtkIntArray> a;
    a->SetNumberOfTuples(4096);
    std::mt19937 rng(1);
    for (int i = 0; i < 4096; ++i)
      a->SetValue(i, int(rng() % 50));
    img->GetPointData()->SetScalars(a);
    vtkNew<vtkVoxxCMapSegmenter> seg;
    seg->SetMaximumDarts(500);
    EventLog log;
    log.Watch(seg);
    seg->SetInputData(img);
    seg->Update();
    EXPECT_GE(log.errors, 1);
    EXPECT_NE(log.allErrors.find("darts"), std::string::npos) << log.allErrors;
    EXPECT_EQ(seg->GetOutput()->GetNumberOfPoints(), 0);
  }
  {
    // A single voxel works.
    vtkNew<vtkImageData> img;
    img->SetDimensions(1, 1, 1);
    vtkNew<vtkIntArray> a;
    a->SetNumberOfTuples(1);
    a->SetValue(0, 4);
    img->GetPointData()->SetScalars(a);
    vtkNew<vtkVoxxCMapSegmenter> seg;
    seg->SetInputData(img);
    seg->Update();
    ASSERT_EQ(seg->GetRegionTable()->GetNumberOfRows(), 1);
    EXPECT_EQ(Column(seg->GetRegionTable(), "EulerCharacteristic", 0), 1);
    EXPECT_EQ(seg->GetMapGeometry()->GetNumberOfPolys(), 6);
  }
}

TEST(VoxxCMapSegmenter, ProgressAndAbort)
{
  std::vector<int> labels;
  auto img = Scene(labels);
  vtkNew<vtkVoxxCMapSegmenter> seg;
  EventLog log;
  log.Watch(seg);
  seg->SetInputData(img);
  seg->Update();
  ASSERT_FALSE(log.progress.empty());
  EXPECT_TRUE(std::is_sorted(log.progress.begin(), log.progress.end()));
  EXPECT_DOUBLE_EQ(log.progress.back(), 1.0);
  vtkNew<vtkVoxxCMapSegmenter> stop;
  EventLog abortLog;
  abortLog.abortAt = 0.35;
  abortLog.Watch(stop);
  stop->SetInputData(img);
  stop->Update();
  EXPECT_EQ(abortLog.errors, 0) << abortLog.allErrors;
  EXPECT_EQ(stop->GetRegionTable()->GetNumberOfRows(), 0);
  // It stopped in the matrix stage (0.3-0.4): nothing reported between there and the
  // executive's closing 1.0.
  for (double f : abortLog.progress)
    EXPECT_TRUE(f <= 0.45 || f == 1.0) << f;
}

TEST(VoxxCMapSegmenter, IntensityDifferenceOnTwoLevels)
{
  // Two blocks of different brightness on a dark background, with Gaussian noise of sd 5:
  // threshold 40 separates the levels 0, 100 and 200 and merges the noise.
  const int n = 24;
  vtkNew<vtkImageData> img;
  img->SetDimensions(n, n, n);
  vtkNew<vtkUnsignedShortArray> a;
  a->SetNumberOfTuples(n * n * n);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 5.0);
  std::vector<int> truth(std::size_t(n * n * n));
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const int i = x + n * (y + n * z);
        int level = 0;
        if (x >= 3 && x < 11 && y >= 3 && y < 20 && z >= 3 && z < 20)
          level = 1;
        else if (x >= 13 && x < 21 && y >= 3 && y < 20 && z >= 3 && z < 20)
          level = 2;
        truth[std::size_t(i)] = level;
        a->SetValue(i, static_cast<unsigned short>(std::lround(20 + 100 * level + noise(rng))));
      }
  img->GetPointData()->SetScalars(a);
  vtkNew<vtkVoxxCMapSegmenter> seg;
  seg->SetMergeCriterionToIntensityDifference();
  seg->SetThreshold(40);
  seg->SetMinimumRegionSize(20);
  EventLog log;
  log.Watch(seg);
  seg->SetInputData(img);
  seg->Update();
  ASSERT_EQ(log.errors, 0) << log.allErrors;
  EXPECT_EQ(seg->GetNumberOfRegions(), 3);
  vtkIntArray* ids = vtkIntArray::SafeDownCast(seg->GetOutput()->GetPointData()->GetArray("RegionId"));
  std::vector<int> found(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i)
    found[i] = ids->GetValue(vtkIdType(i));
  EXPECT_GT(voxx_test::adjusted_rand_index(truth, found), 0.99);
  // A threshold of 0 is refused.
  seg->SetThreshold(0);
  EventLog bad;
  bad.Watch(seg);
  seg->Update();
  EXPECT_GE(bad.errors, 1);
  EXPECT_NE(bad.allErrors.find("threshold"), std::string::npos) << bad.allErrors;
}

// PreserveTopology at the VTK level: a dim ball inside a slightly brighter shell merges into it
// (filling its cavity) unless the property is on; then the shell keeps Betti2 = 1 in the table
// and field data "Merges" counts the refusals.
TEST(VoxxCMapSegmenter, PreserveTopologyKeepsACavity)
{
  const int n = 24;
  vtkNew<vtkImageData> img;
  img->SetDimensions(n, n, n);
  vtkNew<vtkFloatArray> a;
  a->SetName("values");
  a->SetNumberOfTuples(n * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double r = std::sqrt((x - 11.5) * (x - 11.5) + (y - 11.5) * (y - 11.5) + (z - 11.5) * (z - 11.5));
        a->SetValue(x + n * (y + n * z), r < 3.5 ? 90.0f : (r < 7.0 ? 110.0f : 0.0f));
      }
  img->GetPointData()->SetScalars(a);
  vtkNew<vtkVoxxCMapSegmenter> seg;
  seg->SetMergeCriterionToIntensityDifference();
  seg->SetThreshold(50);
  seg->SetInputData(img);
  EXPECT_FALSE(seg->GetPreserveTopology());
  seg->Update();
  EXPECT_EQ(seg->GetNumberOfRegions(), 2); // background, shell + ball
  seg->PreserveTopologyOn();
  EventLog log;
  log.Watch(seg);
  seg->Update();
  ASSERT_EQ(log.errors, 0) << log.allErrors;
  EXPECT_EQ(seg->GetNumberOfRegions(), 3);
  vtkTable* t = seg->GetRegionTable();
  vtkIntArray* ids = vtkIntArray::SafeDownCast(seg->GetOutput()->GetPointData()->GetArray("RegionId"));
  const int shell = ids->GetValue(11 + n * (11 + n * 5));
  vtkDataArray* b2 = vtkDataArray::SafeDownCast(t->GetColumnByName("Betti2"));
  vtkDataArray* rid = vtkDataArray::SafeDownCast(t->GetColumnByName("RegionId"));
  ASSERT_NE(b2, nullptr);
  bool found = false;
  for (vtkIdType row = 0; row < t->GetNumberOfRows(); ++row)
    if (int(rid->GetTuple1(row)) == shell)
    {
      EXPECT_EQ(b2->GetTuple1(row), 1.0);
      found = true;
    }
  EXPECT_TRUE(found);
  vtkIdTypeArray* merges = vtkIdTypeArray::SafeDownCast(t->GetFieldData()->GetArray("Merges"));
  ASSERT_NE(merges, nullptr);
  ASSERT_EQ(merges->GetNumberOfTuples(), 7);
  EXPECT_GE(merges->GetValue(6), 1);
}

TEST(VoxxRegionSelector, ByIdBySeedAndCrop)
{
  std::vector<int> labels;
  auto img = Scene(labels);
  vtkNew<vtkVoxxCMapSegmenter> seg;
  seg->SetInputData(img);
  const std::vector<std::int32_t> oracle = voxx_test::oracle_regions(labels, 20, 18, 16);
  const int core = oracle[std::size_t(5 + 20 * (5 + 18 * 5))];
  vtkNew<vtkVoxxRegionSelector> sel;
  sel->SetInputConnection(seg->GetOutputPort(0));
  sel->AddRegionId(core);
  sel->Update();
  vtkImageData* m = sel->GetOutput();
  int ext[6];
  m->GetExtent(ext);
  EXPECT_EQ(ext[0], 3);
  EXPECT_EQ(ext[1], 22);
  vtkUnsignedCharArray* mask = vtkUnsignedCharArray::SafeDownCast(m->GetPointData()->GetArray("Mask"));
  ASSERT_NE(mask, nullptr);
  long long inMask = 0;
  for (vtkIdType i = 0; i < mask->GetNumberOfTuples(); ++i)
    inMask += mask->GetValue(i);
  EXPECT_EQ(inMask, 27);
  // The passed-through labels are zero outside the mask.
  vtkDataArray* lab = m->GetPointData()->GetArray("labels");
  ASSERT_NE(lab, nullptr);
  for (vtkIdType i = 0; i < lab->GetNumberOfTuples(); ++i)
    ASSERT_EQ(lab->GetTuple1(i), mask->GetValue(i) ? 7.0 : 0.0);

  // Crop with a margin of 1: the core is x 4..6 (index) -> 3..7, plus extent start 3.
  sel->SetOutputModeToCrop();
  sel->SetMargin(1);
  sel->Update();
  m = sel->GetOutput();
  m->GetExtent(ext);
  EXPECT_EQ(ext[0], 3 + 3);
  EXPECT_EQ(ext[1], 3 + 7);
  EXPECT_EQ(ext[2], -2 + 3);
  EXPECT_EQ(ext[5], 5 + 7);
  EXPECT_EQ(m->GetNumberOfPoints(), 125);

  // By seed: the world point of voxel (5, 5, 5) of the scene.
  sel->SetSelectionModeToSeedPoint();
  sel->SetSeedPoint(1 + 0.5 * 8, 2 + 0.5 * 3, 3 + 1.0 * 10);
  sel->SetOutputModeToMask();
  sel->Update();
  ASSERT_EQ(sel->GetSelectedRegionIds().size(), 1u);
  EXPECT_EQ(sel->GetSelectedRegionIds()[0], core);
  // Outside the image: an error.
  sel->SetSeedPoint(-100, 0, 0);
  EventLog log;
  log.Watch(sel);
  sel->Update();
  EXPECT_GE(log.errors, 1);
  EXPECT_NE(log.allErrors.find("outside the image"), std::string::npos) << log.allErrors;
  // Crop with only missing ids: an error; the warning names the id.
  sel->SetSelectionModeToById();
  sel->RemoveAllRegionIds();
  sel->AddRegionId(100000);
  sel->SetOutputModeToCrop();
  EventLog log2;
  log2.Watch(sel);
  sel->Update();
  EXPECT_GE(log2.warnings, 1);
  EXPECT_GE(log2.errors, 1);
}
