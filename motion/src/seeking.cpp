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
  pos(bearing_sigma_rad, "bearing sigma");
  pos(fix_sigma_fraction, "fix sigma fraction");
  pos(max_turn_rate_rad_s, "turn rate");
  pos(ray_memory_s, "ray memory");
  if (!(approach_offset_rad >= 0 && approach_offset_rad <= 1.2))
    throw std::invalid_argument("motion: seeking approach offset must be in [0, 1.2] rad, got " +
                                std::to_string(approach_offset_rad));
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

void SoundSeeking::triangulate(double now_s) noexcept {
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
  // A degenerate ray set (e.g. after a straight run at the source) keeps the last estimate.
  const std::optional<Point> kept = estimate_;
  const double kept_sigma = range_sigma_m_;
  struct Restore {
    SoundSeeking& s;
    std::optional<Point> e;
    double sigma;
    ~Restore() {
      if (!s.estimate_) s.estimate_ = e, s.range_sigma_m_ = sigma;
    }
  } restore{*this, kept, kept_sigma};
  estimate_.reset();
  if (!ranged && baseline < c_.min_baseline_m) return;
  const double det = a11 * a22 - a12 * a12;
  if (ray_count_ < 1 || (!ranged && cmax - cmin < c_.min_spread_rad) || !(det > 1e-12)) return;
  Point p{(a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det};
  // The pseudo-linear estimate above weights every ray's perpendicular miss equally, although a
  // bearing error moves a far ray's line more: it is biased toward the robot. Refine it by
  // Gauss-Newton on the bearing residuals themselves (maximum likelihood for Gaussian bearing
  // noise): residual e_i = wrap(atan2(p - o_i) - angle_i), gradient n_i / rho_i, where rho_i is
  // the distance of p from o_i. Range priors, when there are any, stay in metres (1/rho weight).
  // Robust: each ray's weight is scaled by a Cauchy factor of its residual (scale 2.5 sigma)
  // re-computed every iteration (a reflection's bearing then counts little).
  const double scale = 2.5 * c_.bearing_sigma_rad;
  const std::optional<Point> prior = kept;
  if (prior) p = *prior;  // start from the last solution
  double h11 = 0, h12 = 0, h22 = 0;
  for (int it = 0; it < 12; ++it) {
    double g1 = 0, g2 = 0;
    h11 = h12 = h22 = 0;
    if (prior) {
      const double px = p.x_m - prior->x_m, py = p.y_m - prior->y_m;
      h11 += 0.5 * prior_h11_, h12 += 0.5 * prior_h12_, h22 += 0.5 * prior_h22_;
      g1 += 0.5 * (prior_h11_ * px + prior_h12_ * py);
      g2 += 0.5 * (prior_h12_ * px + prior_h22_ * py);
    }
    for (std::size_t i = 0; i < ray_count_; ++i) {
      const Ray& r = rays_[i];
      const double dx = p.x_m - r.ox, dy = p.y_m - r.oy;
      const double rho2 = std::max(dx * dx + dy * dy, 1e-4);
      const double e = wrap_angle_rad(std::atan2(dy, dx) - r.angle);
      const double w = r.weight * std::exp(-std::max(0.0, now_s - r.t_s) / c_.ray_memory_s) /
                       (1 + (e / scale) * (e / scale));
      const double jx = -dy / rho2, jy = dx / rho2;  // d(bearing)/dp
      h11 += w * jx * jx, h12 += w * jx * jy, h22 += w * jy * jy;
      g1 += w * jx * e, g2 += w * jy * e;
      if (r.range > 0) {  // range residual in units of the range (level ranging is relative)
        const double rho = std::sqrt(rho2);
        const double er = (rho - r.range) / r.range;
        const double kx = dx / (rho * r.range), ky = dy / (rho * r.range);
        const double wr = r.weight * 0.25;
        h11 += wr * kx * kx, h12 += wr * kx * ky, h22 += wr * ky * ky;
        g1 += wr * kx * er, g2 += wr * ky * er;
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
  // Range uncertainty along the latest ray: sigma^2 u' H^-1 u (weights ~1 per good ray).
  const double dh = h11 * h22 - h12 * h12;
  const double dx = p.x_m - last.ox, dy = p.y_m - last.oy, rho = std::hypot(dx, dy);
  if (!(dh > 0) || !(rho > 1e-6)) return;
  const double ux = dx / rho, uy = dy / rho;
  const double var = (h22 * ux * ux - 2 * h12 * ux * uy + h11 * uy * uy) / dh;
  range_sigma_m_ = c_.bearing_sigma_rad * std::sqrt(std::max(var, 0.0));
  estimate_ = p;
  prior_h11_ = h11, prior_h12_ = h12, prior_h22_ = h22;
}

// The stand-off pose: where the circular arc tangent to the robot's heading through the
// source meets the circle of `radius_m` around it, facing the source (a plan from the current
// motion then bends gently instead of turning onto the straight line first). For a source more
// than ~70 degrees off the heading the arc would swing wide: the point on the straight line.
Pose SoundSeeking::stand_off_goal(const Pose& pose, double radius_m) const noexcept {
  const double sx = estimate_->x_m, sy = estimate_->y_m;
  const double c = std::hypot(sx - pose.x_m, sy - pose.y_m);
  const double gamma = wrap_angle_rad(std::atan2(sy - pose.y_m, sx - pose.x_m) - pose.theta_rad);
  auto on_arc = [&](double s_m) {
    const double k = 2 * std::sin(gamma) / c;  // curvature of the arc
    if (std::abs(k) < 1e-9)
      return Point{pose.x_m + s_m * std::cos(pose.theta_rad),
                   pose.y_m + s_m * std::sin(pose.theta_rad)};
    return Point{pose.x_m + (std::sin(pose.theta_rad + k * s_m) - std::sin(pose.theta_rad)) / k,
                 pose.y_m - (std::cos(pose.theta_rad + k * s_m) - std::cos(pose.theta_rad)) / k};
  };
  Point q{sx - radius_m * (sx - pose.x_m) / c, sy - radius_m * (sy - pose.y_m) / c};
  if (std::abs(gamma) < 1.2) {
    const double len = std::abs(gamma) > 1e-9 ? c * gamma / std::sin(gamma) : c;
    double lo = 0, hi = len;  // |Q(s) - S| falls from c to 0 along the arc
    for (int i = 0; i < 40; ++i) {
      const double mid = 0.5 * (lo + hi);
      const Point m = on_arc(mid);
      (std::hypot(sx - m.x_m, sy - m.y_m) > radius_m ? lo : hi) = mid;
    }
    q = on_arc(lo);
  }
  return {q.x_m, q.y_m, std::atan2(sy - q.y_m, sx - q.x_m)};
}

void SoundSeeking::replan(const Pose& pose, double now_s) noexcept {
  if (!estimate_) return;
  const double dist = std::hypot(estimate_->x_m - pose.x_m, estimate_->y_m - pose.y_m);
  if (dist <= c_.stop_distance_m + 0.02) {
    phase_ = SeekPhase::arrived;
    plan_ = Trajectory{};
    return;
  }
  // Aim one range sd short of the stand-off while the fix is loose: the next call refines it
  // before the robot gets there, and an error in range never drives it into the source.
  const double radius = std::min(c_.stop_distance_m + std::min(range_sigma_m_, 0.5),
                                 0.5 * (dist + c_.stop_distance_m));
  const Pose goal = stand_off_goal(pose, std::max(radius, c_.stop_distance_m));
  try {
    SolverOptions opt;
    opt.limits.max_rad_s = 0.8 * c_.limits.max_rad_s;
    opt.extra_turns = 0;
    // keep the current motion: start from the last command (continuous wheel speeds, so the
    // curvature is continuous at the junction of the old path and the new)
    WheelSpeeds w0 = last_cmd_;
    limit_preserving_curvature(w0, opt.limits.max_rad_s);
    const Waypoint wp[] = {{goal, {0, 0}}};
    const double straight = std::hypot(goal.x_m - pose.x_m, goal.y_m - pose.y_m);
    // no faster than cruise on average (the controller's margin), no slower than half of it
    opt.min_time_s = std::max(0.2, straight / c_.cruise_m_s);
    opt.max_time_s = std::max(1.0, 2.5 * straight / c_.cruise_m_s + 2);
    const PathPlan plan = plan_through_states(c_.geometry, pose, w0, wp, opt);
    // a plan that swings wide (a loop, a detour) is refused: steering continues instead
    if (!plan.ok() || plan.trajectory.length_m() > 1.3 * straight + 0.15) {
      ++counters_.plan_failures;
      if (phase_ != SeekPhase::homing) phase_ = SeekPhase::bearing_only;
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
    // Gate only against a fixed estimate: a loose one (or the last ray: near the source the
    // bearing swings fast) would refuse the very rays that fix it; the estimator is robust.
    bool consistent = true;
    if (estimate_ && fixed_) {
      const double expect =
          std::atan2(estimate_->y_m - odo_at_event.y_m, estimate_->x_m - odo_at_event.x_m);
      const double rho =
          std::hypot(estimate_->x_m - odo_at_event.x_m, estimate_->y_m - odo_at_event.y_m);
      // the estimate's own uncertainty seen from here widens the gate
      const double slack = std::atan2(range_sigma_m_, std::max(rho, 1e-3));
      consistent = std::abs(wrap_angle_rad(world - expect)) <= c_.gate_rad + slack;
    } else if (ray_count_ > 0) {  // loose: only against the last ray, twice as wide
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
        fixed_ = false;
        prior_h11_ = prior_h12_ = prior_h22_ = 0;
        planned_for_.reset();
        range_sigma_m_ = 1e300;
        if (phase_ == SeekPhase::homing) phase_ = SeekPhase::bearing_only;
      }
      contradictions_ = 0;
      double range = -1;
      if (c_.source_level_db) range = std::pow(10.0, (*c_.source_level_db - ev.level_db) / 20.0);
      rays_[ray_next_] = {odo_at_event.x_m,
                          odo_at_event.y_m,
                          world,
                          std::max(0.05, static_cast<double>(ev.confidence)),
                          range,
                          t_ev};
      ray_next_ = (ray_next_ + 1) % kRays;
      ray_count_ = std::min(ray_count_ + 1, kRays);
      last_bearing_world_ = world;
      have_bearing_ = true;
      ++counters_.accepted;
      if (side_ == 0) {
        // Keep the source on the side it was heard, unless it is nearly ahead: then on the
        // other side, so that the first turn is toward it (by 0.15 rad or more) either way.
        const double b = ev.azimuth_robot_rad;
        side_ = (b >= 0) == (std::abs(b) >= c_.approach_offset_rad + 0.15) ? 1.0 : -1.0;
      }
      triangulate(now_s);
      if (phase_ == SeekPhase::waiting) phase_ = SeekPhase::bearing_only;
      if (estimate_ && !fixed_) {
        const double to_go =
            std::hypot(estimate_->x_m - last_pose_.x_m, estimate_->y_m - last_pose_.y_m) -
            c_.stop_distance_m;
        fixed_ = range_sigma_m_ <= c_.fix_sigma_fraction * std::max(to_go, 0.0) + 0.1;
      }
      if (estimate_ && fixed_ && phase_ != SeekPhase::arrived &&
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
  // Both wheels' changes scaled by one factor: a turn asked while speeding up is not lost to
  // both wheels hitting the same limit (it starts with the first command).
  const double dl = w.left_rad_s - last_cmd_.left_rad_s, dr = w.right_rad_s - last_cmd_.right_rad_s;
  const double big = std::max(std::abs(dl), std::abs(dr));
  const double f = big > m ? m / big : 1.0;
  w.left_rad_s = last_cmd_.left_rad_s + f * dl;
  w.right_rad_s = last_cmd_.right_rad_s + f * dr;
  WheelCommand cmd;
  cmd.limited = limit_preserving_curvature(w, c_.limits.max_rad_s);
  cmd.wheels = w;
  last_cmd_ = w;
  last_cmd_t_s_ = now_s;
  have_cmd_t_ = true;
  return cmd;
}

// Before the fix: turn toward the source (the estimate when there is one, else the latest ray)
// and drive with it kept approach_offset_rad off the heading, on the side it was first heard:
// the path is then an equiangular spiral about the source (length r / cos(offset), no loop:
// it can only close in), and every call is heard from a new angle (baseline for the fix).
WheelCommand SoundSeeking::steer(const Pose& pose, double now_s) noexcept {
  double toward = last_bearing_world_;
  double dist = 1e300;
  if (estimate_) {
    toward = std::atan2(estimate_->y_m - pose.y_m, estimate_->x_m - pose.x_m);
    dist = std::hypot(estimate_->x_m - pose.x_m, estimate_->y_m - pose.y_m);
  }
  // fixed (a refused plan): straight at the stand-off; the check in step() stops the robot
  const double offset = fixed_ ? 0.0 : side_ * c_.approach_offset_rad;
  const double err = wrap_angle_rad(toward - offset - pose.theta_rad);
  const double omega = std::clamp(3.0 * err, -c_.max_turn_rate_rad_s, c_.max_turn_rate_rad_s);
  double v = c_.cruise_m_s * std::max(0.0, 1.0 - (err / 0.9) * (err / 0.9));
  if (fixed_)  // straight in, braking at 0.3 m/s^2 to the stand-off (step() stops it 2 cm out)
    v = std::min(v, std::max(0.03, std::sqrt(2 * 0.3 * std::max(0.0, dist - c_.stop_distance_m))));
  else if (dist - c_.stop_distance_m < 0.5)  // a loose estimate says near: slow, the next call
    v *= 0.5;                                // fixes it
  return slew(inverse_kinematics(c_.geometry, {v, omega}), now_s);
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
      // close enough already (after a refused plan; a loose estimate is not trusted so near)
      if (estimate_ && std::hypot(estimate_->x_m - pose.x_m, estimate_->y_m - pose.y_m) <=
                           c_.stop_distance_m + (fixed_ ? 0.02 : -0.1)) {
        phase_ = SeekPhase::arrived;
        return step(pose, now_s);
      }
      if (estimate_ && fixed_ && !planned_for_) {
        replan(pose, now_s);
        if (phase_ == SeekPhase::homing) return step(pose, now_s);
      }
      return steer(pose, now_s);
    }
    case SeekPhase::homing: {
      const double t = now_s - plan_t0_s_;
      if (t >= plan_.duration_s()) {
        // The plan is done; stop only if the current estimate agrees, otherwise plan again.
        const double dist =
            estimate_ ? std::hypot(estimate_->x_m - pose.x_m, estimate_->y_m - pose.y_m) : 0.0;
        planned_for_.reset();
        if (dist <= c_.stop_distance_m + 0.02) {
          phase_ = SeekPhase::arrived;
        } else {
          phase_ = SeekPhase::bearing_only;  // steer on if no plan fits the short way left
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
