// Control (paper section 4): the direction-tracking controller (9)-(10) with feed-forward of the
// trajectory's rotation rate, the corrected (11) (ERRATA 6), look-ahead position feedback from
// an external pose source, and per-wheel limits that keep the commanded curvature.
// A closed-loop simulator runs it against a plant with radius errors, slip and noise.
#pragma once

#include <cstdint>
#include <vector>

#include "argonaut/motion/spiral.hpp"

namespace argonaut::motion {

struct ControllerConfig {
  double k1_1_s = 6.0;                ///< linear branch of f in (9): omega correction k1 |da|
  double k2_rad_s = 1.5;              ///< square-root branch of (9): k2 sqrt(|da|)
  double epsilon_rad = 0.15;          ///< (10): full speed below eps, v0/4 below 3 eps, 0 beyond
  double lookahead_m = 0.25;          ///< look-ahead distance for the position feedback
  double lateral_integral_1_s = 0.6;  ///< integral action on the cross-track error (1/s)
  double along_gain_1_s = 2.0;        ///< speed correction per metre of along-track error
  bool position_feedback = true;      ///< false: pure direction tracker (heading only)
  /// @throws std::invalid_argument for negative/non-finite gains or eps <= 0.
  void validate() const;
};

/// Tracks a Trajectory. step() is RT-safe: no allocation, noexcept.
class TrackingController {
 public:
  /// @throws std::invalid_argument for bad geometry, limits, config or period dt_s <= 0.
  TrackingController(const DriveGeometry& g, const WheelLimits& limits,
                     const ControllerConfig& config, double dt_s);
  /// Command for the period [t, t + dt] from the measured (or estimated) pose at t.
  /// A non-finite pose, time or reference state is refused: zero wheels, stop set, and the
  /// reason in `status` (the integral state is left as it was).
  [[nodiscard]] WheelCommand step(const Trajectory& ref, double t_s, const Pose& measured) noexcept;
  void reset() noexcept { integral_m_s_ = 0; }
  /// The shaped heading correction of (9), smoothed near zero (see MOTION.md): for
  /// |x| >= x0 it is max(k1 x, k2 sqrt x) exactly; below x0 the square-root branch is replaced
  /// by its chord k2 x / sqrt(x0), with x0 = (2 k2 dt)^2, so the loop gain per period stays
  /// <= 1/2 and the command cannot chatter as the error goes to zero.
  [[nodiscard]] double shaped(double abs_err_rad) const noexcept;
  [[nodiscard]] double smoothing_rad() const noexcept { return x0_; }

 private:
  DriveGeometry g_;
  WheelLimits limits_;
  ControllerConfig c_;
  double dt_s_;
  double x0_;
  double integral_m_s_ = 0;
};

/// Plant imperfections for the closed-loop simulator.
struct PlantModel {
  double left_radius_error = 0;  ///< relative: actual r = nominal (1 + e)
  double right_radius_error = 0;
  double slip = 0;               ///< fraction of wheel rotation lost (0..1), both wheels
  double wheel_noise_rad_s = 0;  ///< white noise on the executed wheel speeds
  double localiser_noise_m = 0;  ///< external pose noise (std dev)
  double localiser_noise_rad = 0;
  bool external_localiser = true;  ///< false: feed back odometry (nominal radius, no slip)
  std::uint32_t seed = 1;
};

struct SimSample {
  double t_s;
  Pose truth;
  Pose reference;
  WheelSpeeds command;
  double cross_track_m;
};

struct SimResult {
  std::vector<SimSample> samples;
  double rms_cross_track_m = 0;
  double max_cross_track_m = 0;
  double max_tracking_error_m = 0;  ///< max |truth - reference| at the same time
  double steady_cross_track_m = 0;  ///< max |cross-track| over the last quarter of the run
  double max_wheel_rad_s = 0;
  double final_position_error_m = 0;
  double odometry_drift_m = 0;        ///< |odometry - truth| at the end
  double max_command_jump_rad_s = 0;  ///< largest change of a wheel command between periods
};

/// Most periods simulate_closed_loop runs (it keeps one SimSample per period: <= ~80 MB).
inline constexpr long kMaxClosedLoopSteps = 1'000'000;

/// Runs the controller at period dt_s over the trajectory (plus settle_s at its end).
/// @throws std::invalid_argument for bad inputs: non-finite or negative settle time or noise,
/// slip outside [0, 1), radius errors <= -1, a non-finite start, or more than
/// kMaxClosedLoopSteps periods.
[[nodiscard]] SimResult simulate_closed_loop(const DriveGeometry& g, const Trajectory& ref,
                                             const WheelLimits& limits,
                                             const ControllerConfig& config,
                                             const PlantModel& plant, double dt_s,
                                             double settle_s = 0, const Pose* start = nullptr);

}  // namespace argonaut::motion
