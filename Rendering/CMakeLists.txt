vtk_module_add_module(Voxx::Rendering
  CLASSES
    vtkVoxxChannelTransferFunctions
    vtkVoxxRayCastMapper)
vtk_module_link(Voxx::Rendering PRIVATE voxx_rendering_core)
