// listen with the direction module: `--array A.json` adds the bearing of each message's sender
// (DESIGN.md section 2: phonemes' detection reaches direction as a Cue, estimated over exactly
// the frame's span and tones, from the same multichannel audio).
//
// Memory: a ring holding the last `--array-window` seconds (default 20 s) of every channel. A
// frame is reported when its last symbol has been read, so its whole span is in the ring unless
// its airtime (plus the receiver's latency) exceeds the window; then only the overlap (its end)
// is used, and a frame entirely older than the ring gets "bearing_deg": null.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <argonaut/direction.hpp>

#include "command.hpp"
#include "listen_hooks.hpp"

namespace argonaut::tools {
namespace {

struct DirectionState {
  std::string array_path;
  std::string estimator = "SRP-PHAT";
  std::string frame = "robot";
  double window_s = 20;
  double temperature_c = 20;

  std::unique_ptr<direction::ArrayGeometry> geometry;
  std::unique_ptr<direction::CueLocator> locator;
  // Ring of the last `capacity` frames of every channel; written_ frames seen in total.
  std::vector<std::vector<float>> ring;
  std::size_t capacity = 0;
  std::int64_t first_frame = 0;  ///< stream index of the first frame read
  std::int64_t written = 0;      ///< frames appended
  double rate_hz = 0;
  audio::Buffer scratch;  ///< the cue's span, unwrapped (grown to the longest span seen)

  void begin(const BlockSource& reader) {
    locator.reset();
    if (!geometry) return;
    if (reader.channels() != geometry->size())
      throw std::invalid_argument("the audio has " + std::to_string(reader.channels()) +
                                  " channel(s) but the array " + array_path + " describes " +
                                  std::to_string(geometry->size()) +
                                  " microphones (one channel per microphone, in the same order)");
    rate_hz = reader.sample_rate_hz();
    direction::EstimatorConfig cfg = direction::CueLocator::default_config(rate_hz);
    cfg.temperature_c = temperature_c;
    if (rate_hz < 24000) cfg.frame_samples = 512;
    locator = std::make_unique<direction::CueLocator>(*geometry, cfg, estimator);
    capacity = static_cast<std::size_t>(std::ceil(window_s * rate_hz));
    const auto known = static_cast<std::size_t>(reader.frames_hint());
    if (known > 0 && known < capacity) capacity = known;  // a short file fits whole
    ring.assign(geometry->size(), std::vector<float>(capacity, 0.0f));
    written = 0;
    first_frame = -1;
  }

  void block(const audio::BlockView& v) {
    if (!locator) return;
    if (first_frame < 0) first_frame = v.first_frame - written;
    for (std::size_t c = 0; c < ring.size(); ++c) {
      const float* src = v.channel[c];
      std::size_t n = v.frames, off = 0;
      if (n > capacity) {  // only the newest `capacity` frames matter
        off = n - capacity;
      }
      std::size_t pos = static_cast<std::size_t>((written + static_cast<std::int64_t>(off)) %
                                                  static_cast<std::int64_t>(capacity));
      for (std::size_t i = off; i < n;) {
        const std::size_t run = std::min(n - i, capacity - pos);
        std::copy(src + i, src + i + run, ring[c].begin() + static_cast<std::ptrdiff_t>(pos));
        i += run;
        pos = (pos + run) % capacity;
      }
    }
    written += static_cast<std::int64_t>(v.frames);
  }

  void annotate(const phonemes::Frame& f, nlohmann::json& j) {
    if (!locator) return;
    direction::Cue cue;
    cue.first_frame = f.first_frame;
    cue.end_frame = f.end_frame;
    cue.sample_rate_hz = f.sample_rate_hz > 0 ? f.sample_rate_hz : rate_hz;
    cue.band_low_hz = f.band_low_hz;
    cue.band_high_hz = std::min(f.band_high_hz, 0.5 * rate_hz);
    if (f.profile) {
      const double scale = 1.0 + static_cast<double>(f.drift);
      for (std::size_t k = 0; k < f.profile->tone_count && cue.tone_count < direction::Cue::kMaxTones;
           ++k) {
        const double hz = f.profile->tone_hz(k) * scale;
        if (hz > 0 && hz < 0.5 * rate_hz) cue.tones_hz[cue.tone_count++] = static_cast<float>(hz);
      }
    }
    j["bearing_frame"] = frame;
    // The ring holds stream frames [held0, held1).
    const std::int64_t held1 = first_frame + written;
    const std::int64_t held0 = held1 - std::min<std::int64_t>(written, static_cast<std::int64_t>(capacity));
    const std::int64_t b = std::max(cue.first_frame, held0), e = std::min(cue.end_frame, held1);
    std::optional<direction::BearingEvent> ev;
    if (e > b) {
      const std::size_t n = static_cast<std::size_t>(e - b);
      if (scratch.channels() != ring.size() || scratch.frames() < n)
        scratch = audio::Buffer(ring.size(), n, rate_hz);
      for (std::size_t c = 0; c < ring.size(); ++c) {
        std::size_t pos = static_cast<std::size_t>((b - first_frame) % static_cast<std::int64_t>(capacity));
        for (std::size_t i = 0; i < n;) {
          const std::size_t run = std::min(n - i, capacity - pos);
          std::copy(ring[c].begin() + static_cast<std::ptrdiff_t>(pos),
                    ring[c].begin() + static_cast<std::ptrdiff_t>(pos + run),
                    scratch.channel[c].begin() + static_cast<std::ptrdiff_t>(i));
          i += run;
          pos = (pos + run) % capacity;
        }
      }
      const float* ptrs[direction::kMaxMics] = {};
      for (std::size_t c = 0; c < ring.size(); ++c) ptrs[c] = scratch.channel[c].data();
      audio::BlockView view;
      view.channel = std::span<const float* const>(ptrs, ring.size());
      view.frames = n;
      view.sample_rate_hz = rate_hz;
      view.first_frame = b;
      ev = locator->locate(view, cue);
      if (b > cue.first_frame) j["bearing_partial"] = true;  // the frame outlasted the window
    }
    if (!ev) {
      j["bearing_deg"] = nullptr;
      j["bearing_confidence"] = 0.0;
      return;
    }
    const double az = direction::rad_to_deg(frame == "robot" ? ev->azimuth_robot_rad
                                                             : ev->azimuth_array_rad);
    j["bearing_deg"] = std::round(az * 100) / 100;
    j["bearing_confidence"] = std::round(static_cast<double>(ev->confidence) * 1000) / 1000;
    if (ev->mirrored) j["bearing_mirrored"] = true;
  }
};

}  // namespace

void add_listen_extras(CLI::App& cmd, ListenExtras& extras) {
  auto state = std::make_shared<DirectionState>();
  cmd.add_option("--array", state->array_path,
                 "Array geometry JSON ({\"mics\": [[x, y, z], ...], \"mount\": {...}}): with "
                 "--json, adds each sender's bearing_deg and bearing_confidence (the input needs "
                 "one channel per microphone)");
  cmd.add_option("--estimator", state->estimator,
                 "Bearing estimator with --array: SRP-PHAT, GCC-PHAT, MUSIC or NormMUSIC")
      ->check(kEstimatorNames)
      ->capture_default_str();
  cmd.add_option("--bearing-frame", state->frame,
                 "Frame of bearing_deg: robot (array mounting pose applied) or array")
      ->check(CLI::IsMember({"array", "robot"}))
      ->capture_default_str();
  cmd.add_option("--array-window", state->window_s,
                 "Seconds of audio kept for bearings (longer frames use their last part)")
      // At most a minute: the ring is allocated when the stream's length is unknown (stdin).
      ->check(finite_range(1, 60, "s"))
      ->capture_default_str();
  cmd.add_option("--temperature", state->temperature_c, "Air temperature for --array, degC")
      ->check(finite_range(-50, 60, "degC"))
      ->capture_default_str();
  extras.prepare = [state, &extras] {
    if (state->array_path.empty()) return;
    extras.hear_first_channel = true;  // the array's channels are one source's microphones
    // An unreadable or refused array file (malformed, or wider than the 48 kHz frames allow:
    // direction::max_aperture_m()) is an input error (exit 1); the estimator's name was
    // checked when parsing.
    reading_input([&] {
      state->geometry = std::make_unique<direction::ArrayGeometry>(
          direction::ArrayGeometry::from_json_file(state->array_path));
      (void)direction::make_estimator(state->estimator, *state->geometry,
                                      direction::CueLocator::default_config(48000));
    });
  };
  extras.begin_file = [state](const BlockSource& r) { state->begin(r); };
  extras.on_block = [state](const audio::BlockView& v) { state->block(v); };
  extras.annotate = [state](const phonemes::Frame& f, nlohmann::json& j) { state->annotate(f, j); };
  extras.annotate_text = false;
}

}  // namespace argonaut::tools
