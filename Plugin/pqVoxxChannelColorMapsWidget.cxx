#include "pqVoxxChannelColorMapsWidget.h"

#include "pqApplicationCore.h"
#include "pqEditColorMapReaction.h"
#include "pqPipelineRepresentation.h"
#include "pqServerManagerModel.h"
#include "pqView.h"
#include "vtkSMViewProxy.h"
#include "vtkCommand.h"
#include "vtkDataObject.h"
#include "vtkDataSetAttributes.h"
#include "vtkNew.h"
#include "vtkPVArrayInformation.h"
#include "vtkPVDataInformation.h"
#include "vtkPVDataSetAttributesInformation.h"
#include "vtkSMPVRepresentationProxy.h"
#include "vtkSMProperty.h"
#include "vtkSMPropertyHelper.h"
#include "vtkSMSessionProxyManager.h"
#include "vtkSMTransferFunctionManager.h"
#include "vtkScalarsToColors.h"
#include "vtkVoxxChannelTransferFunctions.h"
#include "vtkWeakPointer.h"

#include <QButtonGroup>
#include <QColor>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QImage>
#include <QLabel>
#include <QPixmap>
#include <QPushButton>
#include <QTimer>
#include <QVBoxLayout>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

namespace
{
constexpr int ChannelMapsMode = 3; // vtkVoxxVolumeRepresentation::CHANNELS_MAPS
const char* const ChannelAnnotation = "voxx.channel";

std::string MapName(const std::string& array, int channel)
{
  return array + " channel " + std::to_string(channel);
}
}

//-----------------------------------------------------------------------------
pqVoxxChannelColorMapsWidget::pqVoxxChannelColorMapsWidget(
  vtkSMProxy* smproxy, vtkSMProperty* smproperty, QWidget* parentObject)
  : Superclass(smproxy, parentObject)
{
  this->setShowLabel(false);
  this->setChangeAvailableAsChangeFinished(true);

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  auto* title = new QLabel(tr("Channel color maps (Edit: in the Color Map Editor)"), this);
  layout->addWidget(title);
  this->Message = new QLabel(this);
  this->Message->setObjectName("ChannelMapsMessage");
  this->Message->setWordWrap(true);
  this->Message->hide();
  layout->addWidget(this->Message);
  this->Rows = new QGridLayout();
  this->Rows->setContentsMargins(0, 0, 0, 0);
  layout->addLayout(this->Rows);
  this->ResetButton = new QPushButton(tr("Reset to dyes"), this);
  this->ResetButton->setObjectName("ResetChannelMaps");
  this->ResetButton->setToolTip(
    tr("Every channel's map back to a ramp from black to its dye over the channel's range"));
  layout->addWidget(this->ResetButton, 0, Qt::AlignLeft);

  this->EditButtons = new QButtonGroup(this);
  this->EditButtons->setExclusive(true);
  QObject::connect(this->EditButtons, &QButtonGroup::idClicked, this, &pqVoxxChannelColorMapsWidget::edit);
  QObject::connect(this->ResetButton, &QPushButton::clicked, this, &pqVoxxChannelColorMapsWidget::resetMaps);

  this->RepresentationProxy = smproxy;
  this->setProperty(smproperty);
  this->RepresentationObserver = smproxy->AddObserver(vtkCommand::PropertyModifiedEvent, this,
    &pqVoxxChannelColorMapsWidget::onRepresentationModified);
  this->refresh();
}

//-----------------------------------------------------------------------------
pqVoxxChannelColorMapsWidget::~pqVoxxChannelColorMapsWidget()
{
  this->forgetMaps();
  if (this->RepresentationProxy)
  {
    this->RepresentationProxy->RemoveObserver(this->RepresentationObserver);
  }
}

//-----------------------------------------------------------------------------
void pqVoxxChannelColorMapsWidget::onRepresentationModified(vtkObject*, unsigned long, void* callData)
{
  const char* name = static_cast<const char*>(callData);
  if (!name || this->Refreshing)
  {
    return;
  }
  if (!std::strcmp(name, "Representation"))
  {
    QTimer::singleShot(0, this, &pqVoxxChannelColorMapsWidget::chooseColorArray);
  }
  if (!std::strcmp(name, "VoxxChannelColoring") || !std::strcmp(name, "ColorArrayName"))
  {
    QTimer::singleShot(0, this, &pqVoxxChannelColorMapsWidget::hideLegendForDyes);
  }
  if (!std::strcmp(name, "VoxxChannelColoring") || !std::strcmp(name, "ColorArrayName") ||
    !std::strcmp(name, "LookupTable") || !std::strcmp(name, "Representation") ||
    !std::strcmp(name, "Input"))
  {
    // Later: the property is being changed right now (and may be changed again).
    QTimer::singleShot(0, this, &pqVoxxChannelColorMapsWidget::refresh);
  }
}

//-----------------------------------------------------------------------------
namespace
{
// The active point scalars, else the first point array with 1-4 components: the array the
// representation shows when none is chosen.
vtkPVArrayInformation* DefaultPointArray(vtkSMProxy* repr)
{
  auto* rp = vtkSMRepresentationProxy::SafeDownCast(repr);
  vtkPVDataInformation* data = rp ? rp->GetRepresentedDataInformation() : nullptr;
  vtkPVDataSetAttributesInformation* points = data ? data->GetPointDataInformation() : nullptr;
  if (!points)
  {
    return nullptr;
  }
  if (vtkPVArrayInformation* scalars = points->GetAttributeInformation(vtkDataSetAttributes::SCALARS))
  {
    return scalars;
  }
  for (int i = 0; i < points->GetNumberOfArrays(); ++i)
  {
    vtkPVArrayInformation* a = points->GetArrayInformation(i);
    if (a && a->GetNumberOfComponents() >= 1 && a->GetNumberOfComponents() <= 4)
    {
      return a;
    }
  }
  return nullptr;
}
}

void pqVoxxChannelColorMapsWidget::chooseColorArray()
{
  vtkSMProxy* repr = this->RepresentationProxy;
  const char* type = repr ? vtkSMPropertyHelper(repr, "Representation", true).GetAsString() : nullptr;
  if (!type || std::strcmp(type, "Voxx Ray Cast") != 0)
  {
    return;
  }
  if (!vtkSMPVRepresentationProxy::GetUsingScalarColoring(repr))
  {
    vtkPVArrayInformation* array = DefaultPointArray(repr);
    if (array && array->GetName() &&
      vtkSMPVRepresentationProxy::SetScalarColoring(repr, array->GetName(), vtkDataObject::POINT))
    {
      vtkSMPVRepresentationProxy::RescaleTransferFunctionToDataRange(repr, true);
      repr->UpdateVTKObjects();
    }
  }
  this->hideLegendForDyes();
  pqApplicationCore::instance()->render();
}

//-----------------------------------------------------------------------------
void pqVoxxChannelColorMapsWidget::hideLegendForDyes()
{
  vtkSMProxy* repr = this->RepresentationProxy;
  pqView* pqview = this->view();
  const char* type = repr ? vtkSMPropertyHelper(repr, "Representation", true).GetAsString() : nullptr;
  if (!pqview || !type || std::strcmp(type, "Voxx Ray Cast") != 0 ||
    !vtkSMPVRepresentationProxy::GetUsingScalarColoring(repr))
  {
    return;
  }
  const int mode = vtkSMPropertyHelper(repr, "VoxxChannelColoring", true).GetAsInt();
  vtkPVArrayInformation* info = vtkSMPVRepresentationProxy::GetArrayInformationForColorArray(repr);
  const int comps = info ? info->GetNumberOfComponents() : 0;
  const bool dyes = mode == 2 || (mode == 0 && comps >= 2 && comps <= 4);
  if (dyes && vtkSMPVRepresentationProxy::IsScalarBarVisible(repr, pqview->getViewProxy()))
  {
    vtkSMPVRepresentationProxy::SetScalarBarVisibility(repr, pqview->getViewProxy(), false);
    pqview->render();
  }
}

//-----------------------------------------------------------------------------
void pqVoxxChannelColorMapsWidget::refresh()
{
  vtkSMProxy* repr = this->RepresentationProxy;
  if (!repr || this->Refreshing)
  {
    return;
  }
  this->Refreshing = true;
  struct Done
  {
    bool& flag;
    ~Done() { flag = false; }
  } done{ this->Refreshing };

  auto say = [this](const QString& text) {
    this->Message->setText(text);
    this->Message->setVisible(!text.isEmpty());
  };
  if (vtkSMPropertyHelper(repr, "VoxxChannelColoring", true).GetAsInt() != ChannelMapsMode)
  {
    return; // hidden: the mode is another one
  }

  // Per-channel maps need a colour array (the Color Map Editor edits only then): the active
  // point scalars when none is chosen yet.
  vtkPVArrayInformation* info = vtkSMPVRepresentationProxy::GetArrayInformationForColorArray(repr);
  if (!info)
  {
    vtkPVArrayInformation* scalars = DefaultPointArray(repr);
    if (scalars && scalars->GetName() &&
      vtkSMPVRepresentationProxy::SetScalarColoring(repr, scalars->GetName(), vtkDataObject::POINT))
    {
      repr->UpdateVTKObjects();
      info = vtkSMPVRepresentationProxy::GetArrayInformationForColorArray(repr);
    }
  }
  if (!info || !info->GetName())
  {
    say(tr("Choose a point array to color by first (toolbar)."));
    return;
  }
  const int channels = info->GetNumberOfComponents();
  if (channels < 1 || channels > 4)
  {
    say(tr("%1 has %2 components: one color map per channel needs 1 to 4.")
          .arg(info->GetName())
          .arg(channels));
    return;
  }
  say(QString());

  const std::string array = info->GetName();
  vtkNew<vtkSMTransferFunctionManager> manager;
  std::vector<vtkSMProxy*> maps;
  for (int c = 0; c < channels; ++c)
  {
    vtkSMProxy* lut =
      manager->GetColorTransferFunction(MapName(array, c).c_str(), repr->GetSessionProxyManager());
    if (!lut)
    {
      say(tr("Could not make a color map for channel %1.").arg(c));
      return;
    }
    if (!lut->HasAnnotation(ChannelAnnotation))
    {
      this->initializeMap(lut, c, channels);
    }
    maps.push_back(lut);
  }

  vtkSMPropertyHelper tables(this->property());
  bool changed = tables.GetNumberOfElements() != maps.size();
  for (unsigned int i = 0; !changed && i < maps.size(); ++i)
  {
    changed = tables.GetAsProxy(i) != maps[i];
  }
  if (changed)
  {
    tables.Set(maps.data(), static_cast<unsigned int>(maps.size()));
    repr->UpdateVTKObjects();
    pqApplicationCore::instance()->render();
  }

  // Rows: one per channel.
  bool same = int(maps.size()) == this->Maps.size();
  for (int c = 0; same && c < this->Maps.size(); ++c)
  {
    same = this->Maps[c] == maps[std::size_t(c)];
  }
  if (!same)
  {
    this->forgetMaps();
    for (QAbstractButton* b : this->EditButtons->buttons())
    {
      this->EditButtons->removeButton(b);
    }
    while (QLayoutItem* item = this->Rows->takeAt(0))
    {
      delete item->widget();
      delete item;
    }
    this->Swatches.clear();
    for (int c = 0; c < channels; ++c)
    {
      auto* label = new QLabel(tr("Channel %1").arg(c), this);
      auto* swatch = new QLabel(this);
      swatch->setObjectName(QString("ChannelSwatch%1").arg(c));
      auto* button = new QPushButton(tr("Edit"), this);
      button->setObjectName(QString("EditChannel%1").arg(c));
      button->setCheckable(true);
      button->setToolTip(tr("Edit channel %1's color map and opacity in the Color Map Editor").arg(c));
      this->Rows->addWidget(label, c, 0);
      this->Rows->addWidget(swatch, c, 1);
      this->Rows->addWidget(button, c, 2);
      this->EditButtons->addButton(button, c);
      this->Swatches.append(swatch);
    }
    for (vtkSMProxy* lut : maps)
    {
      this->Maps.append(lut);
    }
    this->observeMaps();
  }

  // The channel being edited is the one whose map is the representation's LookupTable.
  vtkSMProxy* current = vtkSMPropertyHelper(repr, "LookupTable", true).GetAsProxy();
  for (int c = 0; c < this->Maps.size(); ++c)
  {
    this->EditButtons->button(c)->setChecked(this->Maps[c] == current);
  }
  this->updateSwatches();
}

//-----------------------------------------------------------------------------
void pqVoxxChannelColorMapsWidget::initializeMap(vtkSMProxy* lut, int channel, int channels)
{
  vtkPVArrayInformation* info =
    vtkSMPVRepresentationProxy::GetArrayInformationForColorArray(this->RepresentationProxy);
  double range[2] = { 0.0, 1.0 };
  if (info && channel < info->GetNumberOfComponents())
  {
    info->GetComponentRange(channel, range);
  }
  if (!(range[1] > range[0]))
  {
    range[1] = range[0] + 1.0;
  }
  double rgb[3];
  vtkNew<vtkVoxxChannelTransferFunctions> dyes;
  dyes->GetChannelColor(channel, channels, rgb);

  const double points[8] = { range[0], 0.0, 0.0, 0.0, range[1], rgb[0], rgb[1], rgb[2] };
  vtkSMPropertyHelper(lut, "RGBPoints").Set(points, 8);
  vtkSMPropertyHelper(lut, "ColorSpace").Set(0); // RGB
  vtkSMPropertyHelper(lut, "VectorMode").Set(1); // Component: rescaling uses this channel
  vtkSMPropertyHelper(lut, "VectorComponent").Set(channel);
  vtkSMPropertyHelper(lut, "ScalarRangeInitialized", true).Set(1);
  if (vtkSMProxy* opacity = vtkSMPropertyHelper(lut, "ScalarOpacityFunction", true).GetAsProxy())
  {
    const double ramp[8] = { range[0], 0.0, 0.5, 0.0, range[1], 1.0, 0.5, 0.0 };
    vtkSMPropertyHelper(opacity, "Points").Set(ramp, 8);
    opacity->UpdateVTKObjects();
  }
  lut->SetAnnotation(ChannelAnnotation, std::to_string(channel).c_str());
  lut->UpdateVTKObjects();
}

//-----------------------------------------------------------------------------
void pqVoxxChannelColorMapsWidget::edit(int channel)
{
  vtkSMProxy* repr = this->RepresentationProxy;
  if (!repr || channel < 0 || channel >= this->Maps.size() || !this->Maps[channel])
  {
    return;
  }
  vtkSMProxy* lut = this->Maps[channel];
  vtkSMPropertyHelper(repr, "LookupTable").Set(lut);
  vtkSMProxy* opacity = vtkSMPropertyHelper(lut, "ScalarOpacityFunction", true).GetAsProxy();
  if (opacity && repr->GetProperty("ScalarOpacityFunction"))
  {
    vtkSMPropertyHelper(repr, "ScalarOpacityFunction").Set(opacity);
  }
  repr->UpdateVTKObjects();
  // Open ParaView's Color Map Editor on it (it follows the representation's LookupTable).
  auto* model = pqApplicationCore::instance()->getServerManagerModel();
  if (auto* pqrepr = model->findItem<pqPipelineRepresentation*>(repr))
  {
    pqEditColorMapReaction::editColorMap(pqrepr);
  }
  pqApplicationCore::instance()->render();
}

//-----------------------------------------------------------------------------
void pqVoxxChannelColorMapsWidget::resetMaps()
{
  const int channels = this->Maps.size();
  for (int c = 0; c < channels; ++c)
  {
    if (this->Maps[c])
    {
      this->initializeMap(this->Maps[c], c, channels);
    }
  }
  this->updateSwatches();
  pqApplicationCore::instance()->render();
}

//-----------------------------------------------------------------------------
void pqVoxxChannelColorMapsWidget::onMapModified()
{
  if (!this->SwatchesPending && !this->DrawingSwatches)
  {
    this->SwatchesPending = true;
    QTimer::singleShot(0, this, &pqVoxxChannelColorMapsWidget::updateSwatches);
  }
}

void pqVoxxChannelColorMapsWidget::updateSwatches()
{
  this->SwatchesPending = false;
  if (this->DrawingSwatches)
  {
    return;
  }
  this->DrawingSwatches = true;
  for (int c = 0; c < this->Swatches.size() && c < this->Maps.size(); ++c)
  {
    auto* lut = this->Maps[c] ? vtkScalarsToColors::SafeDownCast(this->Maps[c]->GetClientSideObject())
                              : nullptr;
    if (!lut)
    {
      continue;
    }
    const int w = 96, h = 14;
    QImage image(w, h, QImage::Format_RGB32);
    const double* range = lut->GetRange();
    for (int x = 0; x < w; ++x)
    {
      double rgb[3];
      lut->GetColor(range[0] + (range[1] - range[0]) * x / double(w - 1), rgb);
      const QRgb colour = qRgb(int(255 * rgb[0] + 0.5), int(255 * rgb[1] + 0.5), int(255 * rgb[2] + 0.5));
      for (int y = 0; y < h; ++y)
      {
        image.setPixel(x, y, colour);
      }
    }
    this->Swatches[c]->setPixmap(QPixmap::fromImage(image));
  }
  this->DrawingSwatches = false;
}

//-----------------------------------------------------------------------------
void pqVoxxChannelColorMapsWidget::observeMaps()
{
  for (const auto& map : this->Maps)
  {
    vtkObject* lut = map ? vtkObject::SafeDownCast(map->GetClientSideObject()) : nullptr;
    this->MapObjects.append(lut);
    this->MapObservers.append(lut ? lut->AddObserver(vtkCommand::ModifiedEvent, this,
                                      &pqVoxxChannelColorMapsWidget::onMapModified)
                                  : 0);
  }
}

void pqVoxxChannelColorMapsWidget::forgetMaps()
{
  for (int i = 0; i < this->MapObjects.size(); ++i)
  {
    if (this->MapObjects[i])
    {
      this->MapObjects[i]->RemoveObserver(this->MapObservers[i]);
    }
  }
  this->MapObjects.clear();
  this->MapObservers.clear();
  this->Maps.clear();
}
