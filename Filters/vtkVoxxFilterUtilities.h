// Private helper of the Voxx::Filters wrappers (not installed, not wrapped).
#ifndef vtkVoxxFilterUtilities_h
#define vtkVoxxFilterUtilities_h

#include "vtkDataArray.h"
#include "vtkDataObject.h"
#include "vtkDataSet.h"
#include "vtkInformation.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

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
}

#endif
