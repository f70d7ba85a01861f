// Chaplygin equations (2) with erratum 1 (the second row couples phi1'', the mass matrix is
// symmetric) and generalized forces (3).
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "argonaut/motion/dynamics.hpp"

namespace argonaut::motion {

namespace {
std::string num(double x) {
  return std::to_string(x);
}

// Generalized forces (3) from wheel torques: virtual work M1 d phi1 + M2 d phi2 with
// phi2 = phi1 + (2a/r) theta gives Q1 = M1 + M2, Q2 = (2a/r) M2.
struct Q {
  double q1, q2;
};
Q forces(const DynamicsParams& p, const Torques& m) {
  const double k = 2 * p.geometry.half_track_m / p.geometry.wheel_radius_m;
  return {m.left_nm + m.right_nm, k * m.right_nm};
}
Torques motor_torques(const DynamicsParams& p, const DynamicState& s, const Voltages& u) {
  const double k = 2 * p.geometry.half_track_m / p.geometry.wheel_radius_m;
  const double phi2_rate = s.phi1_rad_s + k * s.theta_rad_s;
  return {p.motor[0].gain_nm_per_v * u.left_v - p.motor[0].damping_nm_s_rad * s.phi1_rad_s,
          p.motor[1].gain_nm_per_v * u.right_v - p.motor[1].damping_nm_s_rad * phi2_rate};
}
}  // namespace

MassMatrix mass_matrix(const DynamicsParams& p) noexcept {
  const double r = p.geometry.wheel_radius_m, a = p.geometry.half_track_m;
  const double m = p.total_mass_kg, m0 = p.body_mass_kg, m1 = p.wheel_mass_kg;
  return {r * r * (m + m1), (m + m1) * a * r - m0 * p.com_y_m * r,
          (m + 2 * m1) * a * a - 2 * m0 * p.com_y_m * a + p.inertia_kg_m2};
}

void DynamicsParams::validate() const {
  geometry.validate();
  auto pos = [](double x, const char* what) {
    if (!(std::isfinite(x) && x > 0))
      throw std::invalid_argument(std::string("motion: ") + what + " must be finite and > 0, got " +
                                  num(x));
  };
  pos(body_mass_kg, "body mass m0");
  pos(wheel_mass_kg, "wheel mass m1");
  pos(total_mass_kg, "total mass m");
  pos(inertia_kg_m2, "inertia J");
  if (!std::isfinite(com_x_m) || !std::isfinite(com_y_m))
    throw std::invalid_argument("motion: centre-of-mass offset b must be finite");
  for (const auto& mo : motor) {
    if (!(std::isfinite(mo.gain_nm_per_v) && mo.gain_nm_per_v != 0))
      throw std::invalid_argument("motion: motor gain v_i must be finite and non-zero, got " +
                                  num(mo.gain_nm_per_v));
    if (!(std::isfinite(mo.damping_nm_s_rad) && mo.damping_nm_s_rad >= 0))
      throw std::invalid_argument("motion: motor damping mu_i must be finite and >= 0, got " +
                                  num(mo.damping_nm_s_rad));
  }
  const MassMatrix M = mass_matrix(*this);
  if (!(M.m11 > 0 && M.m11 * M.m22 - M.m12 * M.m12 > 0))
    throw std::invalid_argument("motion: mass matrix of (2) is not positive definite (det " +
                                num(M.m11 * M.m22 - M.m12 * M.m12) + ")");
}

double kinetic_energy_j(const DynamicsParams& p, const DynamicState& s) noexcept {
  const MassMatrix M = mass_matrix(p);
  const double a = s.phi1_rad_s, b = s.theta_rad_s;
  return 0.5 * (M.m11 * a * a + 2 * M.m12 * a * b + M.m22 * b * b);
}

Accelerations forward_dynamics(const DynamicsParams& p, const DynamicState& s,
                               const Torques& m) noexcept {
  const MassMatrix M = mass_matrix(p);
  const double g = p.body_mass_kg * p.com_x_m * p.geometry.wheel_radius_m;  // m0 b1 r
  const Q q = forces(p, m);
  // (2): M11 phi1'' + M12 theta'' - m0 b1 r theta'^2 = Q1
  //      M12 phi1'' + M22 theta'' + m0 b1 r theta' phi1' = Q2   (ERRATA 1: phi1'')
  Eigen::Matrix2d mm;
  mm << M.m11, M.m12, M.m12, M.m22;
  const Eigen::Vector2d rhs(q.q1 + g * s.theta_rad_s * s.theta_rad_s,
                            q.q2 - g * s.theta_rad_s * s.phi1_rad_s);
  const Eigen::Vector2d acc = mm.ldlt().solve(rhs);
  return {acc(0), acc(1)};
}

Accelerations forward_dynamics(const DynamicsParams& p, const DynamicState& s,
                               const Voltages& u) noexcept {
  return forward_dynamics(p, s, motor_torques(p, s, u));
}

DynamicState step_dynamics(const DynamicsParams& p, const DynamicState& s, const Voltages& u,
                           double dt_s) noexcept {
  const double r = p.geometry.wheel_radius_m, a = p.geometry.half_track_m;
  struct D {
    double x, y, th, phi, w, om;
  };
  auto deriv = [&](const DynamicState& st) {
    const Accelerations acc = forward_dynamics(p, st, u);
    const double v = a * st.theta_rad_s + r * st.phi1_rad_s;  // (1)
    return D{v * std::cos(st.pose.theta_rad),
             v * std::sin(st.pose.theta_rad),
             st.theta_rad_s,
             st.phi1_rad_s,
             acc.phi1_rad_s2,
             acc.theta_rad_s2};
  };
  auto add = [](const DynamicState& st, const D& d, double h) {
    DynamicState o = st;
    o.pose.x_m += h * d.x;
    o.pose.y_m += h * d.y;
    o.pose.theta_rad += h * d.th;
    o.phi1_rad += h * d.phi;
    o.phi1_rad_s += h * d.w;
    o.theta_rad_s += h * d.om;
    return o;
  };
  const D k1 = deriv(s);
  const D k2 = deriv(add(s, k1, dt_s / 2));
  const D k3 = deriv(add(s, k2, dt_s / 2));
  const D k4 = deriv(add(s, k3, dt_s));
  const D sum{k1.x + 2 * k2.x + 2 * k3.x + k4.x,     k1.y + 2 * k2.y + 2 * k3.y + k4.y,
              k1.th + 2 * k2.th + 2 * k3.th + k4.th, k1.phi + 2 * k2.phi + 2 * k3.phi + k4.phi,
              k1.w + 2 * k2.w + 2 * k3.w + k4.w,     k1.om + 2 * k2.om + 2 * k3.om + k4.om};
  return add(s, sum, dt_s / 6);
}

InverseDynamics inverse_dynamics(const DynamicsParams& p, const Trajectory& plan,
                                 double t_s) noexcept {
  InverseDynamics out{};
  if (plan.empty()) return out;
  const double r = p.geometry.wheel_radius_m, a = p.geometry.half_track_m;
  const MotionState st = plan.at(t_s);
  // wheel accelerations: constant on the segment containing t
  double t = std::clamp(t_s, 0.0, plan.duration_s());
  const Segment* seg = &plan.segments().front();
  for (const auto& s : plan.segments()) {
    seg = &s;
    if (t <= s.duration_s()) break;
    t -= s.duration_s();
  }
  const double al =
      (seg->end_wheels().left_rad_s - seg->start_wheels().left_rad_s) / seg->duration_s();
  const double ar =
      (seg->end_wheels().right_rad_s - seg->start_wheels().right_rad_s) / seg->duration_s();
  const double phi1_dd = al, theta_dd = r * (ar - al) / (2 * a);
  const double phi1_d = st.wheels.left_rad_s, theta_d = st.omega_rad_s;
  const MassMatrix M = mass_matrix(p);
  const double g = p.body_mass_kg * p.com_x_m * r;
  const double q1 = M.m11 * phi1_dd + M.m12 * theta_dd - g * theta_d * theta_d;
  const double q2 = M.m12 * phi1_dd + M.m22 * theta_dd + g * theta_d * phi1_d;
  const double m2 = q2 * r / (2 * a);
  const double m1 = q1 - m2;
  out.torque = {m1, m2};
  out.voltage = {
      (m1 + p.motor[0].damping_nm_s_rad * st.wheels.left_rad_s) / p.motor[0].gain_nm_per_v,
      (m2 + p.motor[1].damping_nm_s_rad * st.wheels.right_rad_s) / p.motor[1].gain_nm_per_v};
  return out;
}

}  // namespace argonaut::motion
