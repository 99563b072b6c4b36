# VTK-level tests of Voxx::Rendering.
add_executable(TestVoxxChannelTransferFunctions
  ${CMAKE_CURRENT_SOURCE_DIR}/Rendering/TestVoxxChannelTransferFunctions.cxx)
target_link_libraries(TestVoxxChannelTransferFunctions PRIVATE
  Voxx::Rendering VTK::RenderingCore VTK::CommonDataModel VTK::CommonCore
  GTest::gtest GTest::gtest_main)
add_test(NAME VoxxRendering.ChannelTransferFunctions COMMAND TestVoxxChannelTransferFunctions)
set_tests_properties(VoxxRendering.ChannelTransferFunctions PROPERTIES
  ENVIRONMENT "${VOXX_TEST_ENV}" LABELS cxx)
