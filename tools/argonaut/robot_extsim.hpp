// `argonaut robot -c robot.json --extsim -|tcp:PORT`: the robot's stack stepped in lockstep by an
// external simulator (docs/EXTSIM.md). The same hearing node and motion-control node as
// `argonaut robot` runs (hearing_node.hpp, robot_motion.hpp), joined directly instead of over a
// bus, on the simulator's clock: audio blocks and wheel encoders in, wheel set-points and the
// events the nodes published out. Nothing reads the wall clock, so a run is repeatable.
#pragma once

#include <cstdio>
#include <string>

#include "robot_config.hpp"

namespace argonaut::tools {

/// Serves one session on file descriptors (standard input/output for "-"). Returns the exit
/// code: 0 after a `bye`, 1 on a protocol violation (an `error` message is sent first) or when
/// the simulator hangs up mid-session. The motion node's events go to `log` as JSON lines.
int serve_extsim(const RobotConfig& config, int in_fd, int out_fd, std::FILE* log);

/// `--extsim` endpoints: "-" (stdin/stdout) or "tcp:PORT" (listens on 127.0.0.1 and any
/// address, serves one simulator, then exits). @throws InputError when the port cannot be
/// opened; @throws std::invalid_argument for another spelling.
int run_extsim(const RobotConfig& config, const std::string& endpoint, std::FILE* log);

}  // namespace argonaut::tools
