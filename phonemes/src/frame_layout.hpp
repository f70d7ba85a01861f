// Frame construction helpers shared by the sender (frame.cpp) and the receiver.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "argonaut/phonemes/frame.hpp"
#include "coding.hpp"

namespace argonaut::phonemes::detail {

[[nodiscard]] std::array<std::uint8_t, kHeaderBytes> header_bytes(std::uint8_t flags,
                                                                  std::uint8_t from,
                                                                  std::uint8_t to,
                                                                  std::size_t length);
[[nodiscard]] std::size_t coded_symbols(const Profile& p, std::size_t info_bytes);
[[nodiscard]] std::size_t letter_fragments(const PhonemeSet& set);
[[nodiscard]] std::size_t digits_for_bits(const Profile& p, std::size_t bits);
[[nodiscard]] std::uint32_t letters_crc(std::uint32_t tag, std::span<const std::uint8_t> header4,
                                        std::span<const std::uint8_t> segment,
                                        std::span<const std::size_t> letters);
[[nodiscard]] std::array<std::uint8_t, kSegmentHeaderBytes> segment_bytes(const Segment& s) noexcept;
/// The segment header of a segmented frame; nothing if it is not a valid one.
[[nodiscard]] std::optional<Segment> parse_segment(std::span<const std::uint8_t> bytes) noexcept;

/// CRC-24 (OpenPGP polynomial 0x864CFB, init 0xB704CE), fed a byte at a time.
struct Crc24 {
  std::uint32_t state = 0xB704CEu;
  void feed(std::uint8_t b) noexcept {
    state ^= static_cast<std::uint32_t>(b) << 16;
    for (int i = 0; i < 8; ++i) {
      state <<= 1;
      if (state & 0x1000000u) state ^= 0x1864CFBu;
    }
  }
  void feed(std::span<const std::uint8_t> bytes) noexcept {
    for (auto b : bytes) feed(b);
  }
  /// The 24-bit language tag, big-endian, ahead of the header (never sent).
  void feed_tag(std::uint32_t tag) noexcept {
    feed(static_cast<std::uint8_t>(tag >> 16));
    feed(static_cast<std::uint8_t>(tag >> 8));
    feed(static_cast<std::uint8_t>(tag));
  }
  [[nodiscard]] std::uint32_t value() const noexcept { return state & 0xFFFFFFu; }
};
void append_digits(std::span<const std::uint8_t> bytes, unsigned digit_bits, std::size_t digits,
                   std::vector<std::uint16_t>& out);
void append_coded(const Profile& p, std::span<const std::uint8_t> bytes, std::size_t first_symbol,
                  std::vector<std::uint16_t>& out);

}  // namespace argonaut::phonemes::detail

namespace argonaut::phonemes::detail {
/// Start of channel symbol j (0 = first preamble symbol) in samples at the internal rate, from
/// the start of the frame. Letter mode leaves guard_samples of silence after each phoneme.
[[nodiscard]] inline std::size_t symbol_start_samples(const Profile& p, const FrameShape& shape,
                                                      std::size_t fragments, std::size_t j) {
  const std::size_t n = p.symbol_samples;
  if (p.mode != Mode::letters || p.guard_samples == 0 || fragments == 0) return j * n;
  const std::size_t head = shape.preamble + shape.header + shape.segment;
  if (j < head) return j * n;
  const std::size_t letters = (shape.payload - digits_for_bits(p, 24)) / fragments;
  const std::size_t k = j - head;
  const std::size_t phoneme = n * fragments + p.guard_samples;
  if (k < letters * fragments) return head * n + (k / fragments) * phoneme + (k % fragments) * n;
  return head * n + letters * phoneme + (k - letters * fragments) * n;
}
}  // namespace argonaut::phonemes::detail
