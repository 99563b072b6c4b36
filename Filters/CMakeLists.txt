vtk_module_add_module(Voxx::Filters
  CLASSES
    vtkVoxxCMapSegmenter
    vtkVoxxConvolution
    vtkVoxxPhantomSource
    vtkVoxxRegionSelector
  PRIVATE_HEADERS
    vtkVoxxSelectedArray.h)
vtk_module_link(Voxx::Filters PRIVATE voxx_filters_core)
