/**
 * @class   vtkVoxxCMapSegmenter
 * @brief   3D segmentation on the minimal combinatorial map: region image, region table with
 *          Euler characteristics and Betti numbers, and the map's faces as geometry
 *
 * The input is a vtkImageData; the array processed is the active point scalars unless
 * SetInputArrayToProcess(0, ...) picks another (first component).
 *
 * Merge criteria:
 * - LabelEquality (default): the input is a label image. Regions are the 6-connected
 *   (face-adjacent) sets of voxels of equal label, so two blobs of one label are two regions.
 *   Integer arrays of any type are accepted; floating-point arrays only when every value is an
 *   integer (a non-integer or NaN value is an error naming the voxel).
 * - IntensityDifference: the input is a grey image. Initial partition: 6-connected voxels in
 *   the same value bin of width Threshold; then adjacent regions of the map merge, most similar
 *   first, while their means differ by at most Threshold; then regions smaller than
 *   MinimumRegionSize voxels merge into the neighbour of closest mean. Each merge updates the
 *   initial partition's minimal map in place (faces between the two regions removed, then the
 *   edges and vertices left of degree 2), and the adjacency of later merges is read from it.
 *   The outputs describe the final partition (its map is rebuilt for the geometry; field data
 *   "Merges" gives the merge counts and the darts of the initial map before and after merging).
 *   Objects in contact merge (nothing dimmer parts them); a region inside the image that fills
 *   less than 90 % of its moment ellipsoid (table column EllipsoidFill) is reported with a
 *   warning. With SplitTouching on, regions that are not near-perfect ellipsoids (fill below
 *   0.98) are split at the necks of their distance transform, one piece per maximum whose
 *   dynamic is at least 5 % of its depth (voxx::split_touching_regions; field data "Splits").
 *
 * Outputs:
 * - port 0: the input image (arrays passed through) with an int32 point array "RegionId"
 *   (1..N, numbered in order of first appearance, x fastest) as the active scalars;
 * - port 1: a vtkTable, one row per region: RegionId, Label (label mode: the voxels' label),
 *   VoxelCount, Volume (world units), XMin..ZMax (structured index bounds of the whole extent),
 *   CentroidX/Y/Z (world), MeanIntensity, MinIntensity, MaxIntensity, StdIntensity (of the
 *   intensity array: SetInputArrayToProcess(1, ...), default the processed array),
 *   SurfaceArea (world units squared), EllipsoidFill (volume over that of the moment
 *   ellipsoid: 1 for an ellipsoid, 0.82 for two touching balls), BoundaryFaceCount (faces of the minimal map around the
 *   region), NumberOfAdjacentRegions, AdjacentRegions (space-separated ids; 0 = outside the
 *   image), TouchesBorder, ParentRegionId (inclusion tree; 0 = not enclosed),
 *   EulerCharacteristic, Betti0, Betti1, Betti2;
 * - port 2: a vtkPolyData of the minimal map: every boundary surfel as a quad with cell data
 *   FaceId, RegionIdA and RegionIdB (the regions on either side), plus the map's edges as lines
 *   and its vertices as points (CellKind: 0 vertex, 1 edge, 2 fictive edge, 3 face surfel;
 *   FaceId/RegionIdA/RegionIdB are -1 on edges and vertices). Skipped when GenerateMapGeometry
 *   is off.
 * Field data on the table: darts at levels 0-3 of the map (level 0: 24 a voxel; levels 0-2
 * counted from the intervoxel matrix, never built), cell counts and stage timings in seconds.
 *
 * Topology convention ((6,26) digital topology): regions are 6-connected, the complement 26-
 * connected. EulerCharacteristic = voxels - face-adjacent voxel pairs + 2x2 squares - 2x2x2
 * blocks of the region; Betti0 = 1; Betti2 = enclosed cavities (from the map's volumes);
 * Betti1 = Betti0 + Betti2 - EulerCharacteristic (tunnels/handles).
 *
 * Limits: MaximumDarts (default 2^25) bounds the map (building peaks near 130 bytes a dart,
 * about 4.5 GB at the default); a larger one is refused with an error before it is built (a
 * lower bound from the intervoxel matrix is checked first). The whole extent is processed (the filter asks for it). Progress
 * and abort are honoured. The algorithms are the VTK-free voxx::MinimalMap and
 * voxx::segment_by_intensity (Filters/Core/CMap).
 */
#ifndef vtkVoxxCMapSegmenter_h
#define vtkVoxxCMapSegmenter_h

#include "VoxxFiltersModule.h" // for export macro
#include "vtkImageAlgorithm.h"

class vtkVoxxCudaSupport;

class vtkDataArray;
class vtkImageData;
class vtkMultiProcessController;
class vtkPolyData;
class vtkTable;

class VOXXFILTERS_EXPORT vtkVoxxCMapSegmenter : public vtkImageAlgorithm
{
public:
  static vtkVoxxCMapSegmenter* New();
  vtkTypeMacro(vtkVoxxCMapSegmenter, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum MergeCriteria
  {
    LABEL_EQUALITY = 0,
    INTENSITY_DIFFERENCE = 1
  };
  vtkSetClampMacro(MergeCriterion, int, LABEL_EQUALITY, INTENSITY_DIFFERENCE);
  vtkGetMacro(MergeCriterion, int);
  void SetMergeCriterionToLabelEquality() { this->SetMergeCriterion(LABEL_EQUALITY); }
  void SetMergeCriterionToIntensityDifference() { this->SetMergeCriterion(INTENSITY_DIFFERENCE); }

  /// IntensityDifference: bin width of the initial partition and the largest difference of
  /// region means that still merges (value units). Default 1.
  vtkSetMacro(Threshold, double);
  vtkGetMacro(Threshold, double);

  /// IntensityDifference: regions with fewer voxels merge into their most similar neighbour.
  /// Default 1 (none).
  vtkSetClampMacro(MinimumRegionSize, int, 1, VTK_INT_MAX);
  vtkGetMacro(MinimumRegionSize, int);

  /// IntensityDifference: split regions inside the image that are not near-perfect ellipsoids
  /// (fill below 0.98) into one piece per maximum of their distance transform whose dynamic is
  /// at least 5 % of its depth and one voxel, each piece keeping at least
  /// max(MinimumRegionSize, 64) voxels: parts nuclei in contact. Default off.
  vtkSetMacro(SplitTouching, bool);
  vtkGetMacro(SplitTouching, bool);
  vtkBooleanMacro(SplitTouching, bool);

  /// IntensityDifference: make no merge (by threshold or by size) whose union would not have
  /// the Betti numbers of both regions: no cavity filled, no tunnel closed or opened (each
  /// candidate checked exactly, voxx::union_topology). Regions that no merge can absorb
  /// without a change stay, even below MinimumRegionSize. Field data "Merges" counts the
  /// refusals. Default off.
  vtkSetMacro(PreserveTopology, bool);
  vtkGetMacro(PreserveTopology, bool);
  vtkBooleanMacro(PreserveTopology, bool);

  /// Output 2 (the map's faces, edges and vertices). Default on.
  vtkSetMacro(GenerateMapGeometry, bool);
  vtkGetMacro(GenerateMapGeometry, bool);
  vtkBooleanMacro(GenerateMapGeometry, bool);

  /// Largest map built (darts). Default 2^25.
  vtkSetClampMacro(MaximumDarts, vtkIdType, 1, VTK_ID_MAX);
  vtkGetMacro(MaximumDarts, vtkIdType);

  /// Threads of the intervoxel-matrix pass; 0 = all cores.
  vtkSetClampMacro(NumberOfThreads, int, 0, 1024);
  vtkGetMacro(NumberOfThreads, int);

  enum BackendType
  {
    BACKEND_AUTO = 0, // CUDA when a CUDA device is present, else the CPU
    BACKEND_CPU = 1,
    BACKEND_CUDA = 2  // CUDA, falling back to the CPU (with a warning) when it cannot run
  };
  /// Where the intervoxel matrix of the final partition is computed: the CPU, or the GPU
  /// (CUDA/Matrix.cu, bit-identical to the CPU's matrix: VoxxCudaFilterTests compare them byte
  /// for byte, equal on an NVIDIA H100, 2026-12-15; the map is then built from it on the CPU).
  /// The initial map of the intensity merge keeps its CPU matrix. Default BACKEND_AUTO.
  vtkSetClampMacro(Backend, int, BACKEND_AUTO, BACKEND_CUDA);
  vtkGetMacro(Backend, int);
  void SetBackendToAuto() { this->SetBackend(BACKEND_AUTO); }
  void SetBackendToCPU() { this->SetBackend(BACKEND_CPU); }
  void SetBackendToCUDA() { this->SetBackend(BACKEND_CUDA); }
  const char* GetBackendAsString();
  /// Where the last run computed the matrix: BACKEND_CPU or BACKEND_CUDA (BACKEND_AUTO before any).
  vtkGetMacro(LastBackend, int);
  /// Whether this build has the CUDA backend and a device is present.
  static bool IsCUDAAvailable();

  /// Outputs 1 and 2 (GetOutput() is the region image).
  vtkTable* GetRegionTable();
  vtkPolyData* GetMapGeometry();

  /// Number of regions found by the last run.
  vtkGetMacro(NumberOfRegions, int);

protected:
  vtkVoxxCMapSegmenter();
  ~vtkVoxxCMapSegmenter() override;

  int FillOutputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int MergeCriterion = LABEL_EQUALITY;
  double Threshold = 1.0;
  int MinimumRegionSize = 1;
  bool SplitTouching = false;
  bool PreserveTopology = false;
  bool GenerateMapGeometry = true;
  vtkIdType MaximumDarts = vtkIdType(1) << 25;
  int NumberOfThreads = 0;
  int NumberOfRegions = 0;
  int Backend = BACKEND_AUTO;
  int LastBackend = BACKEND_AUTO;

private:
  // Under MPI: the last distributed result, reused when ParaView asks again for the same piece
  // through another output port (it would otherwise gather and segment again).
  struct DistributedCache;
  DistributedCache* Cache;
  vtkVoxxCudaSupport* Cuda;

  bool CheckInput(vtkImageData* input, vtkDataArray* array);
  // The serial segmentation of `input` into the three outputs (the image: input + RegionId).
  int Segment(vtkImageData* input, vtkDataArray* array, vtkDataArray* intensity,
    vtkImageData* output, vtkTable* table, vtkPolyData* geometry);
  // One rank of several: gather on rank 0, segment there, scatter the region ids back.
  int SegmentDistributed(vtkMultiProcessController* controller, const int whole[6],
    vtkImageData* input, vtkDataArray* array, vtkDataArray* intensity, vtkImageData* output,
    vtkTable* table, vtkPolyData* geometry);

  vtkVoxxCMapSegmenter(const vtkVoxxCMapSegmenter&) = delete;
  void operator=(const vtkVoxxCMapSegmenter&) = delete;
};

#endif
