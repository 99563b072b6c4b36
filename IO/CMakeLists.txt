vtk_module_add_module(Voxx::IO
  CLASSES
    vtkVoxxTIFFStackReader)
vtk_module_link(Voxx::IO PRIVATE voxx_io_core)
