#include "argonaut/motion/wire.hpp"

#include <bit>
#include <cmath>

namespace argonaut::motion {

namespace {
constexpr std::byte kCommandMagic{0xC3};
constexpr std::byte kOdometryMagic{0x0D};
constexpr std::byte kEStopMagic{0xE5};
constexpr std::byte kStatusMagic{0x57};

template <typename U>
void put(std::byte* p, U v) noexcept {
  for (std::size_t i = 0; i < sizeof(U); ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
}
template <typename U>
U get(const std::byte* p) noexcept {
  U v = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i)
    v = static_cast<U>(
        v | static_cast<U>(static_cast<U>(std::to_integer<std::uint8_t>(p[i])) << (8 * i)));
  return v;
}
void put_f64(std::byte* p, double v) noexcept {
  put(p, std::bit_cast<std::uint64_t>(v));
}
double get_f64(const std::byte* p) noexcept {
  return std::bit_cast<double>(get<std::uint64_t>(p));
}
std::uint8_t u8(const std::byte* p) noexcept {
  return std::to_integer<std::uint8_t>(*p);
}
bool header_ok(std::span<const std::byte> in, std::size_t size, std::byte magic) noexcept {
  return in.size() == size && in[0] == magic && u8(&in[1]) == kMotionWireVersion;
}
bool finite(std::initializer_list<double> vs) noexcept {
  for (double v : vs)
    if (!std::isfinite(v)) return false;
  return true;
}
}  // namespace

const char* to_string(EStopReason r) noexcept {
  switch (r) {
    case EStopReason::unspecified:
      return "unspecified";
    case EStopReason::operator_request:
      return "operator";
    case EStopReason::remote_node:
      return "remote_node";
    case EStopReason::hardware:
      return "hardware";
  }
  return "?";
}

const char* to_string(MotionPhase p) noexcept {
  switch (p) {
    case MotionPhase::idle:
      return "idle";
    case MotionPhase::waiting:
      return "waiting";
    case MotionPhase::bearing_only:
      return "bearing_only";
    case MotionPhase::homing:
      return "homing";
    case MotionPhase::arrived:
      return "arrived";
  }
  return "?";
}

const char* to_string(StopReason r) noexcept {
  switch (r) {
    case StopReason::none:
      return "none";
    case StopReason::estop:
      return "estop";
    case StopReason::bearing_stale:
      return "bearing_stale";
    case StopReason::heartbeat_stale:
      return "heartbeat_stale";
    case StopReason::link_lost:
      return "link_lost";
    case StopReason::non_finite_pose:
      return "non_finite_pose";
    case StopReason::non_finite_bearing:
      return "non_finite_bearing";
    case StopReason::non_finite_command:
      return "non_finite_command";
    case StopReason::driver_fault:
      return "driver_fault";
    case StopReason::finished:
      return "finished";
    case StopReason::idle:
      return "idle";
    case StopReason::shutdown:
      return "shutdown";
  }
  return "?";
}

std::size_t encode(const WheelCommandMsg& m, std::span<std::byte> out) noexcept {
  if (out.size() < kWheelCommandWireSize) return 0;
  std::byte* p = out.data();
  // A refusal always stops, and a stop is exactly zero: the bytes never ask a motor to move
  // when the sender meant it to stop.
  const bool refusal =
      m.command.status != CommandStatus::ok && m.command.status != CommandStatus::finished;
  const bool stop = m.command.stop || refusal;
  p[0] = kCommandMagic;
  p[1] = std::byte{kMotionWireVersion};
  p[2] = std::byte{static_cast<std::uint8_t>((stop ? 1u : 0u) | (m.command.limited ? 2u : 0u))};
  p[3] = std::byte{static_cast<std::uint8_t>(m.command.status)};
  put(p + 4, m.sequence);
  put(p + 8, m.valid_for_ms);
  put(p + 10, std::uint16_t{0});
  put_f64(p + 12, stop ? 0.0 : m.command.wheels.left_rad_s);
  put_f64(p + 20, stop ? 0.0 : m.command.wheels.right_rad_s);
  return kWheelCommandWireSize;
}

std::optional<WheelCommandMsg> decode_wheel_command(std::span<const std::byte> in) noexcept {
  if (!header_ok(in, kWheelCommandWireSize, kCommandMagic)) return std::nullopt;
  const std::byte* p = in.data();
  const std::uint8_t flags = u8(p + 2), status = u8(p + 3);
  if ((flags & ~3u) != 0 || status > static_cast<std::uint8_t>(CommandStatus::invalid_reference))
    return std::nullopt;
  if (get<std::uint16_t>(p + 10) != 0) return std::nullopt;
  WheelCommandMsg m;
  m.command.stop = (flags & 1u) != 0;
  m.command.limited = (flags & 2u) != 0;
  m.command.status = static_cast<CommandStatus>(status);
  m.sequence = get<std::uint32_t>(p + 4);
  m.valid_for_ms = get<std::uint16_t>(p + 8);
  m.command.wheels.left_rad_s = get_f64(p + 12);
  m.command.wheels.right_rad_s = get_f64(p + 20);
  if (!finite({m.command.wheels.left_rad_s, m.command.wheels.right_rad_s})) return std::nullopt;
  // a stop is exactly zero (bit patterns: -0.0 is refused too, so re-encoding gives these bytes)
  if (m.command.stop && (get<std::uint64_t>(p + 12) != 0 || get<std::uint64_t>(p + 20) != 0))
    return std::nullopt;
  const bool refusal =
      m.command.status != CommandStatus::ok && m.command.status != CommandStatus::finished;
  if (refusal && !m.command.stop) return std::nullopt;
  return m;
}

std::size_t encode(const OdometryMsg& m, std::span<std::byte> out) noexcept {
  if (out.size() < kOdometryWireSize) return 0;
  std::byte* p = out.data();
  p[0] = kOdometryMagic;
  p[1] = std::byte{kMotionWireVersion};
  put(p + 2, std::uint16_t{0});
  put_f64(p + 4, m.t_s);
  put_f64(p + 12, m.pose.x_m);
  put_f64(p + 20, m.pose.y_m);
  put_f64(p + 28, m.pose.theta_rad);
  put_f64(p + 36, m.left_rad);
  put_f64(p + 44, m.right_rad);
  put_f64(p + 52, m.speeds.left_rad_s);
  put_f64(p + 60, m.speeds.right_rad_s);
  return kOdometryWireSize;
}

std::optional<OdometryMsg> decode_odometry(std::span<const std::byte> in) noexcept {
  if (!header_ok(in, kOdometryWireSize, kOdometryMagic)) return std::nullopt;
  const std::byte* p = in.data();
  if (get<std::uint16_t>(p + 2) != 0) return std::nullopt;
  OdometryMsg m;
  m.t_s = get_f64(p + 4);
  m.pose = {get_f64(p + 12), get_f64(p + 20), get_f64(p + 28)};
  m.left_rad = get_f64(p + 36);
  m.right_rad = get_f64(p + 44);
  m.speeds = {get_f64(p + 52), get_f64(p + 60)};
  if (!finite({m.t_s, m.pose.x_m, m.pose.y_m, m.pose.theta_rad, m.left_rad, m.right_rad,
               m.speeds.left_rad_s, m.speeds.right_rad_s}))
    return std::nullopt;
  return m;
}

std::size_t encode(const EStopMsg& m, std::span<std::byte> out) noexcept {
  if (out.size() < kEStopWireSize) return 0;
  std::byte* p = out.data();
  p[0] = kEStopMagic;
  p[1] = std::byte{kMotionWireVersion};
  p[2] = std::byte{static_cast<std::uint8_t>(m.action)};
  p[3] = std::byte{static_cast<std::uint8_t>(m.reason)};
  put(p + 4, m.source);
  put(p + 8, m.sequence);
  return kEStopWireSize;
}

std::optional<EStopMsg> decode_estop(std::span<const std::byte> in) noexcept {
  if (!header_ok(in, kEStopWireSize, kEStopMagic)) return std::nullopt;
  const std::byte* p = in.data();
  const std::uint8_t action = u8(p + 2), reason = u8(p + 3);
  if (action != 1 && action != 2) return std::nullopt;
  if (reason > static_cast<std::uint8_t>(EStopReason::hardware)) return std::nullopt;
  EStopMsg m;
  m.action = static_cast<EStopAction>(action);
  m.reason = static_cast<EStopReason>(reason);
  m.source = get<std::uint32_t>(p + 4);
  m.sequence = get<std::uint32_t>(p + 8);
  return m;
}

std::size_t encode(const MotionStatusMsg& m, std::span<std::byte> out) noexcept {
  if (out.size() < kMotionStatusWireSize) return 0;
  std::byte* p = out.data();
  p[0] = kStatusMagic;
  p[1] = std::byte{kMotionWireVersion};
  p[2] = std::byte{static_cast<std::uint8_t>((m.stopped ? 1u : 0u) | (m.estop_latched ? 2u : 0u))};
  p[3] = std::byte{static_cast<std::uint8_t>(m.phase)};
  p[4] = std::byte{static_cast<std::uint8_t>(m.reason)};
  p[5] = std::byte{0};
  put(p + 6, std::uint16_t{0});
  put_f64(p + 8, m.t_s);
  put(p + 16, m.sequence);
  return kMotionStatusWireSize;
}

std::optional<MotionStatusMsg> decode_status(std::span<const std::byte> in) noexcept {
  if (!header_ok(in, kMotionStatusWireSize, kStatusMagic)) return std::nullopt;
  const std::byte* p = in.data();
  const std::uint8_t flags = u8(p + 2), phase = u8(p + 3), reason = u8(p + 4);
  if ((flags & ~3u) != 0 || phase > static_cast<std::uint8_t>(MotionPhase::arrived) ||
      reason >= kStopReasonCount || u8(p + 5) != 0 || get<std::uint16_t>(p + 6) != 0)
    return std::nullopt;
  MotionStatusMsg m;
  m.stopped = (flags & 1u) != 0;
  m.estop_latched = (flags & 2u) != 0;
  m.phase = static_cast<MotionPhase>(phase);
  m.reason = static_cast<StopReason>(reason);
  m.t_s = get_f64(p + 8);
  m.sequence = get<std::uint32_t>(p + 16);
  if (!std::isfinite(m.t_s)) return std::nullopt;
  if (m.stopped != (m.reason != StopReason::none)) return std::nullopt;
  if (m.estop_latched && m.reason != StopReason::estop) return std::nullopt;
  return m;
}

}  // namespace argonaut::motion
