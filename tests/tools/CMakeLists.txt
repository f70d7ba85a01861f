# Tests of the composition root (tools/argonaut): the hearing node's wire and register map, and
# the demo end to end.
if(TARGET argonaut::phonemes)
  argonaut_test(phonemes_wire_test SOURCES phonemes_wire_test.cpp LIBS argonaut::phonemes)
endif()
if(TARGET argonaut::direction AND TARGET argonaut::sensornet AND TARGET argonaut::motion)
  argonaut_test(tools_hearing_test
    SOURCES hearing_test.cpp ${PROJECT_SOURCE_DIR}/tools/argonaut/hearing_node.cpp
    LIBS argonaut::phonemes argonaut::direction argonaut::sensornet)
  target_include_directories(tools_hearing_test PRIVATE ${PROJECT_SOURCE_DIR}/tools/argonaut)
endif()
if(TARGET argonaut)
  # The CLI on real users' inputs: streams, cut files, endless stdin, stereo (runs the binary).
  argonaut_test(listen_input_test SOURCES listen_input_test.cpp
    LIBS argonaut::audio argonaut::phonemes)
  target_compile_definitions(listen_input_test PRIVATE ARGONAUT_CLI="$<TARGET_FILE:argonaut>")
  add_dependencies(listen_input_test argonaut)
  add_test(NAME demo_end_to_end
           COMMAND $<TARGET_FILE:argonaut> demo --out-dir ${CMAKE_CURRENT_BINARY_DIR}/demo-out --quiet)
  set_tests_properties(demo_end_to_end PROPERTIES LABELS integration TIMEOUT 300)
  add_test(NAME seek_fast COMMAND $<TARGET_FILE:argonaut> seek --fast --quiet
           --csv ${CMAKE_CURRENT_BINARY_DIR}/seek.csv --svg ${CMAKE_CURRENT_BINARY_DIR}/seek.svg)
  set_tests_properties(seek_fast PROPERTIES LABELS integration TIMEOUT 120)
endif()
