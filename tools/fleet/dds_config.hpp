// robot.json "fleet": {"dds": {...}}: the DDS bridge (Cyclone DDS, ROS 2's wire conventions).
// docs/FLEET.md documents each key.
#pragma once

#include <string>

#include "json_strict.hpp"

namespace argonaut::fleet {

enum class CmdVelMode { off, publish, subscribe };

struct DdsConfig {
  int domain_id = 0;              ///< the DDS domain (ROS_DOMAIN_ID), 0..232
  std::string topic_namespace;    ///< ROS 2 namespace of the topics ("" or "/robot1")
  CmdVelMode cmd_vel = CmdVelMode::off;  ///< argonaut drives a ROS 2 base, or teleop drives it
  std::string cyclone_config;     ///< CYCLONEDDS_URI text or file:// path ("": Cyclone's default)
};

/// Reads the "dds" object; every error names its key ("robot.json: fleet.dds.domain_id: ...").
[[nodiscard]] DdsConfig parse_dds_config(tools::StrictObject& o);

}  // namespace argonaut::fleet
