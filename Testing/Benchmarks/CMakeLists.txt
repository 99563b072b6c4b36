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
