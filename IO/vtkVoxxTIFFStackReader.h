/**
 * @class vtkVoxxTIFFStackReader
 * @brief Reads microscopy TIFF stacks into vtkImageData without converting them.
 *
 * Reads a multipage TIFF, a folder of 2D TIFFs (sorted naturally: z2 before z10) or an explicit
 * list of files. The output has one point-data array, "Intensity", with one component per
 * channel in the file's own sample type (8/16/32-bit integers, 32/64-bit float; bilevel pages
 * become 0/1 uint8, palette pages RGB). ImageJ hyperstacks and OME-TIFF give channels, z slices
 * and time steps (TIME_STEPS) and the physical spacing; otherwise X/YResolution is used.
 * Spacing is reported in micrometres (field data "SpacingUnit" says "um", or "pixel" when the
 * file holds no physical size).
 *
 * Only what is asked for is read: RequestInformation touches no pixel, RequestData decodes only
 * the pages, strips and tiles of the update extent, and only the enabled channels. Optional
 * integer resampling (block mean or nearest) happens while reading, so memory is proportional
 * to the output.
 *
 * Errors (missing file, not a TIFF, truncated or corrupt data, pages that disagree, an output
 * over MemoryLimitMiB) give a message naming the file and page, set the error code
 * (vtkErrorCode) and leave the output empty. libtiff's warnings and errors are forwarded as
 * VTK warnings and errors.
 */
#ifndef vtkVoxxTIFFStackReader_h
#define vtkVoxxTIFFStackReader_h

#include "VoxxIOModule.h" // for export macro
#include "vtkErrorCode.h" // for vtkErrorCode::UserError
#include "vtkImageAlgorithm.h"

#include <memory> // for std::unique_ptr

class vtkStringArray;

class VOXXIO_EXPORT vtkVoxxTIFFStackReader : public vtkImageAlgorithm
{
public:
  static vtkVoxxTIFFStackReader* New();
  vtkTypeMacro(vtkVoxxTIFFStackReader, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * A multipage TIFF file, or a folder holding a TIFF series. Default: none.
   * Used when FileNames is empty.
   */
  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);
  ///@}

  ///@{
  /**
   * An explicit, ordered list of TIFF files (one z slice or more each). Overrides FileName when
   * it holds at least one name. Default: none.
   */
  virtual void SetFileNames(vtkStringArray* names);
  vtkGetObjectMacro(FileNames, vtkStringArray);
  void AddFileName(const char* name);
  void RemoveAllFileNames();
  ///@}

  /**
   * Returns 1 when `fname` is a TIFF file this reader can open (a quick header check).
   */
  static int CanReadFile(const char* fname);

  ///@{
  /**
   * Spacing override (x, y, z). Components <= 0 keep the file's value. Default: 0, 0, 0
   * (use the file's spacing). Given in the same unit as the output (micrometres when the file
   * states a unit).
   */
  vtkSetVector3Macro(DataSpacing, double);
  vtkGetVector3Macro(DataSpacing, double);
  ///@}

  ///@{
  /**
   * Integer downsampling factors per axis, applied while reading (>= 1). Default: 1, 1, 1.
   * The output has ceil(n / f) samples per axis; spacing is multiplied by f.
   */
  vtkSetVector3Macro(ResampleFactors, int);
  vtkGetVector3Macro(ResampleFactors, int);
  ///@}

  enum ResampleModes
  {
    RESAMPLE_MEAN = 0,
    RESAMPLE_NEAREST = 1
  };
  ///@{
  /**
   * How a block of ResampleFactors voxels becomes one: its mean (rounded for integer types)
   * or its first voxel. Default: RESAMPLE_MEAN.
   */
  vtkSetClampMacro(ResampleMode, int, RESAMPLE_MEAN, RESAMPLE_NEAREST);
  vtkGetMacro(ResampleMode, int);
  void SetResampleModeToMean() { this->SetResampleMode(RESAMPLE_MEAN); }
  void SetResampleModeToNearest() { this->SetResampleMode(RESAMPLE_NEAREST); }
  ///@}

  ///@{
  /**
   * Channel selection. A disabled channel is neither decoded nor stored. Default: all
   * channels enabled. Channels are numbered in the file's order (channel pages, then samples).
   */
  void SetChannelEnabled(int channel, bool enabled);
  bool GetChannelEnabled(int channel) const;
  void EnableAllChannels();
  ///@}

  ///@{
  /**
   * Largest output one update may allocate, in MiB. 0 means 75% of physical memory.
   * Default: 0.
   */
  vtkSetClampMacro(MemoryLimitMiB, vtkTypeInt64, 0, VTK_TYPE_INT64_MAX);
  vtkGetMacro(MemoryLimitMiB, vtkTypeInt64);
  ///@}

  ///@{
  /**
   * Off (default): file row r becomes y = r, as in vtkTIFFReader and numpy/tifffile. On: rows
   * are flipped so that the first row of a page is the top of the image (largest y), which
   * shows the stack upright, as ImageJ does, under VTK's default camera.
   */
  vtkSetMacro(FlipY, vtkTypeBool);
  vtkGetMacro(FlipY, vtkTypeBool);
  vtkBooleanMacro(FlipY, vtkTypeBool);
  ///@}

  /**
   * Error codes beyond vtkErrorCode's, returned by GetErrorCode().
   */
  enum ErrorCodes
  {
    BadRequestError = vtkErrorCode::UserError,  // bad extent, resample factor or channel choice
    MemoryLimitError = vtkErrorCode::UserError + 1, // output over MemoryLimitMiB
    AbortedError = vtkErrorCode::UserError + 2  // aborted through AbortExecute
  };

  ///@{
  /**
   * What the last RequestInformation found (valid after UpdateInformation()).
   */
  int GetNumberOfChannels() const;
  int GetNumberOfTimeSteps() const;
  const char* GetSpacingUnit() const;
  const char* GetLayoutDescription() const;
  ///@}

protected:
  vtkVoxxTIFFStackReader();
  ~vtkVoxxTIFFStackReader() override;

  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int FillOutputPortInformation(int port, vtkInformation* info) override;

  char* FileName = nullptr;
  vtkStringArray* FileNames = nullptr;
  double DataSpacing[3] = { 0, 0, 0 };
  int ResampleFactors[3] = { 1, 1, 1 };
  int ResampleMode = RESAMPLE_MEAN;
  vtkTypeInt64 MemoryLimitMiB = 0;
  vtkTypeBool FlipY = 0;

private:
  vtkVoxxTIFFStackReader(const vtkVoxxTIFFStackReader&) = delete;
  void operator=(const vtkVoxxTIFFStackReader&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Internal;
};

#endif
