add_executable(VoxxIOWrapperTests "${CMAKE_CURRENT_SOURCE_DIR}/IO/TestVoxxTIFFStackReader.cxx")
target_link_libraries(VoxxIOWrapperTests PRIVATE Voxx::IO voxx_io_core
  VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::IOImage
  GTest::gtest GTest::gtest_main)
voxx_discover_gtests(VoxxIOWrapperTests vtk)
