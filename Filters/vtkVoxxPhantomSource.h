/**
 * @class   vtkVoxxPhantomSource
 * @brief   synthetic fluorescence-microscopy stack of nuclei, with ground-truth labels
 *
 * vtkVoxxPhantomSource produces a vtkImageData of ellipsoidal nuclei placed at random without
 * overlap (unless AllowTouching), imaged in up to four channels: 0 nuclear stain, 1 nuclear
 * envelope, 2 puncta inside the nuclei, 3 diffuse cytoplasm around them. Shot noise (Poisson,
 * PeakPhotons photons at PeakIntensity) and Gaussian read noise are added; PeakPhotons <= 0
 * gives the noiseless image. The output is deterministic for a given Seed.
 *
 * Output point data: "Intensity" (active scalars, unsigned short, NumberOfChannels components)
 * and, when GenerateLabels is on, "Labels" (32-bit int, 0 background, 1..N the nucleus whose
 * ellipsoid contains the voxel centre). Field data "SpacingUnit" = "um". The origin is 0;
 * lengths are in micrometres.
 *
 * The algorithm lives in the VTK-free voxx::generate_nuclei_phantom (Filters/Core/Phantom);
 * this class only maps properties and the pipeline onto it.
 */
#ifndef vtkVoxxPhantomSource_h
#define vtkVoxxPhantomSource_h

#include "VoxxFiltersModule.h" // for export macro
#include "vtkImageAlgorithm.h"

class VOXXFILTERS_EXPORT vtkVoxxPhantomSource : public vtkImageAlgorithm
{
public:
  static vtkVoxxPhantomSource* New();
  vtkTypeMacro(vtkVoxxPhantomSource, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * Number of voxels along x, y, z. Each must be >= 1. Default 128 x 128 x 48.
   */
  vtkSetVector3Macro(Dimensions, int);
  vtkGetVector3Macro(Dimensions, int);
  ///@}

  ///@{
  /**
   * Voxel size in micrometres along x, y, z; each > 0. Default 0.2 x 0.2 x 0.5.
   */
  vtkSetVector3Macro(Spacing, double);
  vtkGetVector3Macro(Spacing, double);
  ///@}

  ///@{
  /**
   * Number of nuclei to place. Fewer are placed (with a warning) when no more fit.
   * Default 12.
   */
  vtkSetClampMacro(NumberOfNuclei, int, 0, 100000);
  vtkGetMacro(NumberOfNuclei, int);
  ///@}

  /**
   * Number of nuclei actually placed by the last execution.
   */
  vtkGetMacro(NumberOfPlacedNuclei, int);

  ///@{
  /**
   * Range of the semi-axes in micrometres (each drawn uniformly from it); 0 < min <= max.
   * Default (2, 4).
   */
  vtkSetVector2Macro(RadiusRange, double);
  vtkGetVector2Macro(RadiusRange, double);
  ///@}

  ///@{
  /**
   * Number of channels (1..4): stain, envelope, puncta, cytoplasm. Default 2.
   */
  vtkSetClampMacro(NumberOfChannels, int, 1, 4);
  vtkGetMacro(NumberOfChannels, int);
  ///@}

  ///@{
  /**
   * Noiseless gray value of full signal above the background. Default 1000.
   */
  vtkSetMacro(PeakIntensity, double);
  vtkGetMacro(PeakIntensity, double);
  ///@}

  ///@{
  /**
   * Photons collected at PeakIntensity: sets the shot noise (camera gain
   * PeakIntensity / PeakPhotons gray levels per photon). <= 0 gives a noiseless image (no read
   * noise either). Default 200.
   */
  vtkSetMacro(PeakPhotons, double);
  vtkGetMacro(PeakPhotons, double);
  ///@}

  ///@{
  /**
   * Standard deviation of the Gaussian read noise, in gray levels. Default 2.
   */
  vtkSetMacro(ReadNoise, double);
  vtkGetMacro(ReadNoise, double);
  ///@}

  ///@{
  /**
   * Background gray level. Default 10.
   */
  vtkSetMacro(Background, double);
  vtkGetMacro(Background, double);
  ///@}

  ///@{
  /**
   * Width in micrometres of the smooth falloff at the nuclear surface; 0 gives a hard edge.
   * Default 0.3.
   */
  vtkSetMacro(EdgeWidth, double);
  vtkGetMacro(EdgeWidth, double);
  ///@}

  ///@{
  /**
   * Seed of the random placement and noise. Default 1.
   */
  vtkSetClampMacro(Seed, vtkIdType, 0, VTK_ID_MAX);
  vtkGetMacro(Seed, vtkIdType);
  ///@}

  ///@{
  /**
   * Let nuclei touch and overlap (dense tissue). Default off.
   */
  vtkSetMacro(AllowTouching, bool);
  vtkGetMacro(AllowTouching, bool);
  vtkBooleanMacro(AllowTouching, bool);
  ///@}

  ///@{
  /**
   * Orient each nucleus at random; off aligns the semi-axes with x, y, z. Default on.
   */
  vtkSetMacro(RandomOrientation, bool);
  vtkGetMacro(RandomOrientation, bool);
  vtkBooleanMacro(RandomOrientation, bool);
  ///@}

  ///@{
  /**
   * Add the ground-truth "Labels" array. Default on.
   */
  vtkSetMacro(GenerateLabels, bool);
  vtkGetMacro(GenerateLabels, bool);
  vtkBooleanMacro(GenerateLabels, bool);
  ///@}

  ///@{
  /**
   * Refuse outputs larger than this many bytes (intensities + labels). Default 4 GiB.
   */
  vtkSetMacro(MaximumOutputBytes, vtkTypeUInt64);
  vtkGetMacro(MaximumOutputBytes, vtkTypeUInt64);
  ///@}

protected:
  vtkVoxxPhantomSource();
  ~vtkVoxxPhantomSource() override;

  int RequestInformation(vtkInformation* request, vtkInformationVector** inputVector,
    vtkInformationVector* outputVector) override;
  int RequestData(vtkInformation* request, vtkInformationVector** inputVector,
    vtkInformationVector* outputVector) override;

  int Dimensions[3];
  double Spacing[3];
  int NumberOfNuclei;
  int NumberOfPlacedNuclei;
  double RadiusRange[2];
  int NumberOfChannels;
  double PeakIntensity;
  double PeakPhotons;
  double ReadNoise;
  double Background;
  double EdgeWidth;
  vtkIdType Seed;
  bool AllowTouching;
  bool RandomOrientation;
  bool GenerateLabels;
  vtkTypeUInt64 MaximumOutputBytes;

private:
  vtkVoxxPhantomSource(const vtkVoxxPhantomSource&) = delete;
  void operator=(const vtkVoxxPhantomSource&) = delete;
};

#endif
