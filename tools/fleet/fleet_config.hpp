// robot.json's "fleet" section: which bridges run and how (docs/FLEET.md). Parsed strictly when
// robot.json is loaded (robot_config.cpp), and again by the plugin when the bridges start, by
// the same code (this small library, which needs no DDS or MQTT library).
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "dds_config.hpp"
#include "foxglove_config.hpp"
#include "mqtt_config.hpp"

namespace argonaut::fleet {

struct FleetConfig {
  std::string robot;  ///< the robot's name (robot.json "name"), in topics and client ids
  std::optional<DdsConfig> dds;
  std::optional<MqttConfig> mqtt;
  std::optional<FoxgloveConfig> foxglove;
  /// Each bridge's queue, in events: a full queue drops (and counts) rather than blocks.
  int queue_events = 4096;
  double odom_rate_hz = 20;  ///< how often the runtime publishes odometry (and path changes)
};

/// @throws tools::ConfigError naming the key ("<file>: fleet.mqtt.port: must be ...").
[[nodiscard]] FleetConfig parse_fleet_config(const nlohmann::json& fleet, const std::string& robot,
                                             const std::string& file = "robot.json");

/// The robot name is used in MQTT topics, DDS namespaces and client ids: letters, digits, '_'
/// and '-' only, 1..64 bytes (no '/', '+', '#', spaces or NUL). Empty when valid, else why not.
[[nodiscard]] std::string robot_name_problem(const std::string& robot);

}  // namespace argonaut::fleet
