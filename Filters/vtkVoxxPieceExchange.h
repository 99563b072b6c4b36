// Private helper of the Voxx::Filters wrappers (not installed, not wrapped): moving image pieces
// between the ranks of a distributed run (ParaView's pvbatch/pvserver under MPI), for filters
// whose result depends on the whole image.
#ifndef vtkVoxxPieceExchange_h
#define vtkVoxxPieceExchange_h

#include "vtkSmartPointer.h"

#include <vector>

class vtkDataArray;
class vtkImageData;
class vtkInformation;
class vtkMultiProcessController;

// The controller of a distributed request: the output is asked for piece p of n > 1 and the
// global controller has n processes of which this is p (ParaView's convention). Null otherwise
// (one process, or pieces streamed in one process), when the caller must work serially.
vtkMultiProcessController* vtkVoxxDistributedController(vtkInformation* outInfo);

// The input request of a filter whose result depends on the whole image, for the output port
// `outInfo` that asked: in one process, the whole input in one piece; on one rank of several,
// that rank's piece only (the piece of the port's UPDATE_EXTENT, or of the whole extent for a
// port without one, e.g. a table), which RequestData then exchanges with the other ranks.
void vtkVoxxRequestGlobalInput(vtkInformation* inInfo, vtkInformation* outInfo);

// The output port an executive request comes from (FROM_OUTPUT_PORT; 0 when absent), within
// `ports`.
int vtkVoxxRequestingPort(vtkInformation* request, int ports);

// Collective. Every rank passes its piece (point arrays `arrays`, by name, on `piece`'s extent);
// rank 0 gets an image of extent `whole` holding those arrays assembled (zero where no piece
// lies) and each rank's extent in `extents` (6 per rank); the other ranks get null. `ok` is this
// rank's verdict on its own input: when any rank passes false nothing is exchanged and every
// rank gets null with `anyFailed` set.
vtkSmartPointer<vtkImageData> vtkVoxxGatherPieces(vtkMultiProcessController* controller,
  vtkImageData* piece, const std::vector<vtkDataArray*>& arrays, const int whole[6], bool ok,
  std::vector<int>& extents, bool& anyFailed);

// Collective, after vtkVoxxGatherPieces. Rank 0 passes `status` (1 ok, 0 failed, 2 aborted) and,
// when 1, `wholeArray` on the whole extent; each rank receives the status and, when 1, its block
// of the array (its extent from the gather). Returns the status on every rank.
int vtkVoxxScatterPieces(vtkMultiProcessController* controller, int status,
  vtkDataArray* wholeArray, const int whole[6], const std::vector<int>& extents,
  vtkSmartPointer<vtkDataArray>& block);

// Copies the tuples of `src` (on extent srcExt) inside `box` into `dst` (on extent dstExt).
void vtkVoxxCopyBlock(vtkDataArray* src, const int srcExt[6], vtkDataArray* dst,
  const int dstExt[6], const int box[6]);

#endif
