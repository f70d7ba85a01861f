// The one conversion from a decoded phoneme frame to direction's Cue (DESIGN.md section 2:
// phonemes' detection reaches direction as a Cue). listen --array, locate, demo, seek, the
// robot's hearing node (all through hearing_pipeline.hpp) and bench_direction use this function,
// so a bench measures the cue that ships. Header-only and pure: it needs only the two modules'
// headers.
#pragma once

#include <algorithm>

#include <argonaut/direction/events.hpp>
#include <argonaut/phonemes/frame.hpp>

namespace argonaut::tools {

/// The cue for frame `f` heard in a stream at `stream_rate_hz`: the frame's span, its band
/// (the top clamped to the stream's Nyquist frequency) and the profile's tone grid scaled by
/// the measured drift, so the bearing uses exactly the message's tones. Tones at or above
/// Nyquist (a profile meant for a faster rate, or a large drift) are dropped: they do not exist
/// in the stream. A frame without a rate counts on the stream's.
[[nodiscard]] inline direction::Cue cue_from_frame(const phonemes::Frame& f,
                                                   double stream_rate_hz) noexcept {
  const double nyquist_hz = 0.5 * stream_rate_hz;
  direction::Cue cue;
  cue.first_frame = f.first_frame;
  cue.end_frame = f.end_frame;
  cue.sample_rate_hz = f.sample_rate_hz > 0 ? f.sample_rate_hz : stream_rate_hz;
  cue.band_low_hz = f.band_low_hz;
  cue.band_high_hz = std::min(f.band_high_hz, nyquist_hz);
  if (f.profile) {
    const double scale = 1.0 + static_cast<double>(f.drift);
    for (std::size_t k = 0;
         k < f.profile->tone_count && cue.tone_count < direction::Cue::kMaxTones; ++k) {
      const double hz = f.profile->tone_hz(k) * scale;
      if (hz > 0 && hz < nyquist_hz) cue.tones_hz[cue.tone_count++] = static_cast<float>(hz);
    }
  }
  return cue;
}

}  // namespace argonaut::tools
