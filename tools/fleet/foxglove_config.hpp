// robot.json "fleet": {"foxglove": {...}}: the Foxglove WebSocket server (a live view).
// docs/FLEET.md documents each key.
#pragma once

#include <cstdint>
#include <string>

#include "json_strict.hpp"

namespace argonaut::fleet {

struct FoxgloveConfig {
  std::string bind = "127.0.0.1";  ///< loopback unless the config says otherwise
  std::uint16_t port = 8765;       ///< 0: an ephemeral port (printed when it starts)
  int max_clients = 8;             ///< more are refused (HTTP 503) and counted
  /// Messages waiting for one client: a client that reads slower than the robot publishes loses
  /// (and counts) what does not fit, instead of stalling the server or the robot.
  int client_queue_messages = 256;
  /// Accept commands from clients (the clientPublish capability: a Foxglove teleop panel on
  /// /cmd_vel, goals, e-stop). Off by default: anyone who can reach the port could drive.
  bool client_publish = false;
};

/// Reads the "foxglove" object; every error names its key.
[[nodiscard]] FoxgloveConfig parse_foxglove_config(tools::StrictObject& o);

}  // namespace argonaut::fleet
