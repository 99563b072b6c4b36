# Voxx: microscopy volume rendering and 3D segmentation for VTK/ParaView.
cmake_minimum_required(VERSION 3.16)
# C is required: ParaView's bundled FindHDF5/FindMPI try_compile in C.
project(Voxx VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif ()

include(GNUInstallDirs)
include(CTest)

option(BUILD_SHARED_LIBS "Build shared libraries (required for the ParaView plugin)" ON)
option(VOXX_ENABLE_CUDA "Build the CUDA backend when nvcc is found" ON)
option(VOXX_ENABLE_PLUGIN "Build the ParaView plugin VoxxPlugin" ON)
option(VOXX_ENABLE_PYTHON "Build the Python package voxx" ON)
if (NOT BUILD_SHARED_LIBS)
  message(FATAL_ERROR "Voxx must be built with BUILD_SHARED_LIBS=ON: a static plugin does not load.")
endif ()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
# Installed libraries find each other and ParaView's VTK.
set(CMAKE_INSTALL_RPATH "$ORIGIN:$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

find_package(ParaView 5.11 REQUIRED)
find_package(TIFF REQUIRED)
find_package(Threads REQUIRED)

# ---- CUDA: on when nvcc is found, unless forced off -------------------------------------------
set(VOXX_HAVE_CUDA OFF)
if (VOXX_ENABLE_CUDA)
  include(CheckLanguage)
  if (NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif ()
  check_language(CUDA)
  if (CMAKE_CUDA_COMPILER)
    if (NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      # Ampere and Hopper (the H100/H200 test machines).
      set(CMAKE_CUDA_ARCHITECTURES "80;90")
    endif ()
    enable_language(CUDA)
    set(VOXX_HAVE_CUDA ON)
  endif ()
endif ()
message(STATUS "Voxx: CUDA backend ${VOXX_HAVE_CUDA}")
if (VOXX_HAVE_CUDA)
  set(VOXX_CUDA_EMBEDDED ON)
  add_subdirectory(CUDA)
endif ()

# ---- VTK-free cores (static, PIC, linked privately into the modules and into unit tests) -------
add_subdirectory(IO/Core)
add_subdirectory(Filters/Core)
add_subdirectory(Rendering/Core)

# ---- VTK modules ------------------------------------------------------------------------------
# Voxx::RenderingParaView (the ParaView representation) only with the plugin: it needs
# ParaView's RemotingViews, which plain VTK users of the other modules do not.
set(_voxx_module_files
  "${CMAKE_CURRENT_SOURCE_DIR}/IO/vtk.module"
  "${CMAKE_CURRENT_SOURCE_DIR}/Filters/vtk.module"
  "${CMAKE_CURRENT_SOURCE_DIR}/Rendering/vtk.module")
set(_voxx_requested Voxx::IO Voxx::Filters Voxx::Rendering)
if (VOXX_ENABLE_PLUGIN)
  list(APPEND _voxx_module_files "${CMAKE_CURRENT_SOURCE_DIR}/Rendering/ParaView/vtk.module")
  list(APPEND _voxx_requested Voxx::RenderingParaView)
endif ()
vtk_module_scan(
  MODULE_FILES ${_voxx_module_files}
  REQUEST_MODULES ${_voxx_requested}
  PROVIDES_MODULES voxx_modules
  ENABLE_TESTS OFF)
vtk_module_build(
  MODULES ${voxx_modules}
  INSTALL_EXPORT VoxxTargets
  PACKAGE Voxx
  CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/voxx"
  HEADERS_DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/voxx"
  VERSION "${PROJECT_VERSION}"
  SOVERSION 1)

# ---- Python package `voxx` ---------------------------------------------------------------------
set(VOXX_PYTHON_DIR "")
if (VOXX_ENABLE_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
  set(VOXX_PYTHON_DIR "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
  vtk_module_wrap_python(
    MODULES Voxx::IO Voxx::Filters Voxx::Rendering
    TARGET Voxx::Python
    INSTALL_EXPORT VoxxPython
    PYTHON_PACKAGE voxx
    MODULE_DESTINATION "${VOXX_PYTHON_DIR}"
    CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/voxx"
    LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
    BUILD_STATIC OFF
    INSTALL_HEADERS OFF)
  add_subdirectory(Python)
endif ()

# ---- ParaView plugin ---------------------------------------------------------------------------
if (VOXX_ENABLE_PLUGIN)
  paraview_plugin_scan(
    PLUGIN_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Plugin/paraview.plugin"
    PROVIDES_PLUGINS voxx_plugins
    ENABLE_BY_DEFAULT ON)
  paraview_plugin_build(
    PLUGINS ${voxx_plugins}
    TARGET Voxx::Plugins
    INSTALL_EXPORT VoxxPlugins
    CMAKE_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/voxx"
    LIBRARY_SUBDIRECTORY "paraview-5.11/plugins"
    AUTOLOAD ${voxx_plugins})
endif ()

# ---- Programs -----------------------------------------------------------------------------------
add_subdirectory(Applications)

# ---- Exported CMake package: find_package(Voxx) → Voxx::IO, Voxx::Filters, Voxx::Rendering ----
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/VoxxConfig.cmake.in
  "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/cmake/voxx/VoxxConfig.cmake"
  INSTALL_DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/voxx")
write_basic_package_version_file(
  "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/cmake/voxx/VoxxConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}" COMPATIBILITY SameMinorVersion)
install(FILES
  "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/cmake/voxx/VoxxConfig.cmake"
  "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/cmake/voxx/VoxxConfigVersion.cmake"
  DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/voxx")
# (vtk_module_build installs the targets as Voxx-targets.cmake and their module properties.)

# build/env.sh: `source build/env.sh` makes `import voxx` and the plugin available.
configure_file(cmake/env.sh.in "${CMAKE_BINARY_DIR}/env.sh" @ONLY)

if (BUILD_TESTING)
  add_subdirectory(Testing)
endif ()
