// Sound seeking (DESIGN.md sections 1 and 3): robot-frame bearings from direction, turned into
// world-frame rays with the odometry at each event's time, triangulated (and ranged from the
// received level when the source level is known), a smooth two-spiral path to a stand-off point,
// re-planned as bearings arrive, slowing to a stop at the set distance.
#pragma once

#include <array>
#include <cstddef>
#include <optional>

#include "argonaut/direction/events.hpp"
#include "argonaut/motion/controller.hpp"
#include "argonaut/motion/solver.hpp"

namespace argonaut::motion {

struct SeekingConfig {
  DriveGeometry geometry{};
  WheelLimits limits{};
  double cruise_m_s = 0.3;
  double stop_distance_m = 0.5;        ///< stand-off from the source
  double min_confidence = 0.3;         ///< bearings below are rejected
  double max_age_s = 1.5;              ///< bearings older than this (event time vs now) are stale
  double gate_rad = 0.35;              ///< a bearing this far from the estimate contradicts it
  int contradictions_to_reset = 3;     ///< consecutive contradictions that mean the source moved
  double min_spread_rad = 0.05;        ///< angular spread of rays needed to triangulate
  double min_baseline_m = 0.2;         ///< spread of the ray origins needed to triangulate
  double max_wheel_accel_rad_s2 = 40;  ///< command slew limit per wheel
  double replan_shift_m = 0.05;        ///< re-plan when the estimate moves more than this
  std::optional<double> source_level_db;  ///< level at 1 m (same scale as level_db): ranging
  double control_period_s = 0.02;
  // Homing that goes straight (issue 14). Constants fitted on tools/bench-homing.sh seeds
  // 1000-1049 only (scored on 1-50, docs/MOTION.md "Homing").
  double approach_offset_rad = 0.35;  ///< until fixed, the source is kept this far off the heading
  double bearing_sigma_rad = 0.035;   ///< bearing noise assumed by the estimator (robust scale)
  double fix_sigma_fraction = 0.4;    ///< fixed when range sd <= this x distance to go + 5 cm
  double max_turn_rate_rad_s = 3.5;   ///< steering before the fix
  /// Rays count less with age (weight exp(-age / this)): odometry heading drifts with distance
  /// (a 1 % wheel-radius error: ~2 degrees per 0.9 m), so old rays disagree with new ones.
  double ray_memory_s = 3.5;
  /// @throws std::invalid_argument for bad geometry, limits, non-positive distances/speeds,
  /// a confidence outside [0, 1], negative spreads/shifts, contradictions_to_reset < 1, or a
  /// non-finite source level.
  void validate() const;
};

struct SeekingCounters {
  unsigned accepted = 0, stale = 0, low_confidence = 0, contradictory = 0, resets = 0, replans = 0,
           plan_failures = 0;
  unsigned invalid = 0;  ///< events or ticks refused for a non-finite value (pose, time, bearing)
};

enum class SeekPhase { waiting, bearing_only, homing, arrived };

class SoundSeeking {
 public:
  /// @throws std::invalid_argument (SeekingConfig::validate).
  explicit SoundSeeking(const SeekingConfig& config);
  /// A new bearing with the odometry pose at the event's time; now_s on the event's clock
  /// (BearingEvent::time_s()). Returns the command for now. noexcept; rejections are counted
  /// (a non-finite bearing, confidence, level or pose in `invalid`).
  WheelCommand update(const direction::BearingEvent& event, const Pose& odometry_at_event,
                      double now_s) noexcept;
  /// Control tick with the current odometry pose. A non-finite pose or time is refused: zero
  /// wheels, stop set, status says why, counted in `invalid`.
  WheelCommand step(const Pose& odometry_now, double now_s) noexcept;
  [[nodiscard]] std::optional<Point> source_estimate() const noexcept { return estimate_; }
  [[nodiscard]] SeekPhase phase() const noexcept { return phase_; }
  [[nodiscard]] const SeekingCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const Trajectory& plan() const noexcept { return plan_; }
  /// Standard deviation of the estimate's range from the latest ray's origin (m; infinite
  /// without an estimate): the homing plan starts once it is small against the distance to go.
  [[nodiscard]] double range_sigma_m() const noexcept { return range_sigma_m_; }
  [[nodiscard]] bool fixed() const noexcept { return fixed_; }

 private:
  struct Ray {
    double ox, oy, angle, weight, range;  // range < 0: unknown
    double t_s;                           // the event's time
  };
  void triangulate(double now_s) noexcept;
  [[nodiscard]] Pose stand_off_goal(const Pose& pose, double radius_m) const noexcept;
  WheelCommand steer(const Pose& pose, double now_s) noexcept;
  void replan(const Pose& pose, double now_s) noexcept;
  WheelCommand slew(WheelSpeeds w, double now_s) noexcept;
  SeekingConfig c_;
  TrackingController ctl_;
  static constexpr std::size_t kRays = 16;
  std::array<Ray, kRays> rays_{};
  std::size_t ray_count_ = 0, ray_next_ = 0;
  std::optional<Point> estimate_, planned_for_;
  double last_bearing_world_ = 0;
  bool have_bearing_ = false;
  int contradictions_ = 0;
  SeekPhase phase_ = SeekPhase::waiting;
  SeekingCounters counters_;
  Trajectory plan_;
  double plan_t0_s_ = 0;
  Pose last_pose_{};
  WheelSpeeds last_cmd_{};
  double last_cmd_t_s_ = 0;
  bool have_cmd_t_ = false;
  double range_sigma_m_ = 1e300;
  bool fixed_ = false;
  // the previous solution's information (sum of w j j'), carried at half weight as a prior: a
  // ray set gone parallel (the straight run in) cannot drag the estimate along the ray
  double prior_h11_ = 0, prior_h12_ = 0, prior_h22_ = 0;
  double side_ = 0;  // +1: the source is kept on the left until fixed, -1 on the right
};

}  // namespace argonaut::motion
