// Planning around obstacles: walls and obstacles as polygons, a clearance kept between the
// robot's reference point D (axle midpoint) and every obstacle, or a reason why no path exists.
// Route: shortest path in a visibility graph over clearance-inflated vertices (a ring of points
// around every polygon vertex); then a D2-smooth composite through the route's corners
// (plan_through_states); then the sampled trajectory is checked against the clearance, and
// re-planned with a larger inflation margin when it cuts in.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "argonaut/motion/solver.hpp"

namespace argonaut::motion {

/// A polygon obstacle (>= 3 vertices, closed, either orientation, need not be convex), or a wall
/// segment (exactly 2 vertices).
struct Polygon {
  std::vector<Point> vertices;
};

/// Distance from p to the polygon (0 inside it). RT-safe.
[[nodiscard]] double distance_to(const Polygon& poly, Point p) noexcept;
/// Smallest distance from the segment a-b to the polygon (0 when they touch or overlap).
[[nodiscard]] double segment_distance_to(const Polygon& poly, Point a, Point b) noexcept;

struct ObstacleOptions {
  /// Distance kept between D and every obstacle: include the robot's own half-width in it.
  double clearance_m = 0.1;
  double cruise_m_s = 0.3;  ///< at the route's corners (reduced where the corner is tight)
  SolverOptions solver{};
  int ring_points = 8;  ///< inflated points around each vertex (>= 4)
  /// @throws std::invalid_argument for a non-positive clearance/cruise or ring_points < 4.
  void validate() const;
};

enum class RouteStatus {
  ok,
  start_blocked,   ///< the start is inside an obstacle or closer to one than the clearance
  goal_blocked,    ///< the same for the goal
  no_route,        ///< no polyline route keeps the clearance (e.g. the goal is walled in)
  no_smooth_path,  ///< a route exists, but no smooth trajectory along it keeps the clearance
};
[[nodiscard]] const char* to_string(RouteStatus s) noexcept;

struct ObstaclePlan {
  Trajectory trajectory;
  std::vector<Point> route;  ///< the polyline route (start, inflated corners, goal)
  RouteStatus status = RouteStatus::no_route;
  std::string reason;           ///< human-readable detail when status != ok
  double min_clearance_m = 0;   ///< smallest distance of the sampled trajectory to any obstacle
  double inflation_margin = 0;  ///< the margin (fraction of the clearance) that succeeded
  [[nodiscard]] bool ok() const noexcept { return status == RouteStatus::ok; }
};

/// Plans start (w_start) -> goal (w_final) around the obstacles, keeping the clearance.
/// @throws std::invalid_argument for bad geometry, options, poses or a polygon with < 2 vertices
/// or non-finite coordinates.
[[nodiscard]] ObstaclePlan plan_around(const DriveGeometry& g, const Pose& start,
                                       const WheelSpeeds& w_start, const Pose& goal,
                                       std::span<const Polygon> obstacles,
                                       const ObstacleOptions& opt, const WheelSpeeds& w_final = {});

/// Most samples min_clearance_m takes (a long, slow trajectory is sampled more coarsely).
inline constexpr std::size_t kMaxClearanceSamples = 1'000'000;
/// Smallest distance of the trajectory (sampled every `step_m` of path length, at least every
/// 10 ms, at most kMaxClearanceSamples samples) to any obstacle.
/// @throws std::invalid_argument for a step_m that is not finite and > 0.
[[nodiscard]] double min_clearance_m(const Trajectory& t, std::span<const Polygon> obstacles,
                                     double step_m = 0.01);

}  // namespace argonaut::motion
