vtk_module_add_module(Voxx::Rendering
  CLASSES
    vtkVoxxChannelTransferFunctions)
vtk_module_link(Voxx::Rendering PRIVATE voxx_rendering_core)
