/**
 * @class   vtkVoxxChannelTransferFunctions
 * @brief   fills a vtkVolumeProperty with one colour and opacity ramp per fluorescence channel
 *
 * Given a vtkImageData whose active point scalars have 1 to 4 components (one per channel),
 * Fill() turns IndependentComponents on and gives every component its own
 * vtkColorTransferFunction (the dye colour) and vtkPiecewiseFunction (an opacity ramp from 0 at
 * the channel's low value to MaxOpacity at its high value). Low and high come from the channel's
 * histogram: the LowPercentile-th and HighPercentile-th percentiles (automatic contrast), or from
 * SetChannelRange(). Percentiles are exact for every scalar type; NaNs are ignored.
 *
 * Dyes default by channel count (DyeAuto): 1 channel grey; 2 green, magenta; 3 blue, green, red;
 * 4 blue, green, red, magenta (far red). SetChannelDye() picks a preset per channel and
 * SetChannelColor() any colour.
 *
 * The computation lives in the VTK-free core (Rendering/Core/ChannelLut.h); this class adapts
 * VTK arrays to it and writes the VTK transfer functions.
 */
#ifndef vtkVoxxChannelTransferFunctions_h
#define vtkVoxxChannelTransferFunctions_h

#include "VoxxRenderingModule.h" // for export macro
#include "vtkObject.h"

class vtkDataArray;
class vtkImageData;
class vtkVolumeProperty;

class VOXXRENDERING_EXPORT vtkVoxxChannelTransferFunctions : public vtkObject
{
public:
  static vtkVoxxChannelTransferFunctions* New();
  vtkTypeMacro(vtkVoxxChannelTransferFunctions, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Channels a property can hold (VTK's VTK_MAX_VRCOMPS).
  enum
  {
    MaximumNumberOfChannels = 4
  };

  /// Dye presets; the order matches voxx::Dye. DyeAuto picks by channel count.
  enum Dyes
  {
    DyeAuto = -1,
    DyeGrey = 0,
    DyeDAPI,
    DyeHoechst,
    DyeGFP,
    DyeAlexa488,
    DyeMCherry,
    DyeAlexa568,
    DyeCy3,
    DyeCy5,
    DyeAlexa647,
    DyeCyan,
    DyeYellow,
    NumberOfDyes
  };

  /// How colour varies along a channel's ramp.
  enum ColorRamps
  {
    ColorRampConstant = 0, ///< the dye colour at every value; intensity is carried by opacity
    ColorRampFromBlack = 1 ///< black at the low value to the dye colour at the high value
  };

  ///@{
  /**
   * Percentile (0–100) of a channel's samples that becomes its low value, where opacity starts
   * rising from 0. Default 0.5.
   */
  vtkSetClampMacro(LowPercentile, double, 0.0, 100.0);
  vtkGetMacro(LowPercentile, double);
  ///@}

  ///@{
  /**
   * Percentile (0–100) of a channel's samples that becomes its high value, where opacity reaches
   * MaxOpacity. Default 99.8.
   */
  vtkSetClampMacro(HighPercentile, double, 0.0, 100.0);
  vtkGetMacro(HighPercentile, double);
  ///@}

  ///@{
  /**
   * Opacity at and above the high value, for channels without their own. Default 1.0.
   */
  vtkSetClampMacro(MaxOpacity, double, 0.0, 1.0);
  vtkGetMacro(MaxOpacity, double);
  ///@}

  ///@{
  /**
   * Shape of the opacity ramp: opacity = max · t^OpacityGamma, t the position between the low and
   * high values. 1 gives a two-node linear ramp; other values sample the curve with
   * OpacityCurveNodes nodes. Default 1.0.
   */
  vtkSetClampMacro(OpacityGamma, double, 0.01, 100.0);
  vtkGetMacro(OpacityGamma, double);
  ///@}

  ///@{
  /**
   * Nodes of a curved (OpacityGamma != 1) opacity ramp. Default 33.
   */
  vtkSetClampMacro(OpacityCurveNodes, int, 3, 1024);
  vtkGetMacro(OpacityCurveNodes, int);
  ///@}

  ///@{
  /**
   * ColorRampConstant or ColorRampFromBlack. Default ColorRampConstant.
   */
  vtkSetClampMacro(ColorRamp, int, ColorRampConstant, ColorRampFromBlack);
  vtkGetMacro(ColorRamp, int);
  void SetColorRampToConstant() { this->SetColorRamp(ColorRampConstant); }
  void SetColorRampToFromBlack() { this->SetColorRamp(ColorRampFromBlack); }
  ///@}

  ///@{
  /**
   * Dye of a channel (0–3): one of Dyes. Default DyeAuto. A custom colour, when set, wins.
   * SetChannelDyeByName accepts preset names and aliases ("DAPI", "Alexa Fluor 488", "FITC",
   * "far red", ...) and returns false (changing nothing) for an unknown name.
   */
  void SetChannelDye(int channel, int dye);
  int GetChannelDye(int channel);
  bool SetChannelDyeByName(int channel, const char* name);
  static const char* GetDyeName(int dye);
  ///@}

  ///@{
  /**
   * A custom colour for a channel, overriding its dye. Default: none.
   * GetChannelColor gives the colour the channel is drawn with for `numberOfChannels` channels.
   */
  void SetChannelColor(int channel, double r, double g, double b);
  void RemoveChannelColor(int channel);
  bool HasChannelColor(int channel);
  void GetChannelColor(int channel, int numberOfChannels, double rgb[3]);
  ///@}

  ///@{
  /**
   * Percentiles of one channel, overriding LowPercentile/HighPercentile. Default: none.
   */
  void SetChannelPercentiles(int channel, double low, double high);
  void RemoveChannelPercentiles(int channel);
  ///@}

  ///@{
  /**
   * Maximum opacity of one channel, overriding MaxOpacity. Default: none.
   */
  void SetChannelMaxOpacity(int channel, double opacity);
  void RemoveChannelMaxOpacity(int channel);
  ///@}

  ///@{
  /**
   * A fixed low/high range for one channel instead of automatic contrast. Default: none.
   */
  void SetChannelRange(int channel, double low, double high);
  void RemoveChannelRange(int channel);
  ///@}

  /**
   * Fills `property` from the active point scalars of `image` (1–4 components). Returns 1 on
   * success, 0 (with an error) when there are no scalars, too many components, or a null
   * argument. The property's other settings (shading, interpolation, ...) are left alone.
   */
  int Fill(vtkImageData* image, vtkVolumeProperty* property);

  /**
   * As Fill(), from any array of 1–4 components (non-AOS and 64-bit arrays are converted).
   */
  int FillFromArray(vtkDataArray* scalars, vtkVolumeProperty* property);

  ///@{
  /**
   * What the last successful Fill() used: channel count, and per channel the low/high values.
   */
  int GetNumberOfChannels();
  void GetChannelComputedRange(int channel, double range[2]);
  ///@}

protected:
  vtkVoxxChannelTransferFunctions();
  ~vtkVoxxChannelTransferFunctions() override;

  double LowPercentile;
  double HighPercentile;
  double MaxOpacity;
  double OpacityGamma;
  int OpacityCurveNodes;
  int ColorRamp;

private:
  vtkVoxxChannelTransferFunctions(const vtkVoxxChannelTransferFunctions&) = delete;
  void operator=(const vtkVoxxChannelTransferFunctions&) = delete;

  bool CheckChannel(int channel, const char* method);

  class vtkInternals;
  vtkInternals* Internals;
};

#endif
