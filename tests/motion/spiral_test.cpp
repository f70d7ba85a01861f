#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"
#include "reference.hpp"

using namespace argonaut::motion;

namespace {
void expect_matches_reference(const DriveGeometry& g, const Pose& p0, WheelSpeeds w0,
                              WheelSpeeds w1, double T) {
  const Segment s(g, p0, w0, w1, T);
  const auto ref = test::reference_end(g, p0, w0, w1, T);
  const Pose e = s.end_pose();
  const double scale = std::max(1.0, s.length_m());
  EXPECT_NEAR(e.x_m, static_cast<double>(ref.x), 1e-12 * scale) << "F- = " << s.f_minus();
  EXPECT_NEAR(e.y_m, static_cast<double>(ref.y), 1e-12 * scale) << "F- = " << s.f_minus();
  EXPECT_NEAR(e.theta_rad, static_cast<double>(ref.theta), 1e-12);
}
}  // namespace

TEST(MotionSpiral, LineAndArc) {
  const DriveGeometry g{0.05, 0.15};
  const Segment l = Segment::line(g, {1, 2, std::numbers::pi / 2}, 3.0, 0.5);
  EXPECT_NEAR(l.end_pose().x_m, 1, 1e-14);
  EXPECT_NEAR(l.end_pose().y_m, 5, 1e-14);
  EXPECT_NEAR(l.duration_s(), 6, 1e-14);
  const Segment a = Segment::arc(g, {0, 0, 0}, 2.0, std::numbers::pi / 2, 0.5);
  EXPECT_NEAR(a.end_pose().x_m, 2, 1e-13);
  EXPECT_NEAR(a.end_pose().y_m, 2, 1e-13);
  EXPECT_NEAR(a.end_pose().theta_rad, std::numbers::pi / 2, 1e-14);
  EXPECT_NEAR(a.length_m(), std::numbers::pi, 1e-13);
  const Segment b = Segment::arc(g, {0, 0, 0}, -1.0, -std::numbers::pi, 0.5);  // right turn
  EXPECT_NEAR(b.end_pose().y_m, -2, 1e-13);
}

TEST(MotionSpiral, ThetaIsThirdRowOf4) {
  const DriveGeometry g{0.05, 0.15};
  const WheelSpeeds w0{3, 5}, w1{8, 2};
  const Segment s(g, {0, 0, 0.3}, w0, w1, 2.0);
  const double t = 0.7;
  const double d0 = w0.right_rad_s - w0.left_rad_s;
  const double th = 0.3 + 0.05 * d0 / 0.3 * t + 0.05 * s.f_minus() / (4 * 0.15 * 2.0) * t * t;
  EXPECT_NEAR(s.at(t).pose.theta_rad, th, 1e-15);
  // (5)/(6): theta(T) - theta0 = r/(2a) (D0 + D1)/2 T
  const double d1 = w1.right_rad_s - w1.left_rad_s;
  EXPECT_NEAR(s.end_pose().theta_rad - 0.3, 0.05 / 0.3 * (d0 + d1) / 2 * 2.0, 1e-14);
}

TEST(MotionSpiral, AgreesWithHighPrecisionIntegrationForAllFMinus) {
  const DriveGeometry g{0.05, 0.15};
  const Pose p0{0.5, -1, 0.4};
  for (double fm : {0.0, 1e-12, 1e-9, -1e-9, 1e-6, 1e-3, -0.1, 1.0, 10.0, -100.0, 1e3}) {
    const WheelSpeeds w0{10, 12};
    const WheelSpeeds w1{10 - fm / 2, 12 + fm / 2};
    expect_matches_reference(g, p0, w0, w1, 5.0);
  }
}

TEST(MotionSpiral, RandomSweepReverseAndManyTurns) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ur(0.02, 0.2), ua(0.05, 0.5), uw(-50, 50), uT(0.01, 20);
  for (int i = 0; i < 200; ++i) {
    const DriveGeometry g{ur(rng), ua(rng)};
    expect_matches_reference(g, {0, 0, uw(rng) / 10}, {uw(rng), uw(rng)}, {uw(rng), uw(rng)},
                             uT(rng));
  }
}

TEST(MotionSpiral, IntermediatePointsAndLength) {
  const DriveGeometry g{0.05, 0.15};
  const WheelSpeeds w0{5, -3}, w1{-4, 6};  // reverses on the way
  const Segment s(g, {0, 0, 0}, w0, w1, 3.0);
  for (double t : {0.0, 0.4, 1.7, 3.0}) {
    const auto ref = test::reference_end(g, {0, 0, 0}, w0, w1, 3.0, t);
    EXPECT_NEAR(s.at(t).pose.x_m, static_cast<double>(ref.x), 1e-13);
    EXPECT_NEAR(s.at(t).pose.y_m, static_cast<double>(ref.y), 1e-13);
  }
  // length: v from +0.05 to +0.05? v0 = r(5-3)/2 = 0.05, v1 = 0.05: no sign change
  EXPECT_NEAR(s.length_m(), 0.15, 1e-14);
}

TEST(MotionSpiral, Trajectory) {
  const DriveGeometry g{0.05, 0.15};
  Trajectory tr;
  tr.append(Segment::line(g, {}, 1.0, 0.5));
  tr.append(Segment(g, tr.segments().back().end_pose(), {10, 10}, {8, 12}, 1.0));
  EXPECT_NEAR(tr.duration_s(), 3.0, 1e-14);
  EXPECT_EQ(tr.max_wheel_jump_rad_s(), 0);
  EXPECT_NEAR(tr.at(2.0).pose.x_m, 1.0, 1e-14);
  EXPECT_NEAR(tr.at(1.0).pose.x_m, 0.5, 1e-14);
  const WheelSpeeds m = tr.mean_wheels(2.0, 3.0);
  EXPECT_NEAR(m.left_rad_s, 9, 1e-12);
  EXPECT_NEAR(m.right_rad_s, 11, 1e-12);
}

TEST(MotionSpiral, BadParametersThrow) {
  const DriveGeometry g{0.05, 0.15};
  EXPECT_THROW(Segment(g, {}, {1, 1}, {1, 1}, 0.0), std::invalid_argument);
  EXPECT_THROW(Segment(g, {NAN, 0, 0}, {1, 1}, {1, 1}, 1.0), std::invalid_argument);
  EXPECT_THROW(Segment(DriveGeometry{0, 0.1}, {}, {1, 1}, {1, 1}, 1.0), std::invalid_argument);
  EXPECT_THROW(Segment::line(g, {}, 1.0, 0.0), std::invalid_argument);
}
