// The bearing of a decoded phoneme message's sender (DESIGN.md section 2): phonemes' receiver
// says where the message is in the stream and which tones it used (a Cue, events.hpp); tools
// passes the Cue and the same multichannel audio here, and direction estimates the bearing over
// exactly that span and band.
//
//   // once, at set-up (allocates):
//   direction::CueLocator locator(geometry, direction::CueLocator::default_config(48000));
//   // per decoded message (no allocation):
//   if (auto bearing = locator.locate(audio_view, frame.cue))
//     print(bearing->azimuth_robot_rad, bearing->confidence);
//
// The view must hold the cue's span (or part of it: the overlap is used) on the same sample
// clock: view.first_frame and cue.first_frame count in the same stream. When cue.tone_count > 0
// only the FFT bins within one bin (about 47 Hz at 48 kHz) of the tones are used (narrowband);
// otherwise the band [band_low_hz, band_high_hz]. The estimator is SRP-PHAT unless another is
// named. The result has track 0 (the tracker is not involved), first_frame = cue.first_frame,
// mirrored = true for a linear array, and the mounting pose applied for azimuth_robot_rad.
// Confidence: narrowband SRP-PHAT (cue.tone_count > 0, the default estimator) uses the cue path's
// own calibrated map, fitted on phoneme messages (docs/DIRECTION.md, "Confidence"); other
// estimators and band-only cues keep the broadband streaming map.
#pragma once

#include <memory>
#include <optional>
#include <string_view>

#include "argonaut/audio/block.hpp"
#include "argonaut/direction/estimator.hpp"
#include "argonaut/direction/events.hpp"
#include "argonaut/direction/geometry.hpp"

namespace argonaut::direction {

class CueLocator {
 public:
  /// A configuration for cues at `sample_rate_hz`: 1024-sample frames, hop 256, band 100 Hz to
  /// min(16 kHz, 0.45 rate).
  [[nodiscard]] static EstimatorConfig default_config(double sample_rate_hz);

  /// @throws std::invalid_argument for a bad configuration or estimator name.
  explicit CueLocator(const ArrayGeometry& geometry, const EstimatorConfig& config,
                      std::string_view estimator = "SRP-PHAT");
  ~CueLocator();

  /// The bearing of the cue's sender, or nothing when the span holds no usable sound (silence,
  /// NaN, dead microphones, no confident peak). No allocation.
  /// @throws std::invalid_argument when the view's channel count differs from the array's, its
  /// rate from the cue's or the configuration's, or the cue's span does not overlap the view.
  [[nodiscard]] std::optional<BearingEvent> locate(const audio::BlockView& view, const Cue& cue);
  /// The same for a whole buffer whose frame 0 is stream frame `buffer_first_frame`.
  [[nodiscard]] std::optional<BearingEvent> locate(const audio::Buffer& buffer, const Cue& cue,
                                                   std::int64_t buffer_first_frame = 0);
  [[nodiscard]] const Estimator& estimator() const noexcept { return *estimator_; }
  /// The direction behind the last locate() result (its raw quality; confidence as reported),
  /// all zero when it found nothing.
  [[nodiscard]] const Doa& last_doa() const noexcept { return last_doa_; }

 private:
  std::unique_ptr<Estimator> estimator_;
  MountPose mount_;
  Doa last_doa_{};
};

/// One-shot convenience (allocates a CueLocator each call: use CueLocator for many cues).
/// @throws std::invalid_argument as CueLocator::locate().
[[nodiscard]] std::optional<BearingEvent> locate_cue(const audio::BlockView& view, const Cue& cue,
                                                     const ArrayGeometry& geometry);
[[nodiscard]] std::optional<BearingEvent> locate_cue(const audio::Buffer& buffer, const Cue& cue,
                                                     const ArrayGeometry& geometry,
                                                     std::int64_t buffer_first_frame = 0);

}  // namespace argonaut::direction
