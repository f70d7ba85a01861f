// Chaplygin dynamics (2)-(3) of the differential drive with DC motors, forward simulation and
// inverse dynamics. Independent coordinates (phi1, theta), phi1 = left wheel angle (ERRATA
// conventions); phi2 = phi1 + (2a/r) theta by the third row of (1).
#pragma once

#include "argonaut/motion/spiral.hpp"
#include "argonaut/motion/types.hpp"

namespace argonaut::motion {

/// Linear motor model of (3) (ERRATA: these v_i, mu_i are motor constants, not speeds):
/// wheel torque M_i = gain_i u_i - damping_i phi_i'.
struct MotorModel {
  double gain_nm_per_v = 0.05;      ///< v_i
  double damping_nm_s_rad = 0.002;  ///< mu_i
};

struct DynamicsParams {
  DriveGeometry geometry;
  double body_mass_kg = 4.0;    ///< m0
  double wheel_mass_kg = 0.3;   ///< m1
  double total_mass_kg = 4.6;   ///< m (body + wheels)
  double inertia_kg_m2 = 0.08;  ///< J, reduced moment of inertia about D
  double com_x_m = 0.02;        ///< b1, body centre of mass ahead of D
  double com_y_m = 0.0;         ///< b2, to the left of D
  MotorModel motor[2];          ///< [0] left (wheel 1), [1] right (wheel 2)
  /// @throws std::invalid_argument naming the value for non-positive masses/inertia, bad geometry,
  /// a zero motor gain, or a mass matrix that is not positive definite.
  void validate() const;
};

/// Full state: pose, wheel-1 angle and the independent speeds phi1', theta'.
struct DynamicState {
  Pose pose;
  double phi1_rad = 0;
  double phi1_rad_s = 0;
  double theta_rad_s = 0;
};

struct Voltages {
  double left_v = 0, right_v = 0;
};
struct Torques {
  double left_nm = 0, right_nm = 0;
};

/// Mass matrix of (2) (symmetric, ERRATA 1) for (phi1, theta).
struct MassMatrix {
  double m11, m12, m22;
};
[[nodiscard]] MassMatrix mass_matrix(const DynamicsParams& p) noexcept;

/// Kinetic energy 1/2 q'^T M q' (J). The gyroscopic terms m0 b1 r theta'^2 of (2) do no work.
[[nodiscard]] double kinetic_energy_j(const DynamicsParams& p, const DynamicState& s) noexcept;

/// Accelerations (phi1'', theta'') from (2)-(3) for voltages u. RT-safe.
struct Accelerations {
  double phi1_rad_s2, theta_rad_s2;
};
[[nodiscard]] Accelerations forward_dynamics(const DynamicsParams& p, const DynamicState& s,
                                             const Voltages& u) noexcept;
/// Same, driven directly by wheel torques (M1, M2).
[[nodiscard]] Accelerations forward_dynamics(const DynamicsParams& p, const DynamicState& s,
                                             const Torques& m) noexcept;

/// One RK4 step of (1)-(3) with voltages held over dt. RT-safe.
[[nodiscard]] DynamicState step_dynamics(const DynamicsParams& p, const DynamicState& s,
                                         const Voltages& u, double dt_s) noexcept;

/// Inverse dynamics along a planned motion at time t: wheel torques and motor voltages that make
/// (2)-(3) follow it (wheel accelerations are constant on each Segment).
struct InverseDynamics {
  Torques torque;
  Voltages voltage;
};
[[nodiscard]] InverseDynamics inverse_dynamics(const DynamicsParams& p, const Trajectory& plan,
                                               double t_s) noexcept;

}  // namespace argonaut::motion
