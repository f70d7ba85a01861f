argonaut_test(direction_estimator_test SOURCES estimator_test.cpp LIBS argonaut::direction)
argonaut_test(direction_misc_test SOURCES misc_test.cpp LIBS argonaut::direction)
# Allocation counting with the malloc replacement (label alloc; not in the ASan build).
argonaut_alloc_test(direction_alloc_test SOURCES alloc_test.cpp LIBS argonaut::direction)
# Room simulations need audio's implementation (ShoeboxRoom).
if(TARGET argonaut_audio AND NOT ARGONAUT_DIRECTION_NO_ROOM_TESTS)
  get_target_property(_audio_type argonaut_audio TYPE)
  if(NOT _audio_type STREQUAL "INTERFACE_LIBRARY")
    argonaut_test(direction_room_test SOURCES room_test.cpp LIBS argonaut::direction)
  endif()
endif()
# End to end through the CLI: `argonaut listen --array` on a simulated room recording of a
# phoneme message (integration: it runs the program, and not under ASan).
if(ARGONAUT_BUILD_INTEGRATION_TESTS AND TARGET argonaut AND TARGET argonaut::phonemes AND TARGET argonaut_audio)
  find_package(nlohmann_json CONFIG REQUIRED)
  argonaut_test(direction_listen_test SOURCES listen_test.cpp
                LIBS argonaut::direction argonaut::phonemes nlohmann_json::nlohmann_json
                LABELS integration)
  target_compile_definitions(direction_listen_test PRIVATE ARGONAUT_EXE="$<TARGET_FILE:argonaut>")
  add_dependencies(direction_listen_test argonaut)
endif()
# Every estimator at apertures from 1 cm to 100 m: refused or located, never out of bounds (a
# unit test, so it runs in the ASan build too).
argonaut_test(direction_aperture_test SOURCES aperture_test.cpp LIBS argonaut::direction)
