// Kinematics of the differential drive: constraints (1) with the conventions of ERRATA.md.
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "argonaut/motion/types.hpp"

namespace argonaut::motion {

namespace {
std::string num(double x) {
  return std::to_string(x);
}
double sinc(double x) noexcept {
  if (std::abs(x) < 1e-4) return 1 - x * x / 6 * (1 - x * x / 20);
  return std::sin(x) / x;
}
}  // namespace

const char* to_string(CommandStatus s) noexcept {
  switch (s) {
    case CommandStatus::ok:
      return "ok";
    case CommandStatus::finished:
      return "finished";
    case CommandStatus::invalid_pose:
      return "the measured pose is not finite";
    case CommandStatus::invalid_time:
      return "the time is not finite";
    case CommandStatus::invalid_reference:
      return "the reference state is not finite";
  }
  return "unknown";
}

void DriveGeometry::validate() const {
  if (!(std::isfinite(wheel_radius_m) && wheel_radius_m > 0))
    throw std::invalid_argument("motion: wheel radius r must be finite and > 0, got " +
                                num(wheel_radius_m));
  if (!(std::isfinite(half_track_m) && half_track_m > 0))
    throw std::invalid_argument("motion: half-track a must be finite and > 0, got " +
                                num(half_track_m));
}

void WheelLimits::validate() const {
  if (!(std::isfinite(max_rad_s) && max_rad_s > 0))
    throw std::invalid_argument("motion: wheel-speed limit must be finite and > 0, got " +
                                num(max_rad_s));
}

void validate_pose(const Pose& p, const char* what) {
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.theta_rad))
    throw std::invalid_argument(std::string("motion: ") + what + " pose must be finite, got (" +
                                num(p.x_m) + ", " + num(p.y_m) + ", " + num(p.theta_rad) + ")");
}

double curvature_1_m(const DriveGeometry& g, const WheelSpeeds& w) noexcept {
  const BodyVelocity b = forward_kinematics(g, w);
  if (b.v_m_s == 0) {
    if (b.omega_rad_s == 0) return 0;
    return b.omega_rad_s > 0 ? std::numeric_limits<double>::infinity()
                             : -std::numeric_limits<double>::infinity();
  }
  return b.omega_rad_s / b.v_m_s;
}

double wrap_angle_rad(double angle_rad) noexcept {
  constexpr double kTwoPi = 2 * std::numbers::pi;
  double r = std::remainder(angle_rad, kTwoPi);  // [-pi, pi]
  if (r <= -std::numbers::pi) r += kTwoPi;
  return r;
}

Pose integrate_constant(const DriveGeometry& g, const Pose& start, const WheelSpeeds& w,
                        double dt_s) noexcept {
  // (1) with constant v, omega: chord of length v dt sinc(omega dt / 2) at the mid heading.
  const BodyVelocity b = forward_kinematics(g, w);
  const double dth = b.omega_rad_s * dt_s;
  const double chord = b.v_m_s * dt_s * sinc(dth / 2);
  const double mid = start.theta_rad + dth / 2;
  return {start.x_m + chord * std::cos(mid), start.y_m + chord * std::sin(mid),
          start.theta_rad + dth};
}

bool limit_preserving_curvature(WheelSpeeds& w, double max_rad_s) noexcept {
  const double m = std::max(std::abs(w.left_rad_s), std::abs(w.right_rad_s));
  if (!(m > max_rad_s)) return false;
  const double s = max_rad_s / m;  // same factor on both wheels: w1/w2 and k = omega/v kept
  w.left_rad_s *= s;
  w.right_rad_s *= s;
  return true;
}

Odometry::Odometry(const DriveGeometry& geometry, const Pose& start, double phi_left_rad,
                   double phi_right_rad)
    : g_(geometry), pose_(start), phi_left_rad_(phi_left_rad), phi_right_rad_(phi_right_rad) {
  g_.validate();
  validate_pose(start, "odometry start");
  if (!std::isfinite(phi_left_rad) || !std::isfinite(phi_right_rad))
    throw std::invalid_argument("motion: odometry start wheel angles must be finite, got " +
                                num(phi_left_rad) + ", " + num(phi_right_rad));
}

void Odometry::update(double phi_left_rad, double phi_right_rad) noexcept {
  if (!std::isfinite(phi_left_rad) || !std::isfinite(phi_right_rad)) {
    ++rejected_;
    return;
  }
  // Wheel angle increments over the interval act as constant speeds over a unit time.
  const WheelSpeeds d{phi_left_rad - phi_left_rad_, phi_right_rad - phi_right_rad_};
  pose_ = integrate_constant(g_, pose_, d, 1.0);
  distance_m_ += std::abs(forward_kinematics(g_, d).v_m_s);
  phi_left_rad_ = phi_left_rad;
  phi_right_rad_ = phi_right_rad;
}

}  // namespace argonaut::motion
