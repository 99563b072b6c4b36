#include "vtkVoxxRegionSelector.h"

#include "vtkCommunicator.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkSmartPointer.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVoxxFilterUtilities.h"
#include "vtkVoxxPieceExchange.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <unordered_set>
#include <vector>

vtkStandardNewMacro(vtkVoxxRegionSelector);

vtkVoxxRegionSelector::vtkVoxxRegionSelector()
{
  this->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "RegionId");
}

void vtkVoxxRegionSelector::AddRegionId(vtkIdType id)
{
  this->RegionIds.push_back(id);
  this->Modified();
}

void vtkVoxxRegionSelector::RemoveAllRegionIds()
{
  if (!this->RegionIds.empty())
  {
    this->RegionIds.clear();
    this->Modified();
  }
}

void vtkVoxxRegionSelector::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "SelectionMode: " << (this->SelectionMode == BY_ID ? "ById" : "SeedPoint") << "\n";
  os << indent << "RegionIds:";
  for (vtkIdType id : this->RegionIds)
    os << " " << id;
  os << "\n";
  os << indent << "SeedPoint: " << this->SeedPoint[0] << " " << this->SeedPoint[1] << " "
     << this->SeedPoint[2] << "\n";
  os << indent << "OutputMode: " << (this->OutputMode == MASK ? "Mask" : "Crop") << "\n";
  os << indent << "Margin: " << this->Margin << "\n";
}

int vtkVoxxRegionSelector::RequestInformation(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // The output's whole extent is the input's; in Crop mode the data's extent is the box, known
  // only once the regions are read.
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  int whole[6];
  inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole, 6);
  vtkDataObject::SetPointDataActiveScalarInfo(outInfo, VTK_UNSIGNED_CHAR, 1);
  // Pieces (MPI ranks): each rank selects on its piece (RequestData agrees the box with the rest).
  outInfo->Set(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT(), 1);
  return 1;
}

int vtkVoxxRegionSelector::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // The box needs the whole image: all of it in one process; under MPI this rank's piece, and
  // the seed's region and the box are agreed in RequestData.
  vtkVoxxRequestGlobalInput(
    inputVector[0]->GetInformationObject(0), outputVector->GetInformationObject(0));
  return 1;
}

int vtkVoxxRegionSelector::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkImageData* input = vtkImageData::GetData(inputVector[0]);
  vtkImageData* output = vtkImageData::GetData(outputVector);
  if (!input || !output)
  {
    vtkErrorMacro(<< "needs a vtkImageData input");
    return 0;
  }
  output->Initialize();
  this->Selected.clear();
  // Aborted, or the input was (VTK marks this output ABORTED too): no error. Under MPI the
  // ranks go on together (their collective steps must all run).
  if (!vtkVoxxDistributedController(outputVector->GetInformationObject(0)) && this->CheckAbort())
  {
    return 1;
  }
  vtkDataArray* ids = this->GetInputArrayToProcess(0, inputVector);
  if (!ids)
  {
    vtkErrorMacro(<< "the input has no region-id point array (expected 'RegionId' from "
                     "vtkVoxxCMapSegmenter, or the array chosen with SetInputArrayToProcess)");
    return 0;
  }
  if (ids->GetNumberOfTuples() != input->GetNumberOfPoints() || ids->GetNumberOfComponents() != 1 ||
    ids->GetDataType() == VTK_FLOAT || ids->GetDataType() == VTK_DOUBLE)
  {
    vtkErrorMacro(<< "array '" << (ids->GetName() ? ids->GetName() : "")
                  << "' is not a one-component integer point array of region ids");
    return 0;
  }
  int ext[6], dims[3];
  input->GetExtent(ext);
  input->GetDimensions(dims);
  const vtkIdType n = input->GetNumberOfPoints();

  // The chosen ids.
  std::unordered_set<long long> chosen;
  vtkMultiProcessController* controller =
    vtkVoxxDistributedController(outputVector->GetInformationObject(0));
  const bool leader = !controller || controller->GetLocalProcessId() == 0;
  if (this->SelectionMode == BY_SEED_POINT)
  {
    // The seed must lie in the whole image; under MPI the rank whose piece holds it tells the
    // others its region.
    int whole[6];
    inputVector[0]->GetInformationObject(0)->Get(
      vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
    double ijk[3];
    input->TransformPhysicalPointToContinuousIndex(this->SeedPoint, ijk);
    int v[3];
    bool mine = true;
    for (int a = 0; a < 3; ++a)
    {
      v[a] = static_cast<int>(std::floor(ijk[a] + 0.5));
      if (!(v[a] >= whole[2 * a] && v[a] <= whole[2 * a + 1]))
      {
        vtkErrorMacro(<< "the seed point (" << this->SeedPoint[0] << ", " << this->SeedPoint[1]
                      << ", " << this->SeedPoint[2] << ") lies outside the image");
        return 0;
      }
      mine = mine && v[a] >= ext[2 * a] && v[a] <= ext[2 * a + 1];
    }
    long long id = std::numeric_limits<long long>::min();
    if (mine)
    {
      const vtkIdType i = (v[0] - ext[0]) + vtkIdType(dims[0]) * ((v[1] - ext[2]) + vtkIdType(dims[1]) * (v[2] - ext[4]));
      id = static_cast<long long>(ids->GetTuple1(i));
    }
    if (controller)
    {
      long long any = id;
      controller->AllReduce(&id, &any, 1, vtkCommunicator::MAX_OP);
      id = any;
    }
    chosen.insert(id);
  }
  else
  {
    for (vtkIdType id : this->RegionIds)
      chosen.insert(static_cast<long long>(id));
  }

  // Mask and box.
  auto mask = vtkSmartPointer<vtkUnsignedCharArray>::New();
  mask->SetName("Mask");
  mask->SetNumberOfTuples(n);
  int box[6] = { std::numeric_limits<int>::max(), std::numeric_limits<int>::min(),
    std::numeric_limits<int>::max(), std::numeric_limits<int>::min(),
    std::numeric_limits<int>::max(), std::numeric_limits<int>::min() };
  std::unordered_set<long long> present;
  vtkIdType i = 0;
  for (int z = 0; z < dims[2]; ++z)
  {
    this->UpdateProgress(0.8 * double(z) / double(dims[2]));
    if (this->CheckAbort())
    {
      output->Initialize();
      return 1;
    }
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x, ++i)
      {
        const long long r = static_cast<long long>(ids->GetTuple1(i));
        const bool in = chosen.count(r) > 0;
        mask->SetValue(i, in ? 1 : 0);
        if (in)
        {
          present.insert(r);
          box[0] = std::min(box[0], x);
          box[1] = std::max(box[1], x);
          box[2] = std::min(box[2], y);
          box[3] = std::max(box[3], y);
          box[4] = std::min(box[4], z);
          box[5] = std::max(box[5], z);
        }
      }
  }
  if (controller)
  {
    // The box and the regions present, over all ranks (the box in whole-image indices).
    int local[6], global[6];
    for (int a = 0; a < 3; ++a)
    {
      const bool none = box[2 * a] > box[2 * a + 1];
      local[2 * a] = none ? std::numeric_limits<int>::max() : box[2 * a] + ext[2 * a];
      local[2 * a + 1] = none ? std::numeric_limits<int>::max() : -(box[2 * a + 1] + ext[2 * a]);
    }
    controller->AllReduce(local, global, 6, vtkCommunicator::MIN_OP);
    for (int a = 0; a < 3; ++a)
    {
      const bool none = global[2 * a] == std::numeric_limits<int>::max();
      box[2 * a] = none ? std::numeric_limits<int>::max() : global[2 * a] - ext[2 * a];
      box[2 * a + 1] = none ? std::numeric_limits<int>::min() : -global[2 * a + 1] - ext[2 * a];
    }
    std::vector<long long> order(chosen.begin(), chosen.end());
    std::sort(order.begin(), order.end());
    std::vector<int> here(order.size()), anywhere(order.size());
    for (std::size_t k = 0; k < order.size(); ++k)
      here[k] = present.count(order[k]) ? 1 : 0;
    controller->AllReduce(here.data(), anywhere.data(), vtkIdType(order.size()), vtkCommunicator::MAX_OP);
    for (std::size_t k = 0; k < order.size(); ++k)
      if (anywhere[k])
        present.insert(order[k]);
  }
  for (long long r : chosen)
    if (present.count(r))
      this->Selected.push_back(vtkIdType(r));
  std::sort(this->Selected.begin(), this->Selected.end());
  if (this->Selected.size() != chosen.size() && leader)
  {
    std::ostringstream missing;
    for (long long r : chosen)
      if (!present.count(r))
        missing << " " << r;
    vtkWarningMacro(<< "region ids not present in '" << (ids->GetName() ? ids->GetName() : "")
                    << "':" << missing.str());
  }
  if (this->OutputMode == CROP && present.empty())
  {
    vtkErrorMacro(<< "none of the chosen regions is in the image: nothing to crop to");
    return 0;
  }

  // The output extent: everything, or the box grown by the margin.
  int outExt[6];
  std::copy(ext, ext + 6, outExt);
  if (this->OutputMode == CROP)
    for (int a = 0; a < 3; ++a)
    {
      outExt[2 * a] = std::max(ext[2 * a], ext[2 * a] + box[2 * a] - this->Margin);
      outExt[2 * a + 1] = std::min(ext[2 * a + 1], ext[2 * a] + box[2 * a + 1] + this->Margin);
    }
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  if (outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES()) > 1)
  {
    int piece[6];
    outInfo->Get(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), piece);
    for (int a = 0; a < 3; ++a)
    {
      outExt[2 * a] = std::max(outExt[2 * a], piece[2 * a]);
      outExt[2 * a + 1] = std::min(outExt[2 * a + 1], piece[2 * a + 1]);
      if (outExt[2 * a + 1] < outExt[2 * a])
        return 1; // this piece holds none of the selection: the output stays empty
    }
  }
  output->SetExtent(outExt);
  output->SetSpacing(input->GetSpacing());
  output->SetOrigin(input->GetOrigin());
  output->SetDirectionMatrix(input->GetDirectionMatrix());
  output->GetFieldData()->ShallowCopy(input->GetFieldData());
  const int od[3] = { outExt[1] - outExt[0] + 1, outExt[3] - outExt[2] + 1, outExt[5] - outExt[4] + 1 };
  const vtkIdType on = vtkIdType(od[0]) * od[1] * od[2];
  auto index = [&](int x, int y, int z) {
    return (x - ext[0]) + vtkIdType(dims[0]) * ((y - ext[2]) + vtkIdType(dims[1]) * (z - ext[4]));
  };
  // Every point array, masked (and cropped).
  vtkPointData* inPD = input->GetPointData();
  auto outMask = vtkSmartPointer<vtkUnsignedCharArray>::New();
  outMask->SetName("Mask");
  outMask->SetNumberOfTuples(on);
  std::vector<vtkSmartPointer<vtkDataArray>> outArrays;
  for (int a = 0; a < inPD->GetNumberOfArrays(); ++a)
  {
    vtkDataArray* src = inPD->GetArray(a);
    if (!src || src->GetNumberOfTuples() != n || (src->GetName() && std::string(src->GetName()) == "Mask"))
      continue;
    vtkSmartPointer<vtkDataArray> dst = vtkSmartPointer<vtkDataArray>::Take(src->NewInstance());
    dst->SetName(src->GetName());
    dst->SetNumberOfComponents(src->GetNumberOfComponents());
    dst->SetNumberOfTuples(on);
    outArrays.push_back(dst);
  }
  vtkIdType o = 0;
  for (int z = outExt[4]; z <= outExt[5]; ++z)
    for (int y = outExt[2]; y <= outExt[3]; ++y)
      for (int x = outExt[0]; x <= outExt[1]; ++x, ++o)
      {
        const vtkIdType s = index(x, y, z);
        const bool in = mask->GetValue(s) != 0;
        outMask->SetValue(o, in ? 1 : 0);
        int k = 0;
        for (int a = 0; a < inPD->GetNumberOfArrays(); ++a)
        {
          vtkDataArray* src = inPD->GetArray(a);
          if (!src || src->GetNumberOfTuples() != n || (src->GetName() && std::string(src->GetName()) == "Mask"))
            continue;
          vtkDataArray* dst = outArrays[std::size_t(k++)];
          if (in)
            dst->SetTuple(o, s, src);
          else
            for (int c = 0; c < dst->GetNumberOfComponents(); ++c)
              dst->SetComponent(o, c, 0.0);
        }
      }
  for (auto& a : outArrays)
    output->GetPointData()->AddArray(a);
  output->GetPointData()->AddArray(outMask);
  output->GetPointData()->SetActiveScalars("Mask");
  this->UpdateProgress(1.0);
  return 1;
}
