// The hearing node's stream-clock heartbeat (subject kSubjectHearingClock), a message of the
// robot runtime itself: it tells the motion node how far the hearing node's audio has got, so
// bearings (stamped on the audio's sample clock) are placed on the motion node's clock, and its
// silence is the "hearing node's heartbeats went stale" safety stop.
//
// HearingClock, version 1, 12 bytes, little-endian:
//   0 u8 magic 0x48   1 u8 version (1)   2 u16 reserved (0)   4 f64 stream_s (>= 0, finite)
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>

namespace argonaut::tools {

inline constexpr std::size_t kHearingClockWireSize = 12;

struct HearingClock {
  double stream_s = 0;  ///< audio processed so far (end of the latest block), seconds
};

[[nodiscard]] inline std::size_t encode(const HearingClock& c, std::span<std::byte> out) noexcept {
  if (out.size() < kHearingClockWireSize) return 0;
  out[0] = std::byte{0x48};
  out[1] = std::byte{1};
  out[2] = out[3] = std::byte{0};
  const auto v = std::bit_cast<std::uint64_t>(c.stream_s);
  for (std::size_t i = 0; i < 8; ++i) out[4 + i] = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
  return kHearingClockWireSize;
}

[[nodiscard]] inline std::optional<HearingClock> decode_hearing_clock(
    std::span<const std::byte> in) noexcept {
  if (in.size() != kHearingClockWireSize || in[0] != std::byte{0x48} || in[1] != std::byte{1} ||
      in[2] != std::byte{0} || in[3] != std::byte{0})
    return std::nullopt;
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i)
    v |= std::uint64_t{std::to_integer<std::uint8_t>(in[4 + i])} << (8 * i);
  const double s = std::bit_cast<double>(v);
  if (!std::isfinite(s) || s < 0) return std::nullopt;
  return HearingClock{s};
}

/// Maps the hearing node's audio clock onto the motion node's clock: each heartbeat says the
/// audio had reached stream_s when it was sent, age_s before it arrived at arrival_s; the
/// least-delayed heartbeat seen gives the offset (queueing only ever adds delay).
class StreamClockMap {
 public:
  void heartbeat(double arrival_s, double age_s, double stream_s) noexcept {
    const double off = arrival_s - age_s - stream_s;
    if (std::isfinite(off) && off < offset_s_) offset_s_ = off;
  }
  [[nodiscard]] bool known() const noexcept { return std::isfinite(offset_s_); }
  /// The local time of an audio time; before the first heartbeat, `fallback_s` (the arrival).
  [[nodiscard]] double to_local(double stream_s, double fallback_s) const noexcept {
    return known() ? stream_s + offset_s_ : fallback_s;
  }

 private:
  double offset_s_ = std::numeric_limits<double>::infinity();
};

}  // namespace argonaut::tools
