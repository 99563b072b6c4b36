# Three tiers, all driven by ctest:
#   Unit/     GoogleTest on the VTK-free cores
#   Cxx/      VTK-level tests of the vtkVoxx* wrappers (C++)
#   Python/   /usr/bin/python3 tests through `import voxx`
#   ParaView/ pvpython tests through VoxxPlugin
find_package(GTest REQUIRED)

set(VOXX_TEST_ENV
  "LD_LIBRARY_PATH=${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}:$ENV{LD_LIBRARY_PATH}"
  "PYTHONPATH=${CMAKE_BINARY_DIR}/${VOXX_PYTHON_DIR}"
  "PV_PLUGIN_PATH=${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/paraview-5.11/plugins"
  "VOXX_TEST_TMP=${CMAKE_BINARY_DIR}/Testing/Temporary"
  "VOXX_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
  "VOXX_BIN_DIR=${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}"
  "VOXX_TEST_DATA=${CMAKE_BINARY_DIR}/data"
  "PYTHONDONTWRITEBYTECODE=1")
file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/Testing/Temporary")

# GoogleTest executables: every TEST() becomes its own ctest entry (gtest_discover_tests).
# The environment goes through `cmake -E env` as the "emulator" of the executable: a list in
# gtest_discover_tests' PROPERTIES ENVIRONMENT is split into separate properties. CMake >= 3.25
# marks GTEST_SKIP() tests as skipped by itself; older versions get the expression here.
include(GoogleTest)
set(VOXX_GTEST_SKIP_PROPERTY)
if (CMAKE_VERSION VERSION_LESS 3.25)
  set(VOXX_GTEST_SKIP_PROPERTY SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif ()
function (voxx_discover_gtests target label)
  set_property(TARGET ${target} PROPERTY
    CROSSCOMPILING_EMULATOR "${CMAKE_COMMAND}" -E env ${VOXX_TEST_ENV})
  gtest_discover_tests(${target}
    TEST_PREFIX "${target}."
    PROPERTIES LABELS ${label} ${VOXX_GTEST_SKIP_PROPERTY}
    DISCOVERY_TIMEOUT 60)
endfunction ()

# voxx_add_gtest(<name> SOURCES <src>... LIBS <lib>...): a unit-test executable of a core.
function (voxx_add_gtest name)
  cmake_parse_arguments(arg "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE ${arg_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  voxx_discover_gtests(${name} unit)
endfunction ()

# Rendering tests share one Xvfb server, started and stopped by the ctest fixture "xvfb"
# (per-test `xvfb-run -a` servers raced under parallel ctest).
#   voxx_xvfb_prefix(<var>)  the command prefix that runs a test on that display
#   voxx_xvfb_test(<test>)   makes <test> require the fixture
find_program(VOXX_XVFB Xvfb)
set(VOXX_XVFB_STATE "${CMAKE_BINARY_DIR}/Testing/Temporary/xvfb.state")
if (VOXX_XVFB)
  add_test(NAME xvfb.start COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/xvfb-fixture.sh" start "${VOXX_XVFB_STATE}")
  add_test(NAME xvfb.stop COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/xvfb-fixture.sh" stop "${VOXX_XVFB_STATE}")
  set_tests_properties(xvfb.start PROPERTIES FIXTURES_SETUP xvfb LABELS fixture)
  set_tests_properties(xvfb.stop PROPERTIES FIXTURES_CLEANUP xvfb LABELS fixture)
endif ()
function (voxx_xvfb_prefix var)
  set(${var} sh "${CMAKE_SOURCE_DIR}/Testing/with-display.sh" "${VOXX_XVFB_STATE}" PARENT_SCOPE)
endfunction ()
function (voxx_xvfb_test test)
  if (VOXX_XVFB)
    set_tests_properties(${test} PROPERTIES FIXTURES_REQUIRED xvfb)
  endif ()
endfunction ()

# voxx_add_python_test(<name> <script> [PVPYTHON] [XVFB])
find_program(VOXX_PVPYTHON pvpython)
function (voxx_add_python_test name script)
  cmake_parse_arguments(arg "PVPYTHON;XVFB" "" "" ${ARGN})
  if (arg_PVPYTHON)
    set(interp "${VOXX_PVPYTHON}" --force-offscreen-rendering)
    set(label paraview)
  else ()
    set(interp /usr/bin/python3)
    set(label python)
  endif ()
  set(cmd ${interp} "${script}")
  if (arg_XVFB)
    voxx_xvfb_prefix(xvfb)
    set(cmd ${xvfb} ${cmd})
  endif ()
  add_test(NAME ${name} COMMAND ${cmd})
  # Exit code 125 = a test that could not run here: reported as skipped, never as passed.
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${VOXX_TEST_ENV}" LABELS ${label}
    SKIP_RETURN_CODE 125 TIMEOUT 600)
  if (arg_XVFB)
    voxx_xvfb_test(${name})
  endif ()
endfunction ()

add_subdirectory(Unit)
add_subdirectory(Cxx)
add_subdirectory(Python)
add_subdirectory(ParaView)
add_subdirectory(MPI)
# Benchmarks are programs, not tests: they are built here and run by Documentation/benchmarks/*.
add_subdirectory(Benchmarks)

# Layering: no file under a Core/ folder may include a VTK header.
add_test(NAME layering.CoresAreVTKFree
  COMMAND "${CMAKE_COMMAND}" -DROOT=${CMAKE_SOURCE_DIR} -P "${CMAKE_CURRENT_SOURCE_DIR}/CheckCoreIncludes.cmake")
set_tests_properties(layering.CoresAreVTKFree PROPERTIES LABELS unit)

# install() rules and the exported package: a separate project finds and uses Voxx::IO.
add_test(NAME install.FindPackageVoxx
  COMMAND "${CMAKE_COMMAND}" -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_BINARY_DIR}/Testing/Temporary/install
    -P "${CMAKE_CURRENT_SOURCE_DIR}/Install/TestInstall.cmake")
set_tests_properties(install.FindPackageVoxx PROPERTIES LABELS install TIMEOUT 600
  ENVIRONMENT "LD_LIBRARY_PATH=$ENV{LD_LIBRARY_PATH}")
