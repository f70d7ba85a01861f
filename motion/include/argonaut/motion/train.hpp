// The robot train (paper section 3): n carts on hinges, only the lead cart driven, kinematics
// (12) with the corrected signs (ERRATA 5) generalized to hinge offsets c, d: each hinge lies c
// behind its cart's axle midpoint and the next axle midpoint d behind the hinge (the paper's
// (12) is c = d = b). Planning by "corridors" and by "reference points".
#pragma once

#include <cstddef>
#include <vector>

#include "argonaut/motion/solver.hpp"
#include "argonaut/motion/spiral.hpp"

namespace argonaut::motion {

inline constexpr std::size_t kMaxCarts = 100;

struct TrainGeometry {
  DriveGeometry drive;               ///< the same wheels on every cart
  std::size_t carts = 4;             ///< n >= 1, the lead cart included
  double hinge_behind_m = 0.2;       ///< c
  double axle_behind_hinge_m = 0.2;  ///< d
  /// @throws std::invalid_argument for bad drive geometry, carts outside [1, kMaxCarts] or
  /// c < 0, d <= 0.
  void validate() const;
};

/// Velocities of cart i+1 from cart i (no lateral slip at the axle of i+1), gamma = th_i - th_i+1:
///   v_{i+1} = v_i cos gamma + c omega_i sin gamma,  d omega_{i+1} = v_i sin gamma - c omega_i cos
///   gamma.
/// With c = d = b and psi = th_{i+1} - th_i this is (12) with ERRATA 5 (tested).
class RobotTrain {
 public:
  /// All carts straight behind the lead. @throws std::invalid_argument for bad inputs.
  RobotTrain(const TrainGeometry& g, const Pose& lead);
  /// Explicit headings of every cart (size n, finite); positions follow from the hinges.
  RobotTrain(const TrainGeometry& g, const Pose& lead, const std::vector<double>& headings_rad);
  [[nodiscard]] const std::vector<Pose>& poses() const noexcept { return poses_; }
  [[nodiscard]] const TrainGeometry& geometry() const noexcept { return g_; }
  /// Body velocities of every cart for the lead's (v, omega).
  void velocities(const BodyVelocity& lead, std::vector<BodyVelocity>& out) const;
  /// Wheel speeds of every cart (left, right) for the lead's wheel speeds.
  [[nodiscard]] std::vector<WheelSpeeds> wheel_speeds(const WheelSpeeds& lead) const;
  /// Advances by dt with the lead following `lead_path` from time t (RK4 on the followers'
  /// headings, the lead exactly on its path). @throws std::invalid_argument for a non-finite
  /// t_s or a dt_s that is not finite and > 0.
  void advance(const Trajectory& lead_path, double t_s, double dt_s);

 private:
  void rebuild_positions();
  void rates(const BodyVelocity& lead, const std::vector<double>& th,
             std::vector<double>& dth) const;
  TrainGeometry g_;
  std::vector<Pose> poses_;
  std::vector<double> th_, k1_, k2_, k3_, k4_, tmp_;
};

struct TrainRun {
  std::vector<double> t_s;
  std::vector<std::vector<Pose>> poses;  ///< per sample, per cart
  std::vector<double> max_offtrack_m;    ///< per cart: max distance from the lead's path
  std::vector<double> final_offtrack_m;  ///< per cart, at the end
  /// per sample, per cart: distance of the axle midpoint from the lead's path (0 for the lead)
  std::vector<std::vector<double>> offtrack_m;
};

/// Bounds on simulate_train's memory: integration steps (8 bytes each) and recorded cart poses
/// (samples x carts, ~32 bytes each).
inline constexpr std::size_t kMaxTrainSteps = 2'000'000;
inline constexpr std::size_t kMaxTrainRecord = 2'000'000;

/// Simulates the train with the lead on `lead_path`, starting straight behind it (or from
/// `start` when given). Samples every `record_every_s`.
/// @throws std::invalid_argument for bad geometry, an empty path, dt_s or record_every_s not
/// finite and > 0, a start with another cart count, more than kMaxTrainSteps steps, or more
/// than kMaxTrainRecord recorded cart poses.
[[nodiscard]] TrainRun simulate_train(const TrainGeometry& g, const Trajectory& lead_path,
                                      double dt_s, double record_every_s,
                                      const RobotTrain* start = nullptr);

/// "Corridors": straight segments through `corners` with a tube of half-width `half_width_m`.
/// The lead's path runs through poses on the segments, placed ever closer to the corners, until
/// every cart stays inside the corridor. ok == false when none does.
struct CorridorPlan {
  Trajectory lead;
  TrainRun run;
  double max_excursion_m = 0;  ///< max distance of any cart from the corridor's centre line
  bool ok = false;
  Reason reason = Reason::ok;
};
[[nodiscard]] CorridorPlan plan_corridor(const TrainGeometry& g, const std::vector<Point>& corners,
                                         double half_width_m, double cruise_m_s,
                                         const SolverOptions& opt, double dt_s = 0.005);

/// "Reference points": poses and lead wheel speeds to pass in order (a two-spiral leg each).
struct ReferencePlan {
  Trajectory lead;
  TrainRun run;
  double max_position_miss_m = 0;  ///< at the reference points, lead cart
  double max_heading_miss_rad = 0;
  bool ok = false;
  Reason reason = Reason::ok;
};
[[nodiscard]] ReferencePlan plan_reference_points(const TrainGeometry& g, const Pose& start,
                                                  const WheelSpeeds& w_start,
                                                  const std::vector<Waypoint>& points,
                                                  const SolverOptions& opt, double dt_s = 0.005);

}  // namespace argonaut::motion
