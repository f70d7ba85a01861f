// Messages and frames. The frame layout is described byte by byte in docs/PHONEMES.md.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "argonaut/phonemes/profile.hpp"

namespace argonaut::phonemes {

inline constexpr std::uint8_t kFrameVersion = 1;
inline constexpr std::uint8_t kBroadcast = 0xff;  ///< receiver address meaning "everyone"

/// What a sender says: a short text (UTF-8 bytes, or any bytes) from one address to another.
struct Message {
  std::uint8_t from = 0;
  std::uint8_t to = kBroadcast;
  std::string text;
  std::uint8_t flags = 0;  ///< bit 0: more frames of the same text follow
};

/// What a receiver heard. Fixed capacity, so a receiver hands it out without allocating.
struct Frame {
  static constexpr std::size_t kMaxPayload = 255;

  bool ok = false;         ///< header and payload verified (CRC-24): the text is exactly right
  bool header_ok = false;  ///< the header's own check passed (from/to/length are valid)
  std::uint8_t from = 0, to = 0, flags = 0;
  std::uint8_t version = 0;
  std::size_t length = 0;  ///< payload bytes (coded) or letters (letter mode)
  std::array<char, kMaxPayload> payload{};
  std::uint32_t corrected_symbols = 0;   ///< channel symbols whose hard decision was wrong
  std::uint32_t rs_corrected_bytes = 0;  ///< bytes repaired by the Reed-Solomon decoder
  float snr_db = 0;  ///< estimated signal over white noise in 0..fs/2 of the input
  float drift = 0;   ///< sender clock relative to receiver (or Doppler), e.g. 0.01 = +1 %
  std::int64_t first_frame = 0;  ///< input sample index of the first sample of the preamble
  std::int64_t end_frame = 0;    ///< one past the last sample of the frame
  double sample_rate_hz = 0;     ///< of the input stream
  double band_low_hz = 0, band_high_hz = 0;  ///< band as received (drift applied)
  const Profile* profile = nullptr;          ///< the receiver's profile

  [[nodiscard]] std::string_view text() const noexcept { return {payload.data(), length}; }
  [[nodiscard]] double start_s() const noexcept {
    return sample_rate_hz > 0 ? static_cast<double>(first_frame) / sample_rate_hz : 0;
  }
  [[nodiscard]] double end_s() const noexcept {
    return sample_rate_hz > 0 ? static_cast<double>(end_frame) / sample_rate_hz : 0;
  }
};

/// CRC-24 (OpenPGP polynomial 0x864CFB, init 0xB704CE), the frame check.
[[nodiscard]] std::uint32_t crc24(std::span<const std::uint8_t> bytes) noexcept;
/// CRC-8 (polynomial 0x07, init 0), the header check.
[[nodiscard]] std::uint8_t crc8(std::span<const std::uint8_t> bytes) noexcept;

/// The channel symbols (tone indices on the profile's grid, in time order, preamble first)
/// that carry `message`. @throws std::invalid_argument if the text is too long for the profile
/// or (letter mode) has a character outside the alphabet.
[[nodiscard]] std::vector<std::uint16_t> channel_symbols(const Profile& profile,
                                                         const Message& message);

/// Symbol counts of a frame: preamble, header, payload part for a payload of `length`.
struct FrameShape {
  std::size_t preamble = 0, header = 0, payload = 0;
  [[nodiscard]] std::size_t total() const noexcept { return preamble + header + payload; }
};
[[nodiscard]] FrameShape frame_shape(const Profile& profile, std::size_t length);

/// Airtime in seconds of a message of `length` payload bytes (letters in letter mode).
[[nodiscard]] double airtime_s(const Profile& profile, std::size_t length);

}  // namespace argonaut::phonemes
