# The fleet bridges (issue 11, docs/FLEET.md): events and config without an engine here; each
# bridge's tests against its real peer (Cyclone DDS processes, a mosquitto broker, a Foxglove
# client under node) in the sections below.
if(TARGET argonaut_fleet_common)
  argonaut_test(fleet_events_test
    SOURCES fleet_events_test.cpp
    LIBS argonaut_fleet_common)
endif()

# --- DDS (helper dds) ---
if(TARGET argonaut_dds_types)
  # Golden CDR bytes of Twist, Odometry and argonaut_msgs/Bearing, and the sample conversions.
  argonaut_test(fleet_dds_cdr_test SOURCES fleet_dds_cdr_test.cpp LIBS argonaut_dds_types)
  # Processes on a loopback-only domain: two `argonaut fleet` bridges and a Cyclone peer on the
  # same IDL (fields, commands, own samples ignored, cmd_vel modes, sockets on 127.0.0.1 only,
  # a malformed cyclone_config).
  if(TARGET argonaut)
    # Bad DDS configs from the CLI, also under ASan: a config Cyclone refuses is exit 1 naming
    # fleet.dds.cyclone_config (no domain starts, no socket opens); an unknown key is exit 2.
    add_test(NAME fleet_dds_bad_config COMMAND sh -c
      "$<TARGET_FILE:argonaut> fleet -c ${CMAKE_CURRENT_SOURCE_DIR}/dds_bad_cyclone_config.json \
         --seconds 1 2>&1 >/dev/null | grep -q 'fleet.dds.cyclone_config: Cyclone DDS refused'; a=$?; \
       $<TARGET_FILE:argonaut> fleet -c ${CMAKE_CURRENT_SOURCE_DIR}/dds_bad_cyclone_config.json \
         --seconds 1 >/dev/null 2>&1; b=$?; \
       $<TARGET_FILE:argonaut> fleet -c ${CMAKE_CURRENT_SOURCE_DIR}/dds_bad_key.json \
         --seconds 1 2>&1 >/dev/null | grep -q 'fleet.dds.qos: unknown key'; c=$?; \
       $<TARGET_FILE:argonaut> fleet -c ${CMAKE_CURRENT_SOURCE_DIR}/dds_bad_key.json \
         --seconds 1 >/dev/null 2>&1; d=$?; \
       echo $a $b $c $d; test $a -eq 0 && test $b -eq 1 && test $c -eq 0 && test $d -eq 2")
    set_tests_properties(fleet_dds_bad_config PROPERTIES LABELS cli TIMEOUT 60)
  endif()
  if(ARGONAUT_BUILD_INTEGRATION_TESTS AND TARGET argonaut)
    add_executable(fleet_dds_peer fleet_dds_peer.cpp)
    target_link_libraries(fleet_dds_peer PRIVATE argonaut_dds_types)
    argonaut_warnings(fleet_dds_peer)
    # Cyclone binds its unicast receive sockets to the wildcard address: loopback_bind.c (an
    # LD_PRELOAD) keeps the test's sockets on 127.0.0.1, which the test asserts.
    add_library(fleet_loopback_bind MODULE loopback_bind.c)
    target_link_libraries(fleet_loopback_bind PRIVATE ${CMAKE_DL_LIBS})
    add_test(NAME fleet_dds_processes
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_dds_test.sh $<TARGET_FILE:argonaut>
                     $<TARGET_FILE:fleet_dds_peer> ${CMAKE_CURRENT_BINARY_DIR}/dds-out
                     $<TARGET_FILE:fleet_loopback_bind>)
    set_tests_properties(fleet_dds_processes PROPERTIES LABELS integration TIMEOUT 120)
  endif()
endif()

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
