// `argonaut robot`: the nodes robot.json lists (hearing, motion control, central), built on one
// Boost.Asio io_context and joined by the sensornet buses the config names: loopback inside the
// process, serial/pty, CAN or TCP between processes. docs/ROBOT.md describes the run.
#pragma once

#include <cstdio>
#include <functional>
#include <memory>

#include <boost/asio/io_context.hpp>

#include "block_source.hpp"
#include "motor_driver.hpp"
#include "robot_config.hpp"

namespace argonaut::tools {

struct RuntimeOptions {
  double seconds = 0;  ///< stop after this long (0: until the input ends, Ctrl-C or SIGTERM)
  bool json = false;   ///< events as JSON lines (else one human line each)
  bool stdin_commands = true;  ///< read "estop", "reset", "quit", "say N text" from stdin
  /// Also log the telemetry sent to the fleet (odom, level, status), which is otherwise not
  /// printed (a --json log stays readable).
  bool log_telemetry = false;
};

/// What the composition root plugs in (cmd_robot.cpp passes robot_drivers.hpp's robot_hooks()).
struct RuntimeHooks {
  /// The motor driver for `motor` (sim: SimMotorDriver, modbus: ModbusMotorDriver; see
  /// robot_drivers.hpp). Unset: the motion node cannot run (an input error).
  std::function<std::unique_ptr<MotorDriver>(const RobotConfig&, boost::asio::io_context&)>
      make_motor;
  /// The live capture source for `"source": "live"` (LiveSource; robot_drivers.hpp). Unset: an
  /// input error.
  std::function<std::unique_ptr<BlockSource>(const RobotConfig&)> make_live_source;
};

/// Runs until the input ends (plus a second for the last events to cross the bus), `seconds`
/// elapse, or a stop is requested (interrupt.hpp); then the wheels are commanded to zero.
/// Events go to `out`. Returns the exit code. @throws InputError for what cannot be opened.
int run_robot(const RobotConfig& config, const RuntimeOptions& options, const RuntimeHooks& hooks,
              std::FILE* out);

/// `argonaut robot --estop` / `--reset`: sends an e-stop engage (or reset) message from the
/// robot's address over the buses of the config's nodes (a sensornet Node's publish) and
/// returns. To the motion node the config names (its own, or its hearing node's publish_to):
/// reliable, exit 0 once it acknowledged; else broadcast three times, exit 0 once sent.
/// @throws InputError when no link came up, or no acknowledgement came.
int send_estop(const RobotConfig& config, bool engage, std::FILE* out);

}  // namespace argonaut::tools
