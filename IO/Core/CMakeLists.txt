# VTK-free reader core (namespace voxx), on libtiff.
add_library(voxx_io_core STATIC
  TiffStack.cxx
  TiffWrite.cxx
  StackMetadata.cxx)
target_include_directories(voxx_io_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(voxx_io_core PUBLIC TIFF::TIFF)
target_compile_features(voxx_io_core PUBLIC cxx_std_17)
