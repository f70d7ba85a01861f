#include "mqtt_config.hpp"

namespace argonaut::fleet {

MqttConfig parse_mqtt_config(tools::StrictObject& o) {
  MqttConfig c;
  if (o.has("host")) c.host = o.string("host", true, 255);
  c.port = static_cast<std::uint16_t>(o.integer("port", c.port, 1, 65535));
  c.client_id = o.string("client_id", false, 128);
  c.username = o.string("username", false, 256);
  c.password = o.string("password", false, 256);
  if (!c.password.empty() && c.username.empty())
    o.fail_at(o.path() + ".password", "needs a username (MQTT sends no password alone)");
  c.keepalive_s = static_cast<int>(o.integer("keepalive_s", c.keepalive_s, 5, 3600));
  if (o.has("topic_prefix")) {
    c.topic_prefix = o.string("topic_prefix", true, 128);
    const std::string& p = c.topic_prefix;
    if (p.find_first_of("+#") != std::string::npos || p.front() == '/' || p.back() == '/')
      o.fail_at(o.path() + ".topic_prefix",
                "must not hold '+' or '#' nor start or end with '/' (got \"" + p + "\")");
  }
  // libmosquitto's message ids are 16 bits: more unacknowledged messages would share ids.
  c.max_queued = static_cast<int>(o.integer("max_queued", c.max_queued, 16, 60000));
  c.resend_window_s = o.number("resend_window_s", c.resend_window_s, 0, 600);
  c.max_inflight = static_cast<int>(o.integer("max_inflight", c.max_inflight, 1, 65535));
  c.reconnect_min_s = o.number("reconnect_min_s", c.reconnect_min_s, 0.01, 60);
  c.reconnect_max_s = o.number("reconnect_max_s", c.reconnect_max_s, 0.01, 600);
  if (c.reconnect_max_s < c.reconnect_min_s)
    o.fail_at(o.path() + ".reconnect_max_s", "must be at least reconnect_min_s");
  c.cafile = o.string("cafile", false);
  c.capath = o.string("capath", false);
  c.certfile = o.string("certfile", false);
  c.keyfile = o.string("keyfile", false);
  if (c.certfile.empty() != c.keyfile.empty())
    o.fail_at(o.path() + (c.certfile.empty() ? ".certfile" : ".keyfile"),
              "is required with " + std::string(c.certfile.empty() ? "keyfile" : "certfile"));
  if (!c.certfile.empty() && c.cafile.empty() && c.capath.empty())
    o.fail_at(o.path() + ".cafile", "is required with certfile (TLS needs the broker's CA)");
  return c;
}

}  // namespace argonaut::fleet
