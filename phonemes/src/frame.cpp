#include "argonaut/phonemes/frame.hpp"

#include <stdexcept>

#include "coding.hpp"
#include "frame_layout.hpp"

namespace argonaut::phonemes {

std::uint32_t crc24(std::span<const std::uint8_t> bytes) noexcept {
  std::uint32_t crc = 0xB704CEu;
  for (auto b : bytes) {
    crc ^= static_cast<std::uint32_t>(b) << 16;
    for (int i = 0; i < 8; ++i) {
      crc <<= 1;
      if (crc & 0x1000000u) crc ^= 0x1864CFBu;
    }
  }
  return crc & 0xFFFFFFu;
}

std::uint8_t crc8(std::span<const std::uint8_t> bytes) noexcept {
  std::uint8_t crc = 0;
  for (auto b : bytes) {
    crc ^= b;
    for (int i = 0; i < 8; ++i)
      crc = static_cast<std::uint8_t>((crc & 0x80) ? (crc << 1) ^ 0x07 : crc << 1);
  }
  return crc;
}

namespace detail {

std::array<std::uint8_t, kHeaderBytes> header_bytes(std::uint8_t flags, std::uint8_t from,
                                                    std::uint8_t to, std::size_t length) {
  std::array<std::uint8_t, kHeaderBytes> h{};
  h[0] = static_cast<std::uint8_t>((kFrameVersion << 4) | (flags & 0x0f));
  h[1] = from;
  h[2] = to;
  h[3] = static_cast<std::uint8_t>(length);
  h[4] = crc8(std::span<const std::uint8_t>(h.data(), 4));
  return h;
}

std::size_t coded_symbols(const Profile& p, std::size_t info_bytes) {
  const std::size_t bits = coded_bits(p.inner_code, info_bytes);
  const unsigned b = p.bits_per_symbol();
  return (bits + b - 1) / b;
}

std::size_t letter_fragments(const PhonemeSet& set) {
  return set.phonemes.empty() ? 0 : set.phonemes.front().size();
}

std::size_t digits_for_bits(const Profile& p, std::size_t bits) {
  const unsigned d = letter_digit_bits(p);
  return (bits + d - 1) / d;
}

// Splits bytes into big-endian digits of `digit_bits` bits (the last one zero-padded).
void append_digits(std::span<const std::uint8_t> bytes, unsigned digit_bits, std::size_t digits,
                   std::vector<std::uint16_t>& out) {
  std::size_t bit = 0;
  for (std::size_t d = 0; d < digits; ++d) {
    unsigned v = 0;
    for (unsigned k = 0; k < digit_bits; ++k, ++bit) {
      const unsigned b = bit < bytes.size() * 8 ? (bytes[bit / 8] >> (7 - bit % 8)) & 1u : 0u;
      v = (v << 1) | b;
    }
    out.push_back(static_cast<std::uint16_t>(v));
  }
}

// CRC-24 over the header's four bytes and each letter index as two big-endian bytes, computed
// in place (the receiver calls it in its real-time path).
std::uint32_t letters_crc(std::span<const std::uint8_t> header4,
                          std::span<const std::size_t> letters) {
  std::uint32_t crc = 0xB704CEu;
  auto feed = [&crc](std::uint8_t b) {
    crc ^= static_cast<std::uint32_t>(b) << 16;
    for (int i = 0; i < 8; ++i) {
      crc <<= 1;
      if (crc & 0x1000000u) crc ^= 0x1864CFBu;
    }
  };
  for (auto b : header4) feed(b);
  for (auto l : letters) {
    feed(static_cast<std::uint8_t>(l >> 8));
    feed(static_cast<std::uint8_t>(l));
  }
  return crc & 0xFFFFFFu;
}

void append_coded(const Profile& p, std::span<const std::uint8_t> bytes, std::size_t first_symbol,
                  std::vector<std::uint16_t>& out) {
  std::vector<std::uint8_t> bits;
  conv_encode(p.inner_code, bytes, bits);
  const unsigned b = p.bits_per_symbol();
  const std::size_t symbols = (bits.size() + b - 1) / b;
  const std::size_t n = symbols * b;
  bits.resize(n, 0);
  std::vector<std::uint8_t> interleaved(n);
  const std::size_t step = interleave_step(n);
  for (std::size_t j = 0; j < n; ++j) interleaved[(j * step) % n] = bits[j];
  for (std::size_t s = 0; s < symbols; ++s) {
    unsigned v = 0;
    for (unsigned k = 0; k < b; ++k) v = (v << 1) | interleaved[s * b + k];
    const std::size_t band = subband_of(p, first_symbol + s);
    out.push_back(static_cast<std::uint16_t>(band * p.tones_per_symbol + gray_inverse(v)));
  }
}

}  // namespace detail

FrameShape frame_shape(const Profile& p, std::size_t length) {
  using namespace detail;
  FrameShape s;
  s.preamble = p.preamble.size();
  if (p.mode == Mode::coded) {
    s.header = coded_symbols(p, kHeaderBytes);
    s.payload = coded_symbols(p, length + kCrcBytes + p.rs_parity_bytes);
  } else {
    const PhonemeSet set = phoneme_set(p);
    s.header = digits_for_bits(p, kHeaderBytes * 8);
    s.payload = length * letter_fragments(set) + digits_for_bits(p, 24);
  }
  return s;
}

double airtime_s(const Profile& p, std::size_t length) {
  const FrameShape s = frame_shape(p, length);
  const double guard = p.mode == Mode::letters
                           ? static_cast<double>(length * p.guard_samples) / p.internal_rate_hz
                           : 0.0;
  return static_cast<double>(s.total()) * p.symbol_duration_s() + guard;
}

std::vector<std::uint16_t> channel_symbols(const Profile& p, const Message& m) {
  using namespace detail;
  std::vector<std::uint16_t> out(p.preamble.begin(), p.preamble.end());
  if (p.mode == Mode::coded) {
    const std::size_t length = m.text.size();
    if (length > p.max_payload_bytes)
      throw std::invalid_argument("message of " + std::to_string(length) +
                                  " bytes is longer than profile '" + p.name + "' carries (" +
                                  std::to_string(p.max_payload_bytes) + ")");
    const auto header = header_bytes(m.flags, m.from, m.to, length);
    append_coded(p, header, 0, out);
    std::vector<std::uint8_t> block(m.text.begin(), m.text.end());
    std::vector<std::uint8_t> checked(header.begin(), header.begin() + 4);
    checked.insert(checked.end(), block.begin(), block.end());
    const std::uint32_t crc = crc24(checked);
    block.push_back(static_cast<std::uint8_t>(crc >> 16));
    block.push_back(static_cast<std::uint8_t>(crc >> 8));
    block.push_back(static_cast<std::uint8_t>(crc));
    std::vector<std::uint8_t> parity(p.rs_parity_bytes);
    ReedSolomon rs(p.rs_parity_bytes);
    rs.encode(block, parity);
    block.insert(block.end(), parity.begin(), parity.end());
    append_coded(p, block, coded_symbols(p, kHeaderBytes), out);
    return out;
  }
  const PhonemeSet set = phoneme_set(p);
  const std::vector<std::size_t> letters = set.alphabet.encode(m.text);
  if (letters.size() > p.max_payload_bytes)
    throw std::invalid_argument("message of " + std::to_string(letters.size()) +
                                " letters is longer than profile '" + p.name + "' carries (" +
                                std::to_string(p.max_payload_bytes) + ")");
  const auto header = header_bytes(m.flags, m.from, m.to, letters.size());
  const unsigned d = letter_digit_bits(p);
  append_digits(header, d, digits_for_bits(p, kHeaderBytes * 8), out);
  for (auto l : letters)
    for (auto tone : set.phonemes[l]) out.push_back(tone);
  const std::uint32_t crc = letters_crc(std::span<const std::uint8_t>(header.data(), 4), letters);
  const std::uint8_t crc_bytes[3] = {static_cast<std::uint8_t>(crc >> 16),
                                     static_cast<std::uint8_t>(crc >> 8),
                                     static_cast<std::uint8_t>(crc)};
  append_digits(crc_bytes, d, digits_for_bits(p, 24), out);
  return out;
}

}  // namespace argonaut::phonemes
