#include "vtkVoxxVolumeRepresentation.h"

#include "vtkColorTransferFunction.h"
#include "vtkDataArray.h"
#include "vtkDiscretizableColorTransferFunction.h"
#include "vtkFieldData.h"
#include "vtkImageAppend.h"
#include "vtkImageData.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPVLODVolume.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkVolumeProperty.h"
#include "vtkCommunicator.h"
#include "vtkVoxxChannelTransferFunctions.h"
#include "vtkVoxxRayCastMapper.h"

#include <algorithm>
#include <cmath>
#include <vector>

vtkStandardNewMacro(vtkVoxxVolumeRepresentation);

namespace
{
// The low/high percentiles of component `comp` of `array` over all ranks' pieces, each point
// counted once: neighbouring pieces share a layer of points, owned by the piece below it (a
// piece drops its upper layer on each axis unless it is the image's). The ranks' histograms are
// summed and the percentile is the sample at rank floor(p/100 (n - 1)), as in
// voxx::compute_percentiles: exact for 8- and 16-bit integers (one bin per value); other types
// use 65536 bins between the global minimum and maximum (within one bin of the serial value).
// Collective: every rank calls it with the same `type` (a rank without the array passes null).
bool GlobalPercentiles(vtkMultiProcessController* c, vtkImageData* piece, vtkDataArray* array,
  int type, int comp, const int whole[6], double lowP, double highP, double out[2])
{
  const bool exact = type == VTK_UNSIGNED_CHAR || type == VTK_SIGNED_CHAR || type == VTK_CHAR ||
    type == VTK_UNSIGNED_SHORT || type == VTK_SHORT;
  const int bins = (type == VTK_UNSIGNED_CHAR || type == VTK_SIGNED_CHAR || type == VTK_CHAR) ? 256 : 65536;
  double offset = 0.0, width = 1.0;
  if (exact)
  {
    offset = (type == VTK_SIGNED_CHAR || type == VTK_CHAR) ? -128.0 : (type == VTK_SHORT ? -32768.0 : 0.0);
  }
  int ext[6] = { 0, -1, 0, -1, 0, -1 };
  if (piece && array)
  {
    piece->GetExtent(ext);
  }
  int own[6];
  for (int a = 0; a < 3; ++a)
  {
    own[2 * a] = ext[2 * a];
    own[2 * a + 1] = ext[2 * a + 1] < whole[2 * a + 1] ? ext[2 * a + 1] - 1 : ext[2 * a + 1];
  }
  const vtkIdType nx = ext[1] - ext[0] + 1, ny = ext[3] - ext[2] + 1;
  auto forEach = [&](auto&& f) {
    if (!piece || !array)
      return;
    for (int k = own[4]; k <= own[5]; ++k)
      for (int j = own[2]; j <= own[3]; ++j)
        for (int i = own[0]; i <= own[1]; ++i)
        {
          const double v = array->GetComponent(
            (i - ext[0]) + nx * ((j - ext[2]) + ny * vtkIdType(k - ext[4])), comp);
          if (!std::isnan(v))
            f(v);
        }
  };
  if (!exact)
  {
    double lo = VTK_DOUBLE_MAX, hi = -VTK_DOUBLE_MAX;
    forEach([&](double v) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    });
    double glo = 0, ghi = 0;
    c->AllReduce(&lo, &glo, 1, vtkCommunicator::MIN_OP);
    c->AllReduce(&hi, &ghi, 1, vtkCommunicator::MAX_OP);
    if (!(glo <= ghi))
      return false;
    offset = glo;
    width = ghi > glo ? (ghi - glo) / (bins - 1) : 1.0;
  }
  std::vector<long long> counts(std::size_t(bins), 0), total(std::size_t(bins), 0);
  forEach([&](double v) {
    const double b = std::floor((v - offset) / width + (exact ? 0.0 : 0.5));
    counts[std::size_t(std::max(0.0, std::min(double(bins - 1), b)))] += 1;
  });
  c->AllReduce(counts.data(), total.data(), bins, vtkCommunicator::SUM_OP);
  long long n = 0;
  for (long long t : total)
    n += t;
  if (n == 0)
    return false;
  const double ps[2] = { lowP, highP };
  for (int q = 0; q < 2; ++q)
  {
    const long long rank = std::min(n - 1, (long long)std::floor(ps[q] / 100.0 * double(n - 1)));
    long long seen = 0;
    int b = 0;
    for (; b < bins; ++b)
    {
      seen += total[std::size_t(b)];
      if (seen > rank)
        break;
    }
    out[q] = offset + width * std::min(b, bins - 1);
  }
  return true;
}
} // namespace

//------------------------------------------------------------------------------
vtkVoxxVolumeRepresentation::vtkVoxxVolumeRepresentation()
{
  // The route ParaView's own plugins take (pvNVIDIAIndeX): swap the protected mapper; the
  // superclass connects its input, scalar selection and cropping in RequestData /
  // UpdateMapperParameters.
  this->VolumeMapper = vtkSmartPointer<vtkVoxxRayCastMapper>::New();
}

vtkVoxxVolumeRepresentation::~vtkVoxxVolumeRepresentation() = default;

vtkVoxxRayCastMapper* vtkVoxxVolumeRepresentation::GetVoxxMapper()
{
  return vtkVoxxRayCastMapper::SafeDownCast(this->VolumeMapper);
}

//------------------------------------------------------------------------------
void vtkVoxxVolumeRepresentation::SetVoxxBlendMode(int mode)
{
  mode = std::max(static_cast<int>(ALPHA), std::min(static_cast<int>(MEAN), mode));
  if (mode != this->VoxxBlendMode)
  {
    const bool gathers = [](int m) { return m == MAXIMUM || m == MEAN; }(mode);
    const bool gathered = this->VoxxBlendMode == MAXIMUM || this->VoxxBlendMode == MEAN;
    this->VoxxBlendMode = mode;
    if (gathers != gathered)
    {
      this->MarkModified(); // RequestData decides what each rank renders (see there)
    }
    else
    {
      this->Modified();
    }
  }
}

void vtkVoxxVolumeRepresentation::SetVoxxSampleDistance(double d)
{
  if (d != this->VoxxSampleDistance)
  {
    this->VoxxSampleDistance = d;
    this->Modified();
  }
}

void vtkVoxxVolumeRepresentation::SetEarlyTerminationOpacity(double v)
{
  this->GetVoxxMapper()->SetEarlyTerminationOpacity(v);
  this->Modified();
}

void vtkVoxxVolumeRepresentation::SetAverageIPScalarRange(double lo, double hi)
{
  this->GetVoxxMapper()->SetAverageIPScalarRange(lo, hi);
  this->Modified();
}

void vtkVoxxVolumeRepresentation::SetEmptySpaceSkipping(int on)
{
  this->GetVoxxMapper()->SetEmptySpaceSkipping(on);
  this->Modified();
}

void vtkVoxxVolumeRepresentation::SetEmptySpaceBlockSize(int size)
{
  this->GetVoxxMapper()->SetEmptySpaceBlockSize(size);
  this->Modified();
}

void vtkVoxxVolumeRepresentation::SetNumberOfThreads(int n)
{
  this->GetVoxxMapper()->SetNumberOfThreads(n);
  this->Modified();
}

void vtkVoxxVolumeRepresentation::SetBackend(int backend)
{
  this->GetVoxxMapper()->SetBackend(backend);
  this->Modified();
}

void vtkVoxxVolumeRepresentation::SetCUDAFiltering(int filtering)
{
  this->GetVoxxMapper()->SetCUDAFiltering(filtering);
  this->Modified();
}

void vtkVoxxVolumeRepresentation::SetChannelColoring(int mode)
{
  mode = std::max(static_cast<int>(CHANNELS_AUTO), std::min(static_cast<int>(CHANNELS_MAPS), mode));
  if (mode != this->ChannelColoring)
  {
    this->ChannelColoring = mode;
    this->DyeTime = 0;
    this->Modified();
  }
}

//------------------------------------------------------------------------------
int vtkVoxxVolumeRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  const int ok = this->Superclass::RequestData(request, inputVector, outputVector);
  this->Gathered = false;
  // Under MPI each rank renders its piece and IceT blends the ranks' images in depth order
  // ("over"). That is alpha compositing, exact for Alpha; a maximum or a mean along the ray is
  // not an "over" of the pieces' maxima or means. So for those two every rank sends its piece
  // to rank 0, which renders the whole image; the others render nothing (their images are
  // empty, so the blend is rank 0's image). This runs on every rank together (RequestData is
  // collective in ParaView's update); the blend mode is the same on all of them.
  vtkMultiProcessController* controller = vtkMultiProcessController::GetGlobalController();
  this->GlobalDyeRanges.clear();
  this->DyeTime = 0;
  if (!ok || !controller || controller->GetNumberOfProcesses() < 2)
  {
    return ok;
  }
  if (this->VoxxBlendMode != MAXIMUM && this->VoxxBlendMode != MEAN)
  {
    this->ComputeGlobalDyeRanges(controller);
    return ok;
  }
  vtkImageData* piece = vtkImageData::SafeDownCast(this->Cache);
  // What travels: geometry and point arrays (field data, e.g. strings with spaces, does not
  // survive the legacy-format marshalling and is not rendered).
  vtkNew<vtkImageData> part;
  if (piece)
  {
    part->ShallowCopy(piece);
    part->GetFieldData()->Initialize();
  }
  std::vector<vtkSmartPointer<vtkDataObject>> pieces;
  controller->Gather(part, pieces, 0);
  vtkSmartPointer<vtkImageData> image = vtkSmartPointer<vtkImageData>::New();
  if (controller->GetLocalProcessId() == 0)
  {
    vtkNew<vtkImageAppend> append;
    append->PreserveExtentsOn();
    for (const auto& p : pieces)
    {
      vtkImageData* part = vtkImageData::SafeDownCast(p);
      if (part && part->GetNumberOfPoints() > 0)
      {
        append->AddInputData(part);
      }
    }
    if (append->GetNumberOfInputConnections(0) > 0)
    {
      append->Update();
      image->ShallowCopy(append->GetOutput());
      if (piece)
      {
        image->SetDirectionMatrix(piece->GetDirectionMatrix());
      }
    }
  }
  this->Cache = image;
  this->VolumeMapper->SetInputData(image);
  this->DataSize = image->GetActualMemorySize();
  this->Gathered = true;
  return ok;
}

//------------------------------------------------------------------------------
void vtkVoxxVolumeRepresentation::ComputeGlobalDyeRanges(vtkMultiProcessController* controller)
{
  // Rank 0 names the point arrays of 1-4 components; every rank then takes part in each
  // array's histograms (with nothing where it lacks the array or has no piece).
  vtkImageData* piece = vtkImageData::SafeDownCast(this->Cache);
  std::string names;
  if (controller->GetLocalProcessId() == 0 && piece)
  {
    vtkPointData* pd = piece->GetPointData();
    for (int a = 0; a < pd->GetNumberOfArrays(); ++a)
    {
      vtkDataArray* array = pd->GetArray(a);
      if (array && array->GetName() && array->GetNumberOfComponents() <= 4)
        names += std::string(array->GetName()) + '\n';
    }
  }
  int length = int(names.size());
  controller->Broadcast(&length, 1, 0);
  names.resize(std::size_t(length));
  controller->Broadcast(&names[0], length, 0);
  std::size_t start = 0;
  while (start < names.size())
  {
    const std::size_t end = names.find('\n', start);
    const std::string name = names.substr(start, end - start);
    start = end + 1;
    vtkDataArray* array = piece ? piece->GetPointData()->GetArray(name.c_str()) : nullptr;
    int info[2] = { array ? array->GetDataType() : -1, array ? array->GetNumberOfComponents() : -1 };
    int agreed[2] = { -1, -1 };
    controller->AllReduce(info, agreed, 2, vtkCommunicator::MAX_OP);
    std::vector<std::array<double, 2>> ranges;
    bool ok = agreed[0] >= 0;
    for (int c = 0; ok && c < agreed[1]; ++c)
    {
      double r[2];
      ok = GlobalPercentiles(controller, piece, array, agreed[0], c, this->WholeExtent,
        this->Dyes->GetLowPercentile(), this->Dyes->GetHighPercentile(), r);
      ranges.push_back({ r[0], r[1] });
    }
    if (ok)
      this->GlobalDyeRanges[name] = ranges;
  }
}

//------------------------------------------------------------------------------
void vtkVoxxVolumeRepresentation::UpdateMapperParameters()
{
  this->Superclass::UpdateMapperParameters();
  vtkVoxxRayCastMapper* mapper = this->GetVoxxMapper();
  switch (this->VoxxBlendMode)
  {
    case MAXIMUM:
      mapper->SetBlendMode(vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND);
      break;
    case MEAN:
      mapper->SetBlendMode(vtkVolumeMapper::AVERAGE_INTENSITY_BLEND);
      break;
    default:
      mapper->SetBlendMode(vtkVolumeMapper::COMPOSITE_BLEND);
  }

  vtkImageData* image = vtkImageData::SafeDownCast(mapper->GetInput());
  double distance = this->VoxxSampleDistance;
  if (!(distance > 0) && image)
  {
    const double* s = image->GetSpacing();
    const double smallest = std::min({ std::abs(s[0]), std::abs(s[1]), std::abs(s[2]) });
    distance = smallest > 0 ? smallest / 2 : 1.0;
  }
  if (distance > 0)
  {
    mapper->SetSampleDistance(distance);
  }

  // No colour array chosen yet (ParaView picks one by itself only for its own Volume type): the
  // superclass hides the volume; we show the active point scalars with channel dyes instead, so
  // that switching to this representation shows the data at once.
  bool noArray = false;
  if (!this->Actor->GetVisibility() && this->GetVisibility() && image &&
    image->GetPointData()->GetScalars())
  {
    noArray = true;
    mapper->SetScalarModeToUsePointData();
    mapper->SelectScalarArray(static_cast<const char*>(nullptr));
    this->Actor->SetVisibility(1);
  }

  // Channel colouring: our own property with one dye per component, or ParaView's.
  vtkDataArray* scalars = nullptr;
  if (image)
  {
    const char* name = noArray ? nullptr : mapper->GetArrayName();
    scalars = (name && name[0]) ? image->GetPointData()->GetArray(name)
                                : image->GetPointData()->GetScalars();
  }
  const int comps = scalars ? scalars->GetNumberOfComponents() : 0;
  const bool dyes = scalars && comps >= 1 && comps <= 4 &&
    (noArray || this->ChannelColoring == CHANNELS_DYES ||
      (this->ChannelColoring == CHANNELS_AUTO && comps > 1));
  const bool maps = scalars && comps >= 1 && comps <= 4 && !noArray &&
    this->ChannelColoring == CHANNELS_MAPS;
  if (maps)
  {
    this->UpdateChannelMaps(scalars);
    if (this->Actor->GetProperty() != this->ChannelMapProperty.GetPointer())
    {
      this->Actor->SetProperty(this->ChannelMapProperty);
    }
  }
  else if (dyes)
  {
    this->UpdateDyes(scalars);
    if (this->Actor->GetProperty() != this->DyeProperty.GetPointer())
    {
      this->Actor->SetProperty(this->DyeProperty);
    }
  }
  else if (this->Actor->GetProperty() != this->Property.GetPointer())
  {
    this->Actor->SetProperty(this->Property);
  }
}

//------------------------------------------------------------------------------
bool vtkVoxxVolumeRepresentation::UpdateDyes(vtkDataArray* scalars)
{
  const int comps = scalars->GetNumberOfComponents();
  if (this->DyeTime != scalars->GetMTime())
  {
    // Under MPI (pieces rendered per rank) the contrast of the whole image, else its own.
    auto global = scalars->GetName() ? this->GlobalDyeRanges.find(scalars->GetName())
                                     : this->GlobalDyeRanges.end();
    for (int c = 0; c < comps; ++c)
    {
      if (global != this->GlobalDyeRanges.end() && c < int(global->second.size()))
        this->Dyes->SetChannelRange(c, global->second[std::size_t(c)][0], global->second[std::size_t(c)][1]);
      else
        this->Dyes->RemoveChannelRange(c);
    }
    if (!this->Dyes->FillFromArray(scalars, this->DyeProperty))
    {
      return false;
    }
    this->DyeTime = scalars->GetMTime();
  }
  this->DyeProperty->SetInterpolationType(this->Property->GetInterpolationType());
  this->DyeProperty->SetIndependentComponents(true);
  return true;
}

//------------------------------------------------------------------------------
void vtkVoxxVolumeRepresentation::UpdateChannelMaps(vtkDataArray* scalars)
{
  const int comps = scalars->GetNumberOfComponents();
  bool haveDyes = false;
  vtkVolumeProperty* p = this->ChannelMapProperty;
  this->ChannelRamps.resize(std::size_t(comps));
  for (int c = 0; c < comps; ++c)
  {
    auto* ctf = vtkColorTransferFunction::SafeDownCast(this->GetChannelLookupTable(c));
    if (ctf)
    {
      p->SetColor(c, ctf);
      auto* dctf = vtkDiscretizableColorTransferFunction::SafeDownCast(ctf);
      vtkPiecewiseFunction* opacity = dctf ? dctf->GetScalarOpacityFunction() : nullptr;
      if (!opacity)
      {
        // No opacity function: a ramp from transparent to opaque over the table's range.
        auto& ramp = this->ChannelRamps[std::size_t(c)];
        if (!ramp)
        {
          ramp = vtkSmartPointer<vtkPiecewiseFunction>::New();
        }
        double range[2];
        ctf->GetRange(range);
        const double high = range[1] > range[0] ? range[1] : range[0] + 1;
        const double* have = ramp->GetRange();
        if (ramp->GetSize() != 2 || have[0] != range[0] || have[1] != high)
        {
          ramp->RemoveAllPoints();
          ramp->AddPoint(range[0], 0.0);
          ramp->AddPoint(high, 1.0);
        }
        opacity = ramp;
      }
      p->SetScalarOpacity(c, opacity);
    }
    else
    {
      if (!haveDyes)
      {
        haveDyes = this->UpdateDyes(scalars);
      }
      if (haveDyes)
      {
        p->SetColor(c, this->DyeProperty->GetRGBTransferFunction(c));
        p->SetScalarOpacity(c, this->DyeProperty->GetScalarOpacity(c));
      }
    }
    p->SetScalarOpacityUnitDistance(c, this->Property->GetScalarOpacityUnitDistance(0));
    p->SetComponentWeight(c, 1.0);
  }
  p->SetInterpolationType(this->Property->GetInterpolationType());
  p->SetIndependentComponents(true);
  p->ShadeOff();
}

//------------------------------------------------------------------------------
void vtkVoxxVolumeRepresentation::AddChannelLookupTable(vtkScalarsToColors* lut)
{
  this->ChannelLookupTables.emplace_back(lut);
  this->Modified();
}

void vtkVoxxVolumeRepresentation::RemoveAllChannelLookupTables()
{
  if (!this->ChannelLookupTables.empty())
  {
    this->ChannelLookupTables.clear();
    this->Modified();
  }
}

vtkScalarsToColors* vtkVoxxVolumeRepresentation::GetChannelLookupTable(int c) const
{
  return (c >= 0 && c < int(this->ChannelLookupTables.size()))
    ? this->ChannelLookupTables[std::size_t(c)].GetPointer()
    : nullptr;
}

//------------------------------------------------------------------------------
void vtkVoxxVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "VoxxBlendMode: " << this->VoxxBlendMode << "\n";
  os << indent << "VoxxSampleDistance: " << this->VoxxSampleDistance << "\n";
  os << indent << "ChannelColoring: " << this->ChannelColoring << "\n";
  os << indent << "ChannelLookupTables: " << this->ChannelLookupTables.size() << "\n";
}
