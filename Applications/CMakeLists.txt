# voxx-stack: the main job. Reads a TIFF stack (or generates the built-in sample stack),
# prints and writes a summary, and writes the volume as .vti.
add_executable(voxx-stack voxx_stack.cxx)
target_link_libraries(voxx-stack PRIVATE Voxx::IO voxx_io_core voxx_filters_core
  VTK::CommonCore VTK::CommonDataModel VTK::CommonMisc VTK::IOXML)
install(TARGETS voxx-stack RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
