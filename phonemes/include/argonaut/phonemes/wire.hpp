// Wire form of a heard message, for sensornet (which carries bytes and knows no payload).
//
// HeardMessage, version 2, 40 + length bytes, little-endian:
//   0  u8  magic 0x9E     1  u8  version (2)
//   2  u8  flags (bit 0 ok, bit 1 header_ok, bit 2 segmented: one frame of a multi-frame text)
//   3  u8  from           4  u8  to             5  u8  length (text bytes, 0..255)
//   6  u16 message id (segmented frames; else 0)
//   8  f32 snr_db         12 i64 first_frame    20 i64 end_frame     28 f64 sample_rate_hz
//   36 u8  segment index  37 u8  segment count  (segmented: 2 <= count, index < count; else 0)
//   38 u16 reserved (0)
//   40 u8[length] text
// decode() accepts exactly this: another magic, version or total size, unknown flag bits, a
// non-zero reserved field, segment fields that disagree with the flag, a non-finite SNR, a
// rate that is not finite and > 0, or end_frame < first_frame give nothing. Both are noexcept
// and allocate nothing.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "argonaut/phonemes/frame.hpp"

namespace argonaut::phonemes {

inline constexpr std::size_t kHeardWireHeader = 40;
inline constexpr std::size_t kHeardWireMaxSize = kHeardWireHeader + Frame::kMaxPayload;
inline constexpr std::byte kHeardWireMagic{0x9E};
inline constexpr std::uint8_t kHeardWireVersion = 2;

/// A heard message as it travels: what a receiver decoded, and where in the stream.
struct HeardMessage {
  bool ok = false;
  bool header_ok = false;
  Segment segment;  ///< where the frame sits in a multi-frame text (count 0: single frame)
  std::uint8_t from = 0, to = 0;
  std::size_t length = 0;
  std::array<char, Frame::kMaxPayload> text_bytes{};
  float snr_db = 0;
  std::int64_t first_frame = 0;
  std::int64_t end_frame = 0;
  double sample_rate_hz = 0;

  [[nodiscard]] std::string_view text() const noexcept { return {text_bytes.data(), length}; }
  [[nodiscard]] double start_s() const noexcept {
    return sample_rate_hz > 0 ? static_cast<double>(first_frame) / sample_rate_hz : 0;
  }
  [[nodiscard]] double end_s() const noexcept {
    return sample_rate_hz > 0 ? static_cast<double>(end_frame) / sample_rate_hz : 0;
  }
};

/// The wire size of a frame (40 + its text length, capped at 255).
[[nodiscard]] std::size_t heard_wire_size(const Frame& frame) noexcept;

/// Writes the frame into out; returns the bytes written, or 0 if out is too small.
[[nodiscard]] std::size_t encode(const Frame& frame, std::span<std::byte> out) noexcept;
/// Reads one message; nothing for anything but a valid version-2 encoding.
[[nodiscard]] std::optional<HeardMessage> decode(std::span<const std::byte> in) noexcept;

}  // namespace argonaut::phonemes
