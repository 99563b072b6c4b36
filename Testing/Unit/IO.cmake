voxx_add_gtest(VoxxIOCoreTests
  SOURCES "${CMAKE_CURRENT_LIST_DIR}/IO/TestTiffStack.cxx"
  LIBS voxx_io_core)
