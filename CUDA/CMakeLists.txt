# voxx_cuda: the CUDA backend behind a plain C++ header (VoxxCuda.h). Builds two ways:
#   standalone  cmake -S CUDA -B build -G Ninja      (needs only CMake, nvcc, GoogleTest sources)
#   embedded    the Voxx top level sets VOXX_CUDA_EMBEDDED, enables CUDA, add_subdirectory(CUDA)
# It knows nothing of VTK, ParaView or the other Voxx modules; it shares one header-only,
# VTK-free algorithm with the CPU core beside it (Rendering/Core/ChessboardDistance.h).
cmake_minimum_required(VERSION 3.18)

if (CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(VOXX_CUDA_STANDALONE ON)
  if (NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES "80;90" CACHE STRING "CUDA architectures")
  endif ()
  if (NOT CMAKE_CUDA_COMPILER AND NOT DEFINED ENV{CUDACXX} AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif ()
  project(VoxxCUDA LANGUAGES CXX CUDA)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif ()
  include(CTest)
else ()
  set(VOXX_CUDA_STANDALONE OFF)
  if (NOT VOXX_CUDA_EMBEDDED)
    message(FATAL_ERROR "CUDA/: set VOXX_CUDA_EMBEDDED and enable_language(CUDA) before add_subdirectory(CUDA)")
  endif ()
  get_property(_voxx_languages GLOBAL PROPERTY ENABLED_LANGUAGES)
  if (NOT "CUDA" IN_LIST _voxx_languages)
    message(FATAL_ERROR "CUDA/: enable_language(CUDA) must be called before add_subdirectory(CUDA)")
  endif ()
endif ()

# Architectures of our targets. Standalone: CMAKE_CUDA_ARCHITECTURES, default "80;90" (90:
# H100/H200, the GPU test machines; 80: A100, plus PTX that newer GPUs JIT-compile). Embedded:
# enable_language(CUDA) has already set CMAKE_CUDA_ARCHITECTURES to the compiler's default (or
# left it empty under policy CMP0104 OLD), so VOXX_CUDA_ARCHITECTURES (default "80;90") is used.
# VOXX_CUDA_ARCHITECTURES, when set, wins in both modes. "native" (CMake >= 3.24) builds for the
# GPUs of the build machine.
if (VOXX_CUDA_STANDALONE)
  set(VOXX_CUDA_ARCHITECTURES "" CACHE STRING
    "CUDA architectures of voxx_cuda and its tests (empty: CMAKE_CUDA_ARCHITECTURES)")
  set(_voxx_cuda_archs "${CMAKE_CUDA_ARCHITECTURES}")
else ()
  set(VOXX_CUDA_ARCHITECTURES "80;90" CACHE STRING "CUDA architectures of voxx_cuda and its tests")
endif ()
if (VOXX_CUDA_ARCHITECTURES)
  set(_voxx_cuda_archs "${VOXX_CUDA_ARCHITECTURES}")
endif ()
message(STATUS "VoxxCUDA: architectures ${_voxx_cuda_archs} (${CMAKE_CUDA_COMPILER_ID} ${CMAKE_CUDA_COMPILER_VERSION})")

find_package(Threads REQUIRED)

add_library(voxx_cuda STATIC
  Convolution.cu
  Internal.cuh
  Matrix.cu
  RayCast.cu
  VoxxCuda.cu
  VoxxCuda.h)
target_include_directories(voxx_cuda PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
# Header-only, VTK-free algorithms shared with the CPU cores: Rendering/Core/ChessboardDistance.h,
# Rendering/Core/AverageRange.h, Filters/Core/Convolution/ConvolutionArithmetic.h,
# Filters/Core/CMap/IntervoxelGeometry.h.
target_include_directories(voxx_cuda PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../Rendering/Core"
  "${CMAKE_CURRENT_SOURCE_DIR}/../Filters/Core")
# The convolution repeats the CPU core's float/double operations in their order: no a * b + c may
# become a fused multiply-add (the CPU core is compiled with -ffp-contract=off likewise).
set_source_files_properties(Convolution.cu PROPERTIES COMPILE_OPTIONS "$<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>")
target_compile_features(voxx_cuda PUBLIC cxx_std_17)
set_target_properties(voxx_cuda PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CUDA_STANDARD 17
  CUDA_STANDARD_REQUIRED ON
  CUDA_ARCHITECTURES "${_voxx_cuda_archs}"
  # The static CUDA runtime: a consumer links voxx_cuda like any C++ library, no CUDA toolkit
  # needed at run time beyond the driver.
  CUDA_RUNTIME_LIBRARY Static)
target_link_libraries(voxx_cuda PUBLIC Threads::Threads)
add_library(Voxx::CUDA ALIAS voxx_cuda)

# ---- tests ------------------------------------------------------------------------------------
if (BUILD_TESTING)
  # GoogleTest: an installed package, else sources: third_party/googletest (copied into the tree
  # for the GPU machine, which has no network), else Debian's /usr/src/googletest.
  option(VOXX_CUDA_GTEST_FROM_SOURCE "Build GoogleTest from VOXX_GTEST_SOURCE_DIR even if a package is installed" OFF)
  if (EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/third_party/googletest/CMakeLists.txt")
    set(_voxx_gtest_default "${CMAKE_CURRENT_SOURCE_DIR}/third_party/googletest")
  else ()
    set(_voxx_gtest_default "/usr/src/googletest")
  endif ()
  set(VOXX_GTEST_SOURCE_DIR "${_voxx_gtest_default}" CACHE PATH "GoogleTest sources, used when no GTest package is found")

  if (NOT TARGET GTest::gtest AND NOT VOXX_CUDA_GTEST_FROM_SOURCE)
    find_package(GTest QUIET)
  endif ()
  if (NOT TARGET GTest::gtest)
    if (NOT EXISTS "${VOXX_GTEST_SOURCE_DIR}/CMakeLists.txt")
      message(FATAL_ERROR "VoxxCUDA: no GTest package and no GoogleTest sources at "
        "VOXX_GTEST_SOURCE_DIR='${VOXX_GTEST_SOURCE_DIR}'. Copy googletest to "
        "${CMAKE_CURRENT_SOURCE_DIR}/third_party/googletest, pass -DVOXX_GTEST_SOURCE_DIR=..., "
        "or -DBUILD_TESTING=OFF.")
    endif ()
    message(STATUS "VoxxCUDA: GoogleTest from sources ${VOXX_GTEST_SOURCE_DIR}")
    set(CMAKE_POLICY_DEFAULT_CMP0077 NEW) # let the variables below win over googletest's options
    set(BUILD_GMOCK OFF)
    set(INSTALL_GTEST OFF)
    set(gtest_force_shared_crt ON)
    add_subdirectory("${VOXX_GTEST_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/googletest" EXCLUDE_FROM_ALL)
    if (NOT TARGET GTest::gtest)
      add_library(GTest::gtest ALIAS gtest)
      add_library(GTest::gtest_main ALIAS gtest_main)
    endif ()
  endif ()

  include(GoogleTest)
  add_executable(VoxxCudaTests Testing/TestVoxxCuda.cxx)
  target_link_libraries(VoxxCudaTests PRIVATE voxx_cuda GTest::gtest GTest::gtest_main Threads::Threads)
  # GTEST_SKIP() (no GPU) must show as skipped in ctest, never as passed. CMake >= 3.25 (checked:
  # 3.25, 4.4) already gives every discovered test SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]";
  # passing it again there breaks CMake 4.x, which writes the value as [[...\]]] (a syntax error
  # in the generated test file). Older CMake gets it from us.
  set(_voxx_skip_property "")
  if (CMAKE_VERSION VERSION_LESS 3.25)
    set(_voxx_skip_property SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  endif ()
  gtest_discover_tests(VoxxCudaTests
    TEST_PREFIX "VoxxCudaTests."
    PROPERTIES LABELS unit ${_voxx_skip_property}
    DISCOVERY_TIMEOUT 60)

  # The GPU ray caster against the CPU core (Rendering/Core, plain C++17 with no VTK: standalone
  # builds compile it from the source tree beside CUDA/; the suite has the target already).
  if (NOT TARGET voxx_rendering_core AND VOXX_CUDA_STANDALONE)
    add_subdirectory("${CMAKE_CURRENT_SOURCE_DIR}/../Rendering/Core" "${CMAKE_CURRENT_BINARY_DIR}/rendering_core")
  endif ()
  add_executable(VoxxCudaRayCastTests Testing/TestVoxxCudaRayCast.cxx)
  target_link_libraries(VoxxCudaRayCastTests PRIVATE voxx_cuda voxx_rendering_core GTest::gtest GTest::gtest_main
    Threads::Threads)
  gtest_discover_tests(VoxxCudaRayCastTests
    TEST_PREFIX "VoxxCudaRayCastTests."
    PROPERTIES LABELS unit ${_voxx_skip_property}
    DISCOVERY_TIMEOUT 60)

  # The GPU convolution and intervoxel matrix against the CPU core (Filters/Core, plain C++17).
  if (NOT TARGET voxx_filters_core AND VOXX_CUDA_STANDALONE)
    add_subdirectory("${CMAKE_CURRENT_SOURCE_DIR}/../Filters/Core" "${CMAKE_CURRENT_BINARY_DIR}/filters_core")
  endif ()
  add_executable(VoxxCudaFilterTests Testing/TestVoxxCudaConvolution.cxx Testing/TestVoxxCudaMatrix.cxx)
  target_link_libraries(VoxxCudaFilterTests PRIVATE voxx_cuda voxx_filters_core GTest::gtest GTest::gtest_main
    Threads::Threads)
  gtest_discover_tests(VoxxCudaFilterTests
    TEST_PREFIX "VoxxCudaFilterTests."
    PROPERTIES LABELS unit ${_voxx_skip_property}
    DISCOVERY_TIMEOUT 60)
endif ()

# ---- benchmark (not a test: it times, and asserts nothing about time) -------------------------
option(VOXX_CUDA_BUILD_BENCHMARKS "Build the GPU ray-casting benchmark (voxx-cuda-bench-raycast)" ON)
if (VOXX_CUDA_BUILD_BENCHMARKS)
  add_executable(voxx-cuda-bench-raycast Benchmarks/BenchRayCast.cu)
  target_link_libraries(voxx-cuda-bench-raycast PRIVATE voxx_cuda Threads::Threads)
  set_target_properties(voxx-cuda-bench-raycast PROPERTIES
    CUDA_STANDARD 17
    CUDA_STANDARD_REQUIRED ON
    CUDA_ARCHITECTURES "${_voxx_cuda_archs}"
    CUDA_RUNTIME_LIBRARY Static)
  # The filters' benchmark times the CPU core beside the GPU on the same machine.
  if (NOT TARGET voxx_filters_core AND VOXX_CUDA_STANDALONE)
    add_subdirectory("${CMAKE_CURRENT_SOURCE_DIR}/../Filters/Core" "${CMAKE_CURRENT_BINARY_DIR}/filters_core")
  endif ()
  add_executable(voxx-cuda-bench-filters Benchmarks/BenchFilters.cu Benchmarks/BenchMatrix.cu)
  target_link_libraries(voxx-cuda-bench-filters PRIVATE voxx_cuda voxx_filters_core Threads::Threads)
  # The label volumes and helpers of the CPU benchmarks (header-only, VTK-free).
  target_include_directories(voxx-cuda-bench-filters PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../Testing/Benchmarks")
  set_target_properties(voxx-cuda-bench-filters PROPERTIES
    CUDA_STANDARD 17
    CUDA_STANDARD_REQUIRED ON
    CUDA_ARCHITECTURES "${_voxx_cuda_archs}"
    CUDA_RUNTIME_LIBRARY Static)
endif ()
