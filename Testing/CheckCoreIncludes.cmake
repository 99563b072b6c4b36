# Fails when any file under a Core/ folder of the source tree includes a VTK header
# (cores are plain C++17; VTK lives only in the vtkVoxx* wrappers).
file(GLOB_RECURSE _files
  "${ROOT}/*/Core/*.h" "${ROOT}/*/Core/*.hpp" "${ROOT}/*/Core/*.cxx" "${ROOT}/*/Core/*.cpp"
  "${ROOT}/*/Core/*.txx" "${ROOT}/*/Core/*.cu" "${ROOT}/*/Core/*.cuh" "${ROOT}/*/Core/*.inl")
list(FILTER _files EXCLUDE REGEX "/build[^/]*/")
set(_bad "")
foreach (_f IN LISTS _files)
  file(STRINGS "${_f}" _lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"](vtk|VTK|vtkm)")
  if (_lines)
    list(APPEND _bad "${_f}: ${_lines}")
  endif ()
endforeach ()
list(LENGTH _files _n)
if (_n EQUAL 0)
  message(FATAL_ERROR "no Core/ sources found under ${ROOT}: the check would be vacuous")
endif ()
if (_bad)
  string(REPLACE ";" "\n  " _msg "${_bad}")
  message(FATAL_ERROR "VTK headers included in VTK-free cores:\n  ${_msg}")
endif ()
message(STATUS "checked ${_n} core files: none includes VTK")
