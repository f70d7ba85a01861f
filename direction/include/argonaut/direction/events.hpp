// Direction's event types, std types only: motion links these (argonaut::direction_events)
// without audio, FFTW, Eigen or Boost (DESIGN.md section 2).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>

namespace argonaut::direction {

/// One bearing of one tracked source.
struct BearingEvent {
  std::int64_t first_frame = 0;               ///< sample index of the first frame the estimate used
  double sample_rate_hz = 0;                  ///< of the stream first_frame counts in
  std::chrono::steady_clock::time_point t{};  ///< device time, when the source had one
  bool has_t = false;
  float azimuth_array_rad = 0;  ///< in array frame A, counter-clockwise from +x_A, (-pi, pi]
  float azimuth_robot_rad = 0;  ///< in robot base frame B (mounting pose applied), (-pi, pi]
  float confidence = 0;         ///< [0, 1], calibrated against error (docs/DIRECTION.md)
  std::uint8_t track = 0;       ///< stays the same across events for one source
  bool mirrored = false;        ///< a 2-microphone array cannot tell front from back
  float level_db = 0;           ///< received level (dB re full scale), for range estimation

  /// Time of the event in seconds on the stream's sample clock.
  [[nodiscard]] double time_s() const noexcept {
    return sample_rate_hz > 0 ? static_cast<double>(first_frame) / sample_rate_hz : 0.0;
  }
};

/// What phonemes' detector tells direction about a decoded message: where it is in the stream
/// and which tones it used, so the bearing is estimated over exactly that span and band.
struct Cue {
  static constexpr std::size_t kMaxTones = 128;
  std::int64_t first_frame = 0;  ///< in the same stream's sample clock as the audio blocks
  std::int64_t end_frame = 0;    ///< one past the last frame
  double sample_rate_hz = 0;
  double band_low_hz = 0;  ///< the band the message occupies
  double band_high_hz = 0;
  std::size_t tone_count = 0;
  float tones_hz[kMaxTones] = {};  ///< the tones actually received (after offset correction)
};

}  // namespace argonaut::direction
