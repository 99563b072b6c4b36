# VTK-level tests of the wrappers. One file per area.
include(IO.cmake)
include(Filters.cmake OPTIONAL)
include(Rendering.cmake OPTIONAL)
