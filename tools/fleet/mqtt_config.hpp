// robot.json "fleet": {"mqtt": {...}}: telemetry to an MQTT broker (libmosquitto).
// docs/FLEET.md ("MQTT") documents each key.
#pragma once

#include <cstdint>
#include <string>

#include "json_strict.hpp"

namespace argonaut::fleet {

struct MqttConfig {
  std::string host = "127.0.0.1";
  std::uint16_t port = 1883;
  std::string client_id;  ///< "": "argonaut-<robot>" (stable: the broker keeps its session)
  std::string username, password;
  int keepalive_s = 10;
  /// Topics are <topic_prefix>/<robot>/<kind>; no '+', '#', NUL, leading or trailing '/'.
  std::string topic_prefix = "argonaut";
  /// Messages published but not yet acknowledged by the broker (PUBACK), also while it is down:
  /// past this many, a new event is dropped and counted ("dropped"), never blocks the robot.
  int max_queued = 20000;
  /// After a lost connection, messages the broker acknowledged in this many seconds before the
  /// loss are sent again (duplicates, which QoS 1 allows): a broker that is killed loses what it
  /// acknowledged since its last save (mosquitto saves every autosave_interval s, not at each
  /// PUBACK). Set it above the broker's save interval; 0: off.
  double resend_window_s = 5;
  int max_inflight = 100;         ///< QoS 1 messages on the wire before their PUBACK
  double reconnect_min_s = 0.25;  ///< back-off after a failed connect, doubling ...
  double reconnect_max_s = 5;     ///< ... up to this
  /// TLS (off unless cafile or capath is set): the broker's CA, and a client certificate and
  /// key (both or neither) when the broker asks for one.
  std::string cafile, capath, certfile, keyfile;
};

/// Reads the "mqtt" object; every error names its key ("robot.json: fleet.mqtt.port: ...").
[[nodiscard]] MqttConfig parse_mqtt_config(tools::StrictObject& o);

}  // namespace argonaut::fleet
