#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"

using namespace argonaut::motion;

TEST(MotionKinematics, ForwardInverseRoundTrip) {
  const DriveGeometry g{0.04, 0.12};
  for (double v : {-1.0, 0.0, 0.3, 2.0})
    for (double om : {-3.0, 0.0, 0.7}) {
      const WheelSpeeds w = inverse_kinematics(g, {v, om});
      const BodyVelocity b = forward_kinematics(g, w);
      EXPECT_NEAR(b.v_m_s, v, 1e-14);
      EXPECT_NEAR(b.omega_rad_s, om, 1e-14);
      // ERRATA conventions: r w1 = v - a omega (left), r w2 = v + a omega (right)
      EXPECT_NEAR(g.wheel_radius_m * w.left_rad_s, v - g.half_track_m * om, 1e-14);
      EXPECT_NEAR(g.wheel_radius_m * w.right_rad_s, v + g.half_track_m * om, 1e-14);
    }
}

TEST(MotionKinematics, CurvatureAndLeftTurn) {
  const DriveGeometry g{0.05, 0.2};
  const WheelSpeeds w{4.0, 6.0};  // right faster: turns left (counter-clockwise)
  EXPECT_GT(forward_kinematics(g, w).omega_rad_s, 0);
  EXPECT_NEAR(curvature_1_m(g, w), 0.05 * 2 / (2 * 0.2 * 0.25), 1e-14);
  EXPECT_TRUE(std::isinf(curvature_1_m(g, {-1, 1})));
}

TEST(MotionKinematics, ExactArcIntegration) {
  const DriveGeometry g{0.05, 0.2};
  const WheelSpeeds w{4.0, 6.0};
  const BodyVelocity b = forward_kinematics(g, w);
  const double R = b.v_m_s / b.omega_rad_s;
  const Pose p = integrate_constant(g, {0, 0, 0}, w, 3.0);
  const double th = b.omega_rad_s * 3.0;
  EXPECT_NEAR(p.x_m, R * std::sin(th), 1e-14);
  EXPECT_NEAR(p.y_m, R * (1 - std::cos(th)), 1e-14);
  EXPECT_NEAR(p.theta_rad, th, 1e-15);
  // many small steps equal one big step for constant speeds
  Pose q{};
  for (int i = 0; i < 300; ++i) q = integrate_constant(g, q, w, 0.01);
  EXPECT_NEAR(q.x_m, p.x_m, 1e-12);
  EXPECT_NEAR(q.y_m, p.y_m, 1e-12);
}

TEST(MotionKinematics, OdometryFromWheelAngles) {
  const DriveGeometry g{0.05, 0.2};
  Odometry odo(g);
  const WheelSpeeds w{4.0, 6.0};
  double pl = 0, pr = 0;
  for (int i = 0; i < 100; ++i) {
    pl += w.left_rad_s * 0.01;
    pr += w.right_rad_s * 0.01;
    odo.update(pl, pr);
  }
  const Pose p = integrate_constant(g, {}, w, 1.0);
  EXPECT_NEAR(odo.pose().x_m, p.x_m, 1e-12);
  EXPECT_NEAR(odo.pose().y_m, p.y_m, 1e-12);
  EXPECT_NEAR(odo.distance_m(), 0.25, 1e-12);
  odo.update(NAN, 0);
  EXPECT_EQ(odo.rejected(), 1u);
  // heading follows phi2 - phi1 = (2a/r) theta, third row of (1)
  EXPECT_NEAR(odo.pose().theta_rad, (pr - pl) * g.wheel_radius_m / (2 * g.half_track_m), 1e-13);
}

TEST(MotionKinematics, LimitKeepsCurvature) {
  const DriveGeometry g{0.05, 0.2};
  WheelSpeeds w{30, -12};
  const double k = curvature_1_m(g, w);
  EXPECT_TRUE(limit_preserving_curvature(w, 10));
  EXPECT_NEAR(std::max(std::abs(w.left_rad_s), std::abs(w.right_rad_s)), 10, 1e-12);
  EXPECT_NEAR(curvature_1_m(g, w), k, 1e-12);
  WheelSpeeds u{1, 2};
  EXPECT_FALSE(limit_preserving_curvature(u, 10));
}

TEST(MotionKinematics, BadParametersThrow) {
  EXPECT_THROW((DriveGeometry{0.0, 0.1}.validate()), std::invalid_argument);
  EXPECT_THROW((DriveGeometry{-1, 0.1}.validate()), std::invalid_argument);
  EXPECT_THROW((DriveGeometry{0.05, NAN}.validate()), std::invalid_argument);
  EXPECT_THROW((WheelLimits{0}.validate()), std::invalid_argument);
  EXPECT_THROW(Odometry(DriveGeometry{0.05, 0.1}, Pose{NAN, 0, 0}), std::invalid_argument);
  try {
    DriveGeometry{-0.5, 0.1}.validate();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("-0.5"), std::string::npos);
  }
  EXPECT_NEAR(wrap_angle_rad(3 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrap_angle_rad(-std::numbers::pi), std::numbers::pi, 1e-12);
}
