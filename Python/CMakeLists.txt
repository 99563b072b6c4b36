# Pure-Python part of the `voxx` package, placed beside the wrapped extension modules.
set(_voxx_py_files __init__.py)
foreach (_f IN LISTS _voxx_py_files)
  configure_file("${CMAKE_CURRENT_SOURCE_DIR}/voxx/${_f}"
    "${CMAKE_BINARY_DIR}/${VOXX_PYTHON_DIR}/voxx/${_f}" COPYONLY)
  install(FILES "voxx/${_f}" DESTINATION "${VOXX_PYTHON_DIR}/voxx")
endforeach ()
