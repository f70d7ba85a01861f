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

# --- Foxglove (helper foxglove) ---
if(TARGET argonaut_fleet_foxglove)
  argonaut_test(foxglove_channels_test
    SOURCES foxglove_channels_test.cpp
    LIBS argonaut_fleet_foxglove)
endif()
# The server against the real client (@foxglove/ws-protocol and ws under node, pinned by
# foxglove/package-lock.json and installed into the build tree with npm ci): protocol, payloads
# and stamps, two clients at once, garbage clients, unsubscribe, clientPublish, max_clients and a
# client that stops reading. "cli": also run under ASan (the server is in argonaut's process).
if(TARGET argonaut AND TARGET argonaut_fleet)
  add_test(NAME fleet_foxglove_client
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/foxglove/run_client_test.sh
            ${CMAKE_CURRENT_BINARY_DIR}/foxglove-node $<TARGET_FILE:argonaut>)
  set_tests_properties(fleet_foxglove_client PROPERTIES LABELS cli TIMEOUT 180
                       SKIP_RETURN_CODE 77)
endif()
