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
// Detection: a hop's directions are taken only when the hop holds a sound. The tracker keeps
// the hop level's noise floor (what the array hears when no source sounds: it follows the
// level down at once and up slowly while nothing is detected) and takes a direction when the
// level stands detect_margin_db above that floor at confidence >= min_confidence_update, or
// 2 dB above it from sure_confidence up. Until the level has moved by the margin either way (a
// file that starts with a source, or noise that never changes), the floor is not known and
// every direction counts as before. A new track emits nothing until hits_to_confirm
// detections have fed it (a tentative track missed for tentative_silence_s ends), and a track
// emits only on the hops whose directions it takes: in silence nothing is printed.
// Why the level and not the map: diffuse noise (pink in most rooms) is coherent at low
// frequencies, so SRP-PHAT finds peaks in it at confidence 0.3-0.75 with a pair; its level, in
// a given room, changes by +-2 dB, while a source 10 dB above it stands out in every hop.
//
// Time: the estimator's covariance is an exponential average, so each estimate describes the
// sound some measurement_delay_s before the hop's time stamp; the tracker files it at that
// time and reports each bearing predicted forward (constant angular rate) to the hop's time,
// so a moving source's bearing does not trail it.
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
  double max_silence_s = 0.5;  ///< a track unheard this long ends (it coasts, silent, until then)
  /// A moving track (rate above 10 deg/s, known from at least 10 detections) coasts this long:
  /// two sources crossing hide one another for a few hundred milliseconds.
  double max_coast_s = 1.0;
  double min_confidence_start = 0.3;    ///< a detection starts a track from this confidence
  double min_confidence_update = 0.05;  ///< weaker detections are ignored
  std::size_t max_tracks = 8;           ///< <= kMaxTracks
  std::size_t hits_to_confirm = 2;      ///< a track emits events from its n-th detection on
  double angle_noise_rad = 2.0 * std::numbers::pi / 180;  ///< measurement sigma at confidence 1
  double accel_noise_rad_s2 = 1.5;  ///< process noise: angular acceleration sigma
  /// How long before the hop's time stamp its estimate's sound lies on average (the mean age of
  /// the estimator's exponentially averaged covariance; for_estimator() computes it). The
  /// default suits the default EstimatorConfig (hop 768 at 48 kHz, integration 60 ms).
  double measurement_delay_s = 0.052;
  /// Level gate (see the header comment): a direction counts when the hop's level is this far
  /// above the noise floor. <= 0 turns the gate off (every direction counts).
  double detect_margin_db = 4.0;
  double sure_confidence = 0.95;  ///< counts from 2 dB above the floor (a steady, clean source)
  double floor_time_constant_s = 1.0;  ///< the floor follows silent hops' level this fast
  double floor_rise_db_s = 0.1;        ///< and creeps up this fast under a detected sound
  double tentative_silence_s = 0.05;   ///< an unconfirmed track unheard this long ends
  /// A direction this close to a live track (that took another direction in the same hop) does
  /// not start a track: a second peak of one source, or its reflection.
  double birth_exclusion_rad = 20 * std::numbers::pi / 180;
  /// Two tracks this close (or mirror images of each other, for a linear array) whose rates
  /// differ by less than merge_rate_rad_s (or their uncertainty) are one source: the younger
  /// is merged into the older.
  double merge_rad = 15 * std::numbers::pi / 180;
  double merge_rate_rad_s = 0.35;

  /// The defaults, with what the tracker needs to know of the estimator that feeds it.
  [[nodiscard]] static TrackerConfig for_estimator(const EstimatorConfig& estimator);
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
  float level_db = 0;  ///< mean level (Estimate::level_db) of the hops that fed it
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
  /// The hop level's noise floor (dB, as Estimate::level_db) and whether it is known yet.
  [[nodiscard]] double noise_floor_db() const noexcept { return floor_db_; }
  [[nodiscard]] bool noise_floor_known() const noexcept { return floor_known_; }
  /// Azimuths of a track in B and A at stream time t_s.
  [[nodiscard]] double robot_azimuth(const Track& track, double t_s) const noexcept;
  [[nodiscard]] double array_azimuth(const Track& track, double t_s) const noexcept;
  void reset() noexcept;

 private:
  void predict(Track& t, double dt) const noexcept;
  void correct(Track& t, double z_w, double sigma) const noexcept;
  /// Updates the noise floor with this hop's level; true when the level gate passes.
  bool level_gate(double level_db, double t_s, bool sure) noexcept;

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
  double floor_db_ = 0, floor_first_db_ = 0, last_level_t_ = 0;
  bool have_floor_ = false, floor_known_ = false;
  static constexpr std::size_t kYawSamples = 256;
  double yaw_t_[kYawSamples]{};
  double yaw_v_[kYawSamples]{};  // unwrapped
  std::size_t yaw_n_ = 0, yaw_head_ = 0;
};

}  // namespace argonaut::direction
