# isocast tests: unit (internals), analytic (closed forms and the reference
# tracer, through the C API), capi (C99 header, status codes, allocation),
# golden (PNG images), extremes (numerical extremes), fuzz (corpus replay),
# cli (hostile input, valgrind). Labels: unit, analytic, capi, golden,
# extremes, fuzz, threads, cli, valgrind
# (e.g. `ctest -L golden`).
#
# Test data paths are derived from the source tree, never from the machine:
#   tests/data            shipped samples (ISC_TEST_DATA_DIR)
#   ../shared/data        large volumes beside the checkout, optional
#                         (ISC_SHARED_DATA_DIR; tests skip when absent)

find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
include(GoogleTest)

set(ISC_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")
set(ISC_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data")
set(ISC_TEST_DEFINITIONS
  "ISC_TEST_DATA_DIR=\"${ISC_TEST_DATA_DIR}\""
  "ISC_SHARED_DATA_DIR=\"${ISC_SHARED_DATA_DIR}\"")

# gtest_discover_tests runs each binary at build time to list its tests;
# give slow machines (and sanitizer builds) time to start it.
set(ISC_DISCOVERY_TIMEOUT 120)

# --- unit tests of the internals (tests/unit/test_*.cpp, one binary) -----------
file(GLOB ISC_UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
if(ISC_UNIT_TEST_SOURCES)
  add_executable(isocast_unit_tests ${ISC_UNIT_TEST_SOURCES})
  target_link_libraries(isocast_unit_tests PRIVATE isocast_core GTest::gtest_main Threads::Threads)
  if(GLM_INCLUDE_DIR)
    target_include_directories(isocast_unit_tests PRIVATE ${GLM_INCLUDE_DIR})
  endif()
  target_include_directories(isocast_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit)
  target_compile_definitions(isocast_unit_tests PRIVATE ${ISC_TEST_DEFINITIONS})
  gtest_discover_tests(isocast_unit_tests
    PROPERTIES LABELS unit
    DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})
endif()

# --- shared test code: reference tracer, analytic volumes, PNG/gzip I/O ---------
add_library(isocast_test_common STATIC
  common/reference_tracer.cpp
  common/volumes.cpp
  common/capi_util.cpp
  common/test_io.cpp)
target_include_directories(isocast_test_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_compile_definitions(isocast_test_common PUBLIC ${ISC_TEST_DEFINITIONS})
# PNG and raw/.raw.gz I/O come from the CLI's isocast_cli_io (src/cli).
target_link_libraries(isocast_test_common PUBLIC isocast isocast_cli_io)

# --- analytic: closed forms and the reference tracer, through the C API ---------
file(GLOB ISC_ANALYTIC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/analytic/*.cpp)
add_executable(isocast_analytic_tests ${ISC_ANALYTIC_SOURCES})
target_link_libraries(isocast_analytic_tests PRIVATE isocast_test_common GTest::gtest_main)
gtest_discover_tests(isocast_analytic_tests
  PROPERTIES LABELS analytic
  DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})

# --- extremes: numerical extremes, each case asserting its behaviour ----------
add_executable(isocast_extremes_tests extremes/test_extremes.cpp)
target_include_directories(isocast_extremes_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/analytic)
target_link_libraries(isocast_extremes_tests PRIVATE isocast_test_common GTest::gtest_main)
gtest_discover_tests(isocast_extremes_tests
  PROPERTIES LABELS extremes
  DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})

# --- capi ------------------------------------------------------------------------
# The public header as strict C99, and a real C program rendering through it.
add_executable(isocast_c99_header capi/c99_header.c)
set_target_properties(isocast_c99_header PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
set_source_files_properties(capi/c99_header.c PROPERTIES
  COMPILE_OPTIONS "-std=c99;-pedantic;-Werror;-Wall;-Wextra")
target_link_libraries(isocast_c99_header PRIVATE isocast m)
add_test(NAME capi.c99_header COMMAND isocast_c99_header)
set_tests_properties(capi.c99_header PROPERTIES LABELS capi)

# The C ABI from a second language (Python ctypes). Not in sanitizer builds:
# an instrumented library cannot be loaded into an uninstrumented python.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND NOT ISC_SANITIZE)
  add_test(NAME capi.python_ctypes
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/capi/test_ctypes.py
            $<TARGET_FILE:isocast>)
  set_tests_properties(capi.python_ctypes PROPERTIES LABELS capi)
endif()

# Every documented status code, bounds, versions, struct layout, and the
# renderer's memory figure (isc_renderer_memory_bytes).
add_executable(isocast_capi_tests capi/test_status_codes.cpp capi/test_brick.cpp
  capi/test_renderer_memory.cpp)
target_compile_options(isocast_capi_tests PRIVATE -pedantic)
# The version CMake gives the shared library (its file name), for the check
# that the header's ISC_VERSION_* were bumped with it.
target_compile_definitions(isocast_capi_tests PRIVATE
  "ISC_CMAKE_PROJECT_VERSION=\"${PROJECT_VERSION}\"")
target_link_libraries(isocast_capi_tests PRIVATE isocast_test_common GTest::gtest_main)
gtest_discover_tests(isocast_capi_tests
  PROPERTIES LABELS capi
  DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})

# The header's thread rules: renderers sharing one volume on different
# threads. `make tsan-test` runs the label threads under ThreadSanitizer.
add_executable(isocast_thread_rules_tests capi/test_thread_rules.cpp)
target_link_libraries(isocast_thread_rules_tests PRIVATE isocast_test_common GTest::gtest_main)
if(ISC_WITH_OSMESA)  # a host with its own OSMesa context
  target_link_libraries(isocast_thread_rules_tests PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(isocast_thread_rules_tests PRIVATE ISC_TEST_OSMESA)
endif()
gtest_discover_tests(isocast_thread_rules_tests
  PROPERTIES LABELS "capi;threads"
  DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})

# ISC_LIMIT_MAX_MEMORY: limits and ISC_ERROR_LIMIT from a render.
add_executable(isocast_limits_tests capi/test_limits.cpp)
target_link_libraries(isocast_limits_tests PRIVATE isocast_test_common GTest::gtest_main)
gtest_discover_tests(isocast_limits_tests
  PROPERTIES LABELS capi
  DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})

# OUT_OF_MEMORY and UNKNOWN: this executable replaces the global operator
# new, which interposes on the shared library's allocations.
add_executable(isocast_capi_oom_tests capi/test_oom.cpp)
target_link_libraries(isocast_capi_oom_tests PRIVATE isocast_test_common GTest::gtest_main)
gtest_discover_tests(isocast_capi_oom_tests
  PROPERTIES LABELS capi
  DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})

# Worker threads that cannot start: this executable interposes
# pthread_create, which the sanitizers interpose themselves.
if(NOT ISC_SANITIZE)
  add_executable(isocast_capi_thread_start_tests capi/test_thread_start.cpp)
  target_link_libraries(isocast_capi_thread_start_tests PRIVATE isocast_test_common
    GTest::gtest_main ${CMAKE_DL_LIBS})
  gtest_discover_tests(isocast_capi_thread_start_tests
    PROPERTIES LABELS capi
    DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})
endif()

# Zero heap allocations per frame after the first: counting operator new and
# malloc. LD_BIND_NOW keeps lazy symbol binding out of the count.
add_executable(isocast_capi_no_alloc_tests capi/test_no_alloc.cpp)
target_link_libraries(isocast_capi_no_alloc_tests PRIVATE isocast_test_common GTest::gtest_main)
gtest_discover_tests(isocast_capi_no_alloc_tests
  PROPERTIES LABELS capi ENVIRONMENT "LD_BIND_NOW=1"
  DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})

# --- cli: hostile input to the isocast program, and valgrind memcheck of it ----
add_test(NAME cli.hostile_input
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_errors.sh $<TARGET_FILE:isocast_cli>)
set_tests_properties(cli.hostile_input PROPERTIES LABELS cli)
if(ISC_SANITIZE)
  set_tests_properties(cli.hostile_input PROPERTIES ENVIRONMENT "ISC_SANITIZED=1")
endif()
# Not in sanitizer builds (valgrind and the sanitizer runtimes exclude each
# other); skipped with a message when valgrind is not installed.
find_program(ISC_VALGRIND valgrind)
if(NOT ISC_SANITIZE)
  if(ISC_VALGRIND)
    add_test(NAME cli.valgrind_memcheck
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/valgrind_cli.sh $<TARGET_FILE:isocast_cli>)
    set_tests_properties(cli.valgrind_memcheck PROPERTIES LABELS "cli;valgrind" TIMEOUT 600)
  else()
    message(STATUS "valgrind not found: cli.valgrind_memcheck is not registered (make deps installs it)")
  endif()
endif()

# --- golden images ---------------------------------------------------------------
# Compared with tests/golden/*.png (per-channel tolerance 2/255, at most 0.1%
# of the pixels may differ). ISC_GOLDEN_UPDATE=1 rewrites them instead
# (`make golden-update`). On failure the actual and diff images go to
# <build>/tests/golden_out/.
add_executable(isocast_golden_tests golden/test_golden.cpp)
target_link_libraries(isocast_golden_tests PRIVATE isocast_test_common GTest::gtest_main)
target_compile_definitions(isocast_golden_tests PRIVATE
  "ISC_GOLDEN_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/golden\""
  "ISC_GOLDEN_OUT_DIR=\"${CMAKE_CURRENT_BINARY_DIR}/golden_out\"")
gtest_discover_tests(isocast_golden_tests
  PROPERTIES LABELS golden
  DISCOVERY_TIMEOUT ${ISC_DISCOVERY_TIMEOUT})

# --- the isocast program (src/cli), run as a user runs it -----------------------
# tests/cli/test_cli.py: one ctest per check (cli.<name>); the volume and its
# isovalues can be pointed elsewhere by running the script by hand.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  foreach(check render_bad_flags render_accel_flags render_turntable render_turntable_atomic
                render_unsupported_method bench_bad_flags bench_legacy bench_table1)
    add_test(NAME cli.${check}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.py
              $<TARGET_FILE:isocast_cli> ${check})
    set_tests_properties(cli.${check} PROPERTIES LABELS cli)
  endforeach()
  # isocast study's accuracy grid on the generated scenes (tests/cli/test_study.py).
  add_test(NAME cli.study_grid
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_study.py
            $<TARGET_FILE:isocast_cli>)
  set_tests_properties(cli.study_grid PROPERTIES LABELS cli)
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/cli/v03.cmake)  # v0.3 CLI checks, tests/examples

# --- bench: memory bricking side by side (tests/bench, docs/bricking.md) ---------
# Not a test: run build/bin/brick_bench by hand (needs ../shared/data).
add_executable(brick_bench bench/brick_bench.cpp)
target_link_libraries(brick_bench PRIVATE isocast_core isocast_cli_io)
target_include_directories(brick_bench PRIVATE ${GLM_INCLUDE_DIR})
target_compile_definitions(brick_bench PRIVATE ${ISC_TEST_DEFINITIONS})

# Not a test either: isbs-full against minmax images along a turntable
# (docs/bsurf.md); run build/bin/bsurf_accuracy by hand (needs ../shared/data).
add_executable(bsurf_accuracy bench/bsurf_accuracy.cpp)
target_link_libraries(bsurf_accuracy PRIVATE isocast isocast_cli_io)
target_include_directories(bsurf_accuracy PRIVATE ${GLM_INCLUDE_DIR} ${PROJECT_SOURCE_DIR}/src/cli)
target_compile_definitions(bsurf_accuracy PRIVATE ${ISC_TEST_DEFINITIONS})
