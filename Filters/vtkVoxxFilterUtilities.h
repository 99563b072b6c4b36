// Private helper of the Voxx::Filters wrappers (not installed, not wrapped).
#ifndef vtkVoxxFilterUtilities_h
#define vtkVoxxFilterUtilities_h

#include "vtkAlgorithm.h"
#include "vtkDataArray.h"
#include "vtkDataObject.h"
#include "vtkDataSet.h"
#include "vtkExtentTranslator.h"
#include "vtkFieldData.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationIntegerRequestKey.h" // UPDATE_SPLIT_MODE
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <algorithm>

// The point array a filter processes: `selected` (what GetInputArrayToProcess found) or, when
// the selection names no array (ParaView's list was empty when the proxy was made, or nothing
// was set), the active point scalars. Null when neither exists; a name that matches nothing
// stays an error for the caller to report.
inline vtkDataArray* vtkVoxxSelectedPointArray(
  vtkDataArray* selected, vtkInformation* selection, vtkDataSet* input)
{
  if (selected)
    return selected;
  const char* name = selection && selection->Has(vtkDataObject::FIELD_NAME())
    ? selection->Get(vtkDataObject::FIELD_NAME())
    : nullptr;
  return (!name || !name[0]) ? input->GetPointData()->GetScalars() : nullptr;
}

// For filters whose result depends on the whole image (regions are global): asks the input for
// its whole extent, exactly, whatever piece is requested downstream.
inline void vtkVoxxRequestWholeInput(vtkInformation* inInfo)
{
  int whole[6];
  inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), whole, 6);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::EXACT_EXTENT(), 1);
  // One piece: a source upstream that splits requests into pieces must not split this one.
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER(), 0);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES(), 1);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_GHOST_LEVELS(), 0);
}

// Pieces (MPI ranks in ParaView). A consumer asks for UPDATE_EXTENT (usually the whole extent)
// with UPDATE_PIECE_NUMBER of UPDATE_NUMBER_OF_PIECES; for an output that sets
// CAN_PRODUCE_SUB_EXTENT the executive splits that extent into the piece just before
// RequestData (vtkStreamingDemandDrivenPipeline::ExecuteDataStart). A filter needs the same
// piece earlier, in RequestUpdateExtent, to ask its input for the piece plus what its kernel
// reaches: this computes it exactly as the executive will.
inline void vtkVoxxPieceExtent(vtkInformation* outInfo, int ext[6])
{
  using SDDP = vtkStreamingDemandDrivenPipeline;
  outInfo->Get(SDDP::UPDATE_EXTENT(), ext);
  const int pieces =
    outInfo->Has(SDDP::UPDATE_NUMBER_OF_PIECES()) ? outInfo->Get(SDDP::UPDATE_NUMBER_OF_PIECES()) : 1;
  if (pieces <= 1 || !outInfo->Has(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT()))
    return;
  const int piece = outInfo->Get(SDDP::UPDATE_PIECE_NUMBER());
  const int ghost = outInfo->Get(SDDP::UPDATE_NUMBER_OF_GHOST_LEVELS());
  const int mode = outInfo->Has(vtkExtentTranslator::UPDATE_SPLIT_MODE())
    ? outInfo->Get(vtkExtentTranslator::UPDATE_SPLIT_MODE())
    : vtkExtentTranslator::BLOCK_MODE;
  int whole[6];
  std::copy(ext, ext + 6, whole);
  vtkNew<vtkExtentTranslator> translator;
  translator->PieceToExtentThreadSafe(piece, pieces, ghost, whole, ext, mode, 0);
}

// Asks the input for `ext` as one piece: the split into pieces was done by the caller
// (vtkVoxxPieceExtent), so the source upstream must not split it again.
inline void vtkVoxxRequestInputExtent(vtkInformation* inInfo, const int ext[6])
{
  using SDDP = vtkStreamingDemandDrivenPipeline;
  inInfo->Set(SDDP::UPDATE_EXTENT(), ext, 6);
  inInfo->Set(SDDP::UPDATE_PIECE_NUMBER(), 0);
  inInfo->Set(SDDP::UPDATE_NUMBER_OF_PIECES(), 1);
  inInfo->Set(SDDP::UPDATE_NUMBER_OF_GHOST_LEVELS(), 0);
}

// Replaces `image` by its sub-block `ext` (inside its extent): every point array is copied,
// geometry and field data kept. No-op when the extents already agree.
inline void vtkVoxxCropImage(vtkImageData* image, const int ext[6])
{
  int current[6];
  image->GetExtent(current);
  if (std::equal(current, current + 6, ext))
    return;
  vtkNew<vtkImageData> piece;
  piece->SetExtent(const_cast<int*>(ext));
  piece->SetSpacing(image->GetSpacing());
  piece->SetOrigin(image->GetOrigin());
  piece->SetDirectionMatrix(image->GetDirectionMatrix());
  piece->GetPointData()->CopyAllocate(image->GetPointData(), piece->GetNumberOfPoints());
  piece->GetPointData()->CopyStructuredData(image->GetPointData(), current, ext);
  piece->GetFieldData()->ShallowCopy(image->GetFieldData());
  image->ShallowCopy(piece);
}

#endif
