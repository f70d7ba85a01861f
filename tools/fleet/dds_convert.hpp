// Between the fleet's events and commands and the DDS samples of ROS 2's messages (the C
// structs idlc generates from msgs/dds/*.idl). Kept apart from the bridge so that the golden-
// byte test serializes exactly the samples the bridge writes.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "argonaut_msgs.h"
#include "events.hpp"
#include "ros2_std.h"

namespace argonaut::fleet::dds {

/// builtin_interfaces/Time from nanoseconds since the Unix epoch (ROS 2's system clock).
[[nodiscard]] builtin_interfaces_msg_dds__Time_ ros_time(std::int64_t unix_ns) noexcept;
[[nodiscard]] std::int64_t ros_time_ns(const builtin_interfaces_msg_dds__Time_& t) noexcept;
/// The system clock now, in nanoseconds since the Unix epoch.
[[nodiscard]] std::int64_t unix_now_ns() noexcept;

/// Frame ids and the robot's name, which the samples below point into (they must outlive them).
struct Frames {
  std::string odom = "odom", base = "base_link", robot;
};

/// The covariance diagonals (x, y, z, roll, pitch, yaw) the bridge sends with odometry: wheel
/// odometry of a planar robot, as ROS 2's diff_drive_controller has them by default; z, roll
/// and pitch do not move (1e6: "unknown, ignore", as REP 105 users read it).
inline constexpr double kPoseCovarianceDiagonal[6] = {1e-3, 1e-3, 1e6, 1e6, 1e6, 1e-2};
inline constexpr double kTwistCovarianceDiagonal[6] = {1e-3, 1e6, 1e6, 1e6, 1e6, 1e-2};

/// A planar pose (yaw about z) as geometry_msgs/Pose.
[[nodiscard]] geometry_msgs_msg_dds__Pose_ pose(double x_m, double y_m, double yaw_rad) noexcept;
/// The yaw of a quaternion (rotation about z of a planar robot's pose).
[[nodiscard]] double yaw_of(const geometry_msgs_msg_dds__Quaternion_& q) noexcept;
/// Degrees to radians in (-pi, pi].
[[nodiscard]] double wrap_rad(double deg) noexcept;

// Strings in the samples point into `f` and the event: both must outlive the sample.
[[nodiscard]] nav_msgs_msg_dds__Odometry_ to_odometry(const Odometry& e, const Frames& f,
                                                      std::int64_t stamp_ns) noexcept;
/// `storage` holds the poses the sample's sequence points to.
[[nodiscard]] nav_msgs_msg_dds__Path_ to_path(
    const Path& e, const Frames& f, std::int64_t stamp_ns,
    std::vector<geometry_msgs_msg_dds__PoseStamped_>& storage);
[[nodiscard]] geometry_msgs_msg_dds__Twist_ to_twist(double v_m_s, double omega_rad_s) noexcept;
[[nodiscard]] argonaut_msgs_msg_dds__Bearing_ to_bearing(const Bearing& e, const Frames& f,
                                                         std::int64_t stamp_ns) noexcept;
[[nodiscard]] argonaut_msgs_msg_dds__HeardMessage_ to_heard(const HeardMessage& e, const Frames& f,
                                                            std::int64_t stamp_ns) noexcept;
[[nodiscard]] argonaut_msgs_msg_dds__Status_ to_status(const Status& e, const Frames& f,
                                                       std::int64_t stamp_ns) noexcept;

/// Commands from samples; nullopt (and why) when a field is not finite, a goal is in another
/// frame than f.odom (the bridge does not transform), a text is too long or an address out of
/// range.
inline constexpr std::size_t kMaxSayBytes = 1024;
[[nodiscard]] std::optional<Command> from_twist(const geometry_msgs_msg_dds__Twist_& s,
                                                std::string& why);
[[nodiscard]] std::optional<Command> from_goal(const geometry_msgs_msg_dds__PoseStamped_& s,
                                               const Frames& f, std::string& why);
[[nodiscard]] std::optional<Command> from_say(const argonaut_msgs_msg_dds__Say_& s,
                                              std::string& why);

/// ROS 2's topic name on DDS: "rt" + namespace + "/" + name ("rt/robot1/odom", "rt/cmd_vel").
[[nodiscard]] std::string topic_name(const std::string& ros_namespace, const char* name);

}  // namespace argonaut::fleet::dds
