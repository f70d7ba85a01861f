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
};

/// Reads the "foxglove" object; every error names its key.
[[nodiscard]] FoxgloveConfig parse_foxglove_config(tools::StrictObject& o);

}  // namespace argonaut::fleet
