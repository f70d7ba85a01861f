// The `sim` motor driver: a pair of simulated wheel drives. Each wheel's speed follows its
// (limited) set-point with a first-order lag, integrated exactly between polls; its angle is what
// the encoders read. A command watchdog stops the wheels when command() stops coming, as the
// real drives do (and as tests/tools/motor_slave plays them), so the simulated robot and the
// real one stop the same way. The plant (the simulated world) turns the true wheel angles into
// motion with its own, possibly different, wheel radius: that error is not the driver's business.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <argonaut/motion/types.hpp>

#include "motor_driver.hpp"

namespace argonaut::tools {

struct SimMotorConfig {
  motion::WheelLimits limits;     ///< set-points are clamped here (keeping the curvature)
  double time_constant_s = 0.05;  ///< first-order lag of wheel speed to set-point; 0 = none
  double watchdog_s = 0.3;        ///< no command() for this long: set-points go to zero
  double counts_per_rev = 0;      ///< > 0: encoder readings are quantised to this resolution
  /// @throws std::invalid_argument naming the field.
  void validate() const;
};

class SimMotorDriver final : public MotorDriver {
 public:
  /// @throws std::invalid_argument for a bad config.
  explicit SimMotorDriver(const SimMotorConfig& config = {});

  /// Takes effect from the latest poll() time (zero-order hold); non-finite speeds count as
  /// zero (counted in rejected_commands()).
  void command(const motion::WheelSpeeds& wheels) noexcept override;
  void stop() noexcept override;
  /// Integrates the wheels up to now_s. The first call only sets the clock; a time that is not
  /// finite or earlier than the last is ignored (counted in rejected_times()).
  void poll(double now_s) noexcept override;
  [[nodiscard]] std::optional<EncoderReading> encoders() const noexcept override;
  [[nodiscard]] std::string fault() const override { return fault_; }
  [[nodiscard]] MotorDriverCounters counters() const noexcept override { return counters_; }

  /// True wheel speeds (rad/s) and unquantised angles at the last poll, for the plant.
  [[nodiscard]] motion::WheelSpeeds speeds() const noexcept { return speed_; }
  [[nodiscard]] EncoderReading true_angles() const noexcept { return {left_rad_, right_rad_, t_s_}; }
  /// The set-point in force (after the limits and the watchdog).
  [[nodiscard]] motion::WheelSpeeds setpoint() const noexcept;
  /// Makes fault() return `why` (empty clears it): for tests of the safety stops.
  void set_fault(std::string why) { fault_ = std::move(why); }
  [[nodiscard]] std::uint64_t watchdog_stops() const noexcept { return watchdog_stops_; }
  [[nodiscard]] std::uint64_t rejected_commands() const noexcept { return rejected_commands_; }
  [[nodiscard]] std::uint64_t rejected_times() const noexcept { return rejected_times_; }

 private:
  void advance(const motion::WheelSpeeds& target, double dt_s) noexcept;

  SimMotorConfig config_;
  motion::WheelSpeeds target_{}, speed_{};
  double left_rad_ = 0, right_rad_ = 0;
  bool have_time_ = false, tripped_ = false;
  double t_s_ = 0, last_command_s_ = 0;
  std::string fault_;
  MotorDriverCounters counters_;
  std::uint64_t watchdog_stops_ = 0, rejected_commands_ = 0, rejected_times_ = 0;
};

}  // namespace argonaut::tools
