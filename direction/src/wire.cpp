#include "argonaut/direction/wire.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace argonaut::direction {

namespace {
template <typename U>
void put(std::byte* p, U v) noexcept {
  for (std::size_t i = 0; i < sizeof(U); ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
}
template <typename U>
U get(const std::byte* p) noexcept {
  U v = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i)
    v |= static_cast<U>(std::to_integer<U>(p[i]) << (8 * i));
  return v;
}
constexpr float kPiTol = 3.14159275f;  // pi rounded up in float
}  // namespace

std::size_t encode(const BearingEvent& e, std::span<std::byte> out) noexcept {
  if (out.size() < kBearingWireSize) return 0;
  std::byte* p = out.data();
  p[0] = kBearingWireMagic;
  p[1] = std::byte{kBearingWireVersion};
  p[2] = std::byte{static_cast<std::uint8_t>((e.has_t ? 1u : 0u) | (e.mirrored ? 2u : 0u))};
  p[3] = std::byte{e.track};
  put(p + 4, static_cast<std::uint64_t>(e.first_frame));
  put(p + 12, std::bit_cast<std::uint64_t>(e.sample_rate_hz));
  const std::int64_t ns =
      e.has_t ? std::chrono::duration_cast<std::chrono::nanoseconds>(e.t.time_since_epoch()).count()
              : 0;
  put(p + 20, static_cast<std::uint64_t>(ns));
  put(p + 28, std::bit_cast<std::uint32_t>(e.azimuth_array_rad));
  put(p + 32, std::bit_cast<std::uint32_t>(e.azimuth_robot_rad));
  put(p + 36, std::bit_cast<std::uint32_t>(e.confidence));
  put(p + 40, std::bit_cast<std::uint32_t>(e.level_db));
  return kBearingWireSize;
}

std::optional<BearingEvent> decode(std::span<const std::byte> in) noexcept {
  if (in.size() != kBearingWireSize) return std::nullopt;
  const std::byte* p = in.data();
  if (p[0] != kBearingWireMagic || std::to_integer<std::uint8_t>(p[1]) != kBearingWireVersion)
    return std::nullopt;
  const auto flags = std::to_integer<std::uint8_t>(p[2]);
  if (flags & ~3u) return std::nullopt;
  BearingEvent e;
  e.has_t = flags & 1u;
  e.mirrored = flags & 2u;
  e.track = std::to_integer<std::uint8_t>(p[3]);
  e.first_frame = static_cast<std::int64_t>(get<std::uint64_t>(p + 4));
  e.sample_rate_hz = std::bit_cast<double>(get<std::uint64_t>(p + 12));
  const auto ns = static_cast<std::int64_t>(get<std::uint64_t>(p + 20));
  if (!e.has_t && ns != 0) return std::nullopt;
  e.t = std::chrono::steady_clock::time_point(
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::nanoseconds(ns)));
  e.azimuth_array_rad = std::bit_cast<float>(get<std::uint32_t>(p + 28));
  e.azimuth_robot_rad = std::bit_cast<float>(get<std::uint32_t>(p + 32));
  e.confidence = std::bit_cast<float>(get<std::uint32_t>(p + 36));
  e.level_db = std::bit_cast<float>(get<std::uint32_t>(p + 40));
  if (!std::isfinite(e.sample_rate_hz) || e.sample_rate_hz < 0) return std::nullopt;
  if (!std::isfinite(e.level_db)) return std::nullopt;
  if (!(std::abs(e.azimuth_array_rad) <= kPiTol) || !(std::abs(e.azimuth_robot_rad) <= kPiTol))
    return std::nullopt;
  if (!(e.confidence >= 0.0f && e.confidence <= 1.0f)) return std::nullopt;
  return e;
}

}  // namespace argonaut::direction
