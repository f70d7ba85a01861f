argonaut_test(audio_test
  SOURCES file_test.cpp resample_test.cpp levels_test.cpp room_test.cpp simulate_test.cpp
          interferers_test.cpp ring_test.cpp writer_test.cpp
  LIBS argonaut::audio)
argonaut_test(audio_live_test SOURCES live_test.cpp LIBS argonaut::audio)
# Ring overruns keep the sample clock: the dropped frames come back as silence in place, and the
# blocks after them are stamped at their capture time (the loopback's runner and daemon below;
# an integration test, so left out where integration tests are not built).
if(NOT DEFINED ARGONAUT_BUILD_INTEGRATION_TESTS OR ARGONAUT_BUILD_INTEGRATION_TESTS)
  add_executable(audio_live_overrun live_overrun.cpp)
  target_link_libraries(audio_live_overrun PRIVATE argonaut::audio Threads::Threads)
  argonaut_warnings(audio_live_overrun)
  add_test(NAME audio_live_overrun
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_loopback.sh $<TARGET_FILE:audio_live_overrun>)
  set_tests_properties(audio_live_overrun PROPERTIES LABELS "integration" SKIP_RETURN_CODE 77
                       TIMEOUT 120 RUN_SERIAL TRUE)
endif()
# Allocation counting with the malloc replacement (label alloc; not in the ASan build).
argonaut_alloc_test(audio_alloc_test SOURCES nomalloc_test.cpp LIBS argonaut::audio)

if(ARGONAUT_BUILD_INTEGRATION_TESTS)
# Live loopback through a private PulseAudio null sink (integration; skipped with 77 when the
# machine cannot run PulseAudio).
add_executable(audio_live_loopback live_loopback.cpp)
target_link_libraries(audio_live_loopback PRIVATE argonaut::audio Threads::Threads)
argonaut_warnings(audio_live_loopback)
add_test(NAME audio_live_loopback
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/live_loopback.sh $<TARGET_FILE:audio_live_loopback>)
set_tests_properties(audio_live_loopback PROPERTIES LABELS "integration" SKIP_RETURN_CODE 77
                     TIMEOUT 120)
endif()
