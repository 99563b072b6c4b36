# GoogleTest on the VTK-free filter cores (Filters/Core).
voxx_add_gtest(VoxxFiltersCoreTests
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/Filters/TestNucleiPhantom.cxx
    ${CMAKE_CURRENT_LIST_DIR}/Filters/TestConvolution.cxx
    ${CMAKE_CURRENT_LIST_DIR}/Filters/TestTopologyOracle.cxx
    ${CMAKE_CURRENT_LIST_DIR}/Filters/TestMinimalMap.cxx
  LIBS voxx_filters_core)
