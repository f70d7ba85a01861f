// robot.json "fleet": {"mqtt": {...}}: telemetry to an MQTT broker (libmosquitto).
// docs/FLEET.md documents each key.
#pragma once

#include <cstdint>
#include <string>

#include "json_strict.hpp"

namespace argonaut::fleet {

struct MqttConfig {
  std::string host = "127.0.0.1";
  std::uint16_t port = 1883;
  std::string client_id;  ///< "": "argonaut-<robot>"
  std::string username, password;
  int keepalive_s = 10;
};

/// Reads the "mqtt" object; every error names its key ("robot.json: fleet.mqtt.port: ...").
[[nodiscard]] MqttConfig parse_mqtt_config(tools::StrictObject& o);

}  // namespace argonaut::fleet
