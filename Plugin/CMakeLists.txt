# Plugin glue only: the modules are built at the top level; this wraps them for ParaView's
# ClientServer layer and adds the server-manager XML and, with ParaView's Qt GUI, the panel
# widget of the representation's per-channel colour maps.
set(voxx_plugin_ui_interfaces)
set(voxx_plugin_sources)
if (PARAVIEW_USE_QT)
  set(CMAKE_AUTOMOC ON)
  paraview_plugin_add_property_widget(
    KIND WIDGET
    TYPE "voxx_channel_color_maps"
    CLASS_NAME pqVoxxChannelColorMapsWidget
    INTERFACES voxx_channel_maps_interfaces
    SOURCES voxx_channel_maps_sources)
  list(APPEND voxx_plugin_ui_interfaces ${voxx_channel_maps_interfaces})
  list(APPEND voxx_plugin_sources
    ${voxx_channel_maps_sources}
    pqVoxxChannelColorMapsWidget.cxx
    pqVoxxChannelColorMapsWidget.h)
endif ()

paraview_add_plugin(VoxxPlugin
  VERSION "${PROJECT_VERSION}"
  MODULES Voxx::IO Voxx::Filters Voxx::Rendering Voxx::RenderingParaView
  UI_INTERFACES ${voxx_plugin_ui_interfaces}
  SOURCES ${voxx_plugin_sources}
  SERVER_MANAGER_XML
    VoxxReaders.xml
    VoxxFilters.xml
    VoxxRepresentations.xml
    VoxxSources.xml)

if (PARAVIEW_USE_QT)
  target_link_libraries(VoxxPlugin
    PRIVATE
      ParaView::pqApplicationComponents
      ParaView::pqComponents
      ParaView::pqCore
      ParaView::RemotingViews
      ParaView::RemotingServerManager
      Voxx::Rendering)
endif ()
