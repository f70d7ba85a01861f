// Differential drive: poses, wheel speeds, geometry, kinematics (1) and odometry.
// Conventions (ERRATA.md "Conventions"): wheel 1 is the LEFT wheel, wheel 2 the right one;
// r w1 = v - a omega, r w2 = v + a omega; the pose is the axle midpoint D and the heading.
#pragma once

#include <cmath>

namespace argonaut::motion {

/// Planar pose of the axle midpoint D: metres and radians (counter-clockwise from +x).
struct Pose {
  double x_m = 0;
  double y_m = 0;
  double theta_rad = 0;
};

/// Wheel angular speeds phi_i' (rad/s); wheel 1 = left, wheel 2 = right.
struct WheelSpeeds {
  double left_rad_s = 0;
  double right_rad_s = 0;
};

/// Why a command is what it is. Anything but `ok` and `finished` is a refusal: the wheels are
/// zero and `stop` is set, so a caller that only looks at `stop` stops too.
enum class CommandStatus {
  ok,
  finished,          ///< the behaviour has finished (no trajectory, or arrived)
  invalid_pose,      ///< the measured pose is not finite
  invalid_time,      ///< the time is not finite
  invalid_reference  ///< the reference (trajectory state) is not finite
};
[[nodiscard]] const char* to_string(CommandStatus s) noexcept;

/// What a controller or behaviour sends to the motor controller.
struct WheelCommand {
  WheelSpeeds wheels;
  bool stop = false;     ///< true when the behaviour has finished or refused (wheels are zero)
  bool limited = false;  ///< true when the per-wheel limit scaled the command down
  CommandStatus status = CommandStatus::ok;  ///< the reason for a stop
};

/// Body velocity: linear speed of D (m/s) and yaw rate (rad/s).
struct BodyVelocity {
  double v_m_s = 0;
  double omega_rad_s = 0;
};

/// Wheel radius r and half-track a (distance from D to each wheel), both in metres, > 0.
struct DriveGeometry {
  double wheel_radius_m = 0.05;
  double half_track_m = 0.15;
  /// @throws std::invalid_argument naming the value if r or a is not finite and positive.
  void validate() const;
};

/// Symmetric wheel-speed limit |phi_i'| <= max_rad_s.
struct WheelLimits {
  double max_rad_s = 20.0;
  /// @throws std::invalid_argument if the limit is not finite and positive.
  void validate() const;
};

/// Forward kinematics: v = r (w1 + w2) / 2, omega = r (w2 - w1) / (2a). RT-safe.
[[nodiscard]] inline BodyVelocity forward_kinematics(const DriveGeometry& g,
                                                     const WheelSpeeds& w) noexcept {
  return {g.wheel_radius_m * (w.left_rad_s + w.right_rad_s) / 2,
          g.wheel_radius_m * (w.right_rad_s - w.left_rad_s) / (2 * g.half_track_m)};
}

/// Inverse kinematics (the corrected (11), ERRATA 6): w1 = (v - a omega)/r, w2 = (v + a omega)/r.
[[nodiscard]] inline WheelSpeeds inverse_kinematics(const DriveGeometry& g,
                                                    const BodyVelocity& b) noexcept {
  return {(b.v_m_s - g.half_track_m * b.omega_rad_s) / g.wheel_radius_m,
          (b.v_m_s + g.half_track_m * b.omega_rad_s) / g.wheel_radius_m};
}

/// Curvature k = omega / v (1/m); +-inf for a turn on the spot with omega != 0, 0 at rest.
[[nodiscard]] double curvature_1_m(const DriveGeometry& g, const WheelSpeeds& w) noexcept;

/// Wraps an angle to (-pi, pi].
[[nodiscard]] double wrap_angle_rad(double angle_rad) noexcept;

/// Exact integration of (1) over dt_s with constant wheel speeds (an arc or a line). RT-safe.
[[nodiscard]] Pose integrate_constant(const DriveGeometry& g, const Pose& start,
                                      const WheelSpeeds& w, double dt_s) noexcept;

/// Scales both wheel speeds by the same factor so that max |w_i| <= limit: the commanded
/// curvature (ratio w1/w2) is kept exactly. Returns true when it had to scale. RT-safe.
bool limit_preserving_curvature(WheelSpeeds& w, double max_rad_s) noexcept;

/// Odometry from absolute wheel angles phi1 (left) and phi2 (right), radians. Between two
/// readings the wheel speeds are taken as constant, so the pose follows the exact arc of (1).
class Odometry {
 public:
  /// @throws std::invalid_argument for a bad geometry, a non-finite start pose or wheel angle.
  explicit Odometry(const DriveGeometry& geometry, const Pose& start = {}, double phi_left_rad = 0,
                    double phi_right_rad = 0);
  /// Feeds new absolute wheel angles (rad). RT-safe; non-finite readings are counted, ignored.
  void update(double phi_left_rad, double phi_right_rad) noexcept;
  [[nodiscard]] const Pose& pose() const noexcept { return pose_; }
  [[nodiscard]] double distance_m() const noexcept { return distance_m_; }
  [[nodiscard]] unsigned rejected() const noexcept { return rejected_; }

 private:
  DriveGeometry g_;
  Pose pose_;
  double phi_left_rad_ = 0, phi_right_rad_ = 0, distance_m_ = 0;
  unsigned rejected_ = 0;
};

/// Throws std::invalid_argument naming `what` if the pose is not finite.
void validate_pose(const Pose& p, const char* what);

}  // namespace argonaut::motion
