# VTK-free core of Voxx::Rendering: plain C++17, namespace voxx (no VTK include may appear here).
add_library(voxx_rendering_core STATIC
  AverageRange.h
  BlockMinMaxGrid.cxx
  BlockMinMaxGrid.h
  ChannelLut.cxx
  ChannelLut.h
  ChessboardDistance.h
  RayCaster.cxx
  RayCaster.h
  RayCasterAvx2.cxx
  RayCasterAvx512.cxx
  RayCasterKernel.h
  VolumeView.cxx
  VolumeView.h)
target_include_directories(voxx_rendering_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(voxx_rendering_core PUBLIC cxx_std_17)
set_target_properties(voxx_rendering_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
find_package(Threads REQUIRED)
target_link_libraries(voxx_rendering_core PUBLIC Threads::Threads)

# The ray caster's fast kernel is compiled three times: portable (RayCaster.cxx), for AVX2
# (RayCasterAvx2.cxx) and, for the mean, for AVX-512 (RayCasterAvx512.cxx), the last two chosen
# at run time when the CPU has them. All must do the same float operations, so none may
# contract a * b + c into a fused multiply-add.
if (CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(RayCaster.cxx RayCasterAvx2.cxx RayCasterAvx512.cxx PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
  if (CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64|i[3-6]86)$")
    set_source_files_properties(RayCasterAvx2.cxx PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-mavx2")
    set_source_files_properties(RayCasterAvx512.cxx PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-mavx512f;-mavx2")
    target_compile_definitions(voxx_rendering_core PRIVATE VOXX_HAVE_AVX2_KERNEL=1 VOXX_HAVE_AVX512_KERNEL=1)
  endif ()
endif ()
