# Fuzz targets (fuzz/README.md). Two builds use this file:
#  - every normal build with tests (ISC_BUILD_TESTS): each target linked
#    with standalone_main.cpp as fuzz_replay_<target>, and a ctest test
#    fuzz.replay.<target> that replays corpus/<target>/ (label fuzz);
#  - a clang build with ISC_BUILD_FUZZ=ON (make fuzz, make fuzz-smoke):
#    the libFuzzer binaries fuzz_<target> (-fsanitize=fuzzer).
set(ISC_FUZZ_TARGETS capi_sequence file_readers traverse_diff)

# The reference tracer and mat.h for traverse_diff (no gtest needed).
add_library(isocast_fuzz_common STATIC
  ${PROJECT_SOURCE_DIR}/tests/common/reference_tracer.cpp)
target_include_directories(isocast_fuzz_common PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/common)
# The libFuzzer binaries link the library statically (the C API over the
# core), so coverage and sanitizers need no shared runtime; the replay
# drivers use the shared library like any other program.
if(ISC_BUILD_FUZZ)
  add_library(isocast_fuzz_capi STATIC ${ISC_CAPI_SOURCES})
  target_link_libraries(isocast_fuzz_capi PUBLIC isocast_core)
  target_link_libraries(isocast_fuzz_common PUBLIC isocast_fuzz_capi isocast_cli_io)
else()
  target_link_libraries(isocast_fuzz_common PUBLIC isocast isocast_cli_io)
endif()
target_compile_definitions(isocast_fuzz_common PUBLIC FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)

foreach(t ${ISC_FUZZ_TARGETS})
  if(ISC_BUILD_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE isocast_fuzz_common)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
  if(ISC_BUILD_TESTS)
    add_executable(fuzz_replay_${t} fuzz_${t}.cpp standalone_main.cpp)
    target_link_libraries(fuzz_replay_${t} PRIVATE isocast_fuzz_common)
    add_test(NAME fuzz.replay.${t}
      COMMAND fuzz_replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    set_tests_properties(fuzz.replay.${t} PROPERTIES LABELS fuzz)
  endif()
endforeach()
