vtk_module_add_module(Voxx::Filters
  CLASSES
    vtkVoxxCMapSegmenter
    vtkVoxxConvolution
    vtkVoxxPhantomSource
    vtkVoxxRegionSelector
  PRIVATE_HEADERS
    vtkVoxxFilterUtilities.h)
vtk_module_link(Voxx::Filters PRIVATE voxx_filters_core)
