#include "vtkVoxxTIFFStackReader.h"

#include "TiffStack.h"

#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkErrorCode.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkIntArray.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkVoxxTIFFStackReader);
vtkCxxSetObjectMacro(vtkVoxxTIFFStackReader, FileNames, vtkStringArray);

struct vtkVoxxTIFFStackReader::Internals
{
  voxx::TiffStack Stack;
  bool Opened = false;
  std::vector<bool> ChannelEnabled; // index = channel; missing = enabled
  std::vector<int> OutputChannels;  // file channel of each output component
  std::string Unit = "pixel";
  std::string Layout;
};

namespace
{
int vtk_type(voxx::SampleType t)
{
  switch (t)
  {
    case voxx::SampleType::UInt8:
      return VTK_UNSIGNED_CHAR;
    case voxx::SampleType::Int8:
      return VTK_SIGNED_CHAR;
    case voxx::SampleType::UInt16:
      return VTK_UNSIGNED_SHORT;
    case voxx::SampleType::Int16:
      return VTK_SHORT;
    case voxx::SampleType::UInt32:
      return VTK_UNSIGNED_INT;
    case voxx::SampleType::Int32:
      return VTK_INT;
    case voxx::SampleType::Float32:
      return VTK_FLOAT;
    case voxx::SampleType::Float64:
      return VTK_DOUBLE;
  }
  return VTK_UNSIGNED_CHAR;
}

unsigned long vtk_error_code(voxx::StackError e)
{
  switch (e)
  {
    case voxx::StackError::None:
      return vtkErrorCode::NoError;
    case voxx::StackError::FileNotFound:
      return vtkErrorCode::FileNotFoundError;
    case voxx::StackError::CannotOpen:
      return vtkErrorCode::CannotOpenFileError;
    case voxx::StackError::NotTiff:
      return vtkErrorCode::UnrecognizedFileTypeError;
    case voxx::StackError::Unsupported:
      return vtkErrorCode::UnrecognizedFileTypeError;
    case voxx::StackError::Inconsistent:
      return vtkErrorCode::FileFormatError;
    case voxx::StackError::Corrupt:
      return vtkErrorCode::PrematureEndOfFileError;
    case voxx::StackError::TooLarge:
      return vtkVoxxTIFFStackReader::MemoryLimitError;
    case voxx::StackError::BadRequest:
      return vtkVoxxTIFFStackReader::BadRequestError;
    case voxx::StackError::Aborted:
      return vtkVoxxTIFFStackReader::AbortedError;
  }
  return vtkErrorCode::UnknownError;
}
} // namespace

vtkVoxxTIFFStackReader::vtkVoxxTIFFStackReader()
  : Internal(new Internals)
{
  this->SetNumberOfInputPorts(0);
  this->SetNumberOfOutputPorts(1);
  this->Internal->Stack.set_message_handler([this](const voxx::StackMessage& m) {
    if (m.isError)
    {
      vtkErrorMacro(<< m.text);
    }
    else
    {
      vtkWarningMacro(<< m.text);
    }
  });
}

vtkVoxxTIFFStackReader::~vtkVoxxTIFFStackReader()
{
  this->SetFileName(nullptr);
  this->SetFileNames(nullptr);
}

int vtkVoxxTIFFStackReader::FillOutputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkImageData");
  return 1;
}

void vtkVoxxTIFFStackReader::AddFileName(const char* name)
{
  if (!name)
  {
    return;
  }
  if (!this->FileNames)
  {
    this->FileNames = vtkStringArray::New();
  }
  this->FileNames->InsertNextValue(name);
  this->Modified();
}

void vtkVoxxTIFFStackReader::RemoveAllFileNames()
{
  if (this->FileNames && this->FileNames->GetNumberOfValues() > 0)
  {
    this->FileNames->Reset();
    this->Modified();
  }
}

int vtkVoxxTIFFStackReader::CanReadFile(const char* fname)
{
  if (!fname)
  {
    return 0;
  }
  std::ifstream in(fname, std::ios::binary);
  unsigned char m[4] = { 0, 0, 0, 0 };
  if (!in.read(reinterpret_cast<char*>(m), 4))
  {
    return 0;
  }
  const bool le = m[0] == 'I' && m[1] == 'I' && (m[2] == 42 || m[2] == 43) && m[3] == 0;
  const bool be = m[0] == 'M' && m[1] == 'M' && m[2] == 0 && (m[3] == 42 || m[3] == 43);
  return (le || be) ? 1 : 0;
}

void vtkVoxxTIFFStackReader::SetChannelEnabled(int channel, bool enabled)
{
  if (channel < 0 || channel > 4096)
  {
    vtkErrorMacro(<< "channel index " << channel << " out of range");
    return;
  }
  auto& v = this->Internal->ChannelEnabled;
  if (channel >= int(v.size()))
  {
    if (enabled)
    {
      return; // missing entries are enabled already
    }
    v.resize(std::size_t(channel) + 1, true);
  }
  if (v[channel] != enabled)
  {
    v[channel] = enabled;
    this->Modified();
  }
}

bool vtkVoxxTIFFStackReader::GetChannelEnabled(int channel) const
{
  const auto& v = this->Internal->ChannelEnabled;
  return channel < 0 ? false : (channel >= int(v.size()) || v[channel]);
}

void vtkVoxxTIFFStackReader::EnableAllChannels()
{
  if (!this->Internal->ChannelEnabled.empty())
  {
    this->Internal->ChannelEnabled.clear();
    this->Modified();
  }
}

int vtkVoxxTIFFStackReader::GetNumberOfChannels() const
{
  return this->Internal->Opened ? this->Internal->Stack.info().channels : 0;
}

int vtkVoxxTIFFStackReader::GetNumberOfTimeSteps() const
{
  return this->Internal->Opened ? this->Internal->Stack.info().timeSteps : 0;
}

const char* vtkVoxxTIFFStackReader::GetSpacingUnit() const
{
  return this->Internal->Unit.c_str();
}

const char* vtkVoxxTIFFStackReader::GetLayoutDescription() const
{
  return this->Internal->Layout.c_str();
}

int vtkVoxxTIFFStackReader::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  Internals& in = *this->Internal;
  this->SetErrorCode(vtkErrorCode::NoError);
  in.Opened = false;
  in.OutputChannels.clear();
  in.Unit = "pixel";
  in.Layout.clear();
  outInfo->Remove(vtkStreamingDemandDrivenPipeline::TIME_STEPS());
  outInfo->Remove(vtkStreamingDemandDrivenPipeline::TIME_RANGE());
  const int empty[6] = { 0, -1, 0, -1, 0, -1 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), empty, 6);

  in.Stack.set_memory_limit(this->MemoryLimitMiB > 0 ? uint64_t(this->MemoryLimitMiB) << 20
                                                     : voxx::TiffStack::default_memory_limit());
  bool ok;
  if (this->FileNames && this->FileNames->GetNumberOfValues() > 0)
  {
    std::vector<std::string> names;
    for (vtkIdType i = 0; i < this->FileNames->GetNumberOfValues(); ++i)
    {
      names.push_back(this->FileNames->GetValue(i));
    }
    ok = in.Stack.open(names);
  }
  else if (this->FileName && *this->FileName)
  {
    ok = in.Stack.open(std::string(this->FileName));
  }
  else
  {
    vtkErrorMacro(<< "no FileName or FileNames given");
    this->SetErrorCode(vtkErrorCode::NoFileNameError);
    return 1; // empty output, no pipeline failure cascade
  }
  if (!ok)
  {
    this->SetErrorCode(vtk_error_code(in.Stack.error_code()));
    return 1;
  }
  const voxx::StackInfo& info = in.Stack.info();
  for (int a = 0; a < 3; ++a)
  {
    if (this->ResampleFactors[a] < 1)
    {
      vtkErrorMacro(<< "ResampleFactors must be >= 1, got " << this->ResampleFactors[0] << ", "
                    << this->ResampleFactors[1] << ", " << this->ResampleFactors[2]);
      this->SetErrorCode(BadRequestError);
      return 1;
    }
  }
  for (int c = 0; c < info.channels; ++c)
  {
    if (this->GetChannelEnabled(c))
    {
      in.OutputChannels.push_back(c);
    }
  }
  if (in.OutputChannels.empty())
  {
    vtkErrorMacro(<< info.files.front() << ": every channel is disabled");
    this->SetErrorCode(BadRequestError);
    return 1;
  }
  int dims[3];
  voxx::TiffStack::output_dimensions(info, this->ResampleFactors, dims);
  const int whole[6] = { 0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1 };
  double spacing[3];
  for (int a = 0; a < 3; ++a)
  {
    const double s = this->DataSpacing[a] > 0 ? this->DataSpacing[a] : info.spacing[a];
    spacing[a] = s * this->ResampleFactors[a];
  }
  // A block mean sits at the centre of its block.
  double origin[3] = { 0, 0, 0 };
  if (this->ResampleMode == RESAMPLE_MEAN)
  {
    for (int a = 0; a < 3; ++a)
    {
      const double s = spacing[a] / this->ResampleFactors[a];
      origin[a] = 0.5 * (this->ResampleFactors[a] - 1) * s;
    }
  }
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole, 6);
  outInfo->Set(vtkDataObject::SPACING(), spacing, 3);
  outInfo->Set(vtkDataObject::ORIGIN(), origin, 3);
  outInfo->Set(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT(), 1);
  vtkDataObject::SetPointDataActiveScalarInfo(
    outInfo, vtk_type(info.type), int(in.OutputChannels.size()));
  if (info.timeSteps > 1)
  {
    std::vector<double> steps(info.timeSteps);
    for (int t = 0; t < info.timeSteps; ++t)
    {
      steps[t] = info.timeInterval > 0 ? t * info.timeInterval : double(t);
    }
    outInfo->Set(vtkStreamingDemandDrivenPipeline::TIME_STEPS(), steps.data(), info.timeSteps);
    const double range[2] = { steps.front(), steps.back() };
    outInfo->Set(vtkStreamingDemandDrivenPipeline::TIME_RANGE(), range, 2);
  }
  in.Unit = info.unit;
  in.Layout = info.layout;
  in.Opened = true;
  return 1;
}

int vtkVoxxTIFFStackReader::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkImageData* output = vtkImageData::GetData(outInfo);
  output->Initialize();
  Internals& in = *this->Internal;
  if (!in.Opened)
  {
    return 1; // RequestInformation already reported the error; the output stays empty
  }
  const voxx::StackInfo& info = in.Stack.info();
  int ext[6];
  outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), ext);
  if (ext[1] < ext[0] || ext[3] < ext[2] || ext[5] < ext[4])
  {
    return 1; // empty request
  }

  voxx::ReadRequest request;
  request.extent.assign(ext, ext + 6);
  for (int a = 0; a < 3; ++a)
  {
    request.resample[a] = this->ResampleFactors[a];
  }
  request.mode = this->ResampleMode == RESAMPLE_NEAREST ? voxx::ResampleMode::Nearest
                                                        : voxx::ResampleMode::Mean;
  request.flipY = this->FlipY != 0;
  request.channelEnabled = in.ChannelEnabled;
  request.timeStep = 0;
  if (info.timeSteps > 1 && outInfo->Has(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP()))
  {
    const double t = outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_TIME_STEP());
    const double dt = info.timeInterval > 0 ? info.timeInterval : 1.0;
    request.timeStep = std::clamp(int(std::lround(t / dt)), 0, info.timeSteps - 1);
  }
  request.progress = [this](double f) {
    this->UpdateProgress(f);
    return !this->CheckAbort();
  };

  const int nc = int(in.OutputChannels.size());
  const uint64_t bytes = in.Stack.output_bytes(request);
  if (bytes > in.Stack.memory_limit())
  {
    vtkErrorMacro(<< info.files.front() << ": output of " << (bytes >> 20)
                  << " MiB exceeds the memory limit of " << (in.Stack.memory_limit() >> 20)
                  << " MiB (raise MemoryLimitMiB, resample or skip channels)");
    this->SetErrorCode(MemoryLimitError);
    return 1;
  }
  output->SetExtent(ext);
  output->AllocateScalars(vtk_type(info.type), nc);
  vtkDataArray* scalars = output->GetPointData()->GetScalars();
  scalars->SetName("Intensity");
  if (!in.Stack.read(request, scalars->GetVoidPointer(0)))
  {
    this->SetErrorCode(vtk_error_code(in.Stack.error_code()));
    output->Initialize();
    return 1;
  }
  for (int k = 0; k < nc; ++k)
  {
    const std::string name = "Channel " + std::to_string(in.OutputChannels[k]);
    scalars->SetComponentName(k, name.c_str());
  }

  // Metadata for scripts and ParaView's Information panel.
  vtkFieldData* fd = output->GetFieldData();
  auto add_string = [fd](const char* name, const std::string& value) {
    vtkNew<vtkStringArray> a;
    a->SetName(name);
    a->InsertNextValue(value);
    fd->AddArray(a);
  };
  add_string("SpacingUnit", info.unit);
  add_string("SpacingSource",
    (this->DataSpacing[0] > 0 || this->DataSpacing[1] > 0 || this->DataSpacing[2] > 0)
      ? std::string("user")
      : std::string(voxx::spacing_source_name(info.spacingSource)));
  add_string("StackLayout", info.layout);
  add_string("Compression", info.compression);
  vtkNew<vtkIntArray> channels;
  channels->SetName("ChannelIndices");
  for (int c : in.OutputChannels)
  {
    channels->InsertNextValue(c);
  }
  fd->AddArray(channels);
  if (info.timeSteps > 1)
  {
    const double t = info.timeInterval > 0 ? request.timeStep * info.timeInterval : request.timeStep;
    output->GetInformation()->Set(vtkDataObject::DATA_TIME_STEP(), t);
  }
  return 1;
}

void vtkVoxxTIFFStackReader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
  os << indent << "FileNames: " << (this->FileNames ? this->FileNames->GetNumberOfValues() : 0)
     << " name(s)\n";
  os << indent << "DataSpacing: " << this->DataSpacing[0] << ", " << this->DataSpacing[1] << ", "
     << this->DataSpacing[2] << "\n";
  os << indent << "ResampleFactors: " << this->ResampleFactors[0] << ", "
     << this->ResampleFactors[1] << ", " << this->ResampleFactors[2] << "\n";
  os << indent << "ResampleMode: " << (this->ResampleMode == RESAMPLE_MEAN ? "Mean" : "Nearest")
     << "\n";
  os << indent << "MemoryLimitMiB: " << this->MemoryLimitMiB << "\n";
  os << indent << "FlipY: " << this->FlipY << "\n";
  os << indent << "DisabledChannels:";
  for (std::size_t c = 0; c < this->Internal->ChannelEnabled.size(); ++c)
  {
    if (!this->Internal->ChannelEnabled[c])
    {
      os << " " << c;
    }
  }
  os << "\n";
}
