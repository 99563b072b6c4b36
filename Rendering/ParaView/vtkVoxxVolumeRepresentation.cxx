#include "vtkVoxxVolumeRepresentation.h"

#include "vtkDataArray.h"
#include "vtkImageAppend.h"
#include "vtkImageData.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPVLODVolume.h"
#include "vtkPointData.h"
#include "vtkVolumeProperty.h"
#include "vtkVoxxChannelTransferFunctions.h"
#include "vtkVoxxRayCastMapper.h"

#include <algorithm>
#include <cmath>
#include <vector>

vtkStandardNewMacro(vtkVoxxVolumeRepresentation);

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

void vtkVoxxVolumeRepresentation::SetEmptySpaceSkipping(int on)
{
  this->GetVoxxMapper()->SetEmptySpaceSkipping(on);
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

void vtkVoxxVolumeRepresentation::SetChannelColoring(int mode)
{
  mode = std::max(static_cast<int>(CHANNELS_AUTO), std::min(static_cast<int>(CHANNELS_DYES), mode));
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
  if (!ok || !controller || controller->GetNumberOfProcesses() < 2 ||
    (this->VoxxBlendMode != MAXIMUM && this->VoxxBlendMode != MEAN))
  {
    return ok;
  }
  vtkImageData* piece = vtkImageData::SafeDownCast(this->Cache);
  vtkNew<vtkImageData> nothing;
  std::vector<vtkSmartPointer<vtkDataObject>> pieces;
  controller->Gather(piece ? static_cast<vtkDataObject*>(piece) : nothing.GetPointer(), pieces, 0);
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
  if (dyes)
  {
    if (this->DyeTime != scalars->GetMTime())
    {
      if (this->Dyes->FillFromArray(scalars, this->DyeProperty))
      {
        this->DyeTime = scalars->GetMTime();
      }
    }
    this->DyeProperty->SetInterpolationType(this->Property->GetInterpolationType());
    this->DyeProperty->SetIndependentComponents(true);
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
void vtkVoxxVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "VoxxBlendMode: " << this->VoxxBlendMode << "\n";
  os << indent << "VoxxSampleDistance: " << this->VoxxSampleDistance << "\n";
  os << indent << "ChannelColoring: " << this->ChannelColoring << "\n";
}
