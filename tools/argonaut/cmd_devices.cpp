// argonaut devices: the audio devices PortAudio sees, with the index and name --device takes.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include <argonaut/audio/live.hpp>

#include "command.hpp"

namespace argonaut::tools {
namespace {

int run_devices(bool json) {
  // A PortAudio that cannot initialise is a runtime error (exit 1): DeviceError says why.
  const auto devices = audio::list_devices();
  if (json) {
    for (const auto& d : devices) {
      nlohmann::json j;
      j["index"] = d.index;
      j["name"] = d.name;
      j["host_api"] = d.host_api;
      j["input_channels"] = d.max_input_channels;
      j["output_channels"] = d.max_output_channels;
      j["default_rate_hz"] = d.default_rate_hz;
      j["default_input"] = d.default_input;
      j["default_output"] = d.default_output;
      // Device names come from drivers: replace what is not UTF-8 rather than fail.
      std::puts(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
    }
    return kOk;
  }
  std::printf("%5s  %-32s  %-10s  %5s  %6s  %9s\n", "index", "name", "host API", "in", "out",
              "rate Hz");
  for (const auto& d : devices) {
    std::string mark;
    if (d.default_input) mark += " default input";
    if (d.default_output) mark += mark.empty() ? " default output" : ", output";
    std::printf("%5d  %-32s  %-10s  %5d  %6d  %9.0f%s\n", d.index, d.name.c_str(),
                d.host_api.c_str(), d.max_input_channels, d.max_output_channels,
                d.default_rate_hz, mark.c_str());
  }
  if (devices.empty()) std::printf("(no audio devices)\n");
  return kOk;
}

const Registrar registrar{Command{
    "devices", 15, [](CLI::App& app, int& exit_code) {
      auto json = std::make_shared<bool>(false);
      auto* cmd = app.add_subcommand("devices", "List the audio devices (capture and playback)");
      cmd->footer(
          "One line per device PortAudio sees: its index, name, host API, input and output\n"
          "channels and default sample rate (with --json one JSON object per line: index,\n"
          "name, host_api, input_channels, output_channels, default_rate_hz, default_input,\n"
          "default_output). --device of say --play, listen --live and locate --live takes\n"
          "the index (all digits) or a part of the name (an exact name first).\n"
          "PortAudio's host APIs may print their own probing notes on standard error.\n"
          "Exit status: 0, or 1 when PortAudio cannot initialise.\n"
          "Example: argonaut devices --json");
      cmd->add_flag("--json", *json, "One JSON object per device and line");
      cmd->callback([json, &exit_code] {
        exit_code = run_guarded("devices", [&] { return run_devices(*json); });
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
