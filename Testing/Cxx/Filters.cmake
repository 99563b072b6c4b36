# VTK-level tests of the Voxx::Filters wrappers (one ctest entry per test case).
set(_voxx_filters_test_modules
  Voxx::Filters VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel
  VTK::ImagingCore VTK::ImagingGeneral)
add_executable(VoxxFiltersVTKTests
  ${CMAKE_CURRENT_SOURCE_DIR}/Filters/TestVoxxPhantomSource.cxx
  ${CMAKE_CURRENT_SOURCE_DIR}/Filters/TestVoxxConvolution.cxx
  ${CMAKE_CURRENT_SOURCE_DIR}/Filters/TestVoxxCMapSegmenter.cxx)
target_include_directories(VoxxFiltersVTKTests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(VoxxFiltersVTKTests PRIVATE
  ${_voxx_filters_test_modules}
  voxx_filters_core # the phantom test compares the wrapper's output with the core's
  GTest::gtest
  GTest::gtest_main)
vtk_module_autoinit(TARGETS VoxxFiltersVTKTests MODULES ${_voxx_filters_test_modules})
voxx_discover_gtests(VoxxFiltersVTKTests cxx)
