voxx_add_gtest(VoxxIOCoreTests
  SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/IO/TestTiffStack.cxx"
  LIBS voxx_io_core)
