# VTK-level tests of Voxx::Rendering.
add_executable(TestVoxxChannelTransferFunctions
  ${CMAKE_CURRENT_SOURCE_DIR}/Rendering/TestVoxxChannelTransferFunctions.cxx)
target_link_libraries(TestVoxxChannelTransferFunctions PRIVATE
  Voxx::Rendering VTK::RenderingCore VTK::CommonDataModel VTK::CommonCore
  GTest::gtest GTest::gtest_main)
add_test(NAME VoxxRendering.ChannelTransferFunctions COMMAND TestVoxxChannelTransferFunctions)
set_tests_properties(VoxxRendering.ChannelTransferFunctions PROPERTIES
  ENVIRONMENT "${VOXX_TEST_ENV}" LABELS cxx)

# vtkVoxxRayCastMapper: rendering tests, run under Xvfb (Mesa llvmpipe); one ctest entry per case.
set(_voxx_raycast_modules
  Voxx::Rendering VTK::RenderingCore VTK::RenderingVolume VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::FiltersSources VTK::CommonDataModel VTK::CommonCore)
add_executable(TestVoxxRayCastMapper ${CMAKE_CURRENT_SOURCE_DIR}/Rendering/TestVoxxRayCastMapper.cxx)
target_link_libraries(TestVoxxRayCastMapper PRIVATE ${_voxx_raycast_modules}
  GTest::gtest GTest::gtest_main)
vtk_module_autoinit(TARGETS TestVoxxRayCastMapper MODULES ${_voxx_raycast_modules})
foreach (_case IN ITEMS
    MaximumIntensityMatchesColumnMaximum MaximumIntensityWithOffsetExtentAndAnisotropicSpacing
    AverageMatchesColumnMean CompositeMatchesFrontToBack OpaqueGeometryInFrontHidesTheVolume
    GeometryInsideAndBehindTheVolume CroppingPlanesInDataCoordinates
    ClippingPlanesKeepTheSideTheNormalPointsTo SingleVoxelVolume EmptyExtentRendersNothing
    ZeroOpacityIsBlack NaNVoxelsAreIgnoredByMaximum CameraInsideTheVolume
    BadSampleDistancesAndCellData AutoAdjustSampleDistancesFollowsTheDesiredUpdateRate
    BackendSelectionAndCPUFallback PrintSelfAndDefaults)
  voxx_xvfb_prefix(_voxx_xvfb)
  add_test(NAME VoxxRendering.RayCastMapper.${_case}
    COMMAND ${_voxx_xvfb} $<TARGET_FILE:TestVoxxRayCastMapper> --gtest_filter=RayCastMapper.${_case})
  set_tests_properties(VoxxRendering.RayCastMapper.${_case} PROPERTIES
    ENVIRONMENT "${VOXX_TEST_ENV}" LABELS cxx TIMEOUT 120
    # a filter that matches nothing must not pass silently
    FAIL_REGULAR_EXPRESSION "0 tests from 0 test suites ran|\\[  FAILED  \\]")
  voxx_xvfb_test(VoxxRendering.RayCastMapper.${_case})
endforeach ()

# vtkVoxxRayCastMapper against vtkGPUVolumeRayCastMapper on the same scene (prints the difference).
add_executable(TestVoxxRayCastMapperVsGPU
  ${CMAKE_CURRENT_SOURCE_DIR}/Rendering/TestVoxxRayCastMapperVsGPU.cxx)
target_link_libraries(TestVoxxRayCastMapperVsGPU PRIVATE ${_voxx_raycast_modules}
  GTest::gtest GTest::gtest_main)
vtk_module_autoinit(TARGETS TestVoxxRayCastMapperVsGPU MODULES ${_voxx_raycast_modules})
foreach (_case IN ITEMS Composite MaximumIntensity)
  voxx_xvfb_prefix(_voxx_xvfb)
  add_test(NAME VoxxRendering.RayCastMapperVsGPU.${_case}
    COMMAND ${_voxx_xvfb} $<TARGET_FILE:TestVoxxRayCastMapperVsGPU>
      --gtest_filter=RayCastMapperVsGPU.${_case})
  set_tests_properties(VoxxRendering.RayCastMapperVsGPU.${_case} PROPERTIES
    ENVIRONMENT "${VOXX_TEST_ENV}" LABELS cxx TIMEOUT 300
    FAIL_REGULAR_EXPRESSION "0 tests from 0 test suites ran|\\[  FAILED  \\]")
  voxx_xvfb_test(VoxxRendering.RayCastMapperVsGPU.${_case})
endforeach ()

# Regression images (vtkRegressionTestImageThreshold; baselines in Testing/Data/Baseline).
add_executable(TestVoxxRayCastMapperImages
  ${CMAKE_CURRENT_SOURCE_DIR}/Rendering/TestVoxxRayCastMapperImages.cxx)
target_link_libraries(TestVoxxRayCastMapperImages PRIVATE ${_voxx_raycast_modules}
  VTK::TestingRendering)
vtk_module_autoinit(TARGETS TestVoxxRayCastMapperImages
  MODULES ${_voxx_raycast_modules} VTK::TestingRendering)
foreach (_case IN ITEMS Composite MaximumIntensity Average TwoChannels Cropping AnisotropicSpacing)
  voxx_xvfb_prefix(_voxx_xvfb)
  add_test(NAME VoxxRendering.RayCastMapperImage.${_case}
    COMMAND ${_voxx_xvfb} $<TARGET_FILE:TestVoxxRayCastMapperImages> ${_case}
      -V "${CMAKE_SOURCE_DIR}/Testing/Data/Baseline/TestVoxxRayCastMapper${_case}.png"
      -T "${CMAKE_BINARY_DIR}/Testing/Temporary")
  set_tests_properties(VoxxRendering.RayCastMapperImage.${_case} PROPERTIES
    ENVIRONMENT "${VOXX_TEST_ENV}" LABELS cxx TIMEOUT 120)
  voxx_xvfb_test(VoxxRendering.RayCastMapperImage.${_case})
endforeach ()
