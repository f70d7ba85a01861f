// Hostile input to the motion library's public entry points: every class of bad number (NaN,
// infinity, negative, huge) is refused with std::invalid_argument, or, on the noexcept real-time
// paths, answered with a stop and its reason; never a wrong value, unbounded work or memory.
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"

using namespace argonaut;
using namespace argonaut::motion;

namespace {
const DriveGeometry kG{0.05, 0.15};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

Trajectory line_path() {
  return Trajectory({Segment::line(kG, {}, 2.0, 0.3)});
}
}  // namespace

// --- TrackingController::step: a non-finite pose or time stops, with the reason ---------------

TEST(MotionBadInput, ControllerStopsOnNonFinitePose) {
  const Trajectory ref = line_path();
  for (const Pose bad : {Pose{kNaN, 0, 0}, Pose{0, kNaN, 0}, Pose{0, 0, kNaN}, Pose{kInf, 0, 0},
                         Pose{0, -kInf, 0}, Pose{0, 0, kInf}}) {
    TrackingController c(kG, {20}, {}, 0.01);
    const WheelCommand cmd = c.step(ref, 0.5, bad);
    EXPECT_TRUE(cmd.stop);
    EXPECT_FALSE(cmd.limited);
    EXPECT_EQ(cmd.status, CommandStatus::invalid_pose);
    EXPECT_EQ(cmd.wheels.left_rad_s, 0.0);
    EXPECT_EQ(cmd.wheels.right_rad_s, 0.0);
    EXPECT_STRNE(to_string(cmd.status), "ok");
  }
}

TEST(MotionBadInput, ControllerStopsOnNonFiniteTime) {
  const Trajectory ref = line_path();
  TrackingController c(kG, {20}, {}, 0.01);
  for (const double t : {kNaN, kInf, -kInf}) {
    const WheelCommand cmd = c.step(ref, t, {});
    EXPECT_TRUE(cmd.stop);
    EXPECT_EQ(cmd.status, CommandStatus::invalid_time);
    EXPECT_EQ(cmd.wheels.left_rad_s, 0.0);
  }
}

TEST(MotionBadInput, ControllerRefusalLeavesNoTrace) {
  // A refused step must not poison the integral state: the next good step is the one a fresh
  // controller gives.
  const Trajectory ref = line_path();
  TrackingController a(kG, {20}, {}, 0.01), b(kG, {20}, {}, 0.01);
  const Pose off{0.3, 0.05, 0.02};
  (void)a.step(ref, 0.2, off);
  (void)b.step(ref, 0.2, off);
  const WheelCommand refused = a.step(ref, 0.21, {0.3, kNaN, 0.02});
  EXPECT_TRUE(refused.stop);
  const WheelCommand ca = a.step(ref, 0.22, off), cb = b.step(ref, 0.22, off);
  EXPECT_FALSE(ca.stop);
  EXPECT_EQ(ca.status, CommandStatus::ok);
  EXPECT_DOUBLE_EQ(ca.wheels.left_rad_s, cb.wheels.left_rad_s);
  EXPECT_DOUBLE_EQ(ca.wheels.right_rad_s, cb.wheels.right_rad_s);
}

TEST(MotionBadInput, ControllerEmptyTrajectoryIsFinished) {
  TrackingController c(kG, {20}, {}, 0.01);
  const WheelCommand cmd = c.step(Trajectory{}, 0, {});
  EXPECT_TRUE(cmd.stop);
  EXPECT_EQ(cmd.status, CommandStatus::finished);
}

TEST(MotionBadInput, ClosedLoopRefusesUnboundedOrNonFiniteRuns) {
  const Trajectory ref = line_path();
  EXPECT_THROW((void)simulate_closed_loop(kG, ref, {20}, {}, {}, 1e-9), std::invalid_argument);
  EXPECT_THROW((void)simulate_closed_loop(kG, ref, {20}, {}, {}, kNaN), std::invalid_argument);
  EXPECT_THROW((void)simulate_closed_loop(kG, ref, {20}, {}, {}, 0.01, kNaN),
               std::invalid_argument);
  EXPECT_THROW((void)simulate_closed_loop(kG, ref, {20}, {}, {}, 0.01, 1e12),
               std::invalid_argument);
  PlantModel noisy;
  noisy.wheel_noise_rad_s = kNaN;
  EXPECT_THROW((void)simulate_closed_loop(kG, ref, {20}, {}, noisy, 0.01), std::invalid_argument);
  noisy = {};
  noisy.left_radius_error = -1;
  EXPECT_THROW((void)simulate_closed_loop(kG, ref, {20}, {}, noisy, 0.01), std::invalid_argument);
  const Pose bad_start{kNaN, 0, 0};
  EXPECT_THROW((void)simulate_closed_loop(kG, ref, {20}, {}, {}, 0.01, 0, &bad_start),
               std::invalid_argument);
  // the limit itself runs
  const SimResult r = simulate_closed_loop(kG, ref, {20}, {}, {}, ref.duration_s() / 1000);
  EXPECT_EQ(r.samples.size(), 1001u);
}

// --- SoundSeeking: non-finite bearings, poses and times are refused and counted ---------------

TEST(MotionBadInput, SeekingRefusesNonFiniteEventsAndTicks) {
  SeekingConfig cfg;
  SoundSeeking s(cfg);
  direction::BearingEvent ev;
  ev.sample_rate_hz = 48000;
  ev.confidence = 0.9f;
  ev.azimuth_robot_rad = std::numeric_limits<float>::quiet_NaN();
  (void)s.update(ev, {}, 0.1);
  EXPECT_EQ(s.counters().invalid, 1u);
  EXPECT_EQ(s.counters().accepted, 0u);
  ev.azimuth_robot_rad = 0.5f;
  (void)s.update(ev, {kNaN, 0, 0}, 0.1);  // odometry at the event
  EXPECT_EQ(s.counters().invalid, 2u);
  ev.confidence = std::numeric_limits<float>::infinity();
  (void)s.update(ev, {}, 0.1);
  EXPECT_EQ(s.counters().invalid, 3u);
  EXPECT_EQ(s.counters().accepted, 0u);
  EXPECT_FALSE(s.source_estimate().has_value());

  const WheelCommand p = s.step({0, kNaN, 0}, 0.2);
  EXPECT_TRUE(p.stop);
  EXPECT_EQ(p.status, CommandStatus::invalid_pose);
  EXPECT_EQ(p.wheels.left_rad_s, 0.0);
  const WheelCommand t = s.step({}, kNaN);
  EXPECT_TRUE(t.stop);
  EXPECT_EQ(t.status, CommandStatus::invalid_time);
  EXPECT_EQ(s.counters().invalid, 5u);
  const WheelCommand ok = s.step({}, 0.3);  // and it goes on from there
  EXPECT_FALSE(ok.stop);
  EXPECT_TRUE(std::isfinite(ok.wheels.left_rad_s));
}

TEST(MotionBadInput, SeekingConfigRefusesBadNumbers) {
  auto refuses = [](auto mutate) {
    SeekingConfig c;
    mutate(c);
    EXPECT_THROW(c.validate(), std::invalid_argument);
  };
  refuses([](SeekingConfig& c) { c.min_confidence = kNaN; });
  refuses([](SeekingConfig& c) { c.min_confidence = 1.5; });
  refuses([](SeekingConfig& c) { c.min_spread_rad = -1; });
  refuses([](SeekingConfig& c) { c.min_baseline_m = kInf; });
  refuses([](SeekingConfig& c) { c.replan_shift_m = kNaN; });
  refuses([](SeekingConfig& c) { c.contradictions_to_reset = 0; });
  refuses([](SeekingConfig& c) { c.source_level_db = kNaN; });
  refuses([](SeekingConfig& c) { c.control_period_s = kNaN; });
  refuses([](SeekingConfig& c) { c.stop_distance_m = -0.5; });
}

// --- Segment: a heading phase beyond kMaxSegmentPhaseRad is refused, not evaluated wrongly ----

TEST(MotionBadInput, SegmentRefusesHugeHeadingPhase) {
  // Turning on the spot at 20 rad/s per wheel for 2.5e7 s: 5e9 rad of heading.
  EXPECT_THROW(Segment(kG, {}, {-20, 20}, {-20, 20}, 2.5e7), std::invalid_argument);
  EXPECT_THROW(Segment::arc(kG, {}, 1.0, 5e8, 0.3), std::invalid_argument);
  EXPECT_THROW(Segment::arc(kG, {}, 1.0, 2 * kMaxSegmentPhaseRad, 0.3), std::invalid_argument);
  // The moments refuse (NaN) rather than return a wrong value.
  const detail::Moments m = detail::fresnel_moments(0.0, 5e8);
  EXPECT_TRUE(std::isnan(m.m0.real()));
  EXPECT_TRUE(std::isnan(detail::fresnel_moments(kNaN, 0.0).m1.imag()));
  EXPECT_TRUE(std::isnan(detail::fresnel_moments(1.0, 0.0, kInf).m0.real()));
}

TEST(MotionBadInput, SegmentJustUnderThePhaseLimitIsExact) {
  // A circle of radius 1 m through 9000 rad: the closed form is the arc's end point.
  const double R = 1.0, ang = 0.9 * kMaxSegmentPhaseRad;
  const Pose start{0.5, -0.25, 0.3};
  const Segment s = Segment::arc(kG, start, R, ang, 0.3);
  const double cx = start.x_m - R * std::sin(start.theta_rad);
  const double cy = start.y_m + R * std::cos(start.theta_rad);
  const double th = start.theta_rad + ang;
  EXPECT_NEAR(s.end_pose().x_m, cx + R * std::sin(th), 1e-8);
  EXPECT_NEAR(s.end_pose().y_m, cy - R * std::cos(th), 1e-8);
  EXPECT_NEAR(s.end_pose().theta_rad, th, 1e-9);
  EXPECT_NEAR(s.at(s.duration_s() / 3).pose.theta_rad, start.theta_rad + ang / 3, 1e-9);
}

// --- Solvers: the search is bounded whatever T_max is ----------------------------------------

TEST(MotionBadInput, SpiralSolveWithHugeTimeWindowStaysWithinThePhaseLimit) {
  SolverOptions o;
  o.max_time_s = 1e6;
  const WheelSpeeds w0{4, 8};  // turning at the start: the phase grows with T
  const Solutions<Segment> sol = solve_spiral(kG, {}, w0, {1.0, 0.6, 0.9}, o);
  for (const Segment& s : sol.all()) {
    EXPECT_LE(Segment::phase_bound_rad(kG, s.start_wheels(), s.end_wheels(), s.duration_s()),
              kMaxSegmentPhaseRad);
    EXPECT_NEAR(s.end_pose().x_m, 1.0, 1e-6);
  }
  // the same target in the ordinary window is still solved
  SolverOptions o20;
  EXPECT_TRUE(solve_spiral(kG, {}, w0, {1.0, 0.6, 0.9}, o20).ok());
  // two-spiral and reachability searches never build a Segment over the limit (they would throw)
  EXPECT_NO_THROW((void)solve_two_spiral(kG, {}, w0, {1.0, 0.6, 0.9}, {5, 5}, o));
  EXPECT_NO_THROW((void)reachable_region(kG, {}, w0, 0.9, o));
}

TEST(MotionBadInput, SolverOptionsAndDubinsRefuseBadNumbers) {
  SolverOptions o;
  o.max_time_s = kNaN;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.max_time_s = kInf;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.min_time_s = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.extra_turns = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_THROW((void)reachable_region(kG, {}, {5, 5}, 0.5, {}, kMaxRegionSamples + 1),
               std::invalid_argument);
  const Pose a{}, b{10, 0, 0};
  const DubinsPath d = dubins_csc(a, b, 0.3);
  EXPECT_THROW((void)dubins_waypoints(a, b, d, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW((void)dubins_waypoints(a, b, d, 1.0, kNaN), std::invalid_argument);
  EXPECT_THROW((void)dubins_waypoints(a, b, d, 1.0, -1.0), std::invalid_argument);
  EXPECT_THROW((void)dubins_waypoints(a, b, d, 1.0, 1e-6), std::invalid_argument);  // 1e7 pieces
  EXPECT_THROW((void)dubins_csc(a, b, kNaN), std::invalid_argument);
}

TEST(MotionBadInput, PlanThroughRefusesAGoalTooFarForItsWindow) {
  SolverOptions o;
  const Pose far[] = {{1e6, 0, 0}};  // 1000 km at 0.3 m/s in 20 s pieces: 2e5 legs
  EXPECT_THROW((void)plan_through(kG, {}, {0, 0}, far, 0.3, o), std::invalid_argument);
  const Pose nan_goal[] = {{kNaN, 0, 0}};
  EXPECT_THROW((void)plan_through(kG, {}, {0, 0}, nan_goal, 0.3, o), std::invalid_argument);
  const Pose near[] = {{2, 0.5, 0}};
  EXPECT_THROW((void)plan_through(kG, {}, {0, 0}, near, kNaN, o), std::invalid_argument);
  EXPECT_THROW((void)plan_through(kG, {}, {0, 0}, near, -0.3, o), std::invalid_argument);
  EXPECT_THROW((void)plan_through(kG, {}, {kNaN, 0}, near, 0.3, o), std::invalid_argument);
}

// --- Train: every numeric parameter validated, memory bounded --------------------------------

TEST(MotionBadInput, TrainSimulationRefusesBadStepsAndRecordIntervals) {
  const TrainGeometry g{kG, 4, 0.2, 0.2};
  const Trajectory path = line_path();
  EXPECT_THROW((void)simulate_train(g, path, 1e-9, 0.05), std::invalid_argument);  // 6.7e9 steps
  EXPECT_THROW((void)simulate_train(g, path, kNaN, 0.05), std::invalid_argument);
  EXPECT_THROW((void)simulate_train(g, path, -0.01, 0.05), std::invalid_argument);
  for (const double rec : {kNaN, kInf, 0.0, -1.0})
    EXPECT_THROW((void)simulate_train(g, path, 0.005, rec), std::invalid_argument) << rec;
  EXPECT_THROW((void)simulate_train(g, path, 1e-5, 1e-5), std::invalid_argument);  // 2.7e6 poses
  TrainGeometry many = g;
  many.carts = kMaxCarts + 1;
  EXPECT_THROW((void)simulate_train(many, path, 0.005, 0.05), std::invalid_argument);
  const RobotTrain other({kG, 3, 0.2, 0.2}, {});
  EXPECT_THROW((void)simulate_train(g, path, 0.005, 0.05, &other), std::invalid_argument);
  // a record interval longer than the run gives the first and the last sample
  const TrainRun r = simulate_train(g, path, 0.005, 1e9);
  ASSERT_EQ(r.t_s.size(), 2u);
  EXPECT_DOUBLE_EQ(r.t_s.back(), path.duration_s());
}

TEST(MotionBadInput, TrainRefusesNonFiniteHeadingsAndSteps) {
  const TrainGeometry g{kG, 3, 0.2, 0.2};
  EXPECT_THROW(RobotTrain(g, {}, {0.0, kNaN, 0.0}), std::invalid_argument);
  RobotTrain t(g, {});
  EXPECT_THROW(t.advance(line_path(), kNaN, 0.01), std::invalid_argument);
  EXPECT_THROW(t.advance(line_path(), 0.0, kInf), std::invalid_argument);
  EXPECT_THROW(t.advance(line_path(), 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW((void)plan_corridor(g, {{0, 0}, {1, 0}}, 0.3, kNaN, {}), std::invalid_argument);
  EXPECT_THROW((void)plan_corridor(g, {{0, 0}, {kInf, 0}}, 0.3, 0.3, {}), std::invalid_argument);
  EXPECT_THROW((void)plan_corridor(g, {{0, 0}, {1, 0}}, kNaN, 0.3, {}), std::invalid_argument);
}

// --- Obstacles, kinematics, dynamics ---------------------------------------------------------

TEST(MotionBadInput, ObstaclesRefuseBadNumbers) {
  const Polygon box{{{1, -0.5}, {2, -0.5}, {2, 0.5}, {1, 0.5}}};
  const Trajectory path = line_path();
  const Polygon obs[] = {box};
  for (const double step : {0.0, -1.0, kNaN, kInf})
    EXPECT_THROW((void)min_clearance_m(path, obs, step), std::invalid_argument) << step;
  // a tiny step is bounded by kMaxClearanceSamples, not refused
  EXPECT_NEAR(min_clearance_m(path, obs, 1e-12), 0.0, 1e-12);
  ObstacleOptions o;
  o.clearance_m = kNaN;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.ring_points = 1 << 20;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  const Polygon bad{{{0, 0}, {kNaN, 1}, {1, 1}}};
  const Polygon bad_obs[] = {bad};
  EXPECT_THROW((void)plan_around(kG, {}, {}, {3, 0, 0}, bad_obs, {}), std::invalid_argument);
  EXPECT_THROW((void)plan_around(kG, {}, {}, {3, kInf, 0}, obs, {}), std::invalid_argument);
}

TEST(MotionBadInput, KinematicsAndDynamicsRefuseOrPropagate) {
  EXPECT_THROW((DriveGeometry{kNaN, 0.15}.validate()), std::invalid_argument);
  EXPECT_THROW((DriveGeometry{0.05, -0.15}.validate()), std::invalid_argument);
  EXPECT_THROW((WheelLimits{kInf}.validate()), std::invalid_argument);
  EXPECT_THROW(Odometry(kG, {}, kNaN, 0), std::invalid_argument);
  Odometry odo(kG);
  odo.update(kNaN, 1.0);
  EXPECT_EQ(odo.rejected(), 1u);
  EXPECT_EQ(odo.pose().x_m, 0.0);
  DynamicsParams p;
  p.inertia_kg_m2 = kNaN;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = {};
  p.motor[1].gain_nm_per_v = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  // the noexcept real-time paths propagate a non-finite input as non-finite (no UB, no value
  // that looks valid)
  const DynamicsParams ok{};
  const DynamicState st = step_dynamics(ok, {}, {kNaN, 0}, 0.01);
  EXPECT_TRUE(std::isnan(st.phi1_rad_s));
  const InverseDynamics inv = inverse_dynamics(ok, line_path(), kNaN);
  EXPECT_FALSE(std::isfinite(inv.torque.left_nm) && std::isfinite(inv.voltage.left_v) &&
               std::isfinite(inv.voltage.right_v) && std::isfinite(inv.torque.right_nm));
}
