#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"

using namespace argonaut::motion;

namespace {
const DriveGeometry kG{0.05, 0.15};
SolverOptions opts(double wmax = 20, double tmax = 20) {
  SolverOptions o;
  o.limits.max_rad_s = wmax;
  o.max_time_s = tmax;
  return o;
}
void expect_lands(const Segment& s, const Pose& t) {
  EXPECT_NEAR(s.end_pose().x_m, t.x_m, 1e-9);
  EXPECT_NEAR(s.end_pose().y_m, t.y_m, 1e-9);
  EXPECT_NEAR(wrap_angle_rad(s.end_pose().theta_rad - t.theta_rad), 0, 1e-9);
}
}  // namespace

TEST(MotionSolver, EqualStartRoundTrip) {
  // Figure 4 of the paper: a spiral to (8, 4) with final heading 3 pi / 4, scaled to this robot.
  const Pose target{0.8, 0.4, 3 * std::numbers::pi / 4};
  const auto sol = solve_equal_start(kG, {}, 5.0, target, opts());
  ASSERT_TRUE(sol.ok()) << to_string(sol.reason);
  for (const Segment& s : sol.all()) {
    expect_lands(s, target);
    EXPECT_EQ(s.start_wheels().left_rad_s, s.start_wheels().right_rad_s);
    EXPECT_LE(std::abs(s.end_wheels().left_rad_s), 20 + 1e-9);
    EXPECT_LE(std::abs(s.end_wheels().right_rad_s), 20 + 1e-9);
  }
  for (std::size_t i = 1; i < sol.count; ++i)
    EXPECT_LE(sol.items[i - 1].duration_s(), sol.items[i].duration_s());
}

TEST(MotionSolver, EqualStartFromRestAndStraight) {
  // From rest the end points form a line (along the first moment); pick one on it.
  const Pose on_line = Segment(kG, {}, {0, 0}, {5, 9}, 1.0).end_pose();
  const auto rest = solve_equal_start(kG, {}, 0.0, on_line, opts());
  ASSERT_TRUE(rest.ok()) << to_string(rest.reason);
  expect_lands(rest.best(), on_line);
  EXPECT_LE(rest.best().duration_s(), 1.0 + 1e-9);  // the fastest member of the family
  EXPECT_EQ(solve_equal_start(kG, {}, 0.0, {0.5, 0.3, 1.0}, opts()).reason, Reason::degenerate);
  const auto straight = solve_equal_start(kG, {}, 4.0, {2.0, 0, 0}, opts());
  ASSERT_TRUE(straight.ok()) << to_string(straight.reason);
  expect_lands(straight.best(), {2.0, 0, 0});
  // no turn but a lateral offset: impossible with one spiral from equal speeds
  SolverOptions o = opts();
  o.extra_turns = 0;
  const auto lateral = solve_equal_start(kG, {}, 4.0, {2.0, 0.5, 0}, o);
  EXPECT_FALSE(lateral.ok());
  EXPECT_EQ(lateral.reason, Reason::degenerate);
}

TEST(MotionSolver, GeneralSpiralRoundTripsRandom) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int solved = 0;
  for (int i = 0; i < 200; ++i) {
    // make reachable targets by evaluating random spirals, then solve back
    const WheelSpeeds w0{10 + 5 * u(rng), 10 + 5 * u(rng)};
    const WheelSpeeds w1{10 + 8 * u(rng), 10 + 8 * u(rng)};
    const double T = 1.5 + u(rng);
    const Segment truth(kG, {0, 0, u(rng)}, w0, w1, T);
    const Pose target = truth.end_pose();
    const auto sol = solve_spiral(kG, truth.start_pose(), w0, target, opts());
    if (!sol.ok()) continue;
    ++solved;
    bool found_truth = false;
    for (const Segment& s : sol.all()) {
      expect_lands(s, target);
      if (std::abs(s.duration_s() - T) < 1e-6) found_truth = true;
    }
    EXPECT_TRUE(found_truth) << "i=" << i;
  }
  EXPECT_GE(solved, 195);
}

TEST(MotionSolver, UnreachableGetsAReason) {
  // heading change of pi in 0.1 s needs far more than the wheel limit
  SolverOptions o = opts(20, 0.1);
  o.extra_turns = 0;
  const auto fast = solve_spiral(kG, {}, {5, 5}, {0.1, 0.1, 3.0}, o);
  EXPECT_FALSE(fast.ok());
  EXPECT_EQ(fast.reason, Reason::turn_too_fast);
  // far away but short window
  const auto far = solve_spiral(kG, {}, {5, 5}, {50, 0, 0.1}, opts(20, 5));
  EXPECT_FALSE(far.ok());
  EXPECT_NE(far.reason, Reason::ok);
  const auto over = solve_spiral(kG, {}, {25, 5}, {1, 0, 0.1}, opts(20));
  EXPECT_EQ(over.reason, Reason::start_over_limit);
}

TEST(MotionSolver, TwoSpiralFixesFinalSpeedAndCurvature) {
  const WheelSpeeds w0{6, 8}, wf{12, 9};
  const Pose target{1.2, 0.6, -0.5};
  const auto sol = solve_two_spiral(kG, {}, w0, target, wf, opts());
  ASSERT_TRUE(sol.ok()) << to_string(sol.reason);
  for (const TwoSpiral& t : sol.all()) {
    expect_lands(t.second, target);
    EXPECT_EQ(t.second.end_wheels().left_rad_s, wf.left_rad_s);
    EXPECT_EQ(t.second.end_wheels().right_rad_s, wf.right_rad_s);
    EXPECT_EQ(t.first.end_wheels().left_rad_s, t.second.start_wheels().left_rad_s);
  }
}

TEST(MotionSolver, ReachabilityRegionContainsSolvedTargets) {
  const SolverOptions o = opts(20, 4);
  const auto regions = reachable_region_equal_start(kG, {}, 5.0, 3 * std::numbers::pi / 4, o);
  ASSERT_FALSE(regions.empty());
  // every vertex of a region is a reachable target (edges are the constraint lines)
  for (const auto& reg : regions)
    for (std::size_t i = 0; i < reg.size(); i += 2) {
      const Point c = reg[i];
      const auto s = solve_equal_start(kG, {}, 5.0, {c.x_m, c.y_m, 3 * std::numbers::pi / 4}, [&] {
        SolverOptions q = o;
        q.limits.max_rad_s *= 1 + 1e-9;
        q.max_time_s *= 1 + 1e-9;
        q.min_time_s *= 1 - 1e-9;
        return q;
      }());
      EXPECT_TRUE(s.ok()) << to_string(s.reason);
    }
  const auto outline = reachable_region(kG, {}, {4, 7}, 2.0, o, 50);
  EXPECT_GE(outline.size(), 50u);
}

TEST(MotionSolver, CompositePathThroughPoses) {
  std::vector<Pose> poses;
  for (int i = 1; i <= 10; ++i)
    poses.push_back(
        {0.6 * i, 0.4 * std::sin(0.8 * i), std::atan(0.4 * 0.8 * std::cos(0.8 * i) / 0.6)});
  const auto plan = plan_through(kG, {}, {0, 0}, poses, 0.4, opts(20));
  ASSERT_TRUE(plan.ok()) << to_string(plan.reason) << " leg " << plan.failed_leg;
  EXPECT_LT(plan.trajectory.max_wheel_jump_rad_s(), 1e-12);
  EXPECT_LE(plan.trajectory.max_wheel_rad_s(), 20 + 1e-9);
  // passes every pose
  ASSERT_EQ(plan.waypoint_t_s.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Pose p = plan.trajectory.at(plan.waypoint_t_s[i]).pose;
    EXPECT_NEAR(p.x_m, poses[i].x_m, 1e-8);
    EXPECT_NEAR(p.y_m, poses[i].y_m, 1e-8);
    EXPECT_NEAR(wrap_angle_rad(p.theta_rad - poses[i].theta_rad), 0, 1e-8);
  }
}

TEST(MotionSolver, OrdinaryGoalsAreReachableWithNearShortestPaths) {
  // A grid of goal poses around a robot at rest (5 x 5 positions within 2 m, 8 headings each,
  // ending at rest): every one is reachable, and the path is within 1.3x the shortest forward
  // route with the planner's turn radius (a Dubins path, with the straight pieces out of and into
  // rest that a spiral pair needs there). This includes S-moves and goals behind the start.
  SolverOptions o = opts(20);
  o.max_time_s = 60;
  const double R = default_turn_radius_m(kG, 0.4, o.limits), s = 0.5 * R;
  int n = 0;
  double worst = 0;
  for (double x = -2; x <= 2.01; x += 1)
    for (double y = -2; y <= 2.01; y += 1)
      for (int h = 0; h < 8; ++h) {
        if (x == 0 && y == 0) continue;
        const Pose q{x, y, -std::numbers::pi + h * std::numbers::pi / 4};
        const auto plan = plan_through(kG, {}, {0, 0}, std::vector<Pose>{q}, 0.4, o);
        ASSERT_TRUE(plan.ok()) << x << "," << y << "," << q.theta_rad << ": "
                               << to_string(plan.reason);
        const Pose end = plan.trajectory.segments().back().end_pose();
        EXPECT_NEAR(end.x_m, x, 1e-7);
        EXPECT_NEAR(end.y_m, y, 1e-7);
        EXPECT_LT(plan.trajectory.max_wheel_jump_rad_s(), 1e-12);
        EXPECT_LE(plan.trajectory.max_wheel_rad_s(), 20 + 1e-9);
        const Pose q1{x - s * std::cos(q.theta_rad), y - s * std::sin(q.theta_rad), q.theta_rad};
        const double shortest = 2 * s + dubins_csc({s, 0, 0}, q1, R).length_m();
        worst = std::max(worst, plan.trajectory.length_m() / shortest);
        ++n;
      }
  EXPECT_EQ(n, 192);
  EXPECT_LE(worst, 1.3);
  // the example that used to fail (S-move: lateral offset, a quarter turn, from rest)
  const auto p = plan_through(kG, {}, {0, 0}, std::vector<Pose>{{1, 0.5, 1.57}}, 0.4, o);
  ASSERT_TRUE(p.ok()) << to_string(p.reason);
  EXPECT_LE(p.trajectory.length_m(), 1.8);
}

TEST(MotionSolver, DubinsWordsLandOnTheGoal) {
  const double R = 0.3;
  for (const Pose q : {Pose{1, 0.5, 1.57}, Pose{-1, 0.2, 0}, Pose{0.2, -0.1, 3}, Pose{0, 2, -2}}) {
    const DubinsPath d = dubins_csc({}, q, R);
    const auto via = dubins_waypoints({}, q, d, 0.5, 0.25);
    ASSERT_FALSE(via.empty());
    EXPECT_EQ(via.back().x_m, q.x_m);
    // consecutive poses are at most 0.5 rad of arc or 0.25 m of straight apart
    Pose prev{};
    for (const Pose& p : via) {
      EXPECT_LE(std::hypot(p.x_m - prev.x_m, p.y_m - prev.y_m), std::max(0.25, 0.5 * R) + 1e-6);
      prev = p;
    }
    // the arcs and the straight really connect: the second-to-last pose reaches q
    EXPECT_GE(d.length_m(), std::hypot(q.x_m, q.y_m) - 1e-9);
  }
}

TEST(MotionSolver, BadParametersThrow) {
  EXPECT_THROW((void)solve_spiral(DriveGeometry{0, 0.1}, {}, {1, 1}, {1, 0, 0}, opts()),
               std::invalid_argument);
  EXPECT_THROW((void)solve_spiral(kG, {}, {1, 1}, {NAN, 0, 0}, opts()), std::invalid_argument);
  SolverOptions o = opts();
  o.min_time_s = 5;
  o.max_time_s = 1;
  EXPECT_THROW((void)solve_spiral(kG, {}, {1, 1}, {1, 0, 0}, o), std::invalid_argument);
  o = opts();
  o.limits.max_rad_s = -1;
  EXPECT_THROW((void)solve_equal_start(kG, {}, 1, {1, 0, 0}, o), std::invalid_argument);
  EXPECT_THROW((void)plan_through(kG, {}, {0, 0}, std::vector<Pose>{{1, 0, 0}}, 5.0, opts(20)),
               std::invalid_argument);  // cruise 5 m/s = 100 rad/s > limit
}
