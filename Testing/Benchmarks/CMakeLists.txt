# Benchmarks. Included from the top level with add_subdirectory(Testing/Benchmarks), after the
# VTK modules (Voxx::IO) and IO/Core (voxx_io_core) exist.
#
# voxx-bench-reader: read throughput and peak memory of vtkVoxxTIFFStackReader against
# vtkTIFFReader. Driven by Documentation/benchmarks/reader/run_reader_benchmark.py.
add_executable(voxx-bench-reader BenchTiffReader.cxx)
target_link_libraries(voxx-bench-reader PRIVATE
  Voxx::IO voxx_io_core
  VTK::IOImage VTK::CommonCore VTK::CommonDataModel VTK::CommonMisc)
# Benchmarks are built, never installed.

# voxx-bench-raycast: frame time and image error of vtkVoxxRayCastMapper against
# vtkFixedPointVolumeRayCastMapper and vtkGPUVolumeRayCastMapper (one case per process). Driven by
# Documentation/benchmarks/raycast/run_raycast_benchmark.py; run under Xvfb.
set(_voxx_bench_raycast_modules
  Voxx::Rendering VTK::RenderingCore VTK::RenderingVolume VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::CommonDataModel VTK::CommonCore)
add_executable(voxx-bench-raycast BenchRayCast.cxx)
target_link_libraries(voxx-bench-raycast PRIVATE ${_voxx_bench_raycast_modules})
vtk_module_autoinit(TARGETS voxx-bench-raycast MODULES ${_voxx_bench_raycast_modules})

# voxx-bench-raycast-core: the Rendering core's ray caster alone (no VTK, no display) on the same
# sparse scene, with the thread count chosen; for measuring the core's own changes.
add_executable(voxx-bench-raycast-core BenchRayCastCore.cxx)
target_link_libraries(voxx-bench-raycast-core PRIVATE voxx_rendering_core)

# voxx-bench-convolution: time, peak memory and error of vtkVoxxConvolution against
# vtkImageGaussianSmooth and vtkImageConvolve (one case per process). Driven by
# Documentation/benchmarks/convolution/run_convolution_benchmark.py.
add_executable(voxx-bench-convolution BenchConvolution.cxx)
target_link_libraries(voxx-bench-convolution PRIVATE
  Voxx::Filters VTK::ImagingGeneral VTK::ImagingCore VTK::CommonDataModel VTK::CommonCore)

# voxx-bench-cmap: label_regions, intervoxel matrix, minimal map, region topology and
# segment_by_intensity of the VTK-free map core (one case per process) on synthetic label volumes
# and nuclei phantoms. Driven by Documentation/benchmarks/cmap/run_cmap_benchmark.py, which times
# scipy.ndimage.label on the same labels.
add_executable(voxx-bench-cmap BenchCMap.cxx)
target_link_libraries(voxx-bench-cmap PRIVATE voxx_filters_core)
