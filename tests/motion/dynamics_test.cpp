#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"

using namespace argonaut::motion;

namespace {
DynamicsParams params() {
  DynamicsParams p;
  p.geometry = {0.05, 0.15};
  p.com_x_m = 0.03;
  p.com_y_m = 0.01;
  return p;
}
}  // namespace

TEST(MotionDynamics, MassMatrixPositiveDefinite) {
  const DynamicsParams p = params();
  EXPECT_NO_THROW(p.validate());
  const MassMatrix M = mass_matrix(p);
  EXPECT_GT(M.m11 * M.m22 - M.m12 * M.m12, 0);
}

TEST(MotionDynamics, EnergyConservedWithoutMotors) {
  DynamicsParams p = params();
  p.motor[0].damping_nm_s_rad = p.motor[1].damping_nm_s_rad = 0;
  DynamicState s;
  s.phi1_rad_s = 8;
  s.theta_rad_s = 1.5;
  const double e0 = kinetic_energy_j(p, s);
  for (int i = 0; i < 2000; ++i) s = step_dynamics(p, s, {0, 0}, 1e-3);
  EXPECT_NEAR(kinetic_energy_j(p, s), e0, 1e-9 * e0);
  // the motion still obeys (1): phi2 = phi1 + (2a/r) theta for the implied right wheel
  EXPECT_TRUE(std::isfinite(s.pose.x_m));
}

TEST(MotionDynamics, PowerBalanceWithMotors) {
  const DynamicsParams p = params();
  DynamicState s;
  s.phi1_rad_s = 4;
  s.theta_rad_s = 0.2;
  const Voltages u{3, 5};
  // dE/dt = sum M_i phi_i'
  const double h = 1e-5;
  const DynamicState s1 = step_dynamics(p, s, u, h);
  const double dE = (kinetic_energy_j(p, s1) - kinetic_energy_j(p, s)) / h;
  const double k = 2 * 0.15 / 0.05;
  const double w2 = s.phi1_rad_s + k * s.theta_rad_s;
  const double m1 =
      p.motor[0].gain_nm_per_v * u.left_v - p.motor[0].damping_nm_s_rad * s.phi1_rad_s;
  const double m2 = p.motor[1].gain_nm_per_v * u.right_v - p.motor[1].damping_nm_s_rad * w2;
  EXPECT_NEAR(dE, m1 * s.phi1_rad_s + m2 * w2, 1e-3 * std::abs(dE) + 1e-6);
}

TEST(MotionDynamics, StraightCoastKeepsMomentum) {
  DynamicsParams p = params();
  p.com_x_m = 0;
  p.motor[0].damping_nm_s_rad = p.motor[1].damping_nm_s_rad = 0;
  DynamicState s;
  s.phi1_rad_s = 10;  // straight line, no rotation: linear momentum constant
  for (int i = 0; i < 1000; ++i) s = step_dynamics(p, s, {0, 0}, 1e-3);
  EXPECT_NEAR(s.phi1_rad_s, 10, 1e-12);
  EXPECT_NEAR(s.pose.x_m, 0.05 * 10 * 1.0, 1e-12);
}

TEST(MotionDynamics, InverseThenForwardReproducesPlan) {
  const DynamicsParams p = params();
  const DriveGeometry& g = p.geometry;
  Trajectory plan;
  plan.append(Segment(g, {}, {2, 2}, {6, 10}, 1.5));
  plan.append(Segment(g, plan.segments().back().end_pose(), {6, 10}, {9, 7}, 1.0));
  DynamicState s;
  s.phi1_rad_s = 2;
  s.theta_rad_s = 0;
  const double dt = 1e-4;
  const int n = static_cast<int>(std::lround(plan.duration_s() / dt));
  for (int i = 0; i < n; ++i) {
    // voltages from inverse dynamics at the step's midpoint (zero-order hold)
    const InverseDynamics id = inverse_dynamics(p, plan, (i + 0.5) * dt);
    s = step_dynamics(p, s, id.voltage, dt);
  }
  const Pose e = plan.segments().back().end_pose();
  EXPECT_NEAR(s.pose.x_m, e.x_m, 1e-5);
  EXPECT_NEAR(s.pose.y_m, e.y_m, 1e-5);
  EXPECT_NEAR(s.pose.theta_rad, e.theta_rad, 1e-5);
  EXPECT_NEAR(s.phi1_rad_s, 9, 1e-4);
}

TEST(MotionDynamics, BadParametersThrow) {
  DynamicsParams p = params();
  p.body_mass_kg = -1;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = params();
  p.motor[1].gain_nm_per_v = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = params();
  p.geometry.wheel_radius_m = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}
