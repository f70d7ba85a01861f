// Sound-seeking behaviour.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "argonaut/motion/seeking.hpp"

namespace argonaut::motion {

void SeekingConfig::validate() const {
  geometry.validate();
  limits.validate();
  auto pos = [](double x, const char* what) {
    if (!(std::isfinite(x) && x > 0))
      throw std::invalid_argument(std::string("motion: seeking ") + what +
                                  " must be finite and > 0, got " + std::to_string(x));
  };
  pos(cruise_m_s, "cruise speed");
  pos(stop_distance_m, "stop distance");
  pos(max_age_s, "max age");
  pos(gate_rad, "gate");
  pos(max_wheel_accel_rad_s2, "wheel acceleration");
  pos(control_period_s, "control period");
  auto nonneg = [](double x, const char* what) {
    if (!(std::isfinite(x) && x >= 0))
      throw std::invalid_argument(std::string("motion: seeking ") + what +
                                  " must be finite and >= 0, got " + std::to_string(x));
  };
  nonneg(min_spread_rad, "min spread");
  nonneg(min_baseline_m, "min baseline");
  nonneg(replan_shift_m, "re-plan shift");
  if (!(min_confidence >= 0 && min_confidence <= 1))
    throw std::invalid_argument("motion: seeking min confidence must be in [0, 1], got " +
                                std::to_string(min_confidence));
  if (contradictions_to_reset < 1)
    throw std::invalid_argument("motion: seeking contradictions_to_reset must be >= 1, got " +
                                std::to_string(contradictions_to_reset));
  if (source_level_db && !std::isfinite(*source_level_db))
    throw std::invalid_argument("motion: seeking source level must be finite");
  if (cruise_m_s / geometry.wheel_radius_m > limits.max_rad_s)
    throw std::invalid_argument("motion: seeking cruise speed " + std::to_string(cruise_m_s) +
                                " m/s exceeds the wheel limit");
}

SoundSeeking::SoundSeeking(const SeekingConfig& config)
    : c_(config),
      ctl_(config.geometry, config.limits, ControllerConfig{}, config.control_period_s) {
  c_.validate();
}

void SoundSeeking::triangulate() noexcept {
  // Weighted least squares over rays: minimise sum w (n_i . (p - o_i))^2 (+ range priors).
  double a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0;
  double cmin = 1e9, cmax = -1e9;
  const double ref = ray_count_ ? rays_[(ray_next_ + kRays - 1) % kRays].angle : 0;
  for (std::size_t i = 0; i < ray_count_; ++i) {
    const Ray& r = rays_[i];
    const double nx = -std::sin(r.angle), ny = std::cos(r.angle);
    a11 += r.weight * nx * nx, a12 += r.weight * nx * ny, a22 += r.weight * ny * ny;
    const double d = nx * r.ox + ny * r.oy;
    b1 += r.weight * nx * d, b2 += r.weight * ny * d;
    const double rel = wrap_angle_rad(r.angle - ref);
    cmin = std::min(cmin, rel), cmax = std::max(cmax, rel);
    if (r.range > 0) {  // a point prior along the ray, both directions
      const double px = r.ox + r.range * std::cos(r.angle), py = r.oy + r.range * std::sin(r.angle);
      const double w = r.weight * 0.25;
      a11 += w, a22 += w, b1 += w * px, b2 += w * py;
    }
  }
  double baseline = 0;
  for (std::size_t i = 0; i < ray_count_; ++i)
    for (std::size_t j = i + 1; j < ray_count_; ++j)
      baseline =
          std::max(baseline, std::hypot(rays_[i].ox - rays_[j].ox, rays_[i].oy - rays_[j].oy));
  const bool ranged = c_.source_level_db.has_value();
  if (!ranged && baseline < c_.min_baseline_m) return;
  const double det = a11 * a22 - a12 * a12;
  if (ray_count_ < 1 || (!ranged && cmax - cmin < c_.min_spread_rad) || !(det > 1e-12)) return;
  Point p{(a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det};
  // The pseudo-linear estimate above weights every ray's perpendicular miss equally, although a
  // bearing error moves a far ray's line more: it is biased toward the robot. Refine it by
  // Gauss-Newton on the bearing residuals themselves (maximum likelihood for Gaussian bearing
  // noise): residual e_i = wrap(atan2(p - o_i) - angle_i), gradient n_i / rho_i, where rho_i is
  // the distance of p from o_i. Range priors, when there are any, stay in metres (1/rho weight).
  for (int it = 0; it < 8; ++it) {
    double h11 = 0, h12 = 0, h22 = 0, g1 = 0, g2 = 0;
    for (std::size_t i = 0; i < ray_count_; ++i) {
      const Ray& r = rays_[i];
      const double dx = p.x_m - r.ox, dy = p.y_m - r.oy;
      const double rho2 = std::max(dx * dx + dy * dy, 1e-4);
      const double e = wrap_angle_rad(std::atan2(dy, dx) - r.angle);
      const double jx = -dy / rho2, jy = dx / rho2;  // d(bearing)/dp
      h11 += r.weight * jx * jx, h12 += r.weight * jx * jy, h22 += r.weight * jy * jy;
      g1 += r.weight * jx * e, g2 += r.weight * jy * e;
      if (r.range > 0) {  // range residual in units of the range (level ranging is relative)
        const double rho = std::sqrt(rho2);
        const double er = (rho - r.range) / r.range;
        const double kx = dx / (rho * r.range), ky = dy / (rho * r.range);
        const double w = r.weight * 0.25;
        h11 += w * kx * kx, h12 += w * kx * ky, h22 += w * ky * ky;
        g1 += w * kx * er, g2 += w * ky * er;
      }
    }
    const double dh = h11 * h22 - h12 * h12;
    if (!(dh > 0)) break;
    const double sx = -(h22 * g1 - h12 * g2) / dh, sy = -(h11 * g2 - h12 * g1) / dh;
    // damp steps longer than half the distance to the nearest ray origin
    double near = 1e300;
    for (std::size_t i = 0; i < ray_count_; ++i)
      near = std::min(near, std::hypot(p.x_m - rays_[i].ox, p.y_m - rays_[i].oy));
    const double len = std::hypot(sx, sy), lim = 0.5 * near;
    const double f = len > lim ? lim / len : 1.0;
    p.x_m += f * sx, p.y_m += f * sy;
    if (len * f < 1e-6) break;
  }
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) return;
  // must lie ahead of the latest ray
  const Ray& last = rays_[(ray_next_ + kRays - 1) % kRays];
  if ((p.x_m - last.ox) * std::cos(last.angle) + (p.y_m - last.oy) * std::sin(last.angle) <= 0)
    return;
  estimate_ = p;
}

void SoundSeeking::replan(const Pose& pose, double now_s) noexcept {
  if (!estimate_) return;
  const double dx = estimate_->x_m - pose.x_m, dy = estimate_->y_m - pose.y_m;
  const double dist = std::hypot(dx, dy);
  if (dist <= c_.stop_distance_m * 1.05) {
    phase_ = SeekPhase::arrived;
    plan_ = Trajectory{};
    return;
  }
  const double heading = std::atan2(dy, dx);
  const Pose goal{estimate_->x_m - c_.stop_distance_m * std::cos(heading),
                  estimate_->y_m - c_.stop_distance_m * std::sin(heading), heading};
  try {
    SolverOptions opt;
    opt.limits.max_rad_s = 0.8 * c_.limits.max_rad_s;
    opt.extra_turns = 0;
    // keep the current motion: start from the last command (continuous wheel speeds)
    WheelSpeeds w0 = last_cmd_;
    limit_preserving_curvature(w0, opt.limits.max_rad_s);
    // One leg to the stand-off pose, ending at rest: a spiral pair, or (when none fits, e.g.
    // the source is beside or behind) a chain through poses on the shortest forward route.
    const Waypoint wp[] = {{goal, {0, 0}}};
    opt.max_time_s = 60;
    const PathPlan plan = plan_through_states(c_.geometry, pose, w0, wp, opt);
    if (!plan.ok()) {
      ++counters_.plan_failures;
      phase_ = SeekPhase::bearing_only;
      return;
    }
    plan_ = plan.trajectory;
    plan_t0_s_ = now_s;
    planned_for_ = estimate_;
    ctl_.reset();
    ++counters_.replans;
    phase_ = SeekPhase::homing;
  } catch (...) {
    ++counters_.plan_failures;
  }
}

WheelCommand SoundSeeking::update(const direction::BearingEvent& ev, const Pose& odo_at_event,
                                  double now_s) noexcept {
  const double t_ev = ev.time_s();
  const bool finite_pose = std::isfinite(odo_at_event.x_m) && std::isfinite(odo_at_event.y_m) &&
                           std::isfinite(odo_at_event.theta_rad);
  if (!std::isfinite(ev.azimuth_robot_rad) || !std::isfinite(ev.confidence) ||
      !std::isfinite(t_ev) || !finite_pose || (c_.source_level_db && !std::isfinite(ev.level_db))) {
    ++counters_.invalid;
  } else if (!(ev.confidence >= c_.min_confidence)) {
    ++counters_.low_confidence;
  } else if (!(now_s - t_ev <= c_.max_age_s)) {
    ++counters_.stale;
  } else {
    const double world = wrap_angle_rad(odo_at_event.theta_rad + ev.azimuth_robot_rad);
    bool consistent = true;
    if (estimate_) {
      const double expect =
          std::atan2(estimate_->y_m - odo_at_event.y_m, estimate_->x_m - odo_at_event.x_m);
      consistent = std::abs(wrap_angle_rad(world - expect)) <= c_.gate_rad;
    } else if (have_bearing_ && ray_count_ > 0) {
      const Ray& last = rays_[(ray_next_ + kRays - 1) % kRays];
      consistent = std::abs(wrap_angle_rad(world - last.angle)) <= 2 * c_.gate_rad;
    }
    if (!consistent && ++contradictions_ < c_.contradictions_to_reset) {
      ++counters_.contradictory;
    } else {
      if (!consistent) {  // several in a row: the source moved, start over
        ++counters_.resets;
        ray_count_ = ray_next_ = 0;
        estimate_.reset();
      }
      contradictions_ = 0;
      double range = -1;
      if (c_.source_level_db) range = std::pow(10.0, (*c_.source_level_db - ev.level_db) / 20.0);
      rays_[ray_next_] = {odo_at_event.x_m, odo_at_event.y_m, world,
                          std::max(0.05, static_cast<double>(ev.confidence)), range};
      ray_next_ = (ray_next_ + 1) % kRays;
      ray_count_ = std::min(ray_count_ + 1, kRays);
      last_bearing_world_ = world;
      have_bearing_ = true;
      ++counters_.accepted;
      triangulate();
      if (phase_ == SeekPhase::waiting) phase_ = SeekPhase::bearing_only;
      if (estimate_ && phase_ != SeekPhase::arrived &&
          (!planned_for_ || std::hypot(estimate_->x_m - planned_for_->x_m,
                                       estimate_->y_m - planned_for_->y_m) > c_.replan_shift_m))
        replan(last_pose_, now_s);
    }
  }
  return step(last_pose_, now_s);
}

WheelCommand SoundSeeking::slew(WheelSpeeds w, double now_s) noexcept {
  const double dt = have_cmd_t_ ? std::max(0.0, now_s - last_cmd_t_s_) : c_.control_period_s;
  const double m = c_.max_wheel_accel_rad_s2 * std::max(dt, 1e-3);
  w.left_rad_s = std::clamp(w.left_rad_s, last_cmd_.left_rad_s - m, last_cmd_.left_rad_s + m);
  w.right_rad_s = std::clamp(w.right_rad_s, last_cmd_.right_rad_s - m, last_cmd_.right_rad_s + m);
  WheelCommand cmd;
  cmd.limited = limit_preserving_curvature(w, c_.limits.max_rad_s);
  cmd.wheels = w;
  last_cmd_ = w;
  last_cmd_t_s_ = now_s;
  have_cmd_t_ = true;
  return cmd;
}

WheelCommand SoundSeeking::step(const Pose& pose, double now_s) noexcept {
  const bool finite_pose =
      std::isfinite(pose.x_m) && std::isfinite(pose.y_m) && std::isfinite(pose.theta_rad);
  if (!finite_pose || !std::isfinite(now_s)) {
    // Refuse: stop now (no slew from a state we cannot trust) and say why.
    ++counters_.invalid;
    last_cmd_ = {};
    WheelCommand c;
    c.stop = true;
    c.status = finite_pose ? CommandStatus::invalid_time : CommandStatus::invalid_pose;
    return c;
  }
  last_pose_ = pose;
  switch (phase_) {
    case SeekPhase::waiting:
      return slew({0, 0}, now_s);
    case SeekPhase::arrived: {
      WheelCommand c = slew({0, 0}, now_s);
      c.stop = c.wheels.left_rad_s == 0 && c.wheels.right_rad_s == 0;
      if (c.stop) c.status = CommandStatus::finished;
      return c;
    }
    case SeekPhase::bearing_only: {
      if (estimate_ && std::hypot(estimate_->x_m - pose.x_m, estimate_->y_m - pose.y_m) <=
                           c_.stop_distance_m * 1.05) {
        phase_ = SeekPhase::arrived;  // close enough already (e.g. after a failed plan)
        return step(pose, now_s);
      }
      if (estimate_ && !planned_for_) replan(pose, now_s);
      // Turn toward the last world bearing at reduced speed: the motion itself builds the
      // baseline that triangulation needs.
      // Driving straight at the source gives no baseline: aim 0.4 rad beside the bearing until
      // the rays have spread enough to triangulate.
      const double offset = estimate_ ? 0.0 : 0.4;
      const double err = wrap_angle_rad(last_bearing_world_ + offset - pose.theta_rad);
      const double omega = std::clamp(2.0 * err, -1.5, 1.5);
      const double v = std::abs(err) < 0.5 ? 0.5 * c_.cruise_m_s : 0.1 * c_.cruise_m_s;
      return slew(inverse_kinematics(c_.geometry, {v, omega}), now_s);
    }
    case SeekPhase::homing: {
      const double t = now_s - plan_t0_s_;
      if (t >= plan_.duration_s()) {
        // The plan is done; stop only if the current estimate agrees, otherwise plan again.
        const double dist =
            estimate_ ? std::hypot(estimate_->x_m - pose.x_m, estimate_->y_m - pose.y_m) : 0.0;
        planned_for_.reset();
        if (dist <= c_.stop_distance_m + 0.05) {
          phase_ = SeekPhase::arrived;
        } else {
          replan(pose, now_s);
          if (phase_ == SeekPhase::homing && plan_t0_s_ == now_s) return step(pose, now_s);
        }
        if (phase_ != SeekPhase::homing) return step(pose, now_s);
        return slew({0, 0}, now_s);
      }
      const WheelCommand c = ctl_.step(plan_, t, pose);
      return slew(c.wheels, now_s);
    }
  }
  return slew({0, 0}, now_s);
}

}  // namespace argonaut::motion
