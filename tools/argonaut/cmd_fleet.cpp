// `argonaut fleet`: the fleet bridges (DDS, MQTT, Foxglove; docs/FLEET.md) without a robot,
// fed a recorded event log (`argonaut robot --json` lines): dashboards and fleets tested offline,
// and the fleet benchmarks' processes. Commands that arrive from the fleet are printed as JSON
// lines, so a script can see what a real robot would have been asked.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "fleet_client.hpp"
#include "fleet_config.hpp"
#include "interrupt.hpp"
#include "json_strict.hpp"
#include "robot_config.hpp"

namespace argonaut::tools {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
constexpr double kMaxSeconds = 1e7;

const char* kHelp =
    "FILE is a robot.json with a \"fleet\" section, or a file holding only\n"
    "  {\"robot\": {\"name\": \"r1\"}, \"fleet\": {\"mqtt\": {\"port\": 1883}}}\n"
    "Examples:\n"
    "  argonaut robot -c robot.json --json --seconds 20 > run.jsonl\n"
    "  argonaut fleet -c fleet.json --replay run.jsonl            # at the recorded pace\n"
    "  argonaut fleet -c fleet.json --replay run.jsonl --speed 0  # as fast as the bridges take\n"
    "  argonaut fleet -c fleet.json --seconds 5                   # only listen for commands\n"
    "Commands from the fleet (cmd_vel, goals, e-stop, text to say) are printed as JSON lines:\n"
    "  {\"command\":\"twist\",\"v_m_s\":0.2,\"omega_rad_s\":0.0,\"via\":\"dds\"}\n"
    "The last line is {\"event\":\"summary\",\"fleet\":{...}} with every bridge's counters.\n"
    "Exit: 0 ok (also after Ctrl-C), 1 a bridge that cannot start or a log that cannot be read,\n"
    "2 a bad option or config (the message names the key).";

struct Options {
  std::string config;
  std::string replay;
  double speed = 1.0;
  double seconds = 0;
  double linger_s = 2.0;
};

struct FleetFile {
  std::string robot;
  std::string fleet_json;
};

FleetFile load_fleet_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the config");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw UsageError(path + ": not JSON: " + e.what());
  }
  FleetFile f;
  if (j.is_object() && j.contains("nodes")) {  // a whole robot.json: validated whole
    try {
      const RobotConfig c = load_robot_config(path);
      if (!c.fleet) throw UsageError(path + ": fleet: is required (no bridge to run)");
      f.robot = c.name;
      f.fleet_json = c.fleet_json;
    } catch (const RobotConfigError& e) {
      throw UsageError(e.what());
    } catch (const RobotConfigReadError& e) {
      throw InputError(e.what());
    }
    return f;
  }
  try {
    StrictObject top(j, "", path);
    StrictObject r = top.object("robot");
    f.robot = r.string("name", true, 64);
    (void)r.string("address", false, 64);
    r.done();
    if (!top.has("fleet")) top.fail_at("fleet", "is required (no bridge to run)");
    const json& fj = j["fleet"];
    (void)top.get("fleet");
    (void)fleet::parse_fleet_config(fj, f.robot, path);
    f.fleet_json = fj.dump();
    top.done();
  } catch (const ConfigError& e) {
    throw UsageError(e.what());
  }
  return f;
}

void print_line(const json& j) {
  static std::mutex mutex;  // commands come from the bridges' threads
  const std::string s = j.dump(-1, ' ', false, json::error_handler_t::replace);
  const std::lock_guard lock(mutex);
  std::fprintf(stdout, "%s\n", s.c_str());
  std::fflush(stdout);
}

/// Sleeps until `until` or a stop request, in short steps.
void sleep_until(Clock::time_point until) {
  while (!stop_requested() && Clock::now() < until)
    std::this_thread::sleep_for(
        std::min<Clock::duration>(until - Clock::now(), std::chrono::milliseconds(20)));
}

int run(const Options& o) {
  if (o.config.empty()) throw UsageError("-c/--config is required");
  const FleetFile f = load_fleet_file(o.config);
  std::unique_ptr<std::ifstream> file;
  std::istream* log = nullptr;
  if (!o.replay.empty()) {
    if (o.replay == "-") {
      log = &std::cin;
    } else {
      file = std::make_unique<std::ifstream>(o.replay, std::ios::binary);
      if (!*file) throw InputError(o.replay + ": cannot open the event log");
      log = file.get();
    }
  }
  install_stop_handler();
  auto fleet = FleetClient::open(f.fleet_json, f.robot, [](const json& c) { print_line(c); });
  const Clock::time_point t0 = Clock::now();
  const Clock::time_point end = o.seconds > 0 ? t0 + std::chrono::duration_cast<Clock::duration>(
                                                         std::chrono::duration<double>(o.seconds))
                                              : Clock::time_point::max();
  std::uint64_t lines = 0, events = 0, bad_lines = 0, queue_full = 0;
  if (log) {
    std::string line;
    double first_t = -1;
    while (!stop_requested() && Clock::now() < end && std::getline(*log, line)) {
      ++lines;
      if (line.empty()) continue;
      const json j = json::parse(line, nullptr, false);
      if (j.is_discarded() || !j.is_object()) {
        ++bad_lines;
        continue;
      }
      if (o.speed > 0 && j.contains("t_s") && j["t_s"].is_number()) {
        const double t = j["t_s"].get<double>();
        if (first_t < 0) first_t = t;
        sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>((t - first_t) / o.speed)));
      }
      if (!fleet->publish(j)) ++queue_full;
      ++events;
    }
    if (log->bad()) throw InputError(o.replay + ": read error");
  }
  if (o.seconds > 0)
    sleep_until(end);
  else if (!log) {
    while (!stop_requested()) sleep_until(Clock::now() + std::chrono::milliseconds(200));
  }
  fleet->close(o.linger_s);
  json summary{{"event", "summary"},     {"lines", lines},           {"events_offered", events},
               {"bad_lines", bad_lines}, {"queue_full", queue_full}, {"fleet", fleet->counters()}};
  print_line(summary);
  return kOk;
}

const Registrar reg{Command{
    "fleet", 65, [](CLI::App& app, int& exit_code) {
      auto* cmd = app.add_subcommand(
          "fleet", "Run the fleet bridges (DDS, MQTT, Foxglove) on a recorded event log");
      cmd->footer(kHelp);
      auto o = std::make_shared<Options>();
      cmd->add_option("-c,--config", o->config,
                      "robot.json, or {\"robot\":{\"name\":...},\"fleet\":{...}} (required)");
      cmd->add_option("--replay", o->replay,
                      "an event log (`argonaut robot --json` lines; - for standard input)");
      cmd->add_option("--speed", o->speed,
                      "replay pace: 1 as recorded (by t_s), 2 twice as fast, 0 as fast as possible")
          ->check(finite_range(0, 1e6, ""));
      cmd->add_option("--seconds", o->seconds,
                      "run this long (0: until the log ends; without a log, until Ctrl-C)")
          ->check(finite_range(0, kMaxSeconds, "s"));
      cmd->add_option("--linger", o->linger_s,
                      "at the end, wait at most this long for the bridges to deliver what is "
                      "queued (default 2 s)")
          ->check(finite_range(0, 600, "s"));
      cmd->callback([o, &exit_code] { exit_code = run_guarded("fleet", [&] { return run(*o); }); });
    }}};

}  // namespace
}  // namespace argonaut::tools
