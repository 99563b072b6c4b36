#include "vtkVoxxPhantomSource.h"

#include "vtkDataObject.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"
#include "vtkTypeInt32Array.h"
#include "vtkUnsignedShortArray.h"
#include "vtkVoxxFilterUtilities.h"

#include "Phantom/NucleiPhantom.h"

#include <algorithm>
#include <exception>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkVoxxPhantomSource);

//------------------------------------------------------------------------------
vtkVoxxPhantomSource::vtkVoxxPhantomSource()
{
  this->SetNumberOfInputPorts(0);
  const voxx::NucleiPhantomParams defaults;
  for (int k = 0; k < 3; ++k)
  {
    this->Dimensions[k] = defaults.dims[k];
    this->Spacing[k] = defaults.spacing[k];
  }
  this->NumberOfNuclei = defaults.numberOfNuclei;
  this->NumberOfPlacedNuclei = 0;
  this->RadiusRange[0] = defaults.radiusMin;
  this->RadiusRange[1] = defaults.radiusMax;
  this->NumberOfChannels = defaults.numberOfChannels;
  this->PeakIntensity = defaults.peakIntensity;
  this->PeakPhotons = defaults.peakPhotons;
  this->ReadNoise = defaults.readNoise;
  this->Background = defaults.background;
  this->EdgeWidth = defaults.edgeWidth;
  this->Seed = static_cast<vtkIdType>(defaults.seed);
  this->AllowTouching = defaults.allowTouching;
  this->RandomOrientation = defaults.randomOrientation;
  this->GenerateLabels = true;
  this->MaximumOutputBytes = defaults.maxOutputBytes;
}

//------------------------------------------------------------------------------
vtkVoxxPhantomSource::~vtkVoxxPhantomSource() = default;

namespace
{
voxx::NucleiPhantomParams ParamsOf(vtkVoxxPhantomSource* self)
{
  voxx::NucleiPhantomParams p;
  const int* dims = self->GetDimensions();
  const double* spacing = self->GetSpacing();
  for (int k = 0; k < 3; ++k)
  {
    p.dims[k] = dims[k];
    p.spacing[k] = spacing[k];
  }
  p.numberOfNuclei = self->GetNumberOfNuclei();
  p.radiusMin = self->GetRadiusRange()[0];
  p.radiusMax = self->GetRadiusRange()[1];
  p.numberOfChannels = self->GetNumberOfChannels();
  p.peakIntensity = self->GetPeakIntensity();
  p.peakPhotons = self->GetPeakPhotons();
  p.readNoise = self->GetReadNoise();
  p.background = self->GetBackground();
  p.edgeWidth = self->GetEdgeWidth();
  p.seed = static_cast<std::uint64_t>(self->GetSeed());
  p.allowTouching = self->GetAllowTouching();
  p.randomOrientation = self->GetRandomOrientation();
  p.generateLabels = self->GetGenerateLabels();
  p.maxOutputBytes = self->GetMaximumOutputBytes();
  return p;
}
} // namespace

//------------------------------------------------------------------------------
int vtkVoxxPhantomSource::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  const voxx::NucleiPhantomParams params = ParamsOf(this);
  std::string error;
  if (!voxx::validate_nuclei_phantom_params(params, error))
  {
    vtkErrorMacro(<< "invalid phantom parameters: " << error);
    // Leave no stale image from an earlier, valid run downstream.
    if (vtkImageData* output = vtkImageData::GetData(outInfo))
    {
      output->Initialize();
    }
    return 0;
  }
  int extent[6] = { 0, params.dims[0] - 1, 0, params.dims[1] - 1, 0, params.dims[2] - 1 };
  double origin[3] = { 0.0, 0.0, 0.0 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent, 6);
  outInfo->Set(vtkDataObject::SPACING(), this->Spacing, 3);
  outInfo->Set(vtkDataObject::ORIGIN(), origin, 3);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, VTK_UNSIGNED_SHORT, this->NumberOfChannels);
  outInfo->Set(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT(), 1); // pieces are cut from the whole
  return 1;
}

//------------------------------------------------------------------------------
int vtkVoxxPhantomSource::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkImageData* output = vtkImageData::GetData(outInfo);
  if (!output)
  {
    vtkErrorMacro(<< "no vtkImageData output");
    return 0;
  }
  output->Initialize();
  this->NumberOfPlacedNuclei = 0;
  const voxx::NucleiPhantomParams params = ParamsOf(this);

  // The phantom is generated whole: placement is global, and the stream per slice keeps
  // any piece identical to the same voxels of the whole.
  int extent[6] = { 0, params.dims[0] - 1, 0, params.dims[1] - 1, 0, params.dims[2] - 1 };
  const vtkIdType voxels = static_cast<vtkIdType>(params.dims[0]) * params.dims[1] * params.dims[2];
  std::string error;
  if (!voxx::validate_nuclei_phantom_params(params, error))
  {
    vtkErrorMacro(<< "invalid phantom parameters: " << error);
    return 0;
  }

  vtkNew<vtkUnsignedShortArray> intensity;
  intensity->SetName("Intensity");
  intensity->SetNumberOfComponents(params.numberOfChannels);
  vtkNew<vtkTypeInt32Array> labels;
  labels->SetName("Labels");
  try
  {
    const bool allocated = intensity->Allocate(voxels * params.numberOfChannels) != 0 &&
      (!params.generateLabels || labels->Allocate(voxels) != 0);
    if (!allocated)
    {
      vtkErrorMacro(<< "cannot allocate " << voxx::nuclei_phantom_output_bytes(params)
                    << " bytes for the phantom");
      return 0;
    }
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro(<< "cannot allocate the phantom: " << e.what());
    return 0;
  }
  intensity->SetNumberOfTuples(voxels);
  if (params.generateLabels)
  {
    labels->SetNumberOfTuples(voxels);
  }

  std::vector<voxx::Nucleus> nuclei;
  std::string warning;
  const bool ok = voxx::generate_nuclei_phantom_into(params, intensity->GetPointer(0),
    params.generateLabels ? labels->GetPointer(0) : nullptr, nuclei, warning, error,
    [this](double fraction) {
      this->UpdateProgress(fraction);
      return !this->CheckAbort();
    });
  if (!ok)
  {
    if (this->CheckAbort())
    {
      vtkDebugMacro(<< "aborted");
      return 1; // an abort is a request, not a failure: the output stays empty
    }
    vtkErrorMacro(<< "phantom generation failed: " << error);
    return 0;
  }
  if (!warning.empty())
  {
    vtkWarningMacro(<< warning);
  }
  this->NumberOfPlacedNuclei = static_cast<int>(nuclei.size());

  output->SetExtent(extent);
  output->SetSpacing(this->Spacing);
  output->SetOrigin(0.0, 0.0, 0.0);
  output->GetPointData()->SetScalars(intensity);
  if (params.generateLabels)
  {
    output->GetPointData()->AddArray(labels);
  }

  vtkFieldData* field = output->GetFieldData();
  vtkNew<vtkStringArray> unit;
  unit->SetName("SpacingUnit");
  unit->InsertNextValue("um");
  field->AddArray(unit);
  // The ground-truth geometry, for checking segmentations against the truth downstream.
  vtkNew<vtkTypeInt32Array> ids;
  ids->SetName("NucleusLabel");
  vtkNew<vtkDoubleArray> centers;
  centers->SetName("NucleusCenter");
  centers->SetNumberOfComponents(3);
  vtkNew<vtkDoubleArray> axes;
  axes->SetName("NucleusSemiAxes");
  axes->SetNumberOfComponents(3);
  vtkNew<vtkDoubleArray> rotations;
  rotations->SetName("NucleusRotation");
  rotations->SetNumberOfComponents(9);
  for (const voxx::Nucleus& n : nuclei)
  {
    ids->InsertNextValue(n.label);
    centers->InsertNextTuple(n.center.data());
    axes->InsertNextTuple(n.semiAxes.data());
    rotations->InsertNextTuple(n.rotation.data());
  }
  field->AddArray(ids);
  field->AddArray(centers);
  field->AddArray(axes);
  field->AddArray(rotations);

  // A piece (MPI rank) or sub-extent request: the same voxels as the whole, cut out of it.
  int piece[6];
  outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), piece);
  bool empty = false;
  for (int a = 0; a < 3; ++a)
  {
    piece[2 * a] = std::max(piece[2 * a], extent[2 * a]);
    piece[2 * a + 1] = std::min(piece[2 * a + 1], extent[2 * a + 1]);
    empty = empty || piece[2 * a + 1] < piece[2 * a];
  }
  if (empty)
  {
    output->Initialize();
    return 1;
  }
  vtkVoxxCropImage(output, piece);
  return 1;
}

//------------------------------------------------------------------------------
void vtkVoxxPhantomSource::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Dimensions: " << this->Dimensions[0] << " " << this->Dimensions[1] << " "
     << this->Dimensions[2] << "\n";
  os << indent << "Spacing: " << this->Spacing[0] << " " << this->Spacing[1] << " "
     << this->Spacing[2] << "\n";
  os << indent << "NumberOfNuclei: " << this->NumberOfNuclei << "\n";
  os << indent << "NumberOfPlacedNuclei: " << this->NumberOfPlacedNuclei << "\n";
  os << indent << "RadiusRange: " << this->RadiusRange[0] << " " << this->RadiusRange[1] << "\n";
  os << indent << "NumberOfChannels: " << this->NumberOfChannels << "\n";
  os << indent << "PeakIntensity: " << this->PeakIntensity << "\n";
  os << indent << "PeakPhotons: " << this->PeakPhotons << "\n";
  os << indent << "ReadNoise: " << this->ReadNoise << "\n";
  os << indent << "Background: " << this->Background << "\n";
  os << indent << "EdgeWidth: " << this->EdgeWidth << "\n";
  os << indent << "Seed: " << this->Seed << "\n";
  os << indent << "AllowTouching: " << (this->AllowTouching ? "On" : "Off") << "\n";
  os << indent << "RandomOrientation: " << (this->RandomOrientation ? "On" : "Off") << "\n";
  os << indent << "GenerateLabels: " << (this->GenerateLabels ? "On" : "Off") << "\n";
  os << indent << "MaximumOutputBytes: " << this->MaximumOutputBytes << "\n";
}
