// The tracker: one identity per source, a new identity per new sound event, and the robot's own
// rotation taken out using its yaw over time.
//
// Frames: estimators give azimuths in the array frame A; the mounting pose (yaw) turns them into
// the robot frame B; the robot's yaw from odometry (plain samples: stream time, yaw) turns them
// into the odometry frame W, where a still source stays still while the robot turns. Each track
// is a constant-angular-velocity Kalman filter in W; events come out in A and B at the time of
// the estimate (events.hpp). A track that is not heard for max_silence_s ends; the next sound
// from there starts a new track with a new identity.
//
// For a linear array (a pair) every detection has a mirror image about the array axis; the
// tracker associates whichever of the two lies closer to a track, so as the robot turns the
// true side can win. Events still carry mirrored = true.
//
// Real-time safe after construction: bounded storage, no allocation, no exception.
#pragma once

#include <cstddef>
#include <cstdint>
#include <numbers>
#include <span>

#include "argonaut/direction/estimator.hpp"
#include "argonaut/direction/events.hpp"
#include "argonaut/direction/geometry.hpp"

namespace argonaut::direction {

inline constexpr std::size_t kMaxTracks = 16;

struct TrackerConfig {
  double gate_rad = 15 * std::numbers::pi / 180;  ///< association gate (plus 3 sigma)
  double max_silence_s = 0.5;                     ///< a track unheard this long ends
  double min_confidence_start = 0.3;    ///< a detection starts a track from this confidence
  double min_confidence_update = 0.05;  ///< weaker detections are ignored
  std::size_t max_tracks = 8;           ///< <= kMaxTracks
  std::size_t hits_to_confirm = 2;      ///< a track emits events from its n-th detection on
  double angle_noise_rad = 2.0 * std::numbers::pi / 180;  ///< measurement sigma at confidence 1
  double accel_noise_rad_s2 = 3.0;  ///< process noise: angular acceleration sigma
};

/// One tracked source, in the odometry frame W.
struct Track {
  std::uint8_t id = 0;
  double azimuth_w_rad = 0;  ///< (-pi, pi]
  double rate_rad_s = 0;
  double p_aa = 0, p_ar = 0, p_rr = 0;  ///< covariance of (azimuth, rate)
  double first_s = 0, last_s = 0;       ///< stream times of the first and latest detection
  std::uint32_t hits = 0;
  float confidence = 0;       ///< latest detection's confidence
  float mean_confidence = 0;  ///< average over the track's detections
  bool mirrored = false;
};

class Tracker {
 public:
  /// @throws std::invalid_argument if config.max_tracks is 0 or above kMaxTracks.
  explicit Tracker(const ArrayGeometry& geometry, const TrackerConfig& config = {});

  /// Robot yaw (radians, counter-clockwise, odometry frame) at stream time t_s (seconds on the
  /// audio's sample clock). Samples must come in increasing time; the last 256 are kept and
  /// interpolated (unwrapped). With none, the yaw is 0.
  void add_yaw(double t_s, double yaw_rad) noexcept;
  [[nodiscard]] double yaw_at(double t_s) const noexcept;

  /// Takes one hop's Estimate, writes one BearingEvent per confirmed track detected in it (at
  /// most out.size()) and returns how many. Ends stale tracks.
  std::size_t update(const Estimate& estimate, std::span<BearingEvent> out) noexcept;

  /// The live tracks.
  [[nodiscard]] std::span<const Track> tracks() const noexcept { return {tracks_, count_}; }
  /// Identities handed out so far (identity switches are counted against this in tests).
  [[nodiscard]] std::uint32_t tracks_started() const noexcept { return started_; }
  /// Azimuths of a track in B and A at stream time t_s.
  [[nodiscard]] double robot_azimuth(const Track& track, double t_s) const noexcept;
  [[nodiscard]] double array_azimuth(const Track& track, double t_s) const noexcept;
  void reset() noexcept;

 private:
  void predict(Track& t, double dt) const noexcept;
  void correct(Track& t, double z_w, double sigma) const noexcept;

  TrackerConfig config_;
  MountPose mount_;
  bool linear_ = false;
  double axis_a_rad_ = 0;
  Track tracks_[kMaxTracks]{};
  std::size_t count_ = 0;
  std::uint32_t started_ = 0;
  std::uint8_t next_id_ = 1;
  double last_t_ = 0;
  bool have_t_ = false;
  static constexpr std::size_t kYawSamples = 256;
  double yaw_t_[kYawSamples]{};
  double yaw_v_[kYawSamples]{};  // unwrapped
  std::size_t yaw_n_ = 0, yaw_head_ = 0;
};

}  // namespace argonaut::direction
