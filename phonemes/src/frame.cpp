#include "argonaut/phonemes/frame.hpp"

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "coding.hpp"
#include "frame_layout.hpp"

namespace argonaut::phonemes {

std::uint32_t crc24(std::span<const std::uint8_t> bytes) noexcept {
  detail::Crc24 crc;
  crc.feed(bytes);
  return crc.value();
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

// CRC-24 over the language tag, the header's four bytes, the segment header (if any) and
// each letter index as 2 big-endian bytes, computed in place (the receiver calls it in its
// real-time path).
std::uint32_t letters_crc(std::uint32_t tag, std::span<const std::uint8_t> header4,
                          std::span<const std::uint8_t> segment,
                          std::span<const std::size_t> letters) {
  Crc24 crc;
  crc.feed_tag(tag);
  crc.feed(header4);
  crc.feed(segment);
  for (auto l : letters) {
    crc.feed(static_cast<std::uint8_t>(l >> 8));
    crc.feed(static_cast<std::uint8_t>(l));
  }
  return crc.value();
}

std::array<std::uint8_t, kSegmentHeaderBytes> segment_bytes(const Segment& s) noexcept {
  return {static_cast<std::uint8_t>(s.message_id >> 8), static_cast<std::uint8_t>(s.message_id),
          s.index, s.count};
}

std::optional<Segment> parse_segment(std::span<const std::uint8_t> b) noexcept {
  if (b.size() < kSegmentHeaderBytes) return std::nullopt;
  Segment s;
  s.message_id = static_cast<std::uint16_t>((b[0] << 8) | b[1]);
  s.index = b[2];
  s.count = b[3];
  // A segmented frame belongs to a text of 2 or more frames and lies inside it.
  if (s.count < 2 || s.index >= s.count) return std::nullopt;
  return s;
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

FrameShape frame_shape(const Profile& p, std::size_t length, bool segmented) {
  using namespace detail;
  FrameShape s;
  s.preamble = p.preamble.size();
  if (p.mode == Mode::coded) {
    s.header = coded_symbols(p, kHeaderBytes);
    const std::size_t bytes = length + (segmented ? kSegmentHeaderBytes : 0);
    s.payload = coded_symbols(p, bytes + kCrcBytes + p.rs_parity_bytes);
  } else {
    const PhonemeSet set = phoneme_set(p);
    s.header = digits_for_bits(p, kHeaderBytes * 8);
    s.segment = segmented ? digits_for_bits(p, kSegmentHeaderBytes * 8) : 0;
    s.payload = length * letter_fragments(set) + digits_for_bits(p, 24);
  }
  return s;
}

double airtime_s(const Profile& p, std::size_t length, bool segmented) {
  const FrameShape s = frame_shape(p, length, segmented);
  const double guard = p.mode == Mode::letters
                           ? static_cast<double>(length * p.guard_samples) / p.internal_rate_hz
                           : 0.0;
  return static_cast<double>(s.total()) * p.symbol_duration_s() + guard;
}

std::size_t text_capacity(const Profile& p, bool segmented) noexcept {
  if (p.mode == Mode::letters) return p.max_payload_bytes;  // the segment rides in digits
  return p.max_payload_bytes > kSegmentHeaderBytes || !segmented
             ? p.max_payload_bytes - (segmented ? kSegmentHeaderBytes : 0)
             : 0;
}

std::size_t max_text_length(const Profile& p) noexcept {
  return kMaxSegments * text_capacity(p, true);
}

std::vector<Message> split_text(const Profile& p, std::uint8_t from, std::uint8_t to,
                                std::string_view text, std::uint16_t message_id) {
  // Pieces over whole code points; bytes that are not UTF-8 (coded mode carries any bytes) are
  // cut anywhere.
  std::vector<std::string> points;
  try {
    points = utf8_code_points(text);
  } catch (const std::invalid_argument&) {
    if (p.mode == Mode::letters) throw;
    points.clear();
    for (char c : text) points.emplace_back(1, c);
  }
  std::size_t letters_total = points.size();
  if (p.mode == Mode::letters) letters_total = phoneme_set(p).alphabet.encode(text).size();
  const std::size_t units_total = p.mode == Mode::coded ? text.size() : letters_total;
  const bool one_frame = units_total <= text_capacity(p, false);
  const std::size_t capacity = text_capacity(p, !one_frame);
  if (capacity == 0)
    throw std::invalid_argument("profile '" + p.name + "' carries no text in a segmented frame");
  std::vector<std::string> pieces;
  std::string current;
  std::size_t units = 0;
  for (const auto& cp : points) {
    const std::size_t cost = p.mode == Mode::coded ? cp.size() : 1;
    if (units + cost > capacity) {
      pieces.push_back(std::move(current));
      current.clear();
      units = 0;
    }
    current += cp;
    units += cost;
  }
  pieces.push_back(std::move(current));
  if (pieces.size() > kMaxSegments)
    throw std::invalid_argument(
        "text of " + std::to_string(units_total) +
        (p.mode == Mode::coded ? " bytes" : " letters") + " needs " +
        std::to_string(pieces.size()) + " frames; profile '" + p.name + "' sends at most " +
        std::to_string(kMaxSegments) + " frames (" + std::to_string(max_text_length(p)) +
        (p.mode == Mode::coded ? " bytes)" : " letters)"));
  std::vector<Message> out;
  out.reserve(pieces.size());
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    Message m;
    m.from = from;
    m.to = to;
    m.text = std::move(pieces[i]);
    if (pieces.size() > 1)
      m.segment = {message_id, static_cast<std::uint8_t>(i),
                   static_cast<std::uint8_t>(pieces.size())};
    out.push_back(std::move(m));
  }
  return out;
}

std::uint32_t language_tag(const Profile& p) {
  // FNV-1a over a canonical listing of everything the waveform depends on, folded to 24 bits.
  // 24 bits, because a CRC-24 tells apart every two prefixes of 24 bits or fewer: two languages
  // with different tags never accept each other's frames on a CRC coincidence.
  std::uint32_t h = 2166136261u;
  auto byte = [&h](std::uint8_t b) {
    h ^= b;
    h *= 16777619u;
  };
  auto number = [&byte](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) byte(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  auto text = [&](std::string_view t) {
    number(t.size());
    for (char c : t) byte(static_cast<std::uint8_t>(c));
  };
  number(static_cast<std::uint64_t>(p.mode));
  number(static_cast<std::uint64_t>(std::llround(p.internal_rate_hz * 1000)));
  number(p.symbol_samples);
  number(p.base_tone);
  number(p.tone_count);
  number(p.preamble.size());
  for (auto t : p.preamble) number(t);
  if (p.mode == Mode::coded) {
    number(p.tones_per_symbol);
    number(p.hop_step);
    number(static_cast<std::uint64_t>(p.inner_code));
    number(p.rs_parity_bytes);
  } else {
    number(p.guard_samples);
    const PhonemeSet set = phoneme_set(p);
    number(set.alphabet.letters.size());
    for (std::size_t l = 0; l < set.alphabet.letters.size(); ++l) {
      text(set.alphabet.letters[l]);
      number(set.phonemes[l].size());
      for (auto t : set.phonemes[l]) number(t);
    }
  }
  return ((h >> 24) ^ h) & 0xFFFFFFu;
}

std::vector<std::uint16_t> channel_symbols(const Profile& p, const Message& m) {
  using namespace detail;
  const bool segmented = m.segment.segmented();
  if (segmented && (m.segment.count < 2 || m.segment.index >= m.segment.count))
    throw std::invalid_argument("segment " + std::to_string(m.segment.index) + " of " +
                                std::to_string(m.segment.count) + " is not a valid segment");
  const std::uint8_t flags = segmented ? kFlagSegmented : 0;
  const auto segment = segment_bytes(m.segment);
  const std::uint32_t tag = language_tag(p);
  std::vector<std::uint16_t> out(p.preamble.begin(), p.preamble.end());
  if (p.mode == Mode::coded) {
    const std::size_t capacity = text_capacity(p, segmented);
    if (m.text.size() > capacity)
      throw std::invalid_argument("message of " + std::to_string(m.text.size()) +
                                  " bytes is longer than one frame of profile '" + p.name +
                                  "' carries (" + std::to_string(capacity) + ")");
    std::vector<std::uint8_t> block;
    if (segmented) block.assign(segment.begin(), segment.end());
    block.insert(block.end(), m.text.begin(), m.text.end());
    const auto header = header_bytes(flags, m.from, m.to, block.size());
    append_coded(p, header, 0, out);
    Crc24 crc;
    crc.feed_tag(tag);
    crc.feed(std::span<const std::uint8_t>(header.data(), 4));
    crc.feed(block);
    const std::uint32_t check = crc.value();
    block.push_back(static_cast<std::uint8_t>(check >> 16));
    block.push_back(static_cast<std::uint8_t>(check >> 8));
    block.push_back(static_cast<std::uint8_t>(check));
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
                                " letters is longer than one frame of profile '" + p.name +
                                "' carries (" + std::to_string(p.max_payload_bytes) + ")");
  const auto header = header_bytes(flags, m.from, m.to, letters.size());
  const unsigned d = letter_digit_bits(p);
  append_digits(header, d, digits_for_bits(p, kHeaderBytes * 8), out);
  const std::span<const std::uint8_t> segment_span =
      segmented ? std::span<const std::uint8_t>(segment) : std::span<const std::uint8_t>();
  if (segmented) append_digits(segment_span, d, digits_for_bits(p, kSegmentHeaderBytes * 8), out);
  for (auto l : letters)
    for (auto tone : set.phonemes[l]) out.push_back(tone);
  const std::uint32_t crc =
      letters_crc(tag, std::span<const std::uint8_t>(header.data(), 4), segment_span, letters);
  const std::uint8_t crc_bytes[3] = {static_cast<std::uint8_t>(crc >> 16),
                                     static_cast<std::uint8_t>(crc >> 8),
                                     static_cast<std::uint8_t>(crc)};
  append_digits(crc_bytes, d, digits_for_bits(p, 24), out);
  return out;
}

}  // namespace argonaut::phonemes
