#include "dds_convert.hpp"

#include <chrono>
#include <cmath>
#include <numbers>

namespace argonaut::fleet::dds {
namespace {

char* text(const std::string& s) noexcept {
  // Cyclone's generated structs hold `char*`; it only reads them when writing.
  return const_cast<char*>(s.c_str());
}

std_msgs_msg_dds__Header_ header(const std::string& frame, std::int64_t stamp_ns) noexcept {
  std_msgs_msg_dds__Header_ h{};
  h.stamp = ros_time(stamp_ns);
  h.frame_id = text(frame);
  return h;
}

bool finite(double x) noexcept {
  return std::isfinite(x);
}

}  // namespace

builtin_interfaces_msg_dds__Time_ ros_time(std::int64_t unix_ns) noexcept {
  constexpr std::int64_t kNsPerS = 1'000'000'000;
  std::int64_t s = unix_ns / kNsPerS, ns = unix_ns % kNsPerS;
  if (ns < 0) {
    ns += kNsPerS;
    --s;
  }
  builtin_interfaces_msg_dds__Time_ t{};
  t.sec = static_cast<std::int32_t>(s);
  t.nanosec = static_cast<std::uint32_t>(ns);
  return t;
}

std::int64_t ros_time_ns(const builtin_interfaces_msg_dds__Time_& t) noexcept {
  return static_cast<std::int64_t>(t.sec) * 1'000'000'000 + t.nanosec;
}

std::int64_t unix_now_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

geometry_msgs_msg_dds__Pose_ pose(double x_m, double y_m, double yaw_rad) noexcept {
  geometry_msgs_msg_dds__Pose_ p{};
  p.position.x = x_m;
  p.position.y = y_m;
  p.orientation.z = std::sin(yaw_rad / 2);
  p.orientation.w = std::cos(yaw_rad / 2);
  return p;
}

double yaw_of(const geometry_msgs_msg_dds__Quaternion_& q) noexcept {
  return std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
}

double wrap_rad(double deg) noexcept {
  double r = std::remainder(deg * std::numbers::pi / 180.0, 2 * std::numbers::pi);
  if (r <= -std::numbers::pi) r += 2 * std::numbers::pi;
  return r;
}

nav_msgs_msg_dds__Odometry_ to_odometry(const Odometry& e, const Frames& f,
                                        std::int64_t stamp_ns) noexcept {
  nav_msgs_msg_dds__Odometry_ o{};
  o.header = header(f.odom, stamp_ns);
  o.child_frame_id = text(f.base);
  o.pose.pose = pose(e.x_m, e.y_m, e.yaw_rad);
  for (int i = 0; i < 6; ++i) {
    o.pose.covariance[i * 7] = kPoseCovarianceDiagonal[i];
    o.twist.covariance[i * 7] = kTwistCovarianceDiagonal[i];
  }
  // The twist is in child_frame_id (the body frame), as nav_msgs/Odometry defines it.
  o.twist.twist = to_twist(e.v_m_s, e.omega_rad_s);
  return o;
}

nav_msgs_msg_dds__Path_ to_path(const Path& e, const Frames& f, std::int64_t stamp_ns,
                                std::vector<geometry_msgs_msg_dds__PoseStamped_>& storage) {
  storage.clear();
  storage.reserve(e.poses.size());
  for (const PathPose& p : e.poses) {
    geometry_msgs_msg_dds__PoseStamped_ s{};
    s.header = header(f.odom, stamp_ns);
    s.pose = pose(p.x_m, p.y_m, p.yaw_rad);
    storage.push_back(s);
  }
  nav_msgs_msg_dds__Path_ out{};
  out.header = header(f.odom, stamp_ns);
  out.poses._length = out.poses._maximum = static_cast<std::uint32_t>(storage.size());
  out.poses._buffer = storage.empty() ? nullptr : storage.data();
  out.poses._release = false;
  return out;
}

geometry_msgs_msg_dds__Twist_ to_twist(double v_m_s, double omega_rad_s) noexcept {
  geometry_msgs_msg_dds__Twist_ t{};
  t.linear.x = v_m_s;
  t.angular.z = omega_rad_s;
  return t;
}

argonaut_msgs_msg_dds__Bearing_ to_bearing(const Bearing& e, const Frames& f,
                                           std::int64_t stamp_ns) noexcept {
  argonaut_msgs_msg_dds__Bearing_ b{};
  b.header = header(f.base, stamp_ns);
  b.robot = text(f.robot);
  b.azimuth_rad = wrap_rad(e.azimuth_deg);
  b.confidence = e.confidence;
  b.track = e.track;
  return b;
}

argonaut_msgs_msg_dds__HeardMessage_ to_heard(const HeardMessage& e, const Frames& f,
                                              std::int64_t stamp_ns) noexcept {
  argonaut_msgs_msg_dds__HeardMessage_ m{};
  m.header = header(f.base, stamp_ns);
  m.robot = text(f.robot);
  m.from_address = e.from;
  m.to_address = e.to;
  m.text = text(e.text);
  m.ok = e.ok;
  m.for_us = e.for_us;
  m.snr_db = e.snr_db;
  m.start_s = e.start_s;
  m.end_s = e.end_s;
  return m;
}

argonaut_msgs_msg_dds__Status_ to_status(const Status& e, const Frames& f,
                                         std::int64_t stamp_ns) noexcept {
  argonaut_msgs_msg_dds__Status_ s{};
  s.header = header(f.base, stamp_ns);
  s.robot = text(f.robot);
  s.phase = text(e.phase);
  s.reason = text(e.reason);
  s.stopped = e.stopped;
  s.estop = e.estop;
  return s;
}

std::optional<Command> from_twist(const geometry_msgs_msg_dds__Twist_& s, std::string& why) {
  if (!finite(s.linear.x) || !finite(s.angular.z)) {
    why = "cmd_vel: a twist that is not finite";
    return std::nullopt;
  }
  return Twist{s.linear.x, s.angular.z};
}

std::optional<Command> from_goal(const geometry_msgs_msg_dds__PoseStamped_& s, const Frames& f,
                                 std::string& why) {
  const char* frame = s.header.frame_id ? s.header.frame_id : "";
  if (*frame != '\0' && f.odom != frame) {
    why = std::string("goal_pose: frame \"") + frame + "\" is not \"" + f.odom +
          "\" (the bridge does not transform goals)";
    return std::nullopt;
  }
  const auto& p = s.pose.position;
  const auto& q = s.pose.orientation;
  if (!finite(p.x) || !finite(p.y) || !finite(q.x) || !finite(q.y) || !finite(q.z) ||
      !finite(q.w)) {
    why = "goal_pose: a pose that is not finite";
    return std::nullopt;
  }
  return Goal{p.x, p.y, yaw_of(q)};
}

std::optional<Command> from_say(const argonaut_msgs_msg_dds__Say_& s, std::string& why) {
  const std::string t = s.text ? s.text : "";
  if (t.empty() || t.size() > kMaxSayBytes) {
    why = "say: the text must be 1.." + std::to_string(kMaxSayBytes) + " bytes";
    return std::nullopt;
  }
  if (s.to_address < 0 || s.to_address > 255) {
    why = "say: to_address must be 0..255";
    return std::nullopt;
  }
  return Say{s.to_address, t};
}

std::string topic_name(const std::string& ros_namespace, const char* name) {
  return "rt" + ros_namespace + "/" + name;
}

}  // namespace argonaut::fleet::dds
