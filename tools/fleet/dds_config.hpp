// robot.json "fleet": {"dds": {...}}: the DDS bridge (Cyclone DDS, ROS 2's wire conventions).
// docs/FLEET.md documents each key.
#pragma once

#include <string>
#include <vector>

#include "json_strict.hpp"

namespace argonaut::fleet {

enum class CmdVelMode { off, publish, subscribe };

struct DdsConfig {
  int domain_id = 0;            ///< the DDS domain (ROS_DOMAIN_ID), 0..232
  std::string topic_namespace;  ///< ROS 2 namespace of the topics ("" or "/robot1"), normalised
  CmdVelMode cmd_vel = CmdVelMode::off;  ///< argonaut drives a ROS 2 base, or teleop drives it
  std::string cyclone_config;  ///< CYCLONEDDS_URI text or file:// path ("": Cyclone's default)
  /// Keep-last depth of every reader and writer (ROS 2's default profile: 10).
  int history_depth = 10;
  /// Namespaces of other robots whose bearings this bridge subscribes to (normalised like
  /// topic_namespace); their counts and latencies are in the bridge's counters.
  std::vector<std::string> peers;
  std::string odom_frame = "odom";       ///< header.frame_id of odom, path and goals
  std::string base_frame = "base_link";  ///< child_frame_id of odom, frame_id of bearings
};

/// Reads the "dds" object; every error names its key ("robot.json: fleet.dds.domain_id: ...").
[[nodiscard]] DdsConfig parse_dds_config(tools::StrictObject& o);

/// A ROS 2 namespace as the bridge uses it: "" (none) or "/a/b", where each part is letters,
/// digits and '_' and does not start with a digit. Accepts "a/b" and "/a/b/" and returns
/// "/a/b"; empty error text when valid, else why not (into `why`).
[[nodiscard]] std::string normalise_ros_namespace(const std::string& ns, std::string& why);

}  // namespace argonaut::fleet
