# Included by one line of tests/CMakeLists.txt: the test_cli.py checks of the
# v0.3 render flags (several surfaces, clipping and caps, host depth, pick)
# and the C examples of tests/examples, so that this and the library's side
# of v0.3 add their tests on different lines of that file.
if(Python3_Interpreter_FOUND)
  foreach(check render_bad_scene_flags render_multi_iso render_clip render_host_depth render_pick)
    add_test(NAME cli.${check}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_LIST_DIR}/test_cli.py
              $<TARGET_FILE:isocast_cli> ${check})
    set_tests_properties(cli.${check} PROPERTIES LABELS cli)
  endforeach()
endif()
add_subdirectory(examples)
