vtk_module_add_module(Voxx::Filters
  CLASSES
    vtkVoxxCMapSegmenter
    vtkVoxxConvolution
    vtkVoxxPhantomSource
    vtkVoxxRegionSelector)
vtk_module_link(Voxx::Filters PRIVATE voxx_filters_core)
