// The `modbus` motor driver: RS-485 wheel-hub servo drives reached through sensornet's Modbus RTU
// master, with the register map from robot.json (docs/MOTION.md "Motor drivers"). Single
// threaded: every call, and every Modbus callback, runs on the thread that runs the io_context.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <system_error>

#include <boost/asio/io_context.hpp>

#include <argonaut/motion/types.hpp>
#include <argonaut/sensornet/modbus.hpp>

#include "motor_driver.hpp"

namespace argonaut::tools {

/// Order of the two 16-bit registers of a 32-bit value.
enum class WordOrder { high_first, low_first };
enum class ModbusWriteFunction { write_single /*FC06*/, write_multiple /*FC16*/ };
enum class ModbusReadFunction { holding /*FC03*/, input /*FC04*/ };

/// Where one wheel's drive keeps its registers.
struct ModbusWheelRegisters {
  std::uint8_t unit = 1;                ///< Modbus unit id, 1..247 (the same for both wheels of a dual drive)
  std::uint16_t setpoint_register = 0;  ///< first register of the speed set-point
  std::uint16_t encoder_register = 0;   ///< first of the two registers of the 32-bit counter
  int direction = 1;  ///< +1, or -1 for a motor mounted mirrored (the right one, usually)
};

/// The register map of a pair of wheel drives. Plain data: the robot config fills it.
struct ModbusMotorMap {
  ModbusWheelRegisters left{1, 0, 16, 1}, right{1, 1, 18, -1};
  // Speed set-points: value = round(direction * wheel_rpm / setpoint_unit_rpm), signed.
  double setpoint_unit_rpm = 1.0;  ///< wheel rpm of one set-point count (0.1: 0.1 rpm units)
  unsigned setpoint_bits = 16;     ///< 16 (one register) or 32 (two registers)
  WordOrder setpoint_word_order = WordOrder::high_first;  ///< of a 32-bit set-point
  ModbusWriteFunction write_function = ModbusWriteFunction::write_multiple;  ///< FC06 needs 16 bits
  // Optional control register, on each wheel's unit.
  std::optional<std::uint16_t> control_register;
  std::uint16_t enable_value = 1;  ///< written first, after a stop(), and after a fault clears
  std::optional<std::uint16_t> stop_value;  ///< written by stop() (brake / quick stop), if set
  // Encoders: signed 32-bit counters, two registers each.
  ModbusReadFunction encoder_function = ModbusReadFunction::holding;
  WordOrder encoder_word_order = WordOrder::high_first;
  double counts_per_rev = 4096;  ///< encoder counts per wheel revolution
  // Timing and faults (seconds, on the caller's clock except the response timeout).
  double poll_period_s = 0.02;      ///< encoder read period
  double refresh_period_s = 0.1;    ///< set-point re-sent at least this often (feeds the drive's watchdog)
  double command_timeout_s = 0.3;   ///< no command() for this long: the driver writes zeros itself
  double response_timeout_s = 0.05; ///< per Modbus request (overrides the port's)
  unsigned failures_before_fault = 3;  ///< consecutive failed writes, or reads, that raise fault()
  /// @throws std::invalid_argument naming the field (e.g. "motor map: right.unit must be 1..247").
  void validate() const;
};

/// Counters beyond MotorDriverCounters; never decremented.
struct ModbusMotorCounters {
  std::uint64_t control_writes = 0;    ///< enable/stop writes issued
  std::uint64_t control_failed = 0;
  std::uint64_t encoder_wraps = 0;     ///< a counter crossed its 32-bit range (handled)
  std::uint64_t encoder_resets = 0;    ///< a counter jumped beyond any speed's reach: re-based,
                                       ///< and the control value and set-points are sent again
  std::uint64_t command_timeouts = 0;  ///< the driver zeroed the wheels: no command() in time
  std::uint64_t rejected_commands = 0; ///< non-finite set-points (taken as zero)
  std::uint64_t faults = 0;            ///< times fault() became non-empty
  std::uint64_t recoveries = 0;        ///< times it cleared again
};

// --- Pure parts (unit tested) -------------------------------------------------------------

/// One or two register values of a set-point.
struct SetpointWords {
  std::array<std::uint16_t, 2> words{};
  std::size_t count = 1;
};
/// Wheel speed (rad/s) to register words: scale, direction, width and word order; saturates to
/// the register's range. Non-finite speeds give zero.
[[nodiscard]] SetpointWords encode_setpoint(double wheel_rad_s, int direction,
                                            const ModbusMotorMap& map) noexcept;
/// Two registers to the signed 32-bit count.
[[nodiscard]] std::int32_t decode_counter(std::uint16_t first, std::uint16_t second,
                                          WordOrder order) noexcept;

/// Accumulates a wrapping signed 32-bit counter into an unbounded count.
class EncoderUnwrapper {
 public:
  enum class Step { first, ok, wrapped, reset };
  /// `max_step_counts`: the largest change the wheel can make since the previous reading; a
  /// larger jump is a reset of the drive's counter (re-based: the count carries on from where it
  /// was). A jump within reach that crosses the 32-bit range is a wrap.
  Step update(std::int32_t raw, double max_step_counts) noexcept;
  [[nodiscard]] std::int64_t count() const noexcept { return count_; }

 private:
  bool have_ = false;
  std::int32_t last_ = 0;
  std::int64_t count_ = 0;
};

// --- The driver ---------------------------------------------------------------------------

class ModbusMotorDriver final : public MotorDriver {
 public:
  /// Opens the port and starts the master. map.response_timeout_s replaces port.response_timeout.
  /// @throws std::invalid_argument for a bad map or limits (naming the field), or a set-point
  /// register too narrow for limits.max_rad_s; std::system_error if the port cannot be opened.
  ModbusMotorDriver(boost::asio::io_context& io, const sensornet::ModbusConfig& port,
                    const ModbusMotorMap& map, const motion::WheelLimits& limits);
  ~ModbusMotorDriver() override;
  ModbusMotorDriver(const ModbusMotorDriver&) = delete;
  ModbusMotorDriver& operator=(const ModbusMotorDriver&) = delete;

  /// Clamps to the limits (keeping the curvature) and sends at once if the bus is idle, else
  /// as soon as it is; the latest set-point wins. Non-finite speeds count as zero.
  void command(const motion::WheelSpeeds& wheels) noexcept override;
  /// Zero set-points (and stop_value to the control register) before anything else queued.
  void stop() noexcept override;
  /// Sends due writes and encoder polls; applies the command timeout. Never blocks.
  void poll(double now_s) noexcept override;
  /// Both wheels' angles (direction applied), t_s = the poll time the read was issued at.
  [[nodiscard]] std::optional<EncoderReading> encoders() const noexcept override;
  [[nodiscard]] std::string fault() const override;
  [[nodiscard]] MotorDriverCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] const ModbusMotorCounters& modbus_counters() const noexcept { return extra_; }
  /// The master's counters: frames, timeouts, resyncs after garbage, exceptions.
  [[nodiscard]] const sensornet::ModbusCounters& bus_counters() const noexcept {
    return master_.counters();
  }

 private:
  enum class Op : std::uint8_t { none, control, setpoint, encoder };
  struct Transfer {  // one request: a set-point write or an encoder read
    std::uint8_t unit = 0;
    std::uint16_t address = 0;
    std::uint8_t wheels = 0;  // bit 0 left, bit 1 right
    std::uint8_t first = 0;   // the wheel whose registers come first (0 left, 1 right)
  };
  void pump() noexcept;
  void send_control(std::size_t i) noexcept;
  void send_setpoint(std::size_t i) noexcept;
  void send_encoder(std::size_t i) noexcept;
  void done(std::error_code ec, std::span<const std::uint16_t> regs) noexcept;
  void failed(Op op, std::error_code ec) noexcept;
  void succeeded(Op op) noexcept;
  void resend_state() noexcept;  // control value and set-points again, before anything else

  ModbusMotorMap map_;
  motion::WheelLimits limits_;
  sensornet::ModbusRtuMaster master_;
  std::array<Transfer, 2> writes_{}, reads_{};
  std::array<std::uint8_t, 2> control_units_{};
  std::size_t n_writes_ = 0, n_reads_ = 0, n_control_ = 0;
  std::uint8_t write_pending_ = 0, read_pending_ = 0, control_pending_ = 0;  // bit masks
  std::uint16_t control_value_ = 0;    // what a pending control write sends
  std::uint16_t desired_control_ = 0;  // what the drives should hold (re-sent after a fault)
  motion::WheelSpeeds target_{};
  bool enabled_ = false;  // the drives were told enable_value since the last stop
  bool timed_out_ = false, have_now_ = false;
  bool last_was_write_ = true;  // so the first encoder round goes before the first set-point
  double now_s_ = 0, last_command_s_ = 0, last_write_s_ = 0, last_read_s_ = 0;
  double round_t_s_ = 0;                 // poll time the current read round was issued at
  std::array<double, 2> last_good_s_{};  // per wheel: round time of the last good reading
  bool round_started_ = false;
  std::uint8_t round_done_ = 0;  // wheels read in this poll round
  Op op_ = Op::none;
  std::size_t op_index_ = 0;
  std::uint16_t op_address_ = 0;
  std::uint8_t op_unit_ = 0;
  std::array<EncoderUnwrapper, 2> unwrap_{};
  std::optional<EncoderReading> reading_;
  struct Failures {  // consecutive failures of one kind: [0] writes, [1] encoder reads
    unsigned count = 0;
    std::error_code ec;
    Op op = Op::none;
    std::uint8_t unit = 0;
    std::uint16_t address = 0;
  };
  std::array<Failures, 2> failures_{};
  [[nodiscard]] bool faulty() const noexcept;
  MotorDriverCounters counters_;
  ModbusMotorCounters extra_;
};

}  // namespace argonaut::tools
