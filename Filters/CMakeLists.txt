vtk_module_add_module(Voxx::Filters
  CLASSES
    vtkVoxxCMapSegmenter
    vtkVoxxConvolution
    vtkVoxxPhantomSource
    vtkVoxxRegionSelector
  SOURCES
    vtkVoxxCudaSupport.cxx
    vtkVoxxPieceExchange.cxx
  PRIVATE_HEADERS
    vtkVoxxCudaSupport.h
    vtkVoxxFilterUtilities.h
    vtkVoxxPieceExchange.h)
vtk_module_link(Voxx::Filters PRIVATE voxx_filters_core)
# The CUDA backend (CUDA/, a static library with the static CUDA runtime) when nvcc was found:
# the GPU twins of the convolution and of the intervoxel matrix.
if (TARGET voxx_cuda)
  vtk_module_link(Voxx::Filters PRIVATE voxx_cuda)
  vtk_module_definitions(Voxx::Filters PRIVATE VOXX_HAVE_CUDA=1)
endif ()
