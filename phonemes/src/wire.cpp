#include "argonaut/phonemes/wire.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace argonaut::phonemes {

namespace {
template <typename U>
void put(std::byte* p, U v) noexcept {
  for (std::size_t i = 0; i < sizeof(U); ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xFFu);
}
template <typename U>
U get(const std::byte* p) noexcept {
  U v = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i)
    v = static_cast<U>(
        v | static_cast<U>(static_cast<U>(std::to_integer<std::uint8_t>(p[i])) << (8 * i)));
  return v;
}
std::size_t text_length(const Frame& f) noexcept {
  return std::min(f.length, Frame::kMaxPayload);
}
}  // namespace

std::size_t heard_wire_size(const Frame& frame) noexcept {
  return kHeardWireHeader + text_length(frame);
}

std::size_t encode(const Frame& f, std::span<std::byte> out) noexcept {
  const std::size_t n = text_length(f);
  if (out.size() < kHeardWireHeader + n) return 0;
  std::byte* p = out.data();
  p[0] = kHeardWireMagic;
  p[1] = std::byte{kHeardWireVersion};
  p[2] = std::byte{static_cast<std::uint8_t>((f.ok ? 1u : 0u) | (f.header_ok ? 2u : 0u) |
                                             (f.segment.segmented() ? 4u : 0u))};
  p[3] = std::byte{f.from};
  p[4] = std::byte{f.to};
  p[5] = std::byte{static_cast<std::uint8_t>(n)};
  const Segment seg = f.segment.segmented() ? f.segment : Segment{};
  put(p + 6, seg.message_id);
  put(p + 8, std::bit_cast<std::uint32_t>(f.snr_db));
  put(p + 12, static_cast<std::uint64_t>(f.first_frame));
  put(p + 20, static_cast<std::uint64_t>(f.end_frame));
  put(p + 28, std::bit_cast<std::uint64_t>(f.sample_rate_hz));
  p[36] = std::byte{seg.index};
  p[37] = std::byte{seg.count};
  put(p + 38, std::uint16_t{0});
  for (std::size_t i = 0; i < n; ++i)
    p[kHeardWireHeader + i] = static_cast<std::byte>(static_cast<unsigned char>(f.payload[i]));
  return kHeardWireHeader + n;
}

std::optional<HeardMessage> decode(std::span<const std::byte> in) noexcept {
  if (in.size() < kHeardWireHeader) return std::nullopt;
  const std::byte* p = in.data();
  if (p[0] != kHeardWireMagic || std::to_integer<std::uint8_t>(p[1]) != kHeardWireVersion)
    return std::nullopt;
  const auto flags = std::to_integer<std::uint8_t>(p[2]);
  if (flags & ~7u) return std::nullopt;
  const auto n = std::to_integer<std::size_t>(p[5]);
  if (in.size() != kHeardWireHeader + n) return std::nullopt;
  if (get<std::uint16_t>(p + 38) != 0) return std::nullopt;
  HeardMessage m;
  m.ok = flags & 1u;
  m.header_ok = flags & 2u;
  Segment seg;
  seg.message_id = get<std::uint16_t>(p + 6);
  seg.index = std::to_integer<std::uint8_t>(p[36]);
  seg.count = std::to_integer<std::uint8_t>(p[37]);
  if (flags & 4u) {
    if (seg.count < 2 || seg.index >= seg.count) return std::nullopt;
  } else if (seg.message_id != 0 || seg.index != 0 || seg.count != 0) {
    return std::nullopt;
  }
  m.segment = seg;
  m.from = std::to_integer<std::uint8_t>(p[3]);
  m.to = std::to_integer<std::uint8_t>(p[4]);
  m.length = n;
  m.snr_db = std::bit_cast<float>(get<std::uint32_t>(p + 8));
  m.first_frame = static_cast<std::int64_t>(get<std::uint64_t>(p + 12));
  m.end_frame = static_cast<std::int64_t>(get<std::uint64_t>(p + 20));
  m.sample_rate_hz = std::bit_cast<double>(get<std::uint64_t>(p + 28));
  if (!std::isfinite(m.snr_db)) return std::nullopt;
  if (!std::isfinite(m.sample_rate_hz) || !(m.sample_rate_hz > 0)) return std::nullopt;
  if (m.end_frame < m.first_frame) return std::nullopt;
  for (std::size_t i = 0; i < n; ++i)
    m.text_bytes[i] = static_cast<char>(std::to_integer<unsigned char>(p[kHeardWireHeader + i]));
  return m;
}

}  // namespace argonaut::phonemes
