// Wire forms of motion's messages, for sensornet (which carries bytes and knows no payload), as
// direction/wire.hpp does for BearingEvent. All little-endian, each with a magic and a version.
//
// WheelCommandMsg, version 1, 28 bytes:
//   0  u8  magic 0xC3    1  u8 version (1)    2  u8 flags (bit 0 stop, bit 1 limited)
//   3  u8  CommandStatus (0 ok .. 4 invalid_reference)
//   4  u32 sequence      8  u16 valid_for_ms (the driver stops the wheels if no newer command
//                                              arrives within it; 0 = no limit)
//   10 u16 reserved (0)  12 f64 left_rad_s   20 f64 right_rad_s
//   A stopped command has both wheels exactly +0; a refusal (any status but ok and finished)
//   has the stop flag set (encode() makes both so whatever it is given).
// OdometryMsg, version 1, 68 bytes:
//   0  u8  magic 0x0D    1  u8 version (1)    2  u16 reserved (0)
//   4  f64 t_s           12 f64 x_m   20 f64 y_m   28 f64 theta_rad
//   36 f64 left_rad      44 f64 right_rad (accumulated wheel angles)
//   52 f64 left_rad_s    60 f64 right_rad_s (wheel speeds)
// EStopMsg, version 1, 12 bytes:
//   0  u8  magic 0xE5    1  u8 version (1)    2  u8 action (1 engage, 2 reset)
//   3  u8  EStopReason   4  u32 source (the sender's sensornet address)   8 u32 sequence
// MotionStatusMsg, version 1, 20 bytes:
//   0  u8  magic 0x57    1  u8 version (1)    2  u8 flags (bit 0 stopped, bit 1 e-stop latched)
//   3  u8  MotionPhase   4  u8 StopReason     5  u8 reserved (0)   6 u16 reserved (0)
//   8  f64 t_s           16 u32 sequence
//   Not stopped means reason `none`; stopped means a reason; latched means stopped by e-stop.
// Every decode_*() accepts exactly its format: another magic, version or size, unknown flag bits
// or enum values, non-zero reserved bytes, a non-finite number or a broken invariant above give
// nothing. All are noexcept and allocate nothing; times are seconds on the sender's clock.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "argonaut/motion/types.hpp"

namespace argonaut::motion {

inline constexpr std::size_t kWheelCommandWireSize = 28;
inline constexpr std::size_t kOdometryWireSize = 68;
inline constexpr std::size_t kEStopWireSize = 12;
inline constexpr std::size_t kMotionStatusWireSize = 20;
inline constexpr std::size_t kMotionWireMaxSize = kOdometryWireSize;
inline constexpr std::uint8_t kMotionWireVersion = 1;

/// A wheel command as it goes to a motor controller on the bus.
struct WheelCommandMsg {
  WheelCommand command;
  std::uint32_t sequence = 0;
  std::uint16_t valid_for_ms = 0;
};

struct OdometryMsg {
  double t_s = 0;
  Pose pose;
  double left_rad = 0, right_rad = 0;  ///< accumulated wheel angles
  WheelSpeeds speeds;
};

enum class EStopAction : std::uint8_t { engage = 1, reset = 2 };
enum class EStopReason : std::uint8_t {
  unspecified = 0,
  operator_request = 1,  ///< a person: the shell (`argonaut robot --estop`, "estop" on stdin)
  remote_node = 2,       ///< another node's logic decided it
  hardware = 3,          ///< a physical button or bumper
};
[[nodiscard]] const char* to_string(EStopReason r) noexcept;

struct EStopMsg {
  EStopAction action = EStopAction::engage;
  EStopReason reason = EStopReason::unspecified;
  std::uint32_t source = 0;
  std::uint32_t sequence = 0;
};

/// What the motion node is doing (SeekPhase, plus idle when no behaviour moves the robot).
enum class MotionPhase : std::uint8_t {
  idle = 0,
  waiting = 1,
  bearing_only = 2,
  homing = 3,
  arrived = 4
};
[[nodiscard]] const char* to_string(MotionPhase p) noexcept;

/// Why the wheels are stopped.
enum class StopReason : std::uint8_t {
  none = 0,
  estop = 1,               ///< an e-stop message (latched until a reset)
  bearing_stale = 2,       ///< no fresh bearing while moving
  heartbeat_stale = 3,     ///< the hearing node's heartbeats stopped
  link_lost = 4,           ///< a bus link went down or a peer was declared dead
  non_finite_pose = 5,     ///< odometry or a pose was NaN/inf
  non_finite_bearing = 6,  ///< a bearing carried a NaN/inf
  non_finite_command = 7,  ///< the behaviour produced a NaN/inf wheel speed
  driver_fault = 8,        ///< the motor driver reported a fault
  finished = 9,            ///< the behaviour finished (arrived) or refused
  idle = 10,               ///< no behaviour moves the robot
  shutdown = 11,           ///< the runtime is stopping (Ctrl-C, SIGTERM, end of input)
};
inline constexpr std::uint8_t kStopReasonCount = 12;
[[nodiscard]] const char* to_string(StopReason r) noexcept;

struct MotionStatusMsg {
  double t_s = 0;
  MotionPhase phase = MotionPhase::idle;
  StopReason reason = StopReason::none;
  bool stopped = false;
  bool estop_latched = false;
  std::uint32_t sequence = 0;
};

/// Each writes its message into out and returns the bytes written, or 0 if out is too small.
[[nodiscard]] std::size_t encode(const WheelCommandMsg& m, std::span<std::byte> out) noexcept;
[[nodiscard]] std::size_t encode(const OdometryMsg& m, std::span<std::byte> out) noexcept;
[[nodiscard]] std::size_t encode(const EStopMsg& m, std::span<std::byte> out) noexcept;
[[nodiscard]] std::size_t encode(const MotionStatusMsg& m, std::span<std::byte> out) noexcept;

[[nodiscard]] std::optional<WheelCommandMsg> decode_wheel_command(
    std::span<const std::byte> in) noexcept;
[[nodiscard]] std::optional<OdometryMsg> decode_odometry(std::span<const std::byte> in) noexcept;
[[nodiscard]] std::optional<EStopMsg> decode_estop(std::span<const std::byte> in) noexcept;
[[nodiscard]] std::optional<MotionStatusMsg> decode_status(std::span<const std::byte> in) noexcept;

}  // namespace argonaut::motion
