/**
 * @class   pqVoxxChannelColorMapsWidget
 * @brief   Properties-panel widget for "Voxx Ray Cast" › Color map per channel
 *
 * The panel widget of the representation's VoxxChannelLookupTables property (panel_widget
 * "voxx_channel_color_maps"). For the coloured array's N components (1–4) it keeps N of
 * ParaView's own colour maps in the property, one per channel, named "ARRAY channel K" in the
 * transfer-function manager (so pvpython's GetColorTransferFunction("ARRAY channel K") is the
 * same map, and state files keep them). A map made here starts as a ramp from black to the
 * channel's dye colour over the channel's data range, opacity a ramp from 0 to 1, and rescales
 * on that component alone (VectorMode Component).
 *
 * Each channel's row has a swatch and an Edit button; Edit makes that channel's map the
 * representation's LookupTable, so ParaView's Color Map Editor (and its presets, rescaling,
 * colour legend) edits that channel. "Reset" gives every channel its dye ramp again.
 *
 * It also does for "Voxx Ray Cast" what ParaView 5.11 does only for its own Volume and Slice
 * types (vtkSMPVRepresentationProxy::SetRepresentationType compares the type's name): when the
 * representation becomes Voxx Ray Cast with no colour array, it colours by a point array (the
 * active scalars first) and rescales that array's colour map to the data range. While the
 * channels are drawn with dyes (which ignore the colour map), it hides the colour map's legend
 * in the view, which would describe colours that are not shown.
 */
#ifndef pqVoxxChannelColorMapsWidget_h
#define pqVoxxChannelColorMapsWidget_h

#include "pqPropertyWidget.h"
#include "vtkWeakPointer.h"

#include <QList>
#include <QPointer>
#include <QString>

class QButtonGroup;
class QGridLayout;
class QLabel;
class QPushButton;
class vtkObject;
class vtkSMProxy;

class pqVoxxChannelColorMapsWidget : public pqPropertyWidget
{
  Q_OBJECT
  typedef pqPropertyWidget Superclass;

public:
  pqVoxxChannelColorMapsWidget(vtkSMProxy* proxy, vtkSMProperty* property, QWidget* parent = nullptr);
  ~pqVoxxChannelColorMapsWidget() override;

private Q_SLOTS:
  // Makes the property hold one map per component of the coloured array (creating missing
  // ones) and rebuilds the rows. Only while the coloring mode is "Color map per channel".
  void refresh();
  // Channel k's map becomes the representation's LookupTable (and its opacity function the
  // ScalarOpacityFunction): the Color Map Editor now edits channel k.
  void edit(int channel);
  // Every channel's map back to its dye ramp over the channel's range.
  void resetMaps();
  // Voxx Ray Cast chosen with no colour array: colour by a point array, as ParaView does for
  // its Volume representation.
  void chooseColorArray();
  // Dyes in use (Channel dyes, or Auto with 2-4 components): no colour-map legend.
  void hideLegendForDyes();
  void updateSwatches();

private:
  void onRepresentationModified(vtkObject*, unsigned long, void* callData);
  // A map's client-side object changed: its swatch is redrawn once the event loop runs again
  // (drawing reads the table, which rebuilds it and fires Modified again).
  void onMapModified();
  void observeMaps();
  void forgetMaps();
  void initializeMap(vtkSMProxy* lut, int channel, int channels);

  QGridLayout* Rows;
  QButtonGroup* EditButtons;
  QPushButton* ResetButton;
  QLabel* Message;
  QList<QLabel*> Swatches;
  vtkWeakPointer<vtkSMProxy> RepresentationProxy;
  QList<vtkWeakPointer<vtkSMProxy>> Maps;          // channel c's lookup-table proxy
  QList<vtkWeakPointer<vtkObject>> MapObjects;     // their client-side objects, observed
  QList<unsigned long> MapObservers;
  unsigned long RepresentationObserver = 0;
  bool Refreshing = false;
  bool SwatchesPending = false;
  bool DrawingSwatches = false;
};

#endif
