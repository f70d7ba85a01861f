// What a robot tells its fleet and what the fleet asks of it, as typed values inside the fleet
// plugin. Outside it (across fleet_abi.h, in recorded logs, on the runtime's --json output) they
// are JSON objects: one line of `argonaut robot --json` is one event. docs/FLEET.md lists the
// fields; units are in the names; times are seconds on the robot's clock since its start.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

namespace argonaut::fleet {

/// A phoneme frame the robot heard ({"event":"heard", ...}).
struct HeardMessage {
  double t_s = 0;
  int from = 0, to = 0;
  std::string text;
  bool ok = false;      ///< the frame's checks passed
  bool for_us = false;  ///< addressed to this robot (or broadcast)
  double snr_db = 0;
  double start_s = 0, end_s = 0;  ///< on the audio's sample clock
};

/// The bearing of a sound source in the robot's frame, counter-clockwise from its heading
/// ({"event":"bearing", ...}).
struct Bearing {
  double t_s = 0;
  double azimuth_deg = 0;
  double confidence = 0;  ///< 0..1
  int track = 0;          ///< the tracker's identity
};

/// The robot's pose in its odometry frame and its body velocity ({"event":"odom", ...}).
struct Odometry {
  double t_s = 0;
  double x_m = 0, y_m = 0, yaw_rad = 0;
  double v_m_s = 0, omega_rad_s = 0;
};

struct PathPose {
  double x_m = 0, y_m = 0, yaw_rad = 0;
};

/// The path the robot plans to drive, in the odometry frame ({"event":"path","poses":[[x,y,yaw],
/// ...]}).
struct Path {
  double t_s = 0;
  std::vector<PathPose> poses;
};

/// The motion node's state ({"event":"status", ...}: phase, reason, stopped; estop engaged).
struct Status {
  double t_s = 0;
  std::string phase, reason;
  bool stopped = true;
  bool estop = false;
};

/// The microphones' level over the last block ({"event":"level", ...}).
struct AudioLevel {
  double t_s = 0;
  double rms_dbfs = -120;
  double peak_dbfs = -120;
};

/// The wheel command the robot's own motion gives ({"event":"twist", ...}): what the DDS
/// bridge's cmd_vel "publish" mode sends to a ROS 2 base.
struct WheelTwist {
  double t_s = 0;
  double v_m_s = 0, omega_rad_s = 0;
};

using Event = std::variant<HeardMessage, Bearing, Odometry, Path, Status, AudioLevel, WheelTwist>;

/// Wheel command as a body twist (ROS 2's geometry_msgs/Twist: linear.x, angular.z).
struct Twist {
  double v_m_s = 0, omega_rad_s = 0;
};
/// Drive to a pose in the odometry frame.
struct Goal {
  double x_m = 0, y_m = 0, yaw_rad = 0;
};
struct EStop {
  bool engage = true;  ///< false: reset
};
/// Say a text with the robot's speaker to a phoneme address (0: everyone).
struct Say {
  int to = 0;
  std::string text;
};

using Command = std::variant<Twist, Goal, EStop, Say>;

/// The event a log line holds, or nullopt when the line is none of the kinds above (links,
/// peers, summaries...) or lacks a field.
[[nodiscard]] std::optional<Event> event_from_json(const nlohmann::json& line);
[[nodiscard]] nlohmann::json event_to_json(const Event& e);
/// "via" names the bridge it came from ("dds", "mqtt", "foxglove").
[[nodiscard]] nlohmann::json command_to_json(const Command& c, const std::string& via);
/// nullopt for anything but a command_to_json object (with or without "via").
[[nodiscard]] std::optional<Command> command_from_json(const nlohmann::json& j);

/// The kind's name as in the JSON: "heard", "bearing", "odom", "path", "status", "level",
/// "twist".
[[nodiscard]] const char* event_kind(const Event& e) noexcept;

}  // namespace argonaut::fleet
