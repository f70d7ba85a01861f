# The fleet bridges (issue 11, docs/FLEET.md): events and config without an engine here; each
# bridge's tests against its real peer (Cyclone DDS processes, a mosquitto broker, a Foxglove
# client under node) in the sections below.
if(TARGET argonaut_fleet_common)
  argonaut_test(fleet_events_test
    SOURCES fleet_events_test.cpp
    LIBS argonaut_fleet_common)
endif()

# --- DDS (helper dds) ---

# --- MQTT (helper mqtt) ---
# The bridge against a real mosquitto (its own, on 127.0.0.1 and a free port, persistence in a
# temporary folder): 3000 messages across a SIGKILL and restart of the broker with nothing lost,
# commands, the last will, an unreachable broker, bad keys (tests/fleet/mqtt_broker_test.py;
# tools/bench-mqtt.sh runs its restart part with 10 000). "integration": not under ASan.
if(TARGET argonaut AND TARGET argonaut_fleet AND ARGONAUT_BUILD_INTEGRATION_TESTS)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_test(NAME fleet_mqtt_broker
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_broker_test.py
            --argonaut $<TARGET_FILE:argonaut> --messages 3000)
  set_tests_properties(fleet_mqtt_broker PROPERTIES LABELS integration TIMEOUT 180)
endif()

# --- Foxglove (helper foxglove) ---
