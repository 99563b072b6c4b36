/**
 * @class   vtkVoxxRegionSelector
 * @brief   Keeps chosen regions of a region image, as a mask or as a cropped sub-volume
 *
 * The input is a vtkImageData with a region-id point array (default "RegionId", as
 * vtkVoxxCMapSegmenter writes it; SetInputArrayToProcess(0, ...) picks another; any integer
 * type). Regions are chosen by id (AddRegionId, repeatable) or, with SelectionMode SeedPoint,
 * as the region of the voxel nearest to SeedPoint (world coordinates; outside the image is an
 * error).
 *
 * Output: a uint8 point array "Mask" (1 in the chosen regions) as the active scalars, and every
 * other point array of the input with voxels outside the chosen regions set to 0 (so the
 * intensities render or measure only inside them). OutputMode Mask keeps the input's extent;
 * Crop cuts the extent to the chosen regions' bounding box grown by Margin voxels (clamped to the
 * image). Ids that do not occur are reported with a warning; with none of them present Crop is
 * an error (there is no box to crop to) and Mask gives an all-zero mask.
 */
#ifndef vtkVoxxRegionSelector_h
#define vtkVoxxRegionSelector_h

#include "VoxxFiltersModule.h" // for export macro
#include "vtkImageAlgorithm.h"

#include <vector> // for the ids

class VOXXFILTERS_EXPORT vtkVoxxRegionSelector : public vtkImageAlgorithm
{
public:
  static vtkVoxxRegionSelector* New();
  vtkTypeMacro(vtkVoxxRegionSelector, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum SelectionModes
  {
    BY_ID = 0,
    BY_SEED_POINT = 1
  };
  vtkSetClampMacro(SelectionMode, int, BY_ID, BY_SEED_POINT);
  vtkGetMacro(SelectionMode, int);
  void SetSelectionModeToById() { this->SetSelectionMode(BY_ID); }
  void SetSelectionModeToSeedPoint() { this->SetSelectionMode(BY_SEED_POINT); }

  void AddRegionId(vtkIdType id);
  void RemoveAllRegionIds();
  int GetNumberOfRegionIds() const { return static_cast<int>(this->RegionIds.size()); }
  vtkIdType GetRegionId(int i) const { return this->RegionIds[static_cast<size_t>(i)]; }

  vtkSetVector3Macro(SeedPoint, double);
  vtkGetVector3Macro(SeedPoint, double);

  enum OutputModes
  {
    MASK = 0,
    CROP = 1
  };
  vtkSetClampMacro(OutputMode, int, MASK, CROP);
  vtkGetMacro(OutputMode, int);
  void SetOutputModeToMask() { this->SetOutputMode(MASK); }
  void SetOutputModeToCrop() { this->SetOutputMode(CROP); }

  /// Crop: voxels added around the box on every side. Default 0.
  vtkSetClampMacro(Margin, int, 0, VTK_INT_MAX);
  vtkGetMacro(Margin, int);

  /// The region ids the last run kept (by id: those present; by seed: the seed's region).
  const std::vector<vtkIdType>& GetSelectedRegionIds() const { return this->Selected; }

protected:
  vtkVoxxRegionSelector();
  ~vtkVoxxRegionSelector() override = default;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int SelectionMode = BY_ID;
  std::vector<vtkIdType> RegionIds;
  double SeedPoint[3] = { 0, 0, 0 };
  int OutputMode = MASK;
  int Margin = 0;
  std::vector<vtkIdType> Selected;

private:
  vtkVoxxRegionSelector(const vtkVoxxRegionSelector&) = delete;
  void operator=(const vtkVoxxRegionSelector&) = delete;
};

#endif
