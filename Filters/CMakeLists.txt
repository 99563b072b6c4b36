vtk_module_add_module(Voxx::Filters
  CLASSES
    vtkVoxxCMapSegmenter
    vtkVoxxConvolution
    vtkVoxxPhantomSource
    vtkVoxxRegionSelector
  SOURCES
    vtkVoxxPieceExchange.cxx
  PRIVATE_HEADERS
    vtkVoxxFilterUtilities.h
    vtkVoxxPieceExchange.h)
vtk_module_link(Voxx::Filters PRIVATE voxx_filters_core)
