#include "fleet_config.hpp"

namespace argonaut::fleet {

std::string robot_name_problem(const std::string& robot) {
  if (robot.empty()) return "must not be empty";
  if (robot.size() > 64) return "is longer than 64 bytes";
  for (const char ch : robot) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
    if (!ok)
      return "must hold only letters, digits, '_' and '-' (it names MQTT topics and DDS "
             "namespaces)";
  }
  return {};
}

FleetConfig parse_fleet_config(const nlohmann::json& fleet, const std::string& robot,
                               const std::string& file) {
  tools::StrictObject o(fleet, "fleet", file);
  FleetConfig c;
  c.robot = robot;
  if (const std::string why = robot_name_problem(robot); !why.empty())
    o.fail_at("robot.name", why + " when a fleet bridge runs");
  c.queue_events = static_cast<int>(o.integer("queue_events", c.queue_events, 16, 1 << 20));
  c.odom_rate_hz = o.number("odom_rate_hz", c.odom_rate_hz, 0.1, 1000);
  if (o.has("dds")) {
    tools::StrictObject d = o.object("dds");
    c.dds = parse_dds_config(d);
    d.done();
  }
  if (o.has("mqtt")) {
    tools::StrictObject m = o.object("mqtt");
    c.mqtt = parse_mqtt_config(m);
    m.done();
  }
  if (o.has("foxglove")) {
    tools::StrictObject f = o.object("foxglove");
    c.foxglove = parse_foxglove_config(f);
    f.done();
  }
  o.done();
  if (!c.dds && !c.mqtt && !c.foxglove)
    o.fail("names no bridge (\"dds\", \"mqtt\" or \"foxglove\")");
  return c;
}

}  // namespace argonaut::fleet
