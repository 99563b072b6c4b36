# Plugin glue only: the modules are built at the top level; this wraps them for ParaView's
# ClientServer layer and adds the server-manager XML.
paraview_add_plugin(VoxxPlugin
  VERSION "${PROJECT_VERSION}"
  MODULES Voxx::IO Voxx::Filters Voxx::Rendering Voxx::RenderingParaView
  SERVER_MANAGER_XML
    VoxxReaders.xml
    VoxxFilters.xml
    VoxxRepresentations.xml
    VoxxSources.xml)
