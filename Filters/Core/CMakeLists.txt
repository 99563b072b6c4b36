# VTK-free algorithms behind the Voxx::Filters module, one subfolder per algorithm.
# Plain C++17 and the standard library only: Testing/CheckCoreIncludes.cmake fails on any VTK
# include here. Static and position-independent, linked privately into the shared module and
# directly into the unit tests.
add_library(voxx_filters_core STATIC
  Convolution/Convolution.h
  Convolution/ConvolutionArithmetic.h
  Convolution/Convolution.cxx
  Convolution/Kernel.cxx
  CMap/CombinatorialMap.h
  CMap/CombinatorialMap.cxx
  CMap/DirectionCode.h
  CMap/DirectionCode.cxx
  CMap/IntervoxelGeometry.h
  CMap/MinimalMap.h
  CMap/MinimalMap.cxx
  CMap/RegionMerging.h
  CMap/RegionMerging.cxx
  CMap/RegionSplitting.h
  CMap/RegionSplitting.cxx
  CMap/RegionStatistics.h
  Phantom/NucleiPhantom.h
  Phantom/NucleiPhantom.cxx
  Phantom/PhantomRandom.h
  VoxxHostDevice.h)
# Code includes "Phantom/NucleiPhantom.h", "Convolution/Convolution.h".
target_include_directories(voxx_filters_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_compile_features(voxx_filters_core PUBLIC cxx_std_17)
set_target_properties(voxx_filters_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
find_package(Threads REQUIRED)
target_link_libraries(voxx_filters_core PUBLIC Threads::Threads)
# The convolution's float arithmetic is mirrored by the CUDA backend (CUDA/Convolution.cu):
# neither may contract a * b + c into a fused multiply-add (baseline x86-64 has no FMA, but
# other targets and -march flags do).
if (CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(Convolution/Convolution.cxx PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
endif ()
# The shared module links this archive privately; CMake still needs it in the export set. (The
# standalone CUDA build compiles this folder for its tests and installs nothing.)
if (NOT VOXX_CUDA_STANDALONE)
  install(TARGETS voxx_filters_core EXPORT VoxxTargets
    ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}")
endif ()
