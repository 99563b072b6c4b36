# Sanitizer build of the VTK-free cores and their unit tests, plus the reader's libFuzzer target.
# A project of its own (no ParaView needed), configured by scripts/sanitize.sh with clang:
#
#   CC=clang-14 CXX=clang++-14 cmake -S Testing/Sanitizers -B build-asan -G Ninja
#   ninja -C build-asan && ctest --test-dir build-asan
#
# Every core source and test is compiled with AddressSanitizer and UndefinedBehaviorSanitizer
# (any report fails the test: -fno-sanitize-recover=all) and, with clang, with libFuzzer's
# coverage instrumentation so that voxx-fuzz-tiff explores the reader core's branches.
cmake_minimum_required(VERSION 3.20)
project(VoxxSanitized C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if (NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif ()
get_filename_component(VOXX_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

set(_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(VOXX_FUZZ OFF)
if (CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(VOXX_FUZZ ON)
  list(APPEND _san -fsanitize=fuzzer-no-link)
endif ()
add_compile_options(${_san})
add_link_options(-fsanitize=address,undefined)

find_package(TIFF REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
include(GNUInstallDirs)

# The cores, exactly as the main build compiles them (their own CMakeLists).
add_subdirectory("${VOXX_ROOT}/IO/Core" io_core)
add_subdirectory("${VOXX_ROOT}/Filters/Core" filters_core)
add_subdirectory("${VOXX_ROOT}/Rendering/Core" rendering_core)

enable_testing()
include(GoogleTest)
file(MAKE_DIRECTORY "${CMAKE_BINARY_DIR}/Testing/Temporary")
set(VOXX_TEST_ENV
  "VOXX_TEST_TMP=${CMAKE_BINARY_DIR}/Testing/Temporary"
  "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1"
  "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
function (voxx_add_gtest name)
  cmake_parse_arguments(arg "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE ${arg_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  set_property(TARGET ${name} PROPERTY
    CROSSCOMPILING_EMULATOR "${CMAKE_COMMAND}" -E env ${VOXX_TEST_ENV})
  gtest_discover_tests(${name} TEST_PREFIX "asan.${name}." PROPERTIES LABELS sanitizer
    DISCOVERY_TIMEOUT 120)
endfunction ()
# The same unit-test lists as the main build.
include("${VOXX_ROOT}/Testing/Unit/IO.cmake")
include("${VOXX_ROOT}/Testing/Unit/Filters.cmake")
include("${VOXX_ROOT}/Testing/Unit/Rendering.cmake")

# Reader fuzzing: seeds written by voxx-fuzz-seeds, regressions kept in Testing/Data/Fuzz.
add_executable(voxx-fuzz-seeds FuzzSeeds.cxx)
target_link_libraries(voxx-fuzz-seeds PRIVATE voxx_io_core)
if (VOXX_FUZZ)
  add_executable(voxx-fuzz-tiff FuzzTiffStack.cxx)
  target_link_libraries(voxx-fuzz-tiff PRIVATE voxx_io_core)
  target_link_options(voxx-fuzz-tiff PRIVATE -fsanitize=fuzzer)
  set(_seeds "${CMAKE_BINARY_DIR}/fuzz-seeds")
  add_test(NAME asan.fuzz.seeds COMMAND voxx-fuzz-seeds "${_seeds}")
  set_tests_properties(asan.fuzz.seeds PROPERTIES FIXTURES_SETUP fuzz_seeds LABELS sanitizer)
  # Every seed and every kept crash input, once each (-runs=0 with directories: run them, no
  # mutation); then a short mutation run from the seeds. Any sanitizer report, crash, leak,
  # timeout or over-limit allocation fails.
  set(_fuzz_flags -rss_limit_mb=1024 -malloc_limit_mb=512 -timeout=10)
  add_test(NAME asan.fuzz.regressions
    COMMAND voxx-fuzz-tiff ${_fuzz_flags} -runs=0 "${_seeds}" "${VOXX_ROOT}/Testing/Data/Fuzz/tiff")
  add_test(NAME asan.fuzz.smoke
    COMMAND voxx-fuzz-tiff ${_fuzz_flags} -runs=20000 -seed=1 "${_seeds}")
  set_tests_properties(asan.fuzz.regressions asan.fuzz.smoke PROPERTIES
    FIXTURES_REQUIRED fuzz_seeds LABELS sanitizer ENVIRONMENT "${VOXX_TEST_ENV}" TIMEOUT 600)

  # Map fuzzing: label volumes and merge scripts (FuzzCMap.cxx); kept inputs in
  # Testing/Data/Fuzz/cmap, then a short mutation run from an empty corpus.
  add_executable(voxx-fuzz-cmap FuzzCMap.cxx)
  target_link_libraries(voxx-fuzz-cmap PRIVATE voxx_filters_core)
  target_link_options(voxx-fuzz-cmap PRIVATE -fsanitize=fuzzer)
  add_test(NAME asan.fuzz.cmap.regressions
    COMMAND voxx-fuzz-cmap ${_fuzz_flags} -runs=0 "${VOXX_ROOT}/Testing/Data/Fuzz/cmap")
  add_test(NAME asan.fuzz.cmap.smoke COMMAND voxx-fuzz-cmap ${_fuzz_flags} -runs=8000 -seed=1
    -max_len=300)
  set_tests_properties(asan.fuzz.cmap.regressions asan.fuzz.cmap.smoke PROPERTIES
    LABELS sanitizer ENVIRONMENT "${VOXX_TEST_ENV}" TIMEOUT 600)
endif ()
