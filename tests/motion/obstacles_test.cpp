#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"

using namespace argonaut::motion;

namespace {
const DriveGeometry kG{0.05, 0.15};

Polygon box(double x0, double y0, double x1, double y1) {
  return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}
}  // namespace

TEST(MotionObstacles, DistanceToPolygonAndWall) {
  const Polygon b = box(0, 0, 1, 1);
  EXPECT_EQ(distance_to(b, {0.5, 0.5}), 0.0);  // inside
  EXPECT_NEAR(distance_to(b, {1.5, 0.5}), 0.5, 1e-15);
  EXPECT_NEAR(distance_to(b, {2, 2}), std::sqrt(2.0), 1e-15);
  const Polygon wall{{{0, 0}, {2, 0}}};
  EXPECT_NEAR(distance_to(wall, {1, 0.3}), 0.3, 1e-15);
  EXPECT_EQ(segment_distance_to(wall, {1, -1}, {1, 1}), 0.0);  // crosses
  EXPECT_NEAR(segment_distance_to(b, {-1, 1.2}, {2, 1.2}), 0.2, 1e-12);
}

TEST(MotionObstacles, PathAroundABoxKeepsClearance) {
  // a 1 m box straight between start and goal
  const std::vector<Polygon> obs{box(1.0, -0.5, 2.0, 0.5)};
  ObstacleOptions o;
  o.clearance_m = 0.2;
  o.cruise_m_s = 0.3;
  o.solver.max_time_s = 60;
  const ObstaclePlan p = plan_around(kG, {0, 0, 0}, {0, 0}, {3, 0, 0}, obs, o);
  ASSERT_TRUE(p.ok()) << to_string(p.status) << ": " << p.reason;
  EXPECT_GE(p.route.size(), 3u);
  const Trajectory& t = p.trajectory;
  const Pose end = t.segments().back().end_pose();
  EXPECT_NEAR(end.x_m, 3, 1e-7);
  EXPECT_NEAR(end.y_m, 0, 1e-7);
  EXPECT_LT(t.max_wheel_jump_rad_s(), 1e-12);  // D2-smooth
  EXPECT_LE(t.max_wheel_rad_s(), o.solver.limits.max_rad_s + 1e-9);
  // clearance checked independently on a fine sampling
  EXPECT_GE(min_clearance_m(t, obs, 0.002), 0.2 * (1 - 1e-6));
  EXPECT_GE(p.min_clearance_m, 0.2 * (1 - 1e-6));
  // and not a wild detour: the box forces about 3 + 2 (0.7 - 0.5) m
  EXPECT_LE(t.length_m(), 1.5 * 3.6);
}

TEST(MotionObstacles, CorridorWithTwoBoxesSlalom) {
  // walls along y = +-1.2, two boxes alternating sides: an S-route between them
  const std::vector<Polygon> obs{Polygon{{{-1, 1.2}, {6, 1.2}}}, Polygon{{{-1, -1.2}, {6, -1.2}}},
                                 box(1.0, -1.2, 1.6, 0.3), box(3.0, -0.3, 3.6, 1.2)};
  ObstacleOptions o;
  o.clearance_m = 0.15;
  o.solver.max_time_s = 60;
  const ObstaclePlan p = plan_around(kG, {0, 0, 0}, {0, 0}, {5, 0, 0}, obs, o);
  ASSERT_TRUE(p.ok()) << to_string(p.status) << ": " << p.reason;
  EXPECT_GE(min_clearance_m(p.trajectory, obs, 0.002), 0.15 * (1 - 1e-6));
}

TEST(MotionObstacles, WalledInGoalReportsNoRoute) {
  // the goal stands in a closed room of four walls
  const std::vector<Polygon> room{Polygon{{{2, -1}, {4, -1}}}, Polygon{{{4, -1}, {4, 1}}},
                                  Polygon{{{4, 1}, {2, 1}}}, Polygon{{{2, 1}, {2, -1}}}};
  ObstacleOptions o;
  const ObstaclePlan p = plan_around(kG, {0, 0, 0}, {0, 0}, {3, 0, 0}, room, o);
  EXPECT_FALSE(p.ok());
  EXPECT_EQ(p.status, RouteStatus::no_route) << p.reason;
  EXPECT_FALSE(p.reason.empty());
  // a room with a 0.3 m door: closed for a clearance of 0.2 m, open for 0.1 m
  const std::vector<Polygon> door{Polygon{{{2, -1}, {4, -1}}}, Polygon{{{4, -1}, {4, 1}}},
                                  Polygon{{{4, 1}, {2, 1}}}, Polygon{{{2, 1}, {2, 0.15}}},
                                  Polygon{{{2, -0.15}, {2, -1}}}};
  ObstacleOptions wide;
  wide.clearance_m = 0.2;
  EXPECT_EQ(plan_around(kG, {0, 0, 0}, {0, 0}, {3, 0, 0}, door, wide).status,
            RouteStatus::no_route);
  ObstacleOptions narrow;
  narrow.clearance_m = 0.1;
  narrow.solver.max_time_s = 60;
  const ObstaclePlan through = plan_around(kG, {0, 0, 0}, {0, 0}, {3, 0, 0}, door, narrow);
  ASSERT_TRUE(through.ok()) << through.reason;
  EXPECT_GE(min_clearance_m(through.trajectory, door, 0.002), 0.1 * (1 - 1e-6));
}

TEST(MotionObstacles, BlockedEndsAndBadInput) {
  const std::vector<Polygon> obs{box(1, -0.5, 2, 0.5)};
  ObstacleOptions o;
  EXPECT_EQ(plan_around(kG, {1.5, 0, 0}, {0, 0}, {3, 0, 0}, obs, o).status,
            RouteStatus::start_blocked);
  EXPECT_EQ(plan_around(kG, {0, 0, 0}, {0, 0}, {2.05, 0, 0}, obs, o).status,
            RouteStatus::goal_blocked);
  const std::vector<Polygon> bad{Polygon{{{0, 0}}}};
  EXPECT_THROW((void)plan_around(kG, {}, {0, 0}, {3, 0, 0}, bad, o), std::invalid_argument);
  o.clearance_m = 0;
  EXPECT_THROW((void)plan_around(kG, {}, {0, 0}, {3, 0, 0}, obs, o), std::invalid_argument);
}
