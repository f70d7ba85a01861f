// `argonaut listen --array FILE`: adds the sender's bearing to each decoded message, estimated by
// direction over exactly the message's span and tones (DESIGN.md section 2). Built when the
// direction module is (tools/argonaut/CMakeLists.txt selects this file or listen_plain.cpp).
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include <argonaut/direction.hpp>

#include "hearing_node.hpp"
#include "listen_hooks.hpp"

namespace argonaut::tools {

namespace {
struct DirectionState {
  std::string array_path;
  std::optional<direction::ArrayGeometry> geometry;
  std::unique_ptr<direction::CueLocator> locator;
  AudioHistory history{30.0};
};
}  // namespace

void add_listen_extras(CLI::App& cmd, ListenExtras& extras) {
  auto state = std::make_shared<DirectionState>();
  cmd.add_option("--array", state->array_path,
                 "Microphone array JSON (direction's format): add each sender's bearing "
                 "(robot frame, degrees) to the --json output");
  extras.prepare = [state] {
    if (!state->array_path.empty())
      state->geometry = direction::ArrayGeometry::from_json_file(state->array_path);
  };
  extras.begin_file = [state](audio::FileReader& reader) {
    state->locator.reset();
    state->history.reset(reader.channels(), reader.sample_rate_hz());
    if (!state->geometry) return;
    if (reader.channels() != state->geometry->size())
      throw std::invalid_argument("the input has " + std::to_string(reader.channels()) +
                                  " channels but the array has " +
                                  std::to_string(state->geometry->size()) + " microphones");
    state->locator = std::make_unique<direction::CueLocator>(
        *state->geometry, direction::CueLocator::default_config(reader.sample_rate_hz()));
  };
  extras.on_block = [state](const audio::BlockView& block) {
    if (state->locator) state->history.append(block);
  };
  extras.annotate = [state](const phonemes::Frame& f, nlohmann::json& j) {
    if (!state->locator || !f.ok) return;
    const direction::Cue cue = cue_from_frame(f);
    if (!state->history.covers(cue.first_frame, cue.end_frame)) return;
    if (auto b = state->history.locate(*state->locator, cue)) {
      j["bearing_deg"] = std::round(direction::rad_to_deg(b->azimuth_robot_rad) * 10) / 10;
      j["bearing_confidence"] = std::round(static_cast<double>(b->confidence) * 1000) / 1000;
    }
  };
}

}  // namespace argonaut::tools
