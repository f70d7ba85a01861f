// The generic sensornet frame (wire format version 2), carried unchanged by every medium:
// COBS-delimited on byte streams (serial, TCP), segmented on CAN, copied on loopback.
// A compact header: only what differs from the common case is on the wire. Byte layout (all
// integers little-endian), see docs/SENSORNET.md section "Frame v2":
//   0      1 E D A W k2 k1 k0   (bit 7 set marks v2; a v1 frame starts with 0x01)
//   1..2   sequence number (u16)
//   [ext]  if E: 0 0 0 0 H G B L (hops, age, boot present; long addresses)
//   src    L ? u32 : u8 (0 = root, else the one level byte)
//   [dst]  if D, same form; absent = broadcast
//   subj   W ? u16 : u8
//   [hops] if H: u8;  [age] if G: u32 us;  [boot] if B: u32 (bit 31 = kBootNew)
//   payload (0..kMaxPayloadBytes), then CRC-32C (u32) over everything before it.
// A broadcast data frame of a fresh event from a depth-1 address with a subject < 256 carries
// 5 header bytes (6 with a 16-bit subject), against 20 in v1.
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

inline constexpr std::uint8_t kFrameVersion = 2;
inline constexpr std::size_t kMinHeaderBytes = 5;   ///< broadcast, short src and subject
inline constexpr std::size_t kMaxHeaderBytes = 23;  ///< every optional field, long addresses
inline constexpr std::size_t kCrcBytes = 4;
inline constexpr std::size_t kMaxPayloadBytes = 480;
inline constexpr std::size_t kMinFrameBytes = kMinHeaderBytes + kCrcBytes;
inline constexpr std::size_t kMaxFrameBytes = kMaxHeaderBytes + kMaxPayloadBytes + kCrcBytes;
/// Boot field: bit 31 set = sent within the sender's first NodeConfig::boot_announce; bits 30..0
/// are the boot id (nonzero, drawn at random when the node is made).
inline constexpr std::uint32_t kBootNew = 0x8000'0000u;
inline constexpr std::uint32_t kBootIdMask = 0x7FFF'FFFFu;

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
  /// The sender's boot id (data, heartbeat), or for ack and cut the boot id of the frame they
  /// answer; 0 = not on the wire. Bit 31 is kBootNew.
  std::uint32_t boot = 0;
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

/// Validates and decodes one frame. Errors: errc::bad_frame (length, malformed header),
/// errc::bad_version (a v1 frame or an unknown version; v1 is refused, not decoded),
/// errc::bad_crc. O(n), RT-safe.
[[nodiscard]] std::error_code decode_frame(std::span<const std::byte> frame,
                                           FrameView& out) noexcept;

/// Re-encodes a decoded frame with another hop count into `out` (hubs; the hops field may
/// appear, so the frame can grow by 2 bytes). Returns the new length, 0 if `out` is too small.
[[nodiscard]] std::size_t encode_with_hops(const FrameView& frame, std::uint8_t hops,
                                           std::span<std::byte> out) noexcept;

}  // namespace argonaut::sensornet
