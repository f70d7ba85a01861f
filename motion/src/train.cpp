// Robot train: kinematics (12) corrected and generalized, simulation, corridor and
// reference-point planning.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "argonaut/motion/train.hpp"

namespace argonaut::motion {

void TrainGeometry::validate() const {
  drive.validate();
  if (carts == 0 || carts > kMaxCarts)
    throw std::invalid_argument("motion: a train has 1 to " + std::to_string(kMaxCarts) +
                                " carts, got " + std::to_string(carts));
  if (!(std::isfinite(hinge_behind_m) && hinge_behind_m >= 0))
    throw std::invalid_argument("motion: hinge offset c must be finite and >= 0, got " +
                                std::to_string(hinge_behind_m));
  if (!(std::isfinite(axle_behind_hinge_m) && axle_behind_hinge_m > 0))
    throw std::invalid_argument("motion: hinge-to-axle distance d must be finite and > 0, got " +
                                std::to_string(axle_behind_hinge_m));
}

RobotTrain::RobotTrain(const TrainGeometry& g, const Pose& lead)
    : RobotTrain(g, lead, std::vector<double>(g.carts, lead.theta_rad)) {}

RobotTrain::RobotTrain(const TrainGeometry& g, const Pose& lead,
                       const std::vector<double>& headings_rad)
    : g_(g), th_(headings_rad) {
  g.validate();
  validate_pose(lead, "train lead");
  if (headings_rad.size() != g.carts)
    throw std::invalid_argument("motion: train needs one heading per cart, got " +
                                std::to_string(headings_rad.size()) + " for " +
                                std::to_string(g.carts));
  for (double h : headings_rad)
    if (!std::isfinite(h)) throw std::invalid_argument("motion: train headings must be finite");
  poses_.assign(g.carts, lead);
  th_[0] = lead.theta_rad;
  k1_.resize(g.carts), k2_.resize(g.carts), k3_.resize(g.carts), k4_.resize(g.carts);
  tmp_.resize(g.carts);
  rebuild_positions();
}

void RobotTrain::rebuild_positions() {
  // P_{i+1} = P_i - c e(th_i) - d e(th_{i+1})
  for (std::size_t i = 0; i < poses_.size(); ++i) {
    poses_[i].theta_rad = th_[i];
    if (i == 0) continue;
    const Pose& p = poses_[i - 1];
    poses_[i].x_m = p.x_m - g_.hinge_behind_m * std::cos(th_[i - 1]) -
                    g_.axle_behind_hinge_m * std::cos(th_[i]);
    poses_[i].y_m = p.y_m - g_.hinge_behind_m * std::sin(th_[i - 1]) -
                    g_.axle_behind_hinge_m * std::sin(th_[i]);
  }
}

void RobotTrain::rates(const BodyVelocity& lead, const std::vector<double>& th,
                       std::vector<double>& dth) const {
  double v = lead.v_m_s, om = lead.omega_rad_s;
  dth[0] = om;
  const double c = g_.hinge_behind_m, d = g_.axle_behind_hinge_m;
  for (std::size_t i = 1; i < th.size(); ++i) {
    const double gm = th[i - 1] - th[i], sg = std::sin(gm), cg = std::cos(gm);
    const double vn = v * cg + c * om * sg;
    const double on = (v * sg - c * om * cg) / d;
    dth[i] = on;
    v = vn, om = on;
  }
}

void RobotTrain::velocities(const BodyVelocity& lead, std::vector<BodyVelocity>& out) const {
  out.resize(th_.size());
  double v = lead.v_m_s, om = lead.omega_rad_s;
  out[0] = lead;
  const double c = g_.hinge_behind_m, d = g_.axle_behind_hinge_m;
  for (std::size_t i = 1; i < th_.size(); ++i) {
    const double gm = th_[i - 1] - th_[i], sg = std::sin(gm), cg = std::cos(gm);
    const double vn = v * cg + c * om * sg;
    const double on = (v * sg - c * om * cg) / d;
    out[i] = {vn, on};
    v = vn, om = on;
  }
}

std::vector<WheelSpeeds> RobotTrain::wheel_speeds(const WheelSpeeds& lead) const {
  std::vector<BodyVelocity> b;
  velocities(forward_kinematics(g_.drive, lead), b);
  std::vector<WheelSpeeds> w;
  for (const auto& x : b) w.push_back(inverse_kinematics(g_.drive, x));
  return w;
}

void RobotTrain::advance(const Trajectory& lead_path, double t_s, double dt_s) {
  if (!std::isfinite(t_s) || !(std::isfinite(dt_s) && dt_s > 0))
    throw std::invalid_argument("motion: train advance needs a finite time and a step > 0, got t " +
                                std::to_string(t_s) + " s, dt " + std::to_string(dt_s) + " s");
  auto lead_at = [&](double t) {
    const MotionState s = lead_path.at(t);
    return BodyVelocity{s.v_m_s, s.omega_rad_s};
  };
  const std::size_t n = th_.size();
  const BodyVelocity b1 = lead_at(t_s), b2 = lead_at(t_s + dt_s / 2), b4 = lead_at(t_s + dt_s);
  rates(b1, th_, k1_);
  for (std::size_t i = 0; i < n; ++i) tmp_[i] = th_[i] + dt_s / 2 * k1_[i];
  rates(b2, tmp_, k2_);
  for (std::size_t i = 0; i < n; ++i) tmp_[i] = th_[i] + dt_s / 2 * k2_[i];
  rates(b2, tmp_, k3_);
  for (std::size_t i = 0; i < n; ++i) tmp_[i] = th_[i] + dt_s * k3_[i];
  rates(b4, tmp_, k4_);
  for (std::size_t i = 1; i < n; ++i)
    th_[i] += dt_s / 6 * (k1_[i] + 2 * k2_[i] + 2 * k3_[i] + k4_[i]);
  const Pose lead = lead_path.at(t_s + dt_s).pose;  // exact, closed form
  th_[0] = lead.theta_rad;
  poses_[0] = lead;
  rebuild_positions();
}

namespace {
double seg_dist(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / l2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - ax - t * dx, py - ay - t * dy);
}
}  // namespace

TrainRun simulate_train(const TrainGeometry& g, const Trajectory& lead_path, double dt_s,
                        double record_every_s, const RobotTrain* start) {
  g.validate();
  if (lead_path.empty()) throw std::invalid_argument("motion: train simulation needs a path");
  if (!(dt_s > 0 && std::isfinite(dt_s)))
    throw std::invalid_argument("motion: train time step must be > 0, got " + std::to_string(dt_s));
  if (!(record_every_s > 0 && std::isfinite(record_every_s)))
    throw std::invalid_argument("motion: train record interval must be finite and > 0, got " +
                                std::to_string(record_every_s));
  if (start && start->poses().size() != g.carts)
    throw std::invalid_argument("motion: train start has " + std::to_string(start->poses().size()) +
                                " carts, geometry " + std::to_string(g.carts));
  // Memory: the step times, and per recorded sample a pose and an off-track figure per cart.
  {
    double steps = 0;
    for (const Segment& seg : lead_path.segments())
      steps += std::max(1.0, std::ceil(seg.duration_s() / dt_s - 1e-9));
    const double samples = std::min(steps, std::ceil(lead_path.duration_s() / record_every_s)) + 2;
    if (!(steps <= static_cast<double>(kMaxTrainSteps)))
      throw std::invalid_argument("motion: train run of " + std::to_string(lead_path.duration_s()) +
                                  " s at a step of " + std::to_string(dt_s) + " s needs " +
                                  std::to_string(steps) + " steps, over the limit of " +
                                  std::to_string(kMaxTrainSteps));
    if (!(samples * static_cast<double>(g.carts) <= static_cast<double>(kMaxTrainRecord)))
      throw std::invalid_argument("motion: train run would record " + std::to_string(samples) +
                                  " samples x " + std::to_string(g.carts) +
                                  " carts, over the limit of " + std::to_string(kMaxTrainRecord) +
                                  " cart poses: record less often");
  }
  RobotTrain train = start ? *start : RobotTrain(g, lead_path.at(0).pose);
  TrainRun run;
  const std::size_t n = g.carts;
  run.max_offtrack_m.assign(n, 0);
  // Lead path as a dense polyline for the off-tracking measure (prepend the straight line the
  // train stands on at the start, so the followers have a path behind the lead too).
  std::vector<Point> path;
  const Pose p0 = lead_path.at(0).pose;
  const double behind = static_cast<double>(n) * (g.hinge_behind_m + g.axle_behind_hinge_m) + 1;
  path.push_back(
      {p0.x_m - behind * std::cos(p0.theta_rad), p0.y_m - behind * std::sin(p0.theta_rad)});
  std::vector<std::size_t> ptr(n, 0);
  // Steps never straddle a segment boundary (the lead's wheel accelerations jump there), so
  // RK4 keeps its fourth order.
  std::vector<double> times{0.0};
  {
    double t0 = 0;
    for (const Segment& seg : lead_path.segments()) {
      const long m = std::max(1L, static_cast<long>(std::ceil(seg.duration_s() / dt_s - 1e-9)));
      for (long j = 1; j <= m; ++j)
        times.push_back(j == m ? t0 + seg.duration_s()
                               : t0 + seg.duration_s() * static_cast<double>(j) /
                                          static_cast<double>(m));
      t0 += seg.duration_s();
    }
  }
  double next_record = 0;
  const std::size_t every = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::lround(std::min(record_every_s / dt_s, 1e9))));
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    if (k > 0) train.advance(lead_path, times[k - 1], t - times[k - 1]);
    path.push_back({train.poses()[0].x_m, train.poses()[0].y_m});
    if (t >= next_record || k + 1 == times.size()) {
      next_record += record_every_s;
      std::vector<double> off(n, 0);
      for (std::size_t i = 1; i < n; ++i) {
        const Pose& p = train.poses()[i];
        double best = 1e300;
        std::size_t bi = ptr[i];
        // the nearest point moves forward along the path: search onwards from the last one
        const std::size_t jend = std::min(path.size(), ptr[i] + 8 * every + 200);
        for (std::size_t j = ptr[i]; j + 1 < jend; ++j) {
          const double d =
              seg_dist(p.x_m, p.y_m, path[j].x_m, path[j].y_m, path[j + 1].x_m, path[j + 1].y_m);
          if (d < best) best = d, bi = j;
        }
        ptr[i] = bi;
        off[i] = best;
        run.max_offtrack_m[i] = std::max(run.max_offtrack_m[i], best);
      }
      run.t_s.push_back(t);
      run.poses.push_back(train.poses());
      run.offtrack_m.push_back(off);
    }
  }
  run.final_offtrack_m = run.offtrack_m.back();
  return run;
}

CorridorPlan plan_corridor(const TrainGeometry& g, const std::vector<Point>& corners,
                           double half_width_m, double cruise_m_s, const SolverOptions& opt,
                           double dt_s) {
  g.validate();
  if (corners.size() < 2) throw std::invalid_argument("motion: a corridor needs >= 2 points");
  for (const Point& p : corners)
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m))
      throw std::invalid_argument("motion: corridor corners must be finite");
  if (!(std::isfinite(cruise_m_s) && cruise_m_s > 0))
    throw std::invalid_argument("motion: corridor cruise speed must be finite and > 0, got " +
                                std::to_string(cruise_m_s));
  if (!(half_width_m > 0))
    throw std::invalid_argument("motion: corridor half-width must be > 0, got " +
                                std::to_string(half_width_m));
  CorridorPlan best;
  best.max_excursion_m = 1e300;
  const double wc = cruise_m_s / g.drive.wheel_radius_m;
  for (double f : {0.45, 0.3, 0.2, 0.12, 0.07}) {
    // Poses on each straight: at fraction f from each end (heading along the straight).
    std::vector<Waypoint> pts;
    const Pose start{corners[0].x_m, corners[0].y_m,
                     std::atan2(corners[1].y_m - corners[0].y_m, corners[1].x_m - corners[0].x_m)};
    for (std::size_t i = 0; i + 1 < corners.size(); ++i) {
      const Point a = corners[i], b = corners[i + 1];
      const double h = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
      const bool last = i + 2 == corners.size();
      for (double u : {f, 1 - f}) {
        if (i == 0 && u == f) continue;
        pts.push_back({{a.x_m + u * (b.x_m - a.x_m), a.y_m + u * (b.y_m - a.y_m), h}, {wc, wc}});
      }
      if (last) pts.push_back({{b.x_m, b.y_m, h}, {wc, wc}});
    }
    const PathPlan plan = plan_through_states(g.drive, start, {wc, wc}, pts, opt);
    if (!plan.ok()) {
      best.reason = plan.reason;
      continue;
    }
    TrainRun run = simulate_train(g, plan.trajectory, dt_s, 0.05);
    // The train starts standing on the first straight, extended backwards by its length.
    const double len = static_cast<double>(g.carts) * (g.hinge_behind_m + g.axle_behind_hinge_m);
    const double bx = corners[0].x_m - len * std::cos(start.theta_rad);
    const double by = corners[0].y_m - len * std::sin(start.theta_rad);
    double worst = 0;
    for (const auto& sample : run.poses)
      for (const Pose& p : sample) {
        double d = seg_dist(p.x_m, p.y_m, bx, by, corners[0].x_m, corners[0].y_m);
        for (std::size_t i = 0; i + 1 < corners.size(); ++i)
          d = std::min(d, seg_dist(p.x_m, p.y_m, corners[i].x_m, corners[i].y_m, corners[i + 1].x_m,
                                   corners[i + 1].y_m));
        worst = std::max(worst, d);
      }
    if (worst < best.max_excursion_m) {
      best.lead = plan.trajectory;
      best.run = std::move(run);
      best.max_excursion_m = worst;
      best.reason = Reason::ok;
    }
    if (worst <= half_width_m) {
      best.ok = true;
      return best;
    }
  }
  if (best.reason == Reason::ok && !best.ok) best.reason = Reason::no_solution_in_window;
  return best;
}

ReferencePlan plan_reference_points(const TrainGeometry& g, const Pose& start,
                                    const WheelSpeeds& w_start, const std::vector<Waypoint>& points,
                                    const SolverOptions& opt, double dt_s) {
  g.validate();
  ReferencePlan out;
  const PathPlan plan = plan_through_states(g.drive, start, w_start, points, opt);
  if (!plan.ok()) {
    out.reason = plan.reason;
    return out;
  }
  out.lead = plan.trajectory;
  out.run = simulate_train(g, plan.trajectory, dt_s, 0.05);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Pose p = plan.trajectory.at(plan.waypoint_t_s[i]).pose;
    const Pose& q = points[i].pose;
    out.max_position_miss_m =
        std::max(out.max_position_miss_m, std::hypot(p.x_m - q.x_m, p.y_m - q.y_m));
    out.max_heading_miss_rad =
        std::max(out.max_heading_miss_rad, std::abs(wrap_angle_rad(p.theta_rad - q.theta_rad)));
  }
  out.ok = true;
  return out;
}

}  // namespace argonaut::motion
