add_executable(VoxxIOWrapperTests "${CMAKE_CURRENT_SOURCE_DIR}/IO/TestVoxxTIFFStackReader.cxx")
target_link_libraries(VoxxIOWrapperTests PRIVATE Voxx::IO voxx_io_core
  VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::IOImage
  GTest::gtest GTest::gtest_main)
gtest_discover_tests(VoxxIOWrapperTests
  TEST_PREFIX "VoxxIOWrapperTests."
  PROPERTIES ENVIRONMENT "${VOXX_TEST_ENV}" LABELS vtk
    SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
  DISCOVERY_TIMEOUT 60)
