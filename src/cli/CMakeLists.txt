# The isocast command-line program, built on the public C API only
# (include/isocast.h + the isocast shared library), plus zlib and libpng.
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)

# File readers and writers, reusable by the tests and fuzzers:
#   volume_file.h  raw / .raw.gz volume readers with exact size checks
#   image_io.h     PNG write/read (RGBA8), PFM write/read
#   atomic_file.h  temp-file-and-rename output
#   input_file.h   opening a file to read, with one-line errors
# They do not depend on the isocast library.
add_library(isocast_cli_io STATIC
  atomic_file.cpp
  image_io.cpp
  volume_file.cpp)
target_include_directories(isocast_cli_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(isocast_cli_io PUBLIC ZLIB::ZLIB PNG::PNG)
set_target_properties(isocast_cli_io PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The program; the target is isocast_cli because `isocast` is the library.
add_executable(isocast_cli
  main.cpp
  args.cpp
  bench_cmd.cpp
  bench_table1.cpp
  cli_common.cpp
  json.cpp
  orbit.cpp
  render_cmd.cpp
  scene_flags.cpp
  study_charts.cpp
  study_cmd.cpp
  study_scaling.cpp
  study_volumes.cpp
  table.cpp)
set_target_properties(isocast_cli PROPERTIES OUTPUT_NAME isocast)
target_link_libraries(isocast_cli PRIVATE isocast isocast_cli_io)
