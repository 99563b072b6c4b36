vtk_module_add_module(Voxx::RenderingParaView
  CLASSES
    vtkVoxxVolumeRepresentation)
