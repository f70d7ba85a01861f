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
