#include "vtkVoxxCMapSegmenter.h"

#include "vtkCellArray.h"
#include "vtkCellData.h"
#include "vtkCommunicator.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkIdTypeArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkIntArray.h"
#include "vtkLongLongArray.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkVoxxCudaSupport.h"
#include "vtkVoxxFilterUtilities.h"
#include "vtkVoxxPieceExchange.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"
#include "vtkTable.h"
#include "vtkUnsignedCharArray.h"

#include "CMap/MinimalMap.h"
#include "CMap/RegionMerging.h"
#include "CMap/RegionSplitting.h"
#include "CMap/RegionStatistics.h"

#ifdef VOXX_HAVE_CUDA
#include "VoxxCuda.h"
#endif

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <new>
#include <sstream>
#include <unordered_map>

vtkStandardNewMacro(vtkVoxxCMapSegmenter);

namespace
{

double seconds_since(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Component 0 of an array, as a contiguous vector of its own type (no copy when it already is).
template <class T>
const T* component0(vtkDataArray* a, std::vector<T>& buffer)
{
  const T* p = static_cast<const T*>(a->GetVoidPointer(0));
  const int nc = a->GetNumberOfComponents();
  if (nc == 1)
    return p;
  const vtkIdType n = a->GetNumberOfTuples();
  buffer.resize(std::size_t(n));
  for (vtkIdType i = 0; i < n; ++i)
    buffer[std::size_t(i)] = p[i * nc];
  return buffer.data();
}

template <class T>
voxx::MapStatus LabelIntegers(vtkDataArray* a, const int dims[3], std::vector<std::int32_t>& regions,
  std::int32_t& count, const voxx::MapOptions& o)
{
  std::vector<T> buffer;
  return voxx::label_regions(component0<T>(a, buffer), dims, regions, count, o);
}

template <class T>
voxx::MapStatus LabelFloats(vtkDataArray* a, const int dims[3], std::vector<std::int32_t>& regions,
  std::int32_t& count, const voxx::MapOptions& o)
{
  const T* p = static_cast<const T*>(a->GetVoidPointer(0));
  const int nc = a->GetNumberOfComponents();
  const vtkIdType n = a->GetNumberOfTuples();
  std::vector<long long> labels(static_cast<std::size_t>(n));
  for (vtkIdType i = 0; i < n; ++i)
  {
    const double v = double(p[i * nc]);
    if (!std::isfinite(v) || v != std::floor(v) || std::fabs(v) > 9.0e15)
    {
      std::ostringstream m;
      m << "label mode needs integer labels, but voxel " << i << " of array '"
        << (a->GetName() ? a->GetName() : "") << "' holds " << v
        << " (use IntensityDifference for grey images, or round the labels first)";
      return voxx::MapStatus::failure(m.str());
    }
    labels[std::size_t(i)] = static_cast<long long>(v);
  }
  return voxx::label_regions(labels.data(), dims, regions, count, o);
}

template <class T>
void Statistics(vtkDataArray* a, const std::int32_t* regions, std::int32_t N, const int dims[3],
  std::vector<voxx::RegionStats>& out)
{
  voxx::region_statistics(regions, N, dims, static_cast<const T*>(a->GetVoidPointer(0)),
    a->GetNumberOfComponents(), 0, out);
}

template <class A>
vtkSmartPointer<A> Column(vtkTable* table, const char* name, vtkIdType rows)
{
  auto c = vtkSmartPointer<A>::New();
  c->SetName(name);
  c->SetNumberOfTuples(rows);
  table->AddColumn(c);
  return c;
}

} // namespace

struct vtkVoxxCMapSegmenter::DistributedCache
{
  vtkSmartPointer<vtkImageData> image;
  vtkSmartPointer<vtkTable> table;
  vtkSmartPointer<vtkPolyData> geometry;
  vtkMTimeType inputTime = 0, filterTime = 0;
  const vtkDataArray* array = nullptr; // identities of the arrays segmented (with their MTimes)
  const vtkDataArray* intensity = nullptr;
  int extent[6] = { 0, -1, 0, -1, 0, -1 };
  int regions = 0;
};

vtkVoxxCMapSegmenter::~vtkVoxxCMapSegmenter()
{
  delete this->Cache;
  delete this->Cuda;
}

vtkVoxxCMapSegmenter::vtkVoxxCMapSegmenter()
  : Cache(new DistributedCache)
  , Cuda(new vtkVoxxCudaSupport)
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(3);
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
}

const char* vtkVoxxCMapSegmenter::GetBackendAsString()
{
  return vtkVoxxCudaSupport::BackendName(this->Backend);
}

bool vtkVoxxCMapSegmenter::IsCUDAAvailable()
{
  return vtkVoxxCudaSupport::Available();
}

vtkTable* vtkVoxxCMapSegmenter::GetRegionTable()
{
  return vtkTable::SafeDownCast(this->GetOutputDataObject(1));
}

vtkPolyData* vtkVoxxCMapSegmenter::GetMapGeometry()
{
  return vtkPolyData::SafeDownCast(this->GetOutputDataObject(2));
}

void vtkVoxxCMapSegmenter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "MergeCriterion: "
     << (this->MergeCriterion == LABEL_EQUALITY ? "LabelEquality" : "IntensityDifference") << "\n";
  os << indent << "Threshold: " << this->Threshold << "\n";
  os << indent << "SplitTouching: " << this->SplitTouching << "\n";
  os << indent << "PreserveTopology: " << this->PreserveTopology << "\n";
  os << indent << "MinimumRegionSize: " << this->MinimumRegionSize << "\n";
  os << indent << "GenerateMapGeometry: " << this->GenerateMapGeometry << "\n";
  os << indent << "MaximumDarts: " << this->MaximumDarts << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "Backend: " << this->GetBackendAsString() << "\n";
  os << indent << "LastBackend: " << (this->LastBackend == BACKEND_AUTO ? "(none)" : vtkVoxxCudaSupport::BackendName(this->LastBackend)) << "\n";
  os << indent << "NumberOfRegions: " << this->NumberOfRegions << "\n";
}

int vtkVoxxCMapSegmenter::FillOutputPortInformation(int port, vtkInformation* info)
{
  if (port == 0)
    info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkImageData");
  else if (port == 1)
    info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkTable");
  else
    info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkPolyData");
  return 1;
}

int vtkVoxxCMapSegmenter::RequestInformation(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  int whole[6];
  inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole, 6);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, VTK_INT, 1);
  // Any piece (an MPI rank's): RequestData gathers the pieces on rank 0 when they are ranks.
  outInfo->Set(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT(), 1);
  for (int port = 1; port < 3; ++port)
  {
    vtkInformation* info = outputVector->GetInformationObject(port);
    info->Remove(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT());
    info->Remove(vtkDataObject::SPACING());
    info->Remove(vtkDataObject::ORIGIN());
  }
  return 1;
}

int vtkVoxxCMapSegmenter::RequestUpdateExtent(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // Regions are global: the whole image in one piece, or under MPI this rank's piece, which
  // RequestData gathers on rank 0.
  const int port = vtkVoxxRequestingPort(request, this->GetNumberOfOutputPorts());
  vtkVoxxRequestGlobalInput(
    inputVector[0]->GetInformationObject(0), outputVector->GetInformationObject(port));
  return 1;
}

int vtkVoxxCMapSegmenter::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkImageData* input = vtkImageData::GetData(inputVector[0]);
  vtkImageData* output = vtkImageData::GetData(outputVector, 0);
  vtkTable* table = vtkTable::GetData(outputVector, 1);
  vtkPolyData* geometry = vtkPolyData::GetData(outputVector, 2);
  if (!input || !output || !table || !geometry)
  {
    vtkErrorMacro(<< "needs a vtkImageData input");
    return 0;
  }
  output->Initialize();
  table->Initialize();
  geometry->Initialize();
  this->NumberOfRegions = 0;

  vtkDataArray* array = vtkVoxxSelectedPointArray(
    this->GetInputArrayToProcess(0, inputVector), this->GetInputArrayInformation(0), input);
  // The intensity array (index 1) only when one was specified.
  vtkInformationVector* specified = this->GetInformation()->Get(INPUT_ARRAYS_TO_PROCESS());
  vtkDataArray* intensity = (specified && specified->GetNumberOfInformationObjects() > 1)
    ? this->GetInputArrayToProcess(1, inputVector)
    : nullptr;
  if (!intensity || intensity->GetNumberOfTuples() != input->GetNumberOfPoints())
    intensity = array;

  vtkInformation* outInfo = outputVector->GetInformationObject(
    vtkVoxxRequestingPort(request, this->GetNumberOfOutputPorts()));
  if (vtkMultiProcessController* controller = vtkVoxxDistributedController(outInfo))
  {
    int whole[6];
    inputVector[0]->GetInformationObject(0)->Get(
      vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
    return this->SegmentDistributed(
      controller, whole, input, array, intensity, output, table, geometry);
  }
  if (this->CheckAbort())
    return 1; // aborted, or the input was (VTK marks the outputs ABORTED too): no error
  if (!this->CheckInput(input, array))
    return 0;
  if (!this->Segment(input, array, intensity, output, table, geometry))
    return 0;
  // Pieces streamed in one process: this call's piece of the whole result.
  vtkInformation* imageInfo = outputVector->GetInformationObject(0);
  if (imageInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()) > 1 &&
    output->GetNumberOfPoints() > 0)
  {
    int piece[6];
    imageInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), piece);
    vtkVoxxCropImage(output, piece);
  }
  return 1;
}

bool vtkVoxxCMapSegmenter::CheckInput(vtkImageData* input, vtkDataArray* array)
{
  if (!array)
  {
    vtkErrorMacro(<< "the input has no point-data array to segment (no active scalars, or the "
                     "selected array does not exist)");
    return false;
  }
  if (input->GetNumberOfPoints() == 0)
  {
    vtkErrorMacro(<< "the input image is empty");
    return false;
  }
  if (array->GetNumberOfTuples() != input->GetNumberOfPoints())
  {
    vtkErrorMacro(<< "array '" << (array->GetName() ? array->GetName() : "") << "' has "
                  << array->GetNumberOfTuples() << " tuples for " << input->GetNumberOfPoints()
                  << " points: only point data can be segmented");
    return false;
  }
  return true;
}

int vtkVoxxCMapSegmenter::SegmentDistributed(vtkMultiProcessController* controller,
  const int whole[6], vtkImageData* input, vtkDataArray* array, vtkDataArray* intensity,
  vtkImageData* output, vtkTable* table, vtkPolyData* geometry)
{
  // Regions are global (a region may cross every piece, and merging is ordered by similarity
  // over the whole image), so rank 0 segments the gathered image with the serial code and each
  // rank gets its piece of the region image back: the result is the serial one, exactly.
  const int rank = controller->GetLocalProcessId();
  // The same piece again (ParaView updates each output port with its own request): every rank
  // must agree before the cached result stands in for a new gather.
  DistributedCache& cache = *this->Cache;
  // The arrays, not the image: the executive touches the input's information between requests.
  const vtkMTimeType inputTime = std::max(array ? array->GetMTime() : vtkMTimeType(0),
    intensity ? intensity->GetMTime() : vtkMTimeType(0));
  int ext[6];
  input->GetExtent(ext);
  int valid = (cache.image && cache.array == array && cache.intensity == intensity &&
                cache.inputTime == inputTime &&
                cache.filterTime == this->GetMTime() && std::equal(ext, ext + 6, cache.extent))
    ? 1
    : 0;
  int allValid = 0;
  controller->AllReduce(&valid, &allValid, 1, vtkCommunicator::MIN_OP);
  if (allValid)
  {
    output->ShallowCopy(cache.image);
    table->ShallowCopy(cache.table);
    geometry->ShallowCopy(cache.geometry);
    this->NumberOfRegions = cache.regions;
    return 1;
  }
  cache.image = nullptr;
  const bool ok = this->CheckInput(input, array);
  std::vector<vtkDataArray*> arrays;
  if (ok)
  {
    arrays.push_back(array);
    if (intensity && intensity != array)
      arrays.push_back(intensity);
  }
  std::vector<int> extents;
  bool anyFailed = false;
  vtkSmartPointer<vtkImageData> all =
    vtkVoxxGatherPieces(controller, input, arrays, whole, ok, extents, anyFailed);
  if (anyFailed)
  {
    if (ok)
      vtkErrorMacro(<< "another rank's piece cannot be segmented (see that rank's error)");
    return 0;
  }
  int status = 1;
  vtkNew<vtkImageData> wholeOutput;
  if (rank == 0)
  {
    vtkDataArray* a = all->GetPointData()->GetArray(0);
    vtkDataArray* b = arrays.size() > 1 ? all->GetPointData()->GetArray(1) : a;
    status = this->Segment(all, a, b, wholeOutput, table, geometry) ? 1 : 0;
    if (status == 1 && wholeOutput->GetNumberOfPoints() == 0)
      status = 2; // aborted: every rank's output stays empty
  }
  all = nullptr; // rank 0: the gathered copy is no longer needed
  vtkSmartPointer<vtkDataArray> ids;
  status = vtkVoxxScatterPieces(controller, status,
    rank == 0 ? wholeOutput->GetPointData()->GetArray("RegionId") : nullptr, whole, extents, ids);
  if (status != 1)
  {
    if (status == 0 && rank != 0)
      vtkErrorMacro(<< "the segmentation failed on rank 0 (see its error)");
    output->Initialize();
    table->Initialize();
    geometry->Initialize();
    return status == 0 ? 0 : 1;
  }
  int regions = this->NumberOfRegions;
  controller->Broadcast(&regions, 1, 0);
  this->NumberOfRegions = regions;

  output->ShallowCopy(input);
  ids->SetName("RegionId");
  output->GetPointData()->AddArray(ids);
  output->GetPointData()->SetActiveScalars("RegionId");

  // The region table and the map's geometry live on rank 0 (the other ranks' are empty, so
  // ParaView's merge of the ranks' tables is rank 0's table).
  cache.image = vtkSmartPointer<vtkImageData>::New();
  cache.image->ShallowCopy(output);
  cache.table = vtkSmartPointer<vtkTable>::New();
  cache.table->ShallowCopy(table);
  cache.geometry = vtkSmartPointer<vtkPolyData>::New();
  cache.geometry->ShallowCopy(geometry);
  cache.inputTime = inputTime;
  cache.array = array;
  cache.intensity = intensity;
  cache.filterTime = this->GetMTime();
  std::copy(ext, ext + 6, cache.extent);
  cache.regions = this->NumberOfRegions;
  return 1;
}

int vtkVoxxCMapSegmenter::Segment(vtkImageData* input, vtkDataArray* array,
  vtkDataArray* intensity, vtkImageData* output, vtkTable* table, vtkPolyData* geometry)
{
  int dims[3];
  input->GetDimensions(dims); // CheckInput: non-empty, and `array` is point data

  // Progress: each stage maps its own [0, 1] into a slice of the filter's.
  auto stage = [this](double lo, double hi) {
    voxx::MapOptions o;
    o.numberOfThreads = this->NumberOfThreads;
    o.maximumDarts = std::uint64_t(this->MaximumDarts);
    o.progress = [this, lo, hi](double f) {
      this->UpdateProgress(lo + (hi - lo) * f);
      return !this->CheckAbort();
    };
    return o;
  };
  auto fail = [&](const voxx::MapStatus& st, const char* what) {
    if (st.aborted)
    {
      output->Initialize();
      table->Initialize();
      geometry->Initialize();
      return 1;
    }
    vtkErrorMacro(<< what << " of array '" << (array->GetName() ? array->GetName() : "")
                  << "': " << st.message);
    output->Initialize();
    table->Initialize();
    geometry->Initialize();
    return 0;
  };

  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::int32_t> regions;
  std::int32_t N = 0;
  voxx::MapStatus st;
  voxx::MergeReport merge;
  if (this->MergeCriterion == LABEL_EQUALITY)
  {
    switch (array->GetDataType())
    {
      case VTK_FLOAT:
        st = LabelFloats<float>(array, dims, regions, N, stage(0.0, 0.15));
        break;
      case VTK_DOUBLE:
        st = LabelFloats<double>(array, dims, regions, N, stage(0.0, 0.15));
        break;
#define VOXX_LABEL_CASE(code, type)                                                              \
  case code:                                                                                       \
    st = LabelIntegers<type>(array, dims, regions, N, stage(0.0, 0.15));                           \
    break;
      VOXX_LABEL_CASE(VTK_CHAR, char)
      VOXX_LABEL_CASE(VTK_SIGNED_CHAR, signed char)
      VOXX_LABEL_CASE(VTK_UNSIGNED_CHAR, unsigned char)
      VOXX_LABEL_CASE(VTK_SHORT, short)
      VOXX_LABEL_CASE(VTK_UNSIGNED_SHORT, unsigned short)
      VOXX_LABEL_CASE(VTK_INT, int)
      VOXX_LABEL_CASE(VTK_UNSIGNED_INT, unsigned int)
      VOXX_LABEL_CASE(VTK_LONG, long)
      VOXX_LABEL_CASE(VTK_UNSIGNED_LONG, unsigned long)
      VOXX_LABEL_CASE(VTK_LONG_LONG, long long)
      VOXX_LABEL_CASE(VTK_UNSIGNED_LONG_LONG, unsigned long long)
      VOXX_LABEL_CASE(VTK_ID_TYPE, vtkIdType)
#undef VOXX_LABEL_CASE
      default:
        vtkErrorMacro(<< "cannot segment arrays of type " << array->GetDataTypeAsString());
        return 0;
    }
  }
  else
  {
    std::vector<float> values(std::size_t(array->GetNumberOfTuples()));
    for (vtkIdType i = 0; i < array->GetNumberOfTuples(); ++i)
      values[std::size_t(i)] = float(array->GetComponent(i, 0));
    voxx::MergeSettings ms;
    ms.threshold = this->Threshold;
    ms.minimumRegionSize = this->MinimumRegionSize;
    ms.preserveTopology = this->PreserveTopology;
    st = voxx::segment_by_intensity(values.data(), dims, ms, stage(0.0, 0.3), regions, N, merge);
    // Stability: bins narrower than the noise fragment the image into specks that only the
    // minimum-size rule removes. More such merges than regions found marks that side of the
    // threshold sweep (Documentation/SpeedAccuracy.md; test_segmentation_stability.py).
    if (st.ok && merge.sizeMerges > std::int64_t(merge.finalRegions))
    {
      vtkWarningMacro(<< "Threshold " << this->Threshold << " of array '"
                      << (array->GetName() ? array->GetName() : "") << "' looks inside the noise: "
                      << merge.sizeMerges << " regions smaller than " << this->MinimumRegionSize
                      << " voxels were merged away, more than the " << merge.finalRegions
                      << " regions found; raise Threshold or smooth the image first.");
    }
  }
  if (!st.ok)
    return fail(st, "segmentation");
  voxx::SplitReport split;
  if (this->MergeCriterion == INTENSITY_DIFFERENCE && this->SplitTouching)
  {
    const voxx::SplitSettings ss = voxx::split_settings_for(this->MinimumRegionSize, input->GetSpacing());
    st = voxx::split_touching_regions(regions, N, dims, ss, stage(0.3, 0.32), split);
    if (!st.ok)
      return fail(st, "splitting of touching regions");
  }
  const double tLabel = seconds_since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  std::vector<std::uint8_t> matrix;
  bool gpuMatrix = false;
  if (this->Cuda->Wanted(this, this->Backend))
  {
#ifdef VOXX_HAVE_CUDA
    try
    {
      matrix.resize((std::size_t(dims[0]) + 1) * (std::size_t(dims[1]) + 1) * (std::size_t(dims[2]) + 1));
      const voxx::cuda::Status gs = this->Cuda->Context().intervoxel_matrix(regions.data(), dims, matrix.data());
      gpuMatrix = gs.ok;
      if (!gs.ok)
        this->Cuda->Warn(this, "CUDA backend: " + gs.message + "; computing the intervoxel matrix on the CPU.");
    }
    catch (const std::bad_alloc&)
    {
      this->Cuda->Warn(this, "CUDA backend: no host memory for the matrix; computing it on the CPU.");
    }
    this->UpdateProgress(0.4);
#endif
  }
  this->LastBackend = gpuMatrix ? BACKEND_CUDA : BACKEND_CPU;
  if (!gpuMatrix)
  {
    st = voxx::compute_intervoxel_matrix(regions.data(), dims, matrix, stage(0.32, 0.4));
    if (!st.ok)
      return fail(st, "intervoxel matrix");
  }
  const double tMatrix = seconds_since(t1);
  const auto t2 = std::chrono::steady_clock::now();
  voxx::MinimalMap map;
  st = map.build(std::move(regions), N, dims, std::move(matrix), stage(0.4, 0.85));
  if (!st.ok)
    return fail(st, "minimal map");
  const double tMap = seconds_since(t2);

  const std::vector<std::int32_t>& regionImage = map.regions();
  const auto t3 = std::chrono::steady_clock::now();
  const std::vector<voxx::RegionTopology> topo = map.region_topology();
  std::vector<voxx::RegionStats> stats;
  switch (intensity->GetDataType())
  {
    vtkTemplateMacro(Statistics<VTK_TT>(intensity, regionImage.data(), N, dims, stats));
    default:
      voxx::region_statistics<float>(regionImage.data(), N, dims, nullptr, 1, 0, stats);
  }
  voxx::region_surface_areas(map.matrix(), regionImage.data(), dims, input->GetSpacing(), stats);
  const double tTopology = seconds_since(t3);
  if (this->CheckAbort())
    return fail(voxx::MapStatus{ false, true, "aborted" }, "segmentation");
  this->UpdateProgress(0.9);

  // ---- output 0: the image with RegionId ----
  // The map's region image is freed before the output array is made, which is filled from the
  // map's matrix plane by plane: one int32 image in memory at a time, not two.
  const std::size_t voxelCount = regionImage.size();
  map.release_regions(); // the returned image is a temporary, freed here
  output->ShallowCopy(input);
  auto ids = vtkSmartPointer<vtkIntArray>::New();
  ids->SetName("RegionId");
  ids->SetNumberOfTuples(vtkIdType(voxelCount));
  {
    std::int32_t* dst = ids->GetPointer(0);
    const std::size_t plane = std::size_t(dims[0]) * std::size_t(dims[1]);
    map.region_planes([&](int z, const std::int32_t* planeIds) {
      std::copy(planeIds, planeIds + plane, dst + plane * std::size_t(z));
      return true;
    });
  }
  output->GetPointData()->AddArray(ids);
  output->GetPointData()->SetActiveScalars("RegionId");

  // ---- output 1: the region table ----
  const vtkIdType rows = N;
  int ext[6];
  input->GetExtent(ext);
  const double* spacing = input->GetSpacing();
  const double voxelVolume = std::fabs(spacing[0] * spacing[1] * spacing[2]);
  auto cId = Column<vtkIntArray>(table, "RegionId", rows);
  vtkSmartPointer<vtkLongLongArray> cLabel;
  if (this->MergeCriterion == LABEL_EQUALITY)
    cLabel = Column<vtkLongLongArray>(table, "Label", rows);
  auto cCount = Column<vtkIdTypeArray>(table, "VoxelCount", rows);
  auto cVolume = Column<vtkDoubleArray>(table, "Volume", rows);
  const char* boundNames[6] = { "XMin", "XMax", "YMin", "YMax", "ZMin", "ZMax" };
  vtkSmartPointer<vtkIntArray> cBounds[6];
  for (int b = 0; b < 6; ++b)
    cBounds[b] = Column<vtkIntArray>(table, boundNames[b], rows);
  auto cCx = Column<vtkDoubleArray>(table, "CentroidX", rows);
  auto cCy = Column<vtkDoubleArray>(table, "CentroidY", rows);
  auto cCz = Column<vtkDoubleArray>(table, "CentroidZ", rows);
  auto cMean = Column<vtkDoubleArray>(table, "MeanIntensity", rows);
  auto cMin = Column<vtkDoubleArray>(table, "MinIntensity", rows);
  auto cMax = Column<vtkDoubleArray>(table, "MaxIntensity", rows);
  auto cStd = Column<vtkDoubleArray>(table, "StdIntensity", rows);
  auto cArea = Column<vtkDoubleArray>(table, "SurfaceArea", rows);
  auto cFill = Column<vtkDoubleArray>(table, "EllipsoidFill", rows);
  auto cFaces = Column<vtkIntArray>(table, "BoundaryFaceCount", rows);
  auto cNAdj = Column<vtkIntArray>(table, "NumberOfAdjacentRegions", rows);
  auto cAdj = vtkSmartPointer<vtkStringArray>::New();
  cAdj->SetName("AdjacentRegions");
  cAdj->SetNumberOfValues(rows);
  table->AddColumn(cAdj);
  auto cBorder = Column<vtkIntArray>(table, "TouchesBorder", rows); // int: CSV writers print chars
  auto cParent = Column<vtkIntArray>(table, "ParentRegionId", rows);
  auto cChi = Column<vtkIntArray>(table, "EulerCharacteristic", rows);
  auto cB0 = Column<vtkIntArray>(table, "Betti0", rows);
  auto cB1 = Column<vtkIntArray>(table, "Betti1", rows);
  auto cB2 = Column<vtkIntArray>(table, "Betti2", rows);
  for (std::int32_t r = 1; r <= N; ++r)
  {
    const vtkIdType row = r - 1;
    const voxx::RegionStats& s = stats[std::size_t(r)];
    const voxx::RegionTopology& t = topo[std::size_t(r)];
    cId->SetValue(row, r);
    if (cLabel)
      cLabel->SetValue(row, static_cast<long long>(array->GetComponent(vtkIdType(s.firstVoxel), 0)));
    cCount->SetValue(row, s.voxels);
    cVolume->SetValue(row, double(s.voxels) * voxelVolume);
    for (int b = 0; b < 6; ++b)
      cBounds[b]->SetValue(row, s.bounds[b] + ext[2 * (b / 2)]);
    double ijk[3], xyz[3];
    for (int a = 0; a < 3; ++a)
      ijk[a] = s.indexSum[a] / double(s.voxels) + ext[2 * a];
    input->TransformContinuousIndexToPhysicalPoint(ijk, xyz);
    cCx->SetValue(row, xyz[0]);
    cCy->SetValue(row, xyz[1]);
    cCz->SetValue(row, xyz[2]);
    const std::int64_t valid = s.voxels - s.nanCount;
    const double mean = s.mean();
    cMean->SetValue(row, mean);
    cMin->SetValue(row, valid > 0 ? s.min : std::nan(""));
    cMax->SetValue(row, valid > 0 ? s.max : std::nan(""));
    cStd->SetValue(row,
      valid > 0 ? std::sqrt(std::max(0.0, s.sumSquares / double(valid) - mean * mean)) : std::nan(""));
    cArea->SetValue(row, s.surfaceArea);
    cFill->SetValue(row, voxx::ellipsoid_fill(s, spacing));
    cFaces->SetValue(row, t.boundaryFaces);
    cNAdj->SetValue(row, int(t.adjacent.size()) - ((!t.adjacent.empty() && t.adjacent[0] == 0) ? 1 : 0));
    std::ostringstream adj;
    bool firstId = true;
    for (std::int32_t q : t.adjacent)
    {
      adj << (firstId ? "" : " ") << q;
      firstId = false;
    }
    cAdj->SetValue(row, adj.str());
    cBorder->SetValue(row, (!t.adjacent.empty() && t.adjacent[0] == 0) ? 1 : 0);
    cParent->SetValue(row, t.parent);
    cChi->SetValue(row, int(t.euler));
    cB0->SetValue(row, int(t.betti0));
    cB1->SetValue(row, int(t.betti1));
    cB2->SetValue(row, int(t.betti2));
  }
  // Stability: merging by mean intensity cannot separate objects in contact (Segmentation.md);
  // such a merge leaves a region that is no ellipsoid. Among the regions inside the image (not
  // touching its border, no cavity, at least 64 voxels), those filling less than 90 % of their
  // moment ellipsoid (two equal touching balls: 82 %) are reported (test_segmentation_touching).
  if (this->MergeCriterion == INTENSITY_DIFFERENCE)
  {
    int suspects = 0, inside = 0;
    for (vtkIdType row = 0; row < rows; ++row)
    {
      if (cBorder->GetValue(row) || cB2->GetValue(row) > 0 || cCount->GetValue(row) < 64)
        continue;
      ++inside;
      if (cFill->GetValue(row) < 0.9)
        ++suspects;
    }
    if (suspects > 0)
    {
      vtkWarningMacro(<< suspects << " of the " << inside << " regions inside the image fill less "
                      << "than 90 % of their moment ellipsoid (column EllipsoidFill; two touching "
                      << "balls fill 82 %): objects in contact were probably merged, which merging "
                      << "by mean intensity cannot undo. "
                      << (this->SplitTouching
                             ? "SplitTouching found in them neither two cores deep enough nor two ellipsoids "
                               "that fit much better than one (or the pieces were too small)."
                             : "Turn on SplitTouching to split them at their necks (or lower Threshold "
                               "where a dimmer seam parts them)."));
    }
  }

  // Field data: the map's size at each level, its cells, and the timings.
  {
    const voxx::LevelCounts& c = map.counts();
    auto darts = vtkSmartPointer<vtkIdTypeArray>::New();
    darts->SetName("DartsPerLevel");
    for (std::uint64_t v : { c.level0, c.level1, c.level2, c.level3 })
      darts->InsertNextValue(vtkIdType(v));
    table->GetFieldData()->AddArray(darts);
    auto cells = vtkSmartPointer<vtkIdTypeArray>::New();
    cells->SetName("MapCells"); // vertices, edges, faces, volumes of the minimal map
    for (int i = 0; i < 4; ++i)
      cells->InsertNextValue(vtkIdType(map.map().count_cells(i)));
    table->GetFieldData()->AddArray(cells);
    auto fictive = vtkSmartPointer<vtkIdTypeArray>::New();
    fictive->SetName("FictiveLinels");
    fictive->InsertNextValue(vtkIdType(c.fictiveLinels));
    table->GetFieldData()->AddArray(fictive);
    auto timing = vtkSmartPointer<vtkDoubleArray>::New();
    timing->SetName("StageSeconds"); // labelling/merging, matrix, map, topology+statistics
    for (double v : { tLabel, tMatrix, tMap, tTopology })
      timing->InsertNextValue(v);
    table->GetFieldData()->AddArray(timing);
    if (this->MergeCriterion == INTENSITY_DIFFERENCE)
    {
      auto m = vtkSmartPointer<vtkIdTypeArray>::New();
      // initial regions, threshold merges, size merges, final regions, darts of the initial
      // map, darts of that map after the in-place merges, merges refused by PreserveTopology
      m->SetName("Merges");
      for (std::int64_t v : { std::int64_t(merge.initialRegions), merge.thresholdMerges,
             merge.sizeMerges, std::int64_t(merge.finalRegions), std::int64_t(merge.initialDarts),
             std::int64_t(merge.finalDarts), merge.topologyRefusals })
        m->InsertNextValue(vtkIdType(v));
      table->GetFieldData()->AddArray(m);
      if (this->SplitTouching)
      {
        auto sp = vtkSmartPointer<vtkIdTypeArray>::New();
        // Regions examined (not ellipsoids), regions split by the distance cores, pieces added,
        // splits by the two-ellipsoid fit.
        sp->SetName("Splits");
        for (std::int32_t v : { split.examined, split.split, split.piecesAdded, split.pairSplits })
          sp->InsertNextValue(vtkIdType(v));
        table->GetFieldData()->AddArray(sp);
      }
    }
  }

  // ---- output 2: the map's geometry ----
  if (this->GenerateMapGeometry)
  {
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToDouble();
    std::unordered_map<std::uint32_t, vtkIdType> pid;
    auto point = [&](std::uint32_t p) {
      auto it = pid.find(p);
      if (it != pid.end())
        return it->second;
      const std::array<int, 3> c = map.pointel_coords(p);
      double ijk[3], xyz[3];
      for (int a = 0; a < 3; ++a)
        ijk[a] = double(c[size_t(a)] + ext[2 * a]) - 0.5;
      input->TransformContinuousIndexToPhysicalPoint(ijk, xyz);
      const vtkIdType id = points->InsertNextPoint(xyz);
      pid.emplace(p, id);
      return id;
    };
    auto verts = vtkSmartPointer<vtkCellArray>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    auto polys = vtkSmartPointer<vtkCellArray>::New();
    std::vector<int> vertKind, lineKind;
    const auto chains = map.edge_chains();
    std::vector<std::uint32_t> vertexPointels;
    for (const auto& ch : chains)
    {
      std::vector<vtkIdType> ids2;
      for (std::uint32_t p : ch.pointels)
        ids2.push_back(point(p));
      lines->InsertNextCell(vtkIdType(ids2.size()), ids2.data());
      lineKind.push_back(ch.fictive ? 2 : 1);
      vertexPointels.push_back(ch.pointels.front());
      vertexPointels.push_back(ch.pointels.back());
    }
    std::sort(vertexPointels.begin(), vertexPointels.end());
    vertexPointels.erase(std::unique(vertexPointels.begin(), vertexPointels.end()), vertexPointels.end());
    for (std::uint32_t p : vertexPointels)
    {
      const vtkIdType id = point(p);
      verts->InsertNextCell(1, &id);
    }
    std::vector<int> faceIds, regionA, regionB;
    const int PX = dims[0] + 1, PY = dims[1] + 1;
    map.for_each_surfel([&](std::int32_t face, std::uint32_t q, int nrm) {
      const int b = (nrm + 1) % 3, c = (nrm + 2) % 3;
      const std::uint32_t sb = b == 0 ? 1u : (b == 1 ? std::uint32_t(PX) : std::uint32_t(PX * PY));
      const std::uint32_t sc = c == 0 ? 1u : (c == 1 ? std::uint32_t(PX) : std::uint32_t(PX * PY));
      const vtkIdType quad[4] = { point(q), point(q + sb), point(q + sb + sc), point(q + sc) };
      polys->InsertNextCell(4, quad);
      faceIds.push_back(face);
      regionA.push_back(map.faces()[std::size_t(face)].regionA);
      regionB.push_back(map.faces()[std::size_t(face)].regionB);
    });
    geometry->SetPoints(points);
    geometry->SetVerts(verts);
    geometry->SetLines(lines);
    geometry->SetPolys(polys);
    // Cell order in a vtkPolyData: vertices, lines, polygons.
    const vtkIdType nv = verts->GetNumberOfCells(), nl = lines->GetNumberOfCells(),
                    np = polys->GetNumberOfCells();
    auto kind = vtkSmartPointer<vtkUnsignedCharArray>::New();
    kind->SetName("CellKind");
    auto fId = vtkSmartPointer<vtkIntArray>::New();
    fId->SetName("FaceId");
    auto rA = vtkSmartPointer<vtkIntArray>::New();
    rA->SetName("RegionIdA");
    auto rB = vtkSmartPointer<vtkIntArray>::New();
    rB->SetName("RegionIdB");
    for (auto* a : { static_cast<vtkDataArray*>(kind), static_cast<vtkDataArray*>(fId),
           static_cast<vtkDataArray*>(rA), static_cast<vtkDataArray*>(rB) })
      a->SetNumberOfTuples(nv + nl + np);
    for (vtkIdType i = 0; i < nv + nl; ++i)
    {
      kind->SetValue(i, static_cast<unsigned char>(i < nv ? 0 : lineKind[std::size_t(i - nv)]));
      fId->SetValue(i, -1);
      rA->SetValue(i, -1);
      rB->SetValue(i, -1);
    }
    for (vtkIdType i = 0; i < np; ++i)
    {
      kind->SetValue(nv + nl + i, 3);
      fId->SetValue(nv + nl + i, faceIds[std::size_t(i)]);
      rA->SetValue(nv + nl + i, regionA[std::size_t(i)]);
      rB->SetValue(nv + nl + i, regionB[std::size_t(i)]);
    }
    geometry->GetCellData()->AddArray(kind);
    geometry->GetCellData()->AddArray(fId);
    geometry->GetCellData()->AddArray(rA);
    geometry->GetCellData()->AddArray(rB);
    geometry->GetCellData()->SetActiveScalars("RegionIdA");
  }
  this->NumberOfRegions = N;
  this->UpdateProgress(1.0);
  return 1;
}
