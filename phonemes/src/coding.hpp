// Channel coding internals: convolutional codes (libfec Viterbi), puncturing, interleaving,
// Reed-Solomon (libfec), Gray mapping. Not part of the public API.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "argonaut/phonemes/profile.hpp"

namespace argonaut::phonemes::detail {

/// Tail bits that return the encoder to state 0 (K - 1).
[[nodiscard]] unsigned tail_bits(InnerCode code) noexcept;
/// Channel bits for `info_bytes` bytes, tail included, after puncturing.
[[nodiscard]] std::size_t coded_bits(InnerCode code, std::size_t info_bytes) noexcept;
/// Coded bits the encoder emits before input bit `info_bit` (so input bit i's own outputs
/// start there, and it drives the outputs up to coded_position(i + K)).
[[nodiscard]] std::size_t coded_position(InnerCode code, std::size_t info_bit) noexcept;
/// Encodes bytes (MSB first) and appends 0/1 channel bits to `out`.
void conv_encode(InnerCode code, std::span<const std::uint8_t> bytes,
                 std::vector<std::uint8_t>& out);

/// A preallocated soft-decision Viterbi decoder for blocks up to max_info_bytes.
class ViterbiDecoder {
 public:
  ViterbiDecoder(InnerCode code, std::size_t max_info_bytes);
  ~ViterbiDecoder();
  ViterbiDecoder(const ViterbiDecoder&) = delete;
  ViterbiDecoder& operator=(const ViterbiDecoder&) = delete;
  /// soft: coded_bits(code, info_bytes) values, 0 = strong 0, 255 = strong 1, 128 = unknown,
  /// in channel (punctured) order. Writes info_bytes bytes to out. No allocation.
  bool decode(std::span<const std::uint8_t> soft, std::size_t info_bytes,
              std::span<std::uint8_t> out) noexcept;

 private:
  InnerCode code_;
  std::size_t max_info_bytes_;
  void* decoder_ = nullptr;
  std::vector<std::uint8_t> depunctured_;
};

/// Reed-Solomon over GF(256) (CCSDS field polynomial 0x11d, fcr 1, prim 1), shortened by
/// leading zeros so that one codec serves every length.
class ReedSolomon {
 public:
  explicit ReedSolomon(std::size_t parity_bytes);
  ~ReedSolomon();
  ReedSolomon(const ReedSolomon&) = delete;
  ReedSolomon& operator=(const ReedSolomon&) = delete;
  [[nodiscard]] std::size_t parity_bytes() const noexcept { return parity_; }
  /// data.size() + parity_bytes() <= 255.
  void encode(std::span<const std::uint8_t> data, std::span<std::uint8_t> parity) noexcept;
  /// Corrects data+parity in place; returns bytes corrected, or -1 if uncorrectable.
  /// erasures: positions within codeword known to be unreliable (may be empty).
  int decode(std::span<std::uint8_t> codeword, std::span<const int> erasures = {}) noexcept;

 private:
  std::size_t parity_;
  void* rs_ = nullptr;
  std::uint8_t block_[255] = {};
  int erasure_positions_[32] = {};
};

/// Interleaver over n channel bits: bit j goes to position (j * step) mod n.
[[nodiscard]] std::size_t interleave_step(std::size_t n) noexcept;

/// Gray code: tone t within a sub-band carries bits t ^ (t >> 1).
[[nodiscard]] inline unsigned gray(unsigned t) noexcept {
  return t ^ (t >> 1);
}
[[nodiscard]] inline unsigned gray_inverse(unsigned g) noexcept {
  unsigned t = 0;
  for (; g; g >>= 1) t ^= g;
  return t;
}

/// Sub-band of coded symbol i (counted from the first symbol after the preamble).
[[nodiscard]] inline std::size_t subband_of(const Profile& p, std::size_t i) noexcept {
  const std::size_t h = p.subbands();
  return h <= 1 ? 0 : (i * p.hop_step) % h;
}

/// Header bytes of a frame: version|flags, from, to, length, crc8 of the four.
inline constexpr std::size_t kHeaderBytes = 5;
/// Bits per digit of the uncoded control fields in letter mode.
[[nodiscard]] unsigned letter_digit_bits(const Profile& p) noexcept;
inline constexpr std::size_t kCrcBytes = 3;

}  // namespace argonaut::phonemes::detail
