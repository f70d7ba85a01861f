// Error category, checksums, COBS and the frame codec.
#include <array>
#include <charconv>
#include <cstring>
#include <optional>

#include "argonaut/sensornet/cobs.hpp"
#include "argonaut/sensornet/crc.hpp"
#include "argonaut/sensornet/errc.hpp"
#include "argonaut/sensornet/frame.hpp"
#include "argonaut/sensornet/link.hpp"

namespace argonaut::sensornet {

namespace {
class Category final : public std::error_category {
 public:
  const char* name() const noexcept override { return "sensornet"; }
  std::string message(int ev) const override {
    switch (static_cast<errc>(ev)) {
      case errc::ok:
        return "ok";
      case errc::would_block:
        return "queue full, try again later";
      case errc::link_down:
        return "no link up towards the destination";
      case errc::payload_too_large:
        return "payload larger than the frame allows";
      case errc::bad_address:
        return "bad address";
      case errc::bad_frame:
        return "malformed frame";
      case errc::bad_crc:
        return "CRC mismatch";
      case errc::bad_version:
        return "unknown wire-format version (this build speaks frame v2; v1 frames are refused)";
      case errc::bad_config:
        return "bad configuration";
      case errc::timeout:
        return "timeout";
      case errc::delivery_failed:
        return "delivery failed";
      case errc::modbus_illegal_function:
        return "modbus exception 1: illegal function";
      case errc::modbus_illegal_address:
        return "modbus exception 2: illegal data address";
      case errc::modbus_illegal_value:
        return "modbus exception 3: illegal data value";
      case errc::modbus_device_failure:
        return "modbus exception 4: server device failure";
      case errc::modbus_bad_response:
        return "modbus: malformed response";
      case errc::busy:
        return "an operation is already in flight";
      case errc::bus_off:
        return "CAN bus-off";
      case errc::unsupported:
        return "not supported by this port or kernel";
      case errc::eof:
        return "end of file: the port was closed or unplugged";
    }
    return "unknown sensornet error";
  }
};

constexpr std::array<std::uint32_t, 256> make_crc32c_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr auto kCrc32cTable = make_crc32c_table();

constexpr std::array<std::uint16_t, 256> make_crc16_table() {
  std::array<std::uint16_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0xA001u : c >> 1;
    t[i] = static_cast<std::uint16_t>(c);
  }
  return t;
}
constexpr auto kCrc16Table = make_crc16_table();

void put16(std::byte* p, std::uint16_t v) {
  p[0] = static_cast<std::byte>(v & 0xFF);
  p[1] = static_cast<std::byte>(v >> 8);
}
void put32(std::byte* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
}
std::uint16_t get16(const std::byte* p) {
  return static_cast<std::uint16_t>(std::to_integer<unsigned>(p[0]) |
                                    (std::to_integer<unsigned>(p[1]) << 8));
}
std::uint32_t get32(const std::byte* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{std::to_integer<std::uint8_t>(p[i])} << (8 * i);
  return v;
}
}  // namespace

const std::error_category& sensornet_category() noexcept {
  static const Category c;
  return c;
}

std::uint32_t crc32c(std::span<const std::byte> data, std::uint32_t seed) noexcept {
  std::uint32_t c = ~seed;
  for (const std::byte b : data)
    c = kCrc32cTable[(c ^ std::to_integer<std::uint32_t>(b)) & 0xFFu] ^ (c >> 8);
  return ~c;
}

std::uint16_t crc16_modbus(std::span<const std::byte> data) noexcept {
  std::uint16_t c = 0xFFFF;
  for (const std::byte b : data)
    c = static_cast<std::uint16_t>(kCrc16Table[(c ^ std::to_integer<unsigned>(b)) & 0xFFu] ^
                                   (c >> 8));
  return c;
}

std::size_t cobs_encode(std::span<const std::byte> in, std::span<std::byte> out) noexcept {
  if (out.size() < cobs_max_encoded_size(in.size())) return 0;
  std::size_t code_at = 0, o = 1;
  std::uint8_t code = 1;
  for (const std::byte b : in) {
    if (b == std::byte{0}) {
      out[code_at] = static_cast<std::byte>(code);
      code_at = o++;
      code = 1;
    } else {
      out[o++] = b;
      if (++code == 0xFF) {
        out[code_at] = static_cast<std::byte>(code);
        code_at = o++;
        code = 1;
      }
    }
  }
  out[code_at] = static_cast<std::byte>(code);
  return o;
}

std::size_t cobs_decode(std::span<const std::byte> in, std::span<std::byte> out) noexcept {
  std::size_t i = 0, o = 0;
  const std::size_t n = in.size();
  if (n == 0) return 0;
  while (i < n) {
    const auto code = std::to_integer<std::size_t>(in[i]);
    if (code == 0 || i + code > n) return 0;
    ++i;
    for (std::size_t k = 1; k < code; ++k) {
      if (in[i] == std::byte{0} || o >= out.size()) return 0;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < n) {
      if (o >= out.size()) return 0;
      out[o++] = std::byte{0};
    }
  }
  return o;
}

namespace {
// Frame v2 bits (frame.hpp).
constexpr unsigned kV2 = 0x80, kExt = 0x40, kDst = 0x20, kAck = 0x10, kWide = 0x08;
constexpr unsigned kHasHops = 0x08, kHasAge = 0x04, kHasBoot = 0x02, kLong = 0x01;

bool short_address(Address a) noexcept {
  return !a.is_broadcast() && a.depth() <= 1;
}
}  // namespace

std::size_t encode_frame(const FrameHeader& h, std::span<const std::byte> payload,
                         std::span<std::byte> out) noexcept {
  if (payload.size() > kMaxPayloadBytes || h.src.is_broadcast()) return 0;
  const auto kind = static_cast<unsigned>(h.kind);
  if (kind < 1 || kind > 7) return 0;
  const bool has_dst = !h.dst.is_broadcast();
  const bool is_long = !short_address(h.src) || (has_dst && !short_address(h.dst));
  const bool wide = h.subject > 0xFF;
  unsigned ext = 0;
  if (h.hops) ext |= kHasHops;
  if (h.age_us) ext |= kHasAge;
  if (h.boot) ext |= kHasBoot;
  if (is_long) ext |= kLong;
  const bool has_ext = ext != 0;
  const std::size_t header = 3 + (has_ext ? 1 : 0) + (is_long ? 4 : 1) * (has_dst ? 2 : 1) +
                             (wide ? 2 : 1) + (h.hops ? 1 : 0) + (h.age_us ? 4 : 0) +
                             (h.boot ? 4 : 0);
  const std::size_t n = header + payload.size() + kCrcBytes;
  if (out.size() < n) return 0;
  std::byte* p = out.data();
  p[0] = static_cast<std::byte>(kV2 | (has_ext ? kExt : 0u) | (has_dst ? kDst : 0u) |
                                ((h.flags & kFlagAckRequested) ? kAck : 0u) | (wide ? kWide : 0u) |
                                kind);
  put16(p + 1, h.seq);
  std::size_t o = 3;
  if (has_ext) p[o++] = static_cast<std::byte>(ext);
  auto put_address = [&](Address a) {
    if (is_long) {
      put32(p + o, a.value);
      o += 4;
    } else {
      p[o++] = static_cast<std::byte>(a.level(0));
    }
  };
  put_address(h.src);
  if (has_dst) put_address(h.dst);
  if (wide) {
    put16(p + o, h.subject);
    o += 2;
  } else {
    p[o++] = static_cast<std::byte>(h.subject);
  }
  if (h.hops) p[o++] = static_cast<std::byte>(h.hops);
  if (h.age_us) {
    put32(p + o, h.age_us);
    o += 4;
  }
  if (h.boot) {
    put32(p + o, h.boot);
    o += 4;
  }
  if (!payload.empty()) std::memcpy(p + o, payload.data(), payload.size());
  o += payload.size();
  put32(p + o, crc32c(std::span<const std::byte>(p, o)));
  return n;
}

std::error_code decode_frame(std::span<const std::byte> f, FrameView& out) noexcept {
  if (f.size() < kMinFrameBytes || f.size() > kMaxFrameBytes) return errc::bad_frame;
  const std::size_t body = f.size() - kCrcBytes;
  if (crc32c(f.first(body)) != get32(f.data() + body)) return errc::bad_crc;
  const auto b0 = std::to_integer<unsigned>(f[0]);
  if (!(b0 & kV2)) return errc::bad_version;  // 0x01: frame v1; anything else: unknown
  const std::byte* p = f.data();
  std::size_t o = 3;
  unsigned ext = 0;
  if (b0 & kExt) {
    ext = std::to_integer<unsigned>(p[o++]);
    if (ext == 0 || (ext & 0xF0u)) return errc::bad_frame;  // reserved bits, or an empty ext
  }
  const bool has_dst = b0 & kDst, is_long = ext & kLong, wide = b0 & kWide;
  const std::size_t header = o + (is_long ? 4 : 1) * (has_dst ? 2 : 1) + (wide ? 2 : 1) +
                             ((ext & kHasHops) ? 1 : 0) + ((ext & kHasAge) ? 4 : 0) +
                             ((ext & kHasBoot) ? 4 : 0);
  if (header > body) return errc::bad_frame;
  const unsigned kind = b0 & 7u;
  if (kind < 1 || kind > 7) return errc::bad_frame;
  FrameHeader& h = out.header;
  h = FrameHeader{};
  h.kind = static_cast<Kind>(kind);
  h.flags = (b0 & kAck) ? kFlagAckRequested : 0;
  h.seq = get16(p + 1);
  auto get_address = [&]() -> std::optional<Address> {
    if (is_long) {
      const Address a{get32(p + o)};
      o += 4;
      return a;
    }
    const auto level = std::to_integer<std::uint8_t>(p[o++]);
    if (level == 0xFF) return std::nullopt;
    return level == 0 ? Address{0} : Address::node(level);
  };
  const auto src = get_address();
  if (!src || src->is_broadcast()) return errc::bad_frame;
  h.src = *src;
  if (has_dst) {
    const auto dst = get_address();
    if (!dst) return errc::bad_frame;
    h.dst = *dst;
  }
  if (wide) {
    h.subject = get16(p + o);
    o += 2;
  } else {
    h.subject = std::to_integer<std::uint8_t>(p[o++]);
  }
  if (ext & kHasHops) h.hops = std::to_integer<std::uint8_t>(p[o++]);
  if (ext & kHasAge) {
    h.age_us = get32(p + o);
    o += 4;
  }
  if (ext & kHasBoot) {
    h.boot = get32(p + o);
    o += 4;
    if ((h.boot & kBootIdMask) == 0) return errc::bad_frame;
  }
  out.payload = f.subspan(o, body - o);
  return {};
}

std::size_t encode_with_hops(const FrameView& frame, std::uint8_t hops,
                             std::span<std::byte> out) noexcept {
  FrameHeader h = frame.header;
  h.hops = hops;
  return encode_frame(h, frame.payload, out);
}

bool check_frame(std::span<const std::byte> frame, LinkCounters& c) noexcept {
  FrameView v;
  const auto ec = decode_frame(frame, v);
  if (!ec) return true;
  if (ec == errc::bad_crc)
    ++c.crc_errors;
  else if (ec == errc::bad_version)
    ++c.version_errors;
  else
    ++c.framing_errors;
  return false;
}

std::optional<Address> Address::parse(std::string_view text) noexcept {
  if (text.empty() || text == "root") return Address{0};
  if (text == "*") return kBroadcast;
  std::uint32_t v = 0;
  int level = 0;
  std::size_t i = 0;
  while (i <= text.size()) {
    const std::size_t dot = text.find('.', i);
    const std::string_view part =
        text.substr(i, dot == std::string_view::npos ? std::string_view::npos : dot - i);
    if (part.empty() || level >= kMaxDepth) return std::nullopt;
    unsigned x = 0;
    const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), x);
    if (ec != std::errc{} || ptr != part.data() + part.size() || x < 1 || x > 254)
      return std::nullopt;
    v |= x << (24 - 8 * level);
    ++level;
    if (dot == std::string_view::npos) break;
    i = dot + 1;
    if (i == text.size()) return std::nullopt;
  }
  return Address{v};
}

std::string Address::to_string() const {
  if (is_broadcast()) return "*";
  const int d = depth();
  if (d == 0) return "root";
  std::string s;
  for (int i = 0; i < d; ++i) {
    if (i) s += '.';
    s += std::to_string(level(i));
  }
  return s;
}

}  // namespace argonaut::sensornet
