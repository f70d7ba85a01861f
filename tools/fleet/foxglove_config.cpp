#include "foxglove_config.hpp"

namespace argonaut::fleet {

FoxgloveConfig parse_foxglove_config(tools::StrictObject& o) {
  FoxgloveConfig c;
  if (o.has("bind")) c.bind = o.string("bind", true, 255);
  c.port = static_cast<std::uint16_t>(o.integer("port", c.port, 0, 65535));
  return c;
}

}  // namespace argonaut::fleet
