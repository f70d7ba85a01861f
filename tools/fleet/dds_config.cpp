#include "dds_config.hpp"

namespace argonaut::fleet {

DdsConfig parse_dds_config(tools::StrictObject& o) {
  DdsConfig c;
  c.domain_id = static_cast<int>(o.integer("domain_id", c.domain_id, 0, 232));
  c.topic_namespace = o.string("namespace", false, 128);
  const std::string mode = o.string("cmd_vel", false, 16);
  if (mode.empty() || mode == "off")
    c.cmd_vel = CmdVelMode::off;
  else if (mode == "publish")
    c.cmd_vel = CmdVelMode::publish;
  else if (mode == "subscribe")
    c.cmd_vel = CmdVelMode::subscribe;
  else
    o.fail_at(o.at("cmd_vel"), "must be \"off\", \"publish\" or \"subscribe\"");
  c.cyclone_config = o.string("cyclone_config", false, 1 << 16);
  return c;
}

}  // namespace argonaut::fleet
