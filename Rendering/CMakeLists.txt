vtk_module_add_module(Voxx::Rendering
  CLASSES
    vtkVoxxChannelTransferFunctions
    vtkVoxxRayCastMapper)
vtk_module_link(Voxx::Rendering PRIVATE voxx_rendering_core)
# The CUDA backend (CUDA/, a static library with the static CUDA runtime) when nvcc was found.
if (TARGET voxx_cuda)
  vtk_module_link(Voxx::Rendering PRIVATE voxx_cuda)
  vtk_module_definitions(Voxx::Rendering PRIVATE VOXX_HAVE_CUDA=1)
endif ()
