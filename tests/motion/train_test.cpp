#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"

using namespace argonaut::motion;

namespace {
const DriveGeometry kG{0.05, 0.15};

Trajectory circle(double radius_m, double v_m_s, double duration_s) {
  const WheelSpeeds w = inverse_kinematics(kG, {v_m_s, v_m_s / radius_m});
  Trajectory t;
  t.append(Segment(kG, {}, w, w, duration_s));
  return t;
}
}  // namespace

TEST(MotionTrain, MatchesCorrectedEquation12ForCart2) {
  // c = d = b: our cart-2 wheel speeds equal (12) with ERRATA 5 for psi2 = theta2 - theta1.
  const double a = 0.15, b = 0.2;
  TrainGeometry g{kG, 2, b, b};
  const double psi = 0.37;
  RobotTrain train(g, {}, {0.0, psi});
  const WheelSpeeds lead{3.0, 5.0};  // phi11', phi12'
  const auto w = train.wheel_speeds(lead);
  const double s = psi, p11 = lead.left_rad_s, p12 = lead.right_rad_s;
  const double phi21 = ((2 * a * b * std::cos(s) + (a * a - b * b) * std::sin(s)) * p12 +
                        (a * a + b * b) * std::sin(s) * p11) /
                       (2 * a * b);
  const double phi22 = ((2 * a * b * std::cos(s) - (a * a - b * b) * std::sin(s)) * p11 -
                        (a * a + b * b) * std::sin(s) * p12) /
                       (2 * a * b);
  EXPECT_NEAR(w[1].left_rad_s, phi21, 1e-12);
  EXPECT_NEAR(w[1].right_rad_s, phi22, 1e-12);
  // a straight train: every cart's wheels turn like the lead's (not w22 = -w11 as printed)
  RobotTrain straight(g, {});
  const auto ws = straight.wheel_speeds({4, 4});
  EXPECT_NEAR(ws[1].right_rad_s, 4, 1e-12);
}

TEST(MotionTrain, SteadyCircleOffTrackingLaw) {
  for (auto [c, d] : {std::pair{0.2, 0.2}, std::pair{0.1, 0.3}, std::pair{0.3, 0.15}}) {
    TrainGeometry g{kG, 10, c, d};
    const double R = 1.5;
    const TrainRun run = simulate_train(g, circle(R, 0.4, 300), 0.01, 10.0);
    const auto& last = run.poses.back();
    const double cx = 0, cy = R;  // the lead's circle centre (starts at origin heading +x)
    double r_prev = std::hypot(last[0].x_m - cx, last[0].y_m - cy);
    for (std::size_t i = 1; i < last.size(); ++i) {
      const double ri = std::hypot(last[i].x_m - cx, last[i].y_m - cy);
      EXPECT_NEAR(ri * ri, r_prev * r_prev + c * c - d * d, 1e-6) << "c=" << c << " cart " << i;
      r_prev = ri;
    }
  }
}

TEST(MotionTrain, StateConvergesWithStepSize) {
  // 20 m of travel with turns: RK4 at 5 ms against 1.25 ms agrees to 1e-9 m
  TrainGeometry g{kG, 10, 0.2, 0.2};
  std::vector<Pose> poses;
  for (int i = 1; i <= 10; ++i)
    poses.push_back(
        {2.1 * i, 1.4 * std::sin(0.8 * i), std::atan(0.4 * 0.8 * std::cos(0.8 * i) / 0.6)});
  SolverOptions o;
  const auto plan = plan_through(kG, {}, {8, 8}, poses, 0.4, o, {8, 8});
  ASSERT_TRUE(plan.ok());
  ASSERT_GE(plan.trajectory.length_m(), 20.0);
  const TrainRun a = simulate_train(g, plan.trajectory, 0.005, 1e9);
  const TrainRun b = simulate_train(g, plan.trajectory, 0.00125, 1e9);
  double worst = 0;
  for (std::size_t i = 0; i < g.carts; ++i)
    worst = std::max(worst, std::hypot(a.poses.back()[i].x_m - b.poses.back()[i].x_m,
                                       a.poses.back()[i].y_m - b.poses.back()[i].y_m));
  EXPECT_LE(worst, 1e-9);
}

TEST(MotionTrain, TailSettlesAfterNinetyDegreeTurn) {
  const double b = 0.2;
  TrainGeometry g{kG, 4, b, b};
  SolverOptions o;
  const double wc = 0.3 / kG.wheel_radius_m;
  const std::vector<Pose> poses{{1.0, 0, 0},
                                {2.0, 1.0, std::numbers::pi / 2},
                                {2.0, 1.0 + 20 * b + 1.0, std::numbers::pi / 2}};
  const auto plan = plan_through(kG, {}, {wc, wc}, poses, 0.3, o, {wc, wc});
  ASSERT_TRUE(plan.ok());
  const TrainRun run = simulate_train(g, plan.trajectory, 0.005, 0.05);
  EXPECT_LT(run.final_offtrack_m.back(), 1e-3 * b) << run.final_offtrack_m.back();
  EXPECT_GT(run.max_offtrack_m.back(), 1e-3 * b);
}

TEST(MotionTrain, CorridorKeepsEveryCartInside) {
  TrainGeometry g{kG, 5, 0.15, 0.15};
  SolverOptions o;
  const std::vector<Point> corners{{0, 0}, {3, 0}, {3, 3}, {6, 3}};
  const CorridorPlan plan = plan_corridor(g, corners, 0.3, 0.3, o);
  ASSERT_TRUE(plan.ok) << plan.max_excursion_m;
  EXPECT_LE(plan.max_excursion_m, 0.3);
}

TEST(MotionTrain, ReferencePointsPassedWithin1cmAnd1deg) {
  TrainGeometry g{kG, 6, 0.15, 0.2};
  SolverOptions o;
  const std::vector<Waypoint> pts{
      {{1.0, 0.3, 0.5}, {6, 8}}, {{2.0, 0.6, -0.2}, {7, 6}}, {{3.0, 0.0, -0.4}, {0, 0}}};
  const ReferencePlan plan = plan_reference_points(g, {}, {0, 0}, pts, o);
  ASSERT_TRUE(plan.ok) << to_string(plan.reason);
  EXPECT_LE(plan.max_position_miss_m, 0.01);
  EXPECT_LE(plan.max_heading_miss_rad, std::numbers::pi / 180);
}

TEST(MotionTrain, BadParametersThrow) {
  EXPECT_THROW((TrainGeometry{kG, 0, 0.2, 0.2}.validate()), std::invalid_argument);
  EXPECT_THROW((TrainGeometry{kG, 3, 0.2, 0.0}.validate()), std::invalid_argument);
  EXPECT_THROW(RobotTrain(TrainGeometry{kG, 3, 0.2, 0.2}, {}, {0.0}), std::invalid_argument);
}
