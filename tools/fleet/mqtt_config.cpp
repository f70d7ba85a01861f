#include "mqtt_config.hpp"

namespace argonaut::fleet {

MqttConfig parse_mqtt_config(tools::StrictObject& o) {
  MqttConfig c;
  if (o.has("host")) c.host = o.string("host", true, 255);
  c.port = static_cast<std::uint16_t>(o.integer("port", c.port, 1, 65535));
  c.client_id = o.string("client_id", false, 128);
  c.username = o.string("username", false, 256);
  c.password = o.string("password", false, 256);
  c.keepalive_s = static_cast<int>(o.integer("keepalive_s", c.keepalive_s, 5, 3600));
  return c;
}

}  // namespace argonaut::fleet
