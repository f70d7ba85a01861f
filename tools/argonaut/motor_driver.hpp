// The robot's wheel motors, as the motion-control node sees them (issue 10). Implemented in
// tools/ (the composition root): `modbus` drives RS-485 wheel-hub servo drivers through
// sensornet's Modbus RTU master with a register map from robot.json; `sim` integrates the
// motion module's drive model for the simulator. Time is injected (now_s), never read.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <argonaut/motion/types.hpp>

namespace argonaut::tools {

/// Accumulated wheel angles, read back from the encoders (radians; left = wheel 1).
struct EncoderReading {
  double left_rad = 0;
  double right_rad = 0;
  double t_s = 0;  ///< when it was read, on the caller's clock (now_s passed to poll())
};

struct MotorDriverCounters {
  std::uint64_t commands_sent = 0;    ///< set-point writes issued
  std::uint64_t commands_failed = 0;  ///< writes that failed (timeout, exception, bad echo)
  std::uint64_t readings = 0;         ///< encoder read-backs received
  std::uint64_t reads_failed = 0;
  std::uint64_t stops = 0;            ///< stop() calls
};

class MotorDriver {
 public:
  virtual ~MotorDriver() = default;
  /// Wheel speed set-points in rad/s (clamped by the driver to its limits). Never blocks: a
  /// bus driver queues the write and sends it from its I/O handler; the latest set-point wins.
  virtual void command(const motion::WheelSpeeds& wheels) noexcept = 0;
  /// Both wheels to zero now (the driver's stop/brake register when the map has one). Never
  /// blocks.
  virtual void stop() noexcept = 0;
  /// Advances the driver to `now_s` (seconds, the caller's clock): the sim driver integrates the
  /// wheels; the bus driver sends due writes and encoder polls. Call every control period.
  virtual void poll(double now_s) noexcept = 0;
  /// The latest encoder reading, nullopt before the first.
  [[nodiscard]] virtual std::optional<EncoderReading> encoders() const noexcept = 0;
  /// Empty while healthy; otherwise why the driver cannot be trusted (no answer for N polls,
  /// exception code, bad echo), for the motion node's safety stop.
  [[nodiscard]] virtual std::string fault() const = 0;
  [[nodiscard]] virtual MotorDriverCounters counters() const noexcept = 0;
};

}  // namespace argonaut::tools
