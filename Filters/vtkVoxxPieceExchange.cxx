#include "vtkVoxxPieceExchange.h"

#include "vtkDataArray.h"
#include "vtkExecutive.h"
#include "vtkExtentTranslator.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkVoxxFilterUtilities.h"

#include <algorithm>

namespace
{
constexpr int kTagPiece = 47001;
constexpr int kTagBlock = 47002;

vtkIdType Points(const int e[6])
{
  vtkIdType n = 1;
  for (int a = 0; a < 3; ++a)
    n *= std::max(0, e[2 * a + 1] - e[2 * a] + 1);
  return n;
}
} // namespace

vtkMultiProcessController* vtkVoxxDistributedController(vtkInformation* outInfo)
{
  using SDDP = vtkStreamingDemandDrivenPipeline;
  vtkMultiProcessController* c = vtkMultiProcessController::GetGlobalController();
  if (!c || !outInfo || !outInfo->Has(SDDP::UPDATE_NUMBER_OF_PIECES()))
    return nullptr;
  const int pieces = outInfo->Get(SDDP::UPDATE_NUMBER_OF_PIECES());
  const int piece = outInfo->Get(SDDP::UPDATE_PIECE_NUMBER());
  if (pieces <= 1 || c->GetNumberOfProcesses() != pieces || c->GetLocalProcessId() != piece)
    return nullptr;
  return c;
}

void vtkVoxxRequestGlobalInput(vtkInformation* inInfo, vtkInformation* outInfo)
{
  using SDDP = vtkStreamingDemandDrivenPipeline;
  if (!vtkVoxxDistributedController(outInfo))
  {
    vtkVoxxRequestWholeInput(inInfo);
    return;
  }
  int piece[6];
  if (outInfo->Has(SDDP::UPDATE_EXTENT()) && outInfo->Has(vtkAlgorithm::CAN_PRODUCE_SUB_EXTENT()))
  {
    vtkVoxxPieceExtent(outInfo, piece);
  }
  else
  {
    int whole[6];
    inInfo->Get(SDDP::WHOLE_EXTENT(), whole);
    vtkNew<vtkExtentTranslator> translator;
    translator->PieceToExtentThreadSafe(outInfo->Get(SDDP::UPDATE_PIECE_NUMBER()),
      outInfo->Get(SDDP::UPDATE_NUMBER_OF_PIECES()), 0, whole, piece, vtkExtentTranslator::BLOCK_MODE, 0);
  }
  vtkVoxxRequestInputExtent(inInfo, piece);
}

int vtkVoxxRequestingPort(vtkInformation* request, int ports)
{
  const int port = request && request->Has(vtkExecutive::FROM_OUTPUT_PORT())
    ? request->Get(vtkExecutive::FROM_OUTPUT_PORT())
    : 0;
  return std::max(0, std::min(port, ports - 1));
}

void vtkVoxxCopyBlock(
  vtkDataArray* src, const int srcExt[6], vtkDataArray* dst, const int dstExt[6], const int box[6])
{
  const vtkIdType sx = srcExt[1] - srcExt[0] + 1, sy = srcExt[3] - srcExt[2] + 1;
  const vtkIdType dx = dstExt[1] - dstExt[0] + 1, dy = dstExt[3] - dstExt[2] + 1;
  const vtkIdType run = box[1] - box[0] + 1;
  if (run <= 0)
    return;
  for (int k = box[4]; k <= box[5]; ++k)
    for (int j = box[2]; j <= box[3]; ++j)
    {
      const vtkIdType s = box[0] - srcExt[0] + sx * ((j - srcExt[2]) + sy * (k - srcExt[4]));
      const vtkIdType d = box[0] - dstExt[0] + dx * ((j - dstExt[2]) + dy * (k - dstExt[4]));
      dst->InsertTuples(d, run, s, src);
    }
}

vtkSmartPointer<vtkImageData> vtkVoxxGatherPieces(vtkMultiProcessController* c,
  vtkImageData* piece, const std::vector<vtkDataArray*>& arrays, const int whole[6], bool ok,
  std::vector<int>& extents, bool& anyFailed)
{
  const int rank = c->GetLocalProcessId(), n = c->GetNumberOfProcesses();
  int mine = ok ? 1 : 0, all = 0;
  c->AllReduce(&mine, &all, 1, vtkCommunicator::MIN_OP);
  anyFailed = all == 0;
  extents.clear();
  if (anyFailed)
    return nullptr;

  vtkNew<vtkImageData> part;
  int ext[6];
  piece->GetExtent(ext);
  part->SetExtent(ext);
  for (vtkDataArray* a : arrays)
    part->GetPointData()->AddArray(a);
  if (rank != 0)
  {
    c->Send(part, 0, kTagPiece);
    return nullptr;
  }

  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetExtent(const_cast<int*>(whole));
  image->SetSpacing(piece->GetSpacing());
  image->SetOrigin(piece->GetOrigin());
  image->SetDirectionMatrix(piece->GetDirectionMatrix());
  const vtkIdType points = Points(whole);
  for (vtkDataArray* a : arrays)
  {
    vtkSmartPointer<vtkDataArray> w = vtkSmartPointer<vtkDataArray>::Take(a->NewInstance());
    w->SetName(a->GetName());
    w->SetNumberOfComponents(a->GetNumberOfComponents());
    w->SetNumberOfTuples(points);
    w->Fill(0.0);
    image->GetPointData()->AddArray(w);
  }
  auto paste = [&](vtkImageData* from) {
    int e[6];
    from->GetExtent(e);
    extents.insert(extents.end(), e, e + 6);
    int box[6];
    for (int a = 0; a < 3; ++a)
    {
      box[2 * a] = std::max(e[2 * a], whole[2 * a]);
      box[2 * a + 1] = std::min(e[2 * a + 1], whole[2 * a + 1]);
    }
    for (std::size_t i = 0; i < arrays.size(); ++i)
    {
      vtkDataArray* src = from->GetPointData()->GetArray(arrays[i]->GetName());
      if (src && src->GetNumberOfTuples() == Points(e))
        vtkVoxxCopyBlock(src, e, image->GetPointData()->GetArray(int(i)), whole, box);
    }
  };
  paste(part);
  for (int r = 1; r < n; ++r)
  {
    vtkNew<vtkImageData> other;
    c->Receive(other, r, kTagPiece);
    paste(other);
  }
  return image;
}

int vtkVoxxScatterPieces(vtkMultiProcessController* c, int status, vtkDataArray* wholeArray,
  const int whole[6], const std::vector<int>& extents, vtkSmartPointer<vtkDataArray>& block)
{
  const int rank = c->GetLocalProcessId(), n = c->GetNumberOfProcesses();
  int header[2] = { status, (status == 1 && wholeArray) ? wholeArray->GetDataType() : VTK_INT };
  c->Broadcast(header, 2, 0);
  status = header[0];
  block = nullptr;
  if (status != 1)
    return status;
  if (rank != 0)
  {
    vtkDataArray* received = vtkDataArray::CreateDataArray(header[1]);
    block = vtkSmartPointer<vtkDataArray>::Take(received);
    c->Receive(block, 0, kTagBlock);
    return status;
  }
  for (int r = 0; r < n; ++r)
  {
    const int* e = &extents[std::size_t(6 * r)];
    vtkSmartPointer<vtkDataArray> b = vtkSmartPointer<vtkDataArray>::Take(wholeArray->NewInstance());
    b->SetName(wholeArray->GetName());
    b->SetNumberOfComponents(wholeArray->GetNumberOfComponents());
    b->SetNumberOfTuples(Points(e));
    vtkVoxxCopyBlock(wholeArray, whole, b, e, e);
    if (r == 0)
      block = b;
    else
      c->Send(b, r, kTagBlock);
  }
  return status;
}
