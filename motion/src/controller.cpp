// Direction-tracking controller (9)-(11) and the closed-loop simulator.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "argonaut/motion/controller.hpp"

namespace argonaut::motion {

void ControllerConfig::validate() const {
  auto nonneg = [](double x, const char* what) {
    if (!(std::isfinite(x) && x >= 0))
      throw std::invalid_argument(std::string("motion: controller ") + what +
                                  " must be finite and >= 0, got " + std::to_string(x));
  };
  nonneg(k1_1_s, "k1");
  nonneg(k2_rad_s, "k2");
  nonneg(lateral_integral_1_s, "lateral integral gain");
  nonneg(along_gain_1_s, "along-track gain");
  if (!(std::isfinite(epsilon_rad) && epsilon_rad > 0))
    throw std::invalid_argument("motion: controller epsilon must be > 0, got " +
                                std::to_string(epsilon_rad));
  if (!(std::isfinite(lookahead_m) && lookahead_m > 0))
    throw std::invalid_argument("motion: controller look-ahead must be > 0, got " +
                                std::to_string(lookahead_m));
}

TrackingController::TrackingController(const DriveGeometry& g, const WheelLimits& limits,
                                       const ControllerConfig& config, double dt_s)
    : g_(g), limits_(limits), c_(config), dt_s_(dt_s) {
  g.validate();
  limits.validate();
  config.validate();
  if (!(std::isfinite(dt_s) && dt_s > 0))
    throw std::invalid_argument("motion: control period must be > 0, got " + std::to_string(dt_s));
  x0_ = 4 * c_.k2_rad_s * c_.k2_rad_s * dt_s * dt_s;
}

double TrackingController::shaped(double x) const noexcept {
  // (9): f(x) = max(k1 x, k2 sqrt(x)); sqrt replaced by its chord below x0.
  const double root =
      x >= x0_ ? c_.k2_rad_s * std::sqrt(x) : (x0_ > 0 ? c_.k2_rad_s * x / std::sqrt(x0_) : 0.0);
  return std::max(c_.k1_1_s * x, root);
}

WheelCommand TrackingController::step(const Trajectory& ref, double t_s,
                                      const Pose& measured) noexcept {
  WheelCommand cmd;
  auto refuse = [&cmd](CommandStatus why) {
    cmd.stop = true;
    cmd.status = why;
    return cmd;
  };
  if (ref.empty()) return refuse(CommandStatus::finished);
  if (!std::isfinite(t_s)) return refuse(CommandStatus::invalid_time);
  if (!std::isfinite(measured.x_m) || !std::isfinite(measured.y_m) ||
      !std::isfinite(measured.theta_rad))
    return refuse(CommandStatus::invalid_pose);
  const MotionState rs = ref.at(t_s);
  if (!std::isfinite(rs.pose.x_m) || !std::isfinite(rs.pose.y_m) ||
      !std::isfinite(rs.pose.theta_rad) || !std::isfinite(rs.v_m_s))
    return refuse(CommandStatus::invalid_reference);
  // Feed-forward: mean wheel speeds over the coming period (exact for linear wheel speeds,
  // so on a perfect plant the heading is reproduced at every sample: the "second derivative"
  // of section 4, the trajectory's own rotation, is in here).
  const BodyVelocity ff = forward_kinematics(g_, ref.mean_wheels(t_s, t_s + dt_s_));
  // Errors in the reference frame.
  const double c = std::cos(rs.pose.theta_rad), s = std::sin(rs.pose.theta_rad);
  const double ex = measured.x_m - rs.pose.x_m, ey = measured.y_m - rs.pose.y_m;
  const double e_along = c * ex + s * ey, e_lat = -s * ex + c * ey;
  const double dir = rs.v_m_s >= 0 ? 1.0 : -1.0;
  double theta_des = rs.pose.theta_rad;
  double integral = integral_m_s_;  // kept only when the command is finite
  if (c_.position_feedback) {
    // Look-ahead point: steer so that the lateral error would vanish over lookahead_m,
    // with integral action against constant biases (radius errors).
    if (t_s < ref.duration_s()) integral += e_lat * dt_s_;
    const double lat = e_lat + c_.lateral_integral_1_s * integral;
    theta_des -= dir * std::atan(lat / c_.lookahead_m);
  }
  const double da = wrap_angle_rad(measured.theta_rad - theta_des);
  const double ad = std::abs(da);
  // (9) with the feed-forward rotation rate.
  const double omega = ff.omega_rad_s - (da > 0 ? 1.0 : -1.0) * shaped(ad);
  // (10) with the absolute value (ERRATA 7): slow down on large heading errors.
  double v = ff.v_m_s;
  if (ad >= 3 * c_.epsilon_rad)
    v = 0;
  else if (ad >= c_.epsilon_rad)
    v /= 4;
  if (c_.position_feedback) v -= c_.along_gain_1_s * e_along * (ad < c_.epsilon_rad ? 1 : 0);
  // Corrected (11) (ERRATA 6): rim speeds v -+ a omega, wheel speeds divided by r.
  const WheelSpeeds w = inverse_kinematics(g_, {v, omega});
  if (!std::isfinite(w.left_rad_s) || !std::isfinite(w.right_rad_s))  // e.g. an overflowing error
    return refuse(CommandStatus::invalid_reference);
  integral_m_s_ = integral;
  cmd.wheels = w;
  cmd.limited = limit_preserving_curvature(cmd.wheels, limits_.max_rad_s);
  return cmd;
}

SimResult simulate_closed_loop(const DriveGeometry& g, const Trajectory& ref,
                               const WheelLimits& limits, const ControllerConfig& config,
                               const PlantModel& plant, double dt_s, double settle_s,
                               const Pose* start) {
  TrackingController ctl(g, limits, config, dt_s);
  if (ref.empty()) throw std::invalid_argument("motion: closed-loop simulation needs a trajectory");
  if (!(plant.slip >= 0 && plant.slip < 1))
    throw std::invalid_argument("motion: slip must be in [0, 1), got " +
                                std::to_string(plant.slip));
  auto finite_nonneg = [](double x, const char* what) {
    if (!(std::isfinite(x) && x >= 0))
      throw std::invalid_argument(std::string("motion: closed-loop ") + what +
                                  " must be finite and >= 0, got " + std::to_string(x));
  };
  finite_nonneg(settle_s, "settle time");
  finite_nonneg(plant.wheel_noise_rad_s, "wheel noise");
  finite_nonneg(plant.localiser_noise_m, "localiser noise");
  finite_nonneg(plant.localiser_noise_rad, "localiser heading noise");
  if (!(std::isfinite(plant.left_radius_error) && std::isfinite(plant.right_radius_error) &&
        plant.left_radius_error > -1 && plant.right_radius_error > -1))
    throw std::invalid_argument("motion: wheel radius errors must be finite and > -1");
  if (start) validate_pose(*start, "closed-loop start");
  // Memory is one sample per period: bound it (kMaxClosedLoopSteps samples of ~80 bytes).
  const double steps_needed = std::ceil((ref.duration_s() + settle_s) / dt_s);
  if (!(steps_needed <= static_cast<double>(kMaxClosedLoopSteps)))
    throw std::invalid_argument("motion: closed-loop run of " +
                                std::to_string(ref.duration_s() + settle_s) + " s at a period of " +
                                std::to_string(dt_s) + " s needs " + std::to_string(steps_needed) +
                                " steps, over the limit of " + std::to_string(kMaxClosedLoopSteps));
  SimResult res;
  std::mt19937 rng(plant.seed);
  std::normal_distribution<double> n01(0, 1);
  Pose truth = start ? *start : ref.at(0).pose;
  Pose odo = truth;
  const DriveGeometry actual_left{g.wheel_radius_m * (1 + plant.left_radius_error), g.half_track_m};
  const long steps = static_cast<long>(std::ceil((ref.duration_s() + settle_s) / dt_s));
  res.samples.reserve(static_cast<std::size_t>(steps) + 1);
  double sum2 = 0;
  WheelSpeeds prev{};
  bool first = true;
  for (long i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) * dt_s;
    Pose meas = truth;
    if (plant.external_localiser) {
      meas.x_m += plant.localiser_noise_m * n01(rng);
      meas.y_m += plant.localiser_noise_m * n01(rng);
      meas.theta_rad += plant.localiser_noise_rad * n01(rng);
    } else {
      meas = odo;
    }
    const MotionState rs = ref.at(t);
    const double ct = -std::sin(rs.pose.theta_rad) * (truth.x_m - rs.pose.x_m) +
                      std::cos(rs.pose.theta_rad) * (truth.y_m - rs.pose.y_m);
    if (i == steps) {
      res.samples.push_back({t, truth, rs.pose, {}, ct});
      break;
    }
    const WheelCommand cmd = ctl.step(ref, t, meas);
    res.samples.push_back({t, truth, rs.pose, cmd.wheels, ct});
    sum2 += ct * ct;
    res.max_cross_track_m = std::max(res.max_cross_track_m, std::abs(ct));
    res.max_tracking_error_m = std::max(
        res.max_tracking_error_m, std::hypot(truth.x_m - rs.pose.x_m, truth.y_m - rs.pose.y_m));
    res.max_wheel_rad_s = std::max(
        {res.max_wheel_rad_s, std::abs(cmd.wheels.left_rad_s), std::abs(cmd.wheels.right_rad_s)});
    if (!first)
      res.max_command_jump_rad_s =
          std::max({res.max_command_jump_rad_s, std::abs(cmd.wheels.left_rad_s - prev.left_rad_s),
                    std::abs(cmd.wheels.right_rad_s - prev.right_rad_s)});
    prev = cmd.wheels;
    first = false;
    // Plant: executed wheel speeds with noise, slip and per-wheel radius errors.
    WheelSpeeds w = cmd.wheels;
    w.left_rad_s += plant.wheel_noise_rad_s * n01(rng);
    w.right_rad_s += plant.wheel_noise_rad_s * n01(rng);
    // odometry sees the wheel rotation with the nominal radius
    odo = integrate_constant(g, odo, w, dt_s);
    // ground truth: rim speeds with actual radii, reduced by slip
    const double rl = actual_left.wheel_radius_m,
                 rr = g.wheel_radius_m * (1 + plant.right_radius_error);
    const double vl = rl * w.left_rad_s * (1 - plant.slip),
                 vr = rr * w.right_rad_s * (1 - plant.slip);
    const WheelSpeeds eff{vl / g.wheel_radius_m, vr / g.wheel_radius_m};
    truth = integrate_constant(g, truth, eff, dt_s);
  }
  const std::size_t n = res.samples.size();
  res.rms_cross_track_m = n > 1 ? std::sqrt(sum2 / static_cast<double>(n - 1)) : 0;
  for (std::size_t i = n - n / 4; i < n; ++i)
    res.steady_cross_track_m =
        std::max(res.steady_cross_track_m, std::abs(res.samples[i].cross_track_m));
  const Pose end = ref.at(ref.duration_s()).pose;
  res.final_position_error_m = std::hypot(truth.x_m - end.x_m, truth.y_m - end.y_m);
  res.odometry_drift_m = std::hypot(truth.x_m - odo.x_m, truth.y_m - odo.y_m);
  return res;
}

}  // namespace argonaut::motion
