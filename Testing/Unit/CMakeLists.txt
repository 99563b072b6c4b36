# One file per area, each owned by the code it tests.
include(IO.cmake)
include(Filters.cmake)
include(Rendering.cmake)
