# Unit tests of the VTK-free Rendering core (Rendering/Core).
voxx_add_gtest(VoxxRenderingCoreTests
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/Rendering/TestRenderingCore.cxx
    ${CMAKE_CURRENT_LIST_DIR}/Rendering/TestRayCaster.cxx
  LIBS voxx_rendering_core)
