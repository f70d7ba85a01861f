// listen with the direction module: `--array A.json` adds the bearing of each message's sender
// (DESIGN.md section 2: phonemes' detection reaches direction as a Cue, estimated over exactly
// the frame's span and tones, from the same multichannel audio).
//
// The bearings come from the hearing pipeline (hearing_pipeline.hpp) that demo, seek and the
// robot run: the same cue and locator for the same frame.
//
// Memory: a ring holding the last `--array-window` seconds (default 20 s) of every channel (no
// longer than the file). A frame is reported when its last symbol has been read, so its whole
// span is in the ring unless its airtime (plus the receiver's latency) exceeds the window; then
// only the overlap (its end) is used ("bearing_partial": true), and a frame entirely older than
// the ring gets "bearing_deg": null.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <argonaut/direction.hpp>

#include "command.hpp"
#include "hearing_pipeline.hpp"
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
  // The hearing pipeline without a receiver (listen runs its own): the history ring, the
  // frame-to-Cue conversion and the CueLocator that demo, seek and the robot use.
  std::unique_ptr<HearingPipeline> pipeline;

  void begin(const BlockSource& source) {
    pipeline.reset();
    if (!geometry) return;
    if (source.channels() != geometry->size())
      throw std::invalid_argument("the audio has " + std::to_string(source.channels()) +
                                  " channel(s) but the array " + array_path + " describes " +
                                  std::to_string(geometry->size()) +
                                  " microphones (one channel per microphone, in the same order)");
    HearingConfig cfg;
    cfg.locate = LocateFrames::every;
    cfg.estimator = estimator;
    cfg.temperature_c = temperature_c;
    cfg.history_s = window_s;
    cfg.frames_hint = source.frames_hint();
    pipeline = std::make_unique<HearingPipeline>(source.sample_rate_hz(), *geometry, cfg);
  }

  void block(const audio::BlockView& v) {
    if (pipeline) pipeline->process(v);
  }

  void annotate(const phonemes::Frame& f, nlohmann::json& j) {
    if (!pipeline) return;
    j["bearing_frame"] = frame;
    const Located where = pipeline->locate(f);
    if (where.partial) j["bearing_partial"] = true;  // the frame outlasted the window
    const std::optional<direction::BearingEvent>& ev = where.bearing;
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
