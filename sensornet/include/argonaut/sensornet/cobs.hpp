// Consistent Overhead Byte Stuffing (Cheshire & Baker 1999): the encoded form contains no zero
// byte, so 0x00 delimits frames on a byte stream and a receiver resynchronises at the next 0x00.
#pragma once

#include <cstddef>
#include <span>

namespace argonaut::sensornet {

/// Largest encoded size for `n` input bytes (without the 0x00 delimiter): n + ceil(n/254) + 1.
constexpr std::size_t cobs_max_encoded_size(std::size_t n) noexcept {
  return n + n / 254 + 1;
}

/// Encodes `in` into `out`. Returns the encoded length, or 0 if `out` is too small.
/// O(n), RT-safe.
[[nodiscard]] std::size_t cobs_encode(std::span<const std::byte> in,
                                      std::span<std::byte> out) noexcept;

/// Decodes one COBS block (delimiter already removed). Returns the decoded length, or 0 when the
/// input is malformed (contains 0x00, a code points past the end) or `out` is too small.
/// An empty input decodes to an error (0) as well: an empty frame is never valid here.
[[nodiscard]] std::size_t cobs_decode(std::span<const std::byte> in,
                                      std::span<std::byte> out) noexcept;

}  // namespace argonaut::sensornet
