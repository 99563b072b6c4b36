# VTK-level tests of the Voxx::Filters wrappers.
add_executable(VoxxFiltersVTKTests ${CMAKE_CURRENT_SOURCE_DIR}/Filters/TestVoxxPhantomSource.cxx)
target_link_libraries(VoxxFiltersVTKTests PRIVATE
  Voxx::Filters
  voxx_filters_core # the test compares the wrapper's output with the core's
  VTK::CommonCore
  VTK::CommonDataModel
  VTK::CommonExecutionModel
  GTest::gtest
  GTest::gtest_main)
add_test(NAME VoxxFilters.vtkVoxxPhantomSource COMMAND VoxxFiltersVTKTests)
set_tests_properties(VoxxFilters.vtkVoxxPhantomSource PROPERTIES
  ENVIRONMENT "${VOXX_TEST_ENV}" LABELS cxx TIMEOUT 300)
