// `argonaut robot`: the program a robot starts at boot (issue 10). robot.json names the nodes
// this process runs (hearing, motion control, central) and the buses that join them to the
// robot's other processes; docs/ROBOT.md documents the file and the run.
#if __has_include(<argonaut/direction.hpp>) && __has_include(<argonaut/motion.hpp>) && \
    __has_include(<argonaut/sensornet.hpp>)
#include <cstdio>
#include <memory>
#include <string>
#include <utility>

#include "command.hpp"
#include "interrupt.hpp"
#include "robot_config.hpp"
#include "robot_drivers.hpp"
#include "robot_extsim.hpp"
#include "robot_runtime.hpp"

namespace argonaut::tools {
namespace {

constexpr double kMaxSeconds = 1e7;

// The shipped examples (tools/examples/robot-*.json), compiled in by CMake.
const std::pair<const char*, const char*> kExamples[] = {
#include "robot_examples.inc"
};

const char* kHelp =
    "Examples:\n"
    "  argonaut robot --print-example sim > robot.json\n"
    "  argonaut robot -c robot.json --check\n"
    "  argonaut robot -c robot.json --json --seconds 3\n"
    "With a bus that leaves the process (robot-hearing.json's pty), --estop sends an e-stop and\n"
    "--reset releases it. While it runs, the lines \"estop\", \"reset\" and \"quit\" on\n"
    "standard input act at once, and \"say N text\" sends an acknowledged message to phoneme\n"
    "address N (255: everyone) with phonemes.link. docs/ROBOT.md documents robot.json.\n"
    "With --extsim - the stack is stepped by another simulator (docs/EXTSIM.md; example client:\n"
    "tools/examples/extsim_client.py); its audio, buses and motor settings are then unused.\n"
    "Exit: 0 ok (also after Ctrl-C/SIGTERM, wheels commanded to zero), 1 a config that names\n"
    "what cannot be opened or run, 2 a bad config (the message names the key) or bad option.";

struct Options {
  std::string config;
  bool check = false, json = false, estop = false, reset = false, no_stdin = false;
  bool log_telemetry = false;
  std::string example;
  std::string extsim;
  double seconds = 0;
};

int run(const Options& o) {
  if (!o.example.empty()) {
    for (const auto& [name, text] : kExamples)
      if (o.example == name) {
        std::fputs(text, stdout);
        return kOk;
      }
    throw UsageError("--print-example: no example '" + o.example +
                     "' (sim, hearing, motion, modbus)");
  }
  if (o.config.empty()) throw UsageError("-c/--config is required");
  RobotConfig cfg;
  try {
    cfg = load_robot_config(o.config);
    check_robot_drivers(cfg);
  } catch (const RobotConfigError& e) {
    throw UsageError(e.what());  // a bad config: exit 2, naming the key
  }
  if (o.check) {
    std::printf("%s: ok (robot %s at %s; nodes:%s%s%s)\n", o.config.c_str(), cfg.name.c_str(),
                cfg.address.c_str(), cfg.hearing ? " hearing" : "", cfg.motion ? " motion" : "",
                cfg.central ? " central" : "");
    return kOk;
  }
  // From here on every failure is the machine's or an input's (a port, a file): exit 1.
  return reading_input([&] {
    if (o.estop || o.reset) return send_estop(cfg, o.estop, stdout);
    if (!o.extsim.empty()) {
      install_stop_handler();
      return run_extsim(cfg, o.extsim, stderr);
    }
    RuntimeOptions ro;
    ro.seconds = o.seconds;
    ro.json = o.json;
    ro.stdin_commands = !o.no_stdin;
    ro.log_telemetry = o.log_telemetry;
    return run_robot(cfg, ro, robot_hooks(), stdout);
  });
}

const Registrar reg{Command{
    "robot", 60, [](CLI::App& app, int& exit_code) {
      auto* cmd = app.add_subcommand("robot", "Run this robot's nodes from robot.json");
      cmd->footer(kHelp);
      auto o = std::make_shared<Options>();
      cmd->add_option("-c,--config", o->config, "robot.json (required unless --print-example)");
      cmd->add_option("--print-example", o->example,
                      "print a shipped robot.json (sim, hearing, motion, modbus) and exit");
      cmd->add_flag("--check", o->check, "validate the config and exit (nothing is started)");
      cmd->add_option("--seconds", o->seconds,
                      "stop after this many seconds (0: until the input "
                      "ends or Ctrl-C)")
          ->check(finite_range(0, kMaxSeconds, "s"));
      cmd->add_flag("--json", o->json, "events as JSON lines");
      auto* estop =
          cmd->add_flag("--estop", o->estop, "send an e-stop over the config's buses and exit");
      cmd->add_flag("--reset", o->reset, "send an e-stop reset over the config's buses and exit")
          ->excludes(estop);
      cmd->add_flag("--no-stdin", o->no_stdin,
                    "do not read estop/reset/quit/say from standard input");
      cmd->add_flag("--log-telemetry", o->log_telemetry,
                    "also print the odom, level and status events sent to the fleet");
      cmd->add_option("--extsim", o->extsim,
                      "be stepped by an external simulator in lockstep over - (standard "
                      "input/output) or tcp:PORT (docs/EXTSIM.md); the simulator sends the "
                      "microphones' audio and the encoders, and gets wheel set-points and events")
          ->excludes(estop);
      cmd->callback([o, &exit_code] { exit_code = run_guarded("robot", [&] { return run(*o); }); });
    }}};

}  // namespace
}  // namespace argonaut::tools
#endif
