if (VOXX_ENABLE_PLUGIN)
  file(GLOB _voxx_pv_tests RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
  foreach (_t IN LISTS _voxx_pv_tests)
    get_filename_component(_n "${_t}" NAME_WE)
    voxx_add_python_test(paraview.${_n} "${CMAKE_CURRENT_SOURCE_DIR}/${_t}" PVPYTHON XVFB)
  endforeach ()
endif ()
# The GUI tests, under Xvfb, driven by /usr/bin/python3: paraview --script (raycast), and
# recorded Qt events (pqevents): open, reader dialog, Apply, representation, panel property,
# screenshots; one colour map per channel in the Color Map Editor; the automatic colour array.
if (VOXX_ENABLE_PLUGIN)
  foreach (_g IN ITEMS raycast pqevents channel_maps auto_color)
    voxx_add_python_test(paraview.gui.${_g} "${CMAKE_CURRENT_SOURCE_DIR}/GUI/test_gui_${_g}.py" XVFB)
    set_tests_properties(paraview.gui.${_g} PROPERTIES LABELS "paraview;gui")
  endforeach ()
endif ()
