// Error category, checksums, COBS and the frame codec.
#include <array>
#include <charconv>
#include <cstring>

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
        return "unknown wire-format version";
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

std::size_t encode_frame(const FrameHeader& h, std::span<const std::byte> payload,
                         std::span<std::byte> out) noexcept {
  if (payload.size() > kMaxPayloadBytes) return 0;
  const std::size_t n = kHeaderBytes + payload.size() + kCrcBytes;
  if (out.size() < n) return 0;
  std::byte* p = out.data();
  p[0] = static_cast<std::byte>(kFrameVersion);
  p[1] = static_cast<std::byte>(h.kind);
  p[2] = static_cast<std::byte>(h.flags);
  p[3] = static_cast<std::byte>(h.hops);
  put32(p + 4, h.src.value);
  put32(p + 8, h.dst.value);
  put16(p + 12, h.subject);
  put16(p + 14, h.seq);
  put32(p + 16, h.age_us);
  if (!payload.empty()) std::memcpy(p + kHeaderBytes, payload.data(), payload.size());
  put32(p + kHeaderBytes + payload.size(),
        crc32c(std::span<const std::byte>(p, kHeaderBytes + payload.size())));
  return n;
}

std::error_code decode_frame(std::span<const std::byte> f, FrameView& out) noexcept {
  if (f.size() < kHeaderBytes + kCrcBytes || f.size() > kMaxFrameBytes) return errc::bad_frame;
  const std::size_t body = f.size() - kCrcBytes;
  if (crc32c(f.first(body)) != get32(f.data() + body)) return errc::bad_crc;
  if (std::to_integer<std::uint8_t>(f[0]) != kFrameVersion) return errc::bad_version;
  const auto kind = std::to_integer<std::uint8_t>(f[1]);
  if (kind < 1 || kind > 7) return errc::bad_frame;
  out.header.kind = static_cast<Kind>(kind);
  out.header.flags = std::to_integer<std::uint8_t>(f[2]);
  out.header.hops = std::to_integer<std::uint8_t>(f[3]);
  out.header.src.value = get32(f.data() + 4);
  out.header.dst.value = get32(f.data() + 8);
  out.header.subject = get16(f.data() + 12);
  out.header.seq = get16(f.data() + 14);
  out.header.age_us = get32(f.data() + 16);
  out.payload = f.subspan(kHeaderBytes, body - kHeaderBytes);
  return {};
}

void set_hops(std::span<std::byte> f, std::uint8_t hops) noexcept {
  if (f.size() < kHeaderBytes + kCrcBytes) return;
  f[3] = static_cast<std::byte>(hops);
  const std::size_t body = f.size() - kCrcBytes;
  put32(f.data() + body, crc32c(f.first(body)));
}

bool check_frame(std::span<const std::byte> frame, LinkCounters& c) noexcept {
  FrameView v;
  const auto ec = decode_frame(frame, v);
  if (!ec) return true;
  if (ec == errc::bad_crc)
    ++c.crc_errors;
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
