# Distributed runs (mpiexec + pvbatch under Xvfb) compared with one process.
if (VOXX_ENABLE_PLUGIN)
  voxx_add_python_test(mpi.pipeline_vs_serial "${CMAKE_CURRENT_SOURCE_DIR}/test_mpi_vs_serial.py" XVFB)
  set_tests_properties(mpi.pipeline_vs_serial PROPERTIES LABELS "mpi;paraview" PROCESSORS 2)
endif ()
if (VOXX_ENABLE_PLUGIN)
  voxx_add_python_test(mpi.pvserver_client "${CMAKE_CURRENT_SOURCE_DIR}/test_pvserver_client.py" XVFB)
  set_tests_properties(mpi.pvserver_client PROPERTIES LABELS "mpi;paraview" PROCESSORS 2)
endif ()
