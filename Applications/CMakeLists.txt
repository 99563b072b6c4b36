# voxx-stack: the main job. Reads a TIFF stack (or generates the built-in sample stack),
# prints and writes a summary, writes the volume as .vti, and renders it offscreen with
# vtkVoxxRayCastMapper (PNG per blend mode, orbit movie).
set(_voxx_stack_render_modules
  VTK::RenderingCore VTK::RenderingVolume VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2
  VTK::IOImage VTK::IOFFMPEG VTK::IOCore)
add_executable(voxx-stack voxx_stack.cxx voxx_render.cxx voxx_render.h)
target_link_libraries(voxx-stack PRIVATE Voxx::IO Voxx::Filters Voxx::Rendering voxx_io_core voxx_filters_core
  VTK::CommonCore VTK::CommonDataModel VTK::CommonMisc VTK::IOXML ${_voxx_stack_render_modules})
# Factory overrides: the OpenGL render window and the ray-cast image display helper.
vtk_module_autoinit(TARGETS voxx-stack MODULES Voxx::Rendering Voxx::Filters ${_voxx_stack_render_modules})
install(TARGETS voxx-stack RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
