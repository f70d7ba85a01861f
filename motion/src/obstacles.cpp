// Planning around polygon obstacles with a clearance: visibility graph over inflated vertices,
// Dijkstra, a D2-smooth composite through the route, verification of the sampled trajectory.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "argonaut/motion/obstacles.hpp"

namespace argonaut::motion {

namespace {

double cross3(Point o, Point a, Point b) noexcept {
  return (a.x_m - o.x_m) * (b.y_m - o.y_m) - (a.y_m - o.y_m) * (b.x_m - o.x_m);
}
double point_segment(Point p, Point a, Point b) noexcept {
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m, l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / l2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x_m - a.x_m - t * dx, p.y_m - a.y_m - t * dy);
}
bool segments_cross(Point a, Point b, Point c, Point d) noexcept {
  const double d1 = cross3(a, b, c), d2 = cross3(a, b, d), d3 = cross3(c, d, a),
               d4 = cross3(c, d, b);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}
double segment_segment(Point a, Point b, Point c, Point d) noexcept {
  if (segments_cross(a, b, c, d)) return 0;
  return std::min({point_segment(a, c, d), point_segment(b, c, d), point_segment(c, a, b),
                   point_segment(d, a, b)});
}
bool inside(const Polygon& poly, Point p) noexcept {
  const auto& v = poly.vertices;
  if (v.size() < 3) return false;
  bool in = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    if ((v[i].y_m > p.y_m) != (v[j].y_m > p.y_m) &&
        p.x_m < (v[j].x_m - v[i].x_m) * (p.y_m - v[i].y_m) / (v[j].y_m - v[i].y_m) + v[i].x_m)
      in = !in;
  }
  return in;
}
std::size_t edge_count(const Polygon& poly) noexcept {
  return poly.vertices.size() == 2 ? 1 : poly.vertices.size();
}

double dist_all(std::span<const Polygon> obs, Point p) noexcept {
  double d = std::numeric_limits<double>::infinity();
  for (const Polygon& o : obs) d = std::min(d, distance_to(o, p));
  return d;
}
double seg_dist_all(std::span<const Polygon> obs, Point a, Point b, double stop_below) noexcept {
  double d = std::numeric_limits<double>::infinity();
  for (const Polygon& o : obs) {
    d = std::min(d, segment_distance_to(o, a, b));
    if (d < stop_below) break;
  }
  return d;
}

void check_polygons(std::span<const Polygon> obs) {
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (obs[k].vertices.size() < 2)
      throw std::invalid_argument("motion: obstacle " + std::to_string(k + 1) +
                                  " needs at least 2 vertices (2 = a wall segment)");
    for (const Point& p : obs[k].vertices)
      if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m))
        throw std::invalid_argument("motion: obstacle " + std::to_string(k + 1) +
                                    " has a non-finite vertex");
  }
}

/// Shortest route start -> goal in the visibility graph over rings of radius rho / cos(pi/n)
/// around every vertex (the chords of such a ring stay rho from its vertex). Edges must keep
/// rho from every obstacle (or the end's own clearance, for the start and goal).
std::vector<Point> shortest_route(std::span<const Polygon> obs, Point s, Point t, double rho,
                                  int ring) {
  std::vector<Point> nodes{s, t};
  std::vector<double> clear{dist_all(obs, s), dist_all(obs, t)};
  const double rn = rho / std::cos(std::numbers::pi / ring);
  for (const Polygon& o : obs)
    for (const Point& v : o.vertices)
      for (int k = 0; k < ring; ++k) {
        const double a = 2 * std::numbers::pi * (k + 0.5) / ring;
        const Point p{v.x_m + rn * std::cos(a), v.y_m + rn * std::sin(a)};
        const double d = dist_all(obs, p);
        if (d >= rho * (1 - 1e-9)) nodes.push_back(p), clear.push_back(d);
      }
  const std::size_t n = nodes.size();
  std::vector<double> dist{0.0};
  dist.resize(n, std::numeric_limits<double>::infinity());
  std::vector<std::size_t> prev(n, n);
  std::vector<char> done(n, 0);
  for (;;) {
    std::size_t u = n;
    for (std::size_t i = 0; i < n; ++i)
      if (!done[i] && dist[i] < std::numeric_limits<double>::infinity() &&
          (u == n || dist[i] < dist[u]))
        u = i;
    if (u == n || u == 1) break;
    done[u] = 1;
    for (std::size_t v = 0; v < n; ++v) {
      if (done[v] || v == u) continue;
      const double len = std::hypot(nodes[v].x_m - nodes[u].x_m, nodes[v].y_m - nodes[u].y_m);
      if (dist[u] + len >= dist[v]) continue;
      const double need = std::min({rho, clear[u], clear[v]}) * (1 - 1e-9);
      if (seg_dist_all(obs, nodes[u], nodes[v], need) < need) continue;
      dist[v] = dist[u] + len;
      prev[v] = u;
    }
  }
  if (prev[1] == n) return {};
  std::vector<Point> route;
  for (std::size_t i = 1; i != n; i = prev[i]) route.push_back(nodes[i]);
  std::reverse(route.begin(), route.end());
  return route;
}

}  // namespace

double distance_to(const Polygon& poly, Point p) noexcept {
  const auto& v = poly.vertices;
  if (v.empty()) return std::numeric_limits<double>::infinity();
  if (v.size() == 1) return std::hypot(p.x_m - v[0].x_m, p.y_m - v[0].y_m);
  if (inside(poly, p)) return 0;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < edge_count(poly); ++i)
    d = std::min(d, point_segment(p, v[i], v[(i + 1) % v.size()]));
  return d;
}

double segment_distance_to(const Polygon& poly, Point a, Point b) noexcept {
  const auto& v = poly.vertices;
  if (v.empty()) return std::numeric_limits<double>::infinity();
  if (v.size() == 1) return point_segment(v[0], a, b);
  if (inside(poly, a) || inside(poly, b)) return 0;
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < edge_count(poly); ++i)
    d = std::min(d, segment_segment(a, b, v[i], v[(i + 1) % v.size()]));
  return d;
}

void ObstacleOptions::validate() const {
  if (!(std::isfinite(clearance_m) && clearance_m > 0))
    throw std::invalid_argument("motion: clearance must be finite and > 0, got " +
                                std::to_string(clearance_m));
  if (!(std::isfinite(cruise_m_s) && cruise_m_s > 0))
    throw std::invalid_argument("motion: cruise speed must be finite and > 0, got " +
                                std::to_string(cruise_m_s));
  if (ring_points < 4 || ring_points > 64)
    throw std::invalid_argument("motion: ring_points must be in [4, 64], got " +
                                std::to_string(ring_points));
  solver.validate();
}

const char* to_string(RouteStatus s) noexcept {
  switch (s) {
    case RouteStatus::ok:
      return "ok";
    case RouteStatus::start_blocked:
      return "the start is inside an obstacle or closer to one than the clearance";
    case RouteStatus::goal_blocked:
      return "the goal is inside an obstacle or closer to one than the clearance";
    case RouteStatus::no_route:
      return "no route keeps the clearance from every obstacle";
    case RouteStatus::no_smooth_path:
      return "a route exists, but no smooth trajectory along it keeps the clearance";
  }
  return "unknown";
}

double min_clearance_m(const Trajectory& t, std::span<const Polygon> obstacles, double step_m) {
  if (!(std::isfinite(step_m) && step_m > 0))
    throw std::invalid_argument("motion: clearance sampling step must be finite and > 0, got " +
                                std::to_string(step_m));
  double d = std::numeric_limits<double>::infinity();
  if (t.empty() || obstacles.empty()) return d;
  double tt = 0;
  const double T = t.duration_s();
  // At most kMaxClearanceSamples samples: the time step never drops below T / that.
  const double dt_min = T / static_cast<double>(kMaxClearanceSamples);
  for (;;) {
    const MotionState s = t.at(tt);
    d = std::min(d, dist_all(obstacles, {s.pose.x_m, s.pose.y_m}));
    if (tt >= T) break;
    const double v = std::abs(s.v_m_s);
    tt = std::min(T, tt + std::max(dt_min, std::min(0.01, v > 0 ? step_m / v : 0.01)));
  }
  return d;
}

ObstaclePlan plan_around(const DriveGeometry& g, const Pose& start, const WheelSpeeds& w_start,
                         const Pose& goal, std::span<const Polygon> obstacles,
                         const ObstacleOptions& opt, const WheelSpeeds& w_final) {
  g.validate();
  opt.validate();
  validate_pose(start, "start");
  validate_pose(goal, "goal");
  check_polygons(obstacles);
  ObstaclePlan out;
  const Point s{start.x_m, start.y_m}, t{goal.x_m, goal.y_m};
  const double c = opt.clearance_m;
  if (dist_all(obstacles, s) < c) {
    out.status = RouteStatus::start_blocked;
    out.reason = "start is " + std::to_string(dist_all(obstacles, s)) + " m from an obstacle";
    return out;
  }
  if (dist_all(obstacles, t) < c) {
    out.status = RouteStatus::goal_blocked;
    out.reason = "goal is " + std::to_string(dist_all(obstacles, t)) + " m from an obstacle";
    return out;
  }
  const double r = g.wheel_radius_m, a = g.half_track_m;
  const double vtop = 0.9 * r * opt.solver.limits.max_rad_s;
  double best_clear = -1;
  bool any_route = false;
  // Variant 1 routes between points a little ahead of the start and behind the goal (along
  // their headings), so the legs out of the start and into the goal are straight: without them
  // the fallback for an awkward end heading is a Dubins loop that may swing into an obstacle.
  const double lead = std::max(2 * c, default_turn_radius_m(g, opt.cruise_m_s, opt.solver.limits));
  for (double margin : {0.1, 0.3, 0.6, 1.0, 1.6})
    for (int variant = 0; variant < 2; ++variant) {
    const double rho = c * (1 + margin);
    Point s1 = s, t1 = t;
    if (variant % 2 == 1) {
      const Point a1{s.x_m + lead * std::cos(start.theta_rad), s.y_m + lead * std::sin(start.theta_rad)};
      const Point b1{t.x_m - lead * std::cos(goal.theta_rad), t.y_m - lead * std::sin(goal.theta_rad)};
      if (dist_all(obstacles, a1) >= rho && seg_dist_all(obstacles, s, a1, c) >= c) s1 = a1;
      if (dist_all(obstacles, b1) >= rho && seg_dist_all(obstacles, b1, t, c) >= c) t1 = b1;
      if (s1.x_m == s.x_m && s1.y_m == s.y_m && t1.x_m == t.x_m && t1.y_m == t.y_m) continue;
    }
    const std::vector<Point> core = shortest_route(obstacles, s1, t1, rho, opt.ring_points);
    if (core.empty()) continue;
    std::vector<Point> route;
    route.reserve(core.size() + 2);
    if (s1.x_m != s.x_m || s1.y_m != s.y_m) route.push_back(s);
    for (const Point& q : core) route.push_back(q);
    if (t1.x_m != t.x_m || t1.y_m != t.y_m) route.push_back(t);
    any_route = true;
    // Drop collinear corners, then replace each corner V by two poses on its legs at the same
    // distance e before and after V (heading along the leg): the spiral pair between them is a
    // symmetric turn (a spiral pair only turns with end deviations from its chord within a
    // factor 2 of each other), and between corners the robot drives straight. e is limited by
    // half the shorter leg and by how far the turn may cut the corner (~ e tan(beta/4), kept
    // within half the inflation margin). The speed there keeps the turn within the limits.
    std::vector<Point> rt{route.front()};
    for (std::size_t i = 1; i + 1 < route.size(); ++i) {
      const Point p = rt.back(), q = route[i], n = route[i + 1];
      if (std::abs(cross3(p, q, n)) >
          1e-9 * std::hypot(q.x_m - p.x_m, q.y_m - p.y_m) * std::hypot(n.x_m - q.x_m, n.y_m - q.y_m))
        rt.push_back(q);
    }
    rt.push_back(route.back());
    std::vector<Waypoint> pts;
    for (std::size_t i = 1; i + 1 < rt.size(); ++i) {
      const Point p = rt[i - 1], q = rt[i], n = rt[i + 1];
      const double h_in = std::atan2(q.y_m - p.y_m, q.x_m - p.x_m);
      const double h_out = std::atan2(n.y_m - q.y_m, n.x_m - q.x_m);
      const double beta = std::abs(wrap_angle_rad(h_out - h_in));
      const double l_in = std::hypot(q.x_m - p.x_m, q.y_m - p.y_m);
      const double l_out = std::hypot(n.x_m - q.x_m, n.y_m - q.y_m);
      // a corner next to the start or goal may use its whole leg there, others half of it
      const double lim_in = i == 1 ? 0.9 * l_in : 0.5 * l_in;
      const double lim_out = i + 2 == rt.size() ? 0.9 * l_out : 0.5 * l_out;
      const double e = std::min({lim_in, lim_out, 0.5 * margin * c / std::tan(beta / 4)});
      const double kappa = beta / std::max(e, 1e-9);  // peak curvature of the spiral pair
      const double v = std::min(opt.cruise_m_s, vtop / (1 + a * kappa));
      const double w = v / r;
      const Pose before{q.x_m - e * std::cos(h_in), q.y_m - e * std::sin(h_in), h_in};
      const Pose after{q.x_m + e * std::cos(h_out), q.y_m + e * std::sin(h_out), h_out};
      if (!pts.empty() && std::hypot(pts.back().pose.x_m - before.x_m,
                                     pts.back().pose.y_m - before.y_m) < 1e-6 * c) {
        pts.back().pose = before;  // the two corners share the point: slower of the two
        pts.back().wheels.left_rad_s = std::min(pts.back().wheels.left_rad_s, w);
        pts.back().wheels.right_rad_s = pts.back().wheels.left_rad_s;
      } else {
        pts.push_back({before, {w, w}});
      }
      pts.push_back({after, {w, w}});
    }
    pts.push_back({goal, w_final});
    const PathPlan plan = plan_through_states(g, start, w_start, pts, opt.solver);
    if (!plan.ok()) {
      out.reason = std::string("smoothing failed: ") + to_string(plan.reason);
      continue;
    }
    const double clear = min_clearance_m(plan.trajectory, obstacles, 0.1 * c);
    if (clear > best_clear) {
      best_clear = clear;
      out.trajectory = plan.trajectory;
      out.route = route;
      out.min_clearance_m = clear;
      out.inflation_margin = margin;
    }
    if (clear >= c * (1 - 1e-9)) {
      out.status = RouteStatus::ok;
      out.reason.clear();
      return out;
    }
    out.reason = "smooth trajectory comes within " + std::to_string(clear) + " m";
  }
  out.status = any_route ? RouteStatus::no_smooth_path : RouteStatus::no_route;
  if (!any_route) out.reason = "no visibility route keeps " + std::to_string(c) + " m";
  return out;
}

}  // namespace argonaut::motion
