if (VOXX_ENABLE_PLUGIN)
  file(GLOB _voxx_pv_tests RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
  foreach (_t IN LISTS _voxx_pv_tests)
    get_filename_component(_n "${_t}" NAME_WE)
    voxx_add_python_test(paraview.${_n} "${CMAKE_CURRENT_SOURCE_DIR}/${_t}" PVPYTHON XVFB)
  endforeach ()
endif ()
# The GUI test: paraview --script under Xvfb, driven by /usr/bin/python3.
if (VOXX_ENABLE_PLUGIN)
  voxx_add_python_test(paraview.gui.raycast "${CMAKE_CURRENT_SOURCE_DIR}/GUI/test_gui_raycast.py" XVFB)
  set_tests_properties(paraview.gui.raycast PROPERTIES LABELS "paraview;gui")
endif ()
# The GUI driven by recorded Qt events (pqevents): open, reader dialog, Apply, representation,
# panel property, screenshots.
if (VOXX_ENABLE_PLUGIN)
  voxx_add_python_test(paraview.gui.pqevents "${CMAKE_CURRENT_SOURCE_DIR}/GUI/test_gui_pqevents.py" XVFB)
  set_tests_properties(paraview.gui.pqevents PROPERTIES LABELS "paraview;gui")
endif ()
# One colour map per channel, edited in ParaView's Color Map Editor (pqevents).
if (VOXX_ENABLE_PLUGIN)
  voxx_add_python_test(paraview.gui.channel_maps "${CMAKE_CURRENT_SOURCE_DIR}/GUI/test_gui_channel_maps.py" XVFB)
  set_tests_properties(paraview.gui.channel_maps PROPERTIES LABELS "paraview;gui")
endif ()
# Voxx Ray Cast chosen in the toolbar colours by the data's array by itself (pqevents).
if (VOXX_ENABLE_PLUGIN)
  voxx_add_python_test(paraview.gui.auto_color "${CMAKE_CURRENT_SOURCE_DIR}/GUI/test_gui_auto_color.py" XVFB)
  set_tests_properties(paraview.gui.auto_color PROPERTIES LABELS "paraview;gui")
endif ()
