# tests/examples: C programs that show how a host uses isocast, each built
# and run by ctest in a check mode (docs/examples.md).

# Host OpenGL geometry and isocast composited through the host's depth
# buffer: C99 on the public header and OSMesa / GL 1.x only, so it is built
# when the library is built with OSMesa (which defines PkgConfig::OSMESA).
if(ISC_WITH_OSMESA)
  add_executable(host_depth_example host_depth_example.c)
  set_target_properties(host_depth_example PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  target_compile_options(host_depth_example PRIVATE -pedantic -Werror)
  target_link_libraries(host_depth_example PRIVATE isocast PkgConfig::OSMESA m)
  # The occlusion both ways: the quad in front hides the sphere (and the
  # ray ended at its depth), the sphere hides the quad behind it.
  add_test(NAME examples.host_depth COMMAND host_depth_example --check)
  set_tests_properties(examples.host_depth PROPERTIES LABELS examples)
else()
  message(STATUS "ISC_WITH_OSMESA is off: examples.host_depth is not built")
endif()
