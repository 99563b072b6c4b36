# VTK-free core of Voxx::Rendering: plain C++17, namespace voxx (no VTK include may appear here).
add_library(voxx_rendering_core STATIC
  BlockMinMaxGrid.cxx
  BlockMinMaxGrid.h
  ChannelLut.cxx
  ChannelLut.h
  RayCaster.cxx
  RayCaster.h
  VolumeView.cxx
  VolumeView.h)
target_include_directories(voxx_rendering_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(voxx_rendering_core PUBLIC cxx_std_17)
set_target_properties(voxx_rendering_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
find_package(Threads REQUIRED)
target_link_libraries(voxx_rendering_core PUBLIC Threads::Threads)
