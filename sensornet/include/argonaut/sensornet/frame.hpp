// The generic sensornet frame (wire format version 1), carried unchanged by every medium:
// COBS-delimited on byte streams (serial, TCP), segmented on CAN, copied on loopback.
// Byte layout (all integers little-endian), see docs/SENSORNET.md section "Frame v1":
//   0      version (1)
//   1      kind (Kind)
//   2      flags (kFlag*)
//   3      hops (incremented by each hub)
//   4..7   source address (path, Address)
//   8..11  destination address (path; kBroadcast = 0xFFFFFFFF)
//   12..13 subject
//   14..15 sequence number
//   16..19 age of the event at transmission, microseconds (saturates at 0xFFFFFFFF)
//   20..   payload (0..kMaxPayloadBytes)
//   last 4 CRC-32C over bytes 0 .. end of payload
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

namespace argonaut::sensornet {

inline constexpr std::uint8_t kFrameVersion = 1;
inline constexpr std::size_t kHeaderBytes = 20;
inline constexpr std::size_t kCrcBytes = 4;
inline constexpr std::size_t kMaxPayloadBytes = 480;
inline constexpr std::size_t kMaxFrameBytes = kHeaderBytes + kMaxPayloadBytes + kCrcBytes;

enum class Kind : std::uint8_t {
  data = 1,       ///< a published event
  ack = 2,        ///< acknowledges (src, seq) of a data frame with kFlagAckRequested
  heartbeat = 3,  ///< liveness; payload empty
  poll = 4,       ///< RS-485 master gives the bus to `dst`
  poll_end = 5,   ///< RS-485 polled node hands the bus back
  subscribe = 6,  ///< telemetry client: payload = list of u16 subjects (empty = all)
  cut = 7,        ///< a hub could not forward (src, seq): the frame was cut, not delivered
};

inline constexpr std::uint8_t kFlagAckRequested = 0x01;

/// Hierarchical path address: up to 4 levels of one byte each, most significant byte first,
/// written "a.b.c.d". Level bytes are 1..254; a 0 byte ends the path. The empty path (0) is the
/// root (the core of a star); 0xFFFFFFFF is broadcast.
struct Address {
  std::uint32_t value = 0;
  static constexpr int kMaxDepth = 4;

  friend constexpr bool operator==(Address, Address) = default;
  [[nodiscard]] constexpr int depth() const noexcept {
    int d = 0;
    while (d < kMaxDepth && level(d) != 0) ++d;
    return d;
  }
  /// Byte at level `i` (0 = top), 0 past the end.
  [[nodiscard]] constexpr std::uint8_t level(int i) const noexcept {
    return static_cast<std::uint8_t>((value >> (24 - 8 * i)) & 0xFFu);
  }
  /// True when `other` is this address or lies below it.
  [[nodiscard]] constexpr bool contains(Address other) const noexcept {
    const int d = depth();
    for (int i = 0; i < d; ++i)
      if (level(i) != other.level(i)) return false;
    return true;
  }
  [[nodiscard]] constexpr Address child(std::uint8_t c) const noexcept {
    const int d = depth();
    if (d >= kMaxDepth) return *this;
    return Address{value | (std::uint32_t{c} << (24 - 8 * d))};
  }
  [[nodiscard]] constexpr bool is_broadcast() const noexcept { return value == 0xFFFFFFFFu; }
  /// The last level byte (the node id on a flat bus such as RS-485 or CAN); 0 for the root.
  [[nodiscard]] constexpr std::uint8_t leaf() const noexcept {
    const int d = depth();
    return d == 0 ? 0 : level(d - 1);
  }
  /// Parses "1.2.3", "" or "root" (the root), "*" (broadcast). Empty optional on bad input:
  /// a level outside 1..254, more than 4 levels, stray characters.
  [[nodiscard]] static std::optional<Address> parse(std::string_view text) noexcept;
  [[nodiscard]] std::string to_string() const;
  /// One-level node address (flat buses); `id` in 1..254.
  [[nodiscard]] static constexpr Address node(std::uint8_t id) noexcept {
    return Address{std::uint32_t{id} << 24};
  }
};
inline constexpr Address kBroadcast{0xFFFFFFFFu};

struct FrameHeader {
  Kind kind = Kind::data;
  std::uint8_t flags = 0;
  std::uint8_t hops = 0;
  Address src{};
  Address dst = kBroadcast;
  std::uint16_t subject = 0;
  std::uint16_t seq = 0;
  std::uint32_t age_us = 0;
};

/// A decoded frame; `payload` views the buffer passed to decode_frame.
struct FrameView {
  FrameHeader header;
  std::span<const std::byte> payload;
};

/// Encodes header + payload + CRC into `out`. Returns the frame length, or 0 when the payload
/// exceeds kMaxPayloadBytes or `out` is too small. O(n), RT-safe.
[[nodiscard]] std::size_t encode_frame(const FrameHeader& header,
                                       std::span<const std::byte> payload,
                                       std::span<std::byte> out) noexcept;

/// Validates and decodes one frame. Errors: errc::bad_frame (length), errc::bad_version,
/// errc::bad_crc. O(n), RT-safe.
[[nodiscard]] std::error_code decode_frame(std::span<const std::byte> frame,
                                           FrameView& out) noexcept;

/// Rewrites the `hops` byte and the CRC of an encoded, valid frame in place (used by hubs).
void set_hops(std::span<std::byte> frame, std::uint8_t hops) noexcept;

}  // namespace argonaut::sensornet
