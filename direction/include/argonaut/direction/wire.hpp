// Wire form of direction's events, for sensornet (which carries bytes and knows no payload).
//
// BearingEvent, version 1, 44 bytes, little-endian:
//   0  u8  magic 0xBE     1  u8  version (1)    2  u8  flags (bit 0 has_t, bit 1 mirrored)
//   3  u8  track          4  i64 first_frame    12 f64 sample_rate_hz
//   20 i64 t (nanoseconds of steady_clock's epoch; 0 without has_t)
//   28 f32 azimuth_array_rad   32 f32 azimuth_robot_rad   36 f32 confidence   40 f32 level_db
// decode() accepts exactly this: another magic, version, size, unknown flag bits, a non-finite
// value, an azimuth outside [-pi, pi], a confidence outside [0, 1] or a negative rate give
// nothing. Both are noexcept and allocate nothing.
#pragma once

#include <cstddef>
#include <optional>
#include <span>

#include "argonaut/direction/events.hpp"

namespace argonaut::direction {

inline constexpr std::size_t kBearingWireSize = 44;
inline constexpr std::byte kBearingWireMagic{0xBE};
inline constexpr std::uint8_t kBearingWireVersion = 1;

/// Writes the event into out; returns the bytes written (kBearingWireSize), or 0 if out is too
/// small.
[[nodiscard]] std::size_t encode(const BearingEvent& event, std::span<std::byte> out) noexcept;
/// Reads one event; nothing for anything but a valid version-1 encoding.
[[nodiscard]] std::optional<BearingEvent> decode(std::span<const std::byte> in) noexcept;

}  // namespace argonaut::direction
