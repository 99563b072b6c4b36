/**
 * @class   vtkVoxxVolumeRepresentation
 * @brief   ParaView volume representation that renders with vtkVoxxRayCastMapper
 *
 * The "Voxx Ray Cast" representation of image data in ParaView's render view: ParaView's own
 * vtkImageVolumeRepresentation (colour map, opacity, cropping, LOD, picking, parallel
 * compositing) with our ray caster as the volume mapper, plus the properties ParaView's shared
 * volume properties lack: the blend mode (Alpha, Maximum, Mean), the sample distance, the
 * early-termination threshold, empty-space skipping, the thread count, and channel colouring:
 * multichannel data (2–4 components, e.g. a microscopy stack) can be drawn with one dye colour
 * and automatic contrast per channel (vtkVoxxChannelTransferFunctions), or with one ParaView
 * colour map (colour and opacity) per channel, instead of ParaView's single colour map.
 *
 * ParaView's shared "BlendMode" (Composite / Isosurface / Slice) is ignored here: VoxxBlendMode
 * rules.
 */
#ifndef vtkVoxxVolumeRepresentation_h
#define vtkVoxxVolumeRepresentation_h

#include "VoxxRenderingParaViewModule.h" // for export macro
#include "vtkImageVolumeRepresentation.h"
#include "vtkNew.h"                     // for members
#include "vtkSmartPointer.h"            // for members

#include <array>  // for GlobalDyeRanges
#include <map>    // for GlobalDyeRanges
#include <string> // for GlobalDyeRanges
#include <vector> // for GlobalDyeRanges

class vtkDataArray;
class vtkMultiProcessController;
class vtkPiecewiseFunction;
class vtkScalarsToColors;
class vtkVoxxChannelTransferFunctions;
class vtkVoxxRayCastMapper;

class VOXXRENDERINGPARAVIEW_EXPORT vtkVoxxVolumeRepresentation : public vtkImageVolumeRepresentation
{
public:
  static vtkVoxxVolumeRepresentation* New();
  vtkTypeMacro(vtkVoxxVolumeRepresentation, vtkImageVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum VoxxBlendModes
  {
    ALPHA = 0,
    MAXIMUM = 1,
    MEAN = 2
  };

  ///@{
  /**
   * Alpha (front-to-back compositing), Maximum (intensity projection) or Mean (the arithmetic
   * mean along each ray, per channel). Default ALPHA.
   */
  void SetVoxxBlendMode(int mode);
  vtkGetMacro(VoxxBlendMode, int);
  ///@}

  /**
   * ParaView's shared blend mode (Composite/Isosurface/Slice): recorded, not used.
   */
  void SetBlendMode(int mode) { this->ParaViewBlendMode = mode; }

  ///@{
  /**
   * Distance between samples along a ray, world units; <= 0 (default) means half the smallest
   * spacing of the data.
   */
  void SetVoxxSampleDistance(double d);
  vtkGetMacro(VoxxSampleDistance, double);
  ///@}

  ///@{
  /**
   * Forwarded to vtkVoxxRayCastMapper (see there): early-termination opacity (default 0.99),
   * empty-space skipping (default on) and its block size (0 = automatic), threads (0 = every
   * core), backend (0 Auto: CUDA when a device is present, 1 CPU, 2 CUDA; default Auto).
   */
  void SetEarlyTerminationOpacity(double v);
  // Mean: only values in [lo, hi] are averaged (vtkVolumeMapper::SetAverageIPScalarRange).
  void SetAverageIPScalarRange(double lo, double hi);
  void SetEmptySpaceSkipping(int on);
  void SetEmptySpaceBlockSize(int size);
  void SetNumberOfThreads(int n);
  void SetBackend(int backend);
  void SetCUDAFiltering(int filtering); // vtkVoxxRayCastMapper::CUDAFilteringType
  ///@}

  enum ChannelColorings
  {
    CHANNELS_AUTO = 0,      // dyes for 2–4 components, ParaView's colour map for one
    CHANNELS_COLOR_MAP = 1, // always ParaView's colour map and opacity
    CHANNELS_DYES = 2,      // always one dye colour and automatic contrast per component
    CHANNELS_MAPS = 3       // one colour map (and its opacity function) per component
  };

  ///@{
  /**
   * How components are coloured. Default CHANNELS_AUTO.
   */
  void SetChannelColoring(int mode);
  vtkGetMacro(ChannelColoring, int);
  ///@}

  ///@{
  /**
   * CHANNELS_MAPS: the colour map of each component, in component order (ParaView: the
   * VoxxChannelLookupTables property, lookup-table proxies). Component c is coloured by the
   * c-th table (a vtkColorTransferFunction; its opacity from the vtkPiecewiseFunction of
   * vtkDiscretizableColorTransferFunction::GetScalarOpacityFunction(), a linear ramp over the
   * table's range when it has none); a component without a table gets its dye.
   */
  void AddChannelLookupTable(vtkScalarsToColors* lut);
  void RemoveAllChannelLookupTables();
  int GetNumberOfChannelLookupTables() const { return int(this->ChannelLookupTables.size()); }
  vtkScalarsToColors* GetChannelLookupTable(int c) const;
  ///@}

  /**
   * The mapper (for tests and scripts that read its statistics).
   */
  vtkVoxxRayCastMapper* GetVoxxMapper();

protected:
  vtkVoxxVolumeRepresentation();
  ~vtkVoxxVolumeRepresentation() override;

  void UpdateMapperParameters() override;
  // Under MPI with Maximum or Mean: gathers the pieces into one image on rank 0 (see .cxx).
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  // Fills DyeProperty from `scalars` (once per change of the array).
  bool UpdateDyes(vtkDataArray* scalars);
  // Fills ChannelMapProperty from ChannelLookupTables (dyes for components without one).
  void UpdateChannelMaps(vtkDataArray* scalars);
  // Collective: fills GlobalDyeRanges from all ranks' pieces.
  void ComputeGlobalDyeRanges(vtkMultiProcessController* controller);

  int VoxxBlendMode = ALPHA;
  int ParaViewBlendMode = 0;
  double VoxxSampleDistance = 0.0;
  int ChannelColoring = CHANNELS_AUTO;

  vtkNew<vtkVolumeProperty> DyeProperty;
  vtkNew<vtkVoxxChannelTransferFunctions> Dyes;
  vtkMTimeType DyeTime = 0; // MTime of the scalars the dye property was filled from
  std::vector<vtkSmartPointer<vtkScalarsToColors>> ChannelLookupTables;
  vtkNew<vtkVolumeProperty> ChannelMapProperty;
  // Opacity ramps for channel tables that carry no opacity function.
  std::vector<vtkSmartPointer<vtkPiecewiseFunction>> ChannelRamps;
  bool Gathered = false;     // this rank renders the gathered whole image, or nothing
  // Under MPI, per point array (by name) and channel: the dyes' low/high values from the
  // percentiles of the whole image (all ranks), so that every piece gets the same contrast.
  std::map<std::string, std::vector<std::array<double, 2>>> GlobalDyeRanges;

private:
  vtkVoxxVolumeRepresentation(const vtkVoxxVolumeRepresentation&) = delete;
  void operator=(const vtkVoxxVolumeRepresentation&) = delete;
};

#endif
