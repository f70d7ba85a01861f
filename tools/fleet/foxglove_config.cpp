#include "foxglove_config.hpp"

#include <arpa/inet.h>

namespace argonaut::fleet {

FoxgloveConfig parse_foxglove_config(tools::StrictObject& o) {
  FoxgloveConfig c;
  if (o.has("bind")) {
    c.bind = o.string("bind", true, 255);
    // Checked here rather than when the server starts, so that a typo is a config error (exit 2)
    // naming the key; host names are refused because the bind address decides who can connect.
    unsigned char addr[16];
    if (inet_pton(AF_INET, c.bind.c_str(), addr) != 1 &&
        inet_pton(AF_INET6, c.bind.c_str(), addr) != 1)
      o.fail_at(o.at("bind"),
                "must be an IPv4 or IPv6 address such as 127.0.0.1 (got \"" + c.bind + "\")");
  }
  c.port = static_cast<std::uint16_t>(o.integer("port", c.port, 0, 65535));
  c.max_clients = static_cast<int>(o.integer("max_clients", c.max_clients, 1, 64));
  c.client_queue_messages =
      static_cast<int>(o.integer("client_queue_messages", c.client_queue_messages, 8, 65536));
  c.client_publish = o.boolean("client_publish", c.client_publish);
  return c;
}

}  // namespace argonaut::fleet
