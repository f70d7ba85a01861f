#include "argonaut/direction/cue.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "frontend.hpp"

namespace argonaut::direction {

EstimatorConfig CueLocator::default_config(double sample_rate_hz) {
  EstimatorConfig c;
  c.sample_rate_hz = sample_rate_hz;
  c.frame_samples = 1024;
  c.hop_samples = 256;
  c.band_low_hz = 100;
  c.band_high_hz = std::min(16000.0, 0.45 * sample_rate_hz);
  return c;
}

CueLocator::CueLocator(const ArrayGeometry& geometry, const EstimatorConfig& config,
                       std::string_view estimator)
    : estimator_(make_estimator(estimator, geometry, config)), mount_(geometry.mount()) {}

CueLocator::~CueLocator() = default;

std::optional<BearingEvent> CueLocator::locate(const audio::BlockView& view, const Cue& cue) {
  if (cue.sample_rate_hz > 0 &&
      std::abs(cue.sample_rate_hz - view.sample_rate_hz) > 1e-6 * view.sample_rate_hz)
    throw std::invalid_argument("the cue counts frames at " + std::to_string(cue.sample_rate_hz) +
                                " Hz but the audio is at " + std::to_string(view.sample_rate_hz) +
                                " Hz");
  const std::int64_t v0 = view.first_frame;
  const std::int64_t v1 = v0 + static_cast<std::int64_t>(view.frames);
  const std::int64_t b = std::max(cue.first_frame, v0), e = std::min(cue.end_frame, v1);
  if (cue.end_frame <= cue.first_frame || e <= b)
    throw std::invalid_argument("the cue's span [" + std::to_string(cue.first_frame) + ", " +
                                std::to_string(cue.end_frame) + ") does not overlap the audio [" +
                                std::to_string(v0) + ", " + std::to_string(v1) + ")");
  Band band;
  band.low_hz = cue.band_low_hz;
  band.high_hz = cue.band_high_hz;
  const std::size_t tones = std::min(cue.tone_count, Cue::kMaxTones);
  if (tones > 0) band.tones_hz = std::span<const float>(cue.tones_hz, tones);
  const auto doas = estimator_->locate(view, static_cast<std::size_t>(b - v0),
                                       static_cast<std::size_t>(e - v0), band);
  if (doas.empty()) {
    last_doa_ = {};
    return std::nullopt;
  }
  last_doa_ = doas.front();
  Doa& d = last_doa_;
  // Narrowband SRP-PHAT has its own calibrated map: over a few hundred bins diffuse noise alone
  // reaches q 0.3-0.5 (more with fewer microphones), so the broadband map overrates middling q.
  if (tones > 0 && estimator_->name() == "SRP-PHAT")
    d.confidence = detail::cue_confidence_from_quality(d.quality, estimator_->geometry().size());
  BearingEvent ev;
  ev.first_frame = cue.first_frame;
  ev.sample_rate_hz = view.sample_rate_hz;
  ev.t = view.t0;
  ev.has_t = false;
  ev.azimuth_array_rad = d.azimuth_rad;
  ev.azimuth_robot_rad = static_cast<float>(array_to_robot(d.azimuth_rad, mount_));
  ev.confidence = d.confidence;
  ev.track = 0;
  ev.mirrored = d.mirrored;
  ev.level_db = estimator_->last_estimate().level_db;
  return ev;
}

std::optional<BearingEvent> CueLocator::locate(const audio::Buffer& buffer, const Cue& cue,
                                               std::int64_t buffer_first_frame) {
  const float* ptrs[kMaxMics] = {};
  if (buffer.channels() > kMaxMics)
    throw std::invalid_argument("the audio has " + std::to_string(buffer.channels()) +
                                " channels, more than any array");
  for (std::size_t c = 0; c < buffer.channels(); ++c) ptrs[c] = buffer.channel[c].data();
  audio::BlockView v;
  v.channel = std::span<const float* const>(ptrs, buffer.channels());
  v.frames = buffer.frames();
  v.sample_rate_hz = buffer.sample_rate_hz;
  v.first_frame = buffer_first_frame;
  return locate(v, cue);
}

std::optional<BearingEvent> locate_cue(const audio::BlockView& view, const Cue& cue,
                                       const ArrayGeometry& geometry) {
  CueLocator l(geometry, CueLocator::default_config(view.sample_rate_hz));
  return l.locate(view, cue);
}

std::optional<BearingEvent> locate_cue(const audio::Buffer& buffer, const Cue& cue,
                                       const ArrayGeometry& geometry,
                                       std::int64_t buffer_first_frame) {
  CueLocator l(geometry, CueLocator::default_config(buffer.sample_rate_hz));
  return l.locate(buffer, cue, buffer_first_frame);
}

}  // namespace argonaut::direction
