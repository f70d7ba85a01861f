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

inline constexpr std::uint8_t kFrameVersion = 2;
inline constexpr std::uint8_t kBroadcast = 0xff;  ///< receiver address meaning "everyone"
/// Header flag: the frame is one of several that carry one text; a 4-byte segment header
/// (message id, index, count) precedes the text, covered by the frame's CRC-24.
inline constexpr std::uint8_t kFlagSegmented = 0x01;
inline constexpr std::size_t kSegmentHeaderBytes = 4;
inline constexpr std::size_t kMaxSegments = 255;

/// Where a frame sits in a multi-frame text. count == 0: a single-frame message.
struct Segment {
  std::uint16_t message_id = 0;  ///< the same in every frame of one text; the sender picks it
  std::uint8_t index = 0;        ///< 0 .. count-1, in the order the text is cut
  std::uint8_t count = 0;        ///< frames in the text: 0 (not segmented) or 2 .. 255

  [[nodiscard]] bool segmented() const noexcept { return count != 0; }
  friend bool operator==(const Segment&, const Segment&) = default;
};

/// What a sender says in one frame: a short text (UTF-8 bytes, or any bytes) from one address
/// to another. split_text() cuts a longer text into several.
struct Message {
  std::uint8_t from = 0;
  std::uint8_t to = kBroadcast;
  std::string text;
  Segment segment;  ///< set by split_text() for the frames of a multi-frame text
};

/// What a receiver heard. Fixed capacity, so a receiver hands it out without allocating.
struct Frame {
  static constexpr std::size_t kMaxPayload = 255;

  bool ok = false;         ///< header and payload verified (CRC-24): the text is exactly right
  bool header_ok = false;  ///< the header's own check passed (from/to/length are valid)
  std::uint8_t from = 0, to = 0, flags = 0;
  std::uint8_t version = 0;
  Segment segment;         ///< valid when ok (it is inside the checked payload)
  std::size_t length = 0;  ///< text bytes in payload (the segment header is not counted)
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

/// Text bytes (letters in letter mode) one frame carries: the profile's maximum payload, less
/// the segment header in a frame of a multi-frame text.
[[nodiscard]] std::size_t text_capacity(const Profile& profile, bool segmented) noexcept;

/// Cuts `text` into the frames that carry it, never inside a UTF-8 code point: one frame with
/// no segment header when it fits, else up to kMaxSegments frames with id `message_id`.
/// @throws std::invalid_argument if it needs more than kMaxSegments frames or (letter mode)
/// has a character outside the alphabet.
[[nodiscard]] std::vector<Message> split_text(const Profile& profile, std::uint8_t from,
                                              std::uint8_t to, std::string_view text,
                                              std::uint16_t message_id);

/// The longest text (bytes; letters in letter mode) split_text() accepts.
[[nodiscard]] std::size_t max_text_length(const Profile& profile) noexcept;

/// Symbol counts of a frame: preamble, header, segment header (letter mode: digits after the
/// header; coded mode carries it inside the payload codeword), payload.
struct FrameShape {
  std::size_t preamble = 0, header = 0, segment = 0, payload = 0;
  [[nodiscard]] std::size_t total() const noexcept {
    return preamble + header + segment + payload;
  }
};
/// The shape of a frame carrying `length` text bytes (letters), with or without segment header.
[[nodiscard]] FrameShape frame_shape(const Profile& profile, std::size_t length,
                                     bool segmented = false);

/// Airtime in seconds of a frame of `length` text bytes (letters in letter mode).
[[nodiscard]] double airtime_s(const Profile& profile, std::size_t length, bool segmented = false);

/// 24-bit identity of what a receiver must share with the sender to read a frame: the tone
/// grid, timing, coding and (letter mode) the alphabet and its phonemes. It is fed to the
/// frame's CRC-24 ahead of the header (never sent), so a frame heard with another alphabet,
/// phoneme set or profile fails its check (docs/PHONEMES.md, "Identity").
[[nodiscard]] std::uint32_t language_tag(const Profile& profile);

}  // namespace argonaut::phonemes
