#include "coding.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

extern "C" {
#include <fec.h>
}

namespace argonaut::phonemes::detail {

namespace {
int parity_of(unsigned x) noexcept {
  return __builtin_parity(x);
}
// Generator polynomials, in the convention libfec's decoders use by default.
constexpr unsigned kV27[2] = {V27POLYA, V27POLYB};
constexpr unsigned kV39[3] = {V39POLYA, V39POLYB, V39POLYC};
constexpr unsigned kV29[2] = {V29POLYA, V29POLYB};
bool is_k9(InnerCode code) {
  return code == InnerCode::conv_r13_k9 || code == InnerCode::conv_r12_k9;
}
}  // namespace

unsigned tail_bits(InnerCode code) noexcept {
  return is_k9(code) ? 8 : 6;
}

std::size_t coded_bits(InnerCode code, std::size_t info_bytes) noexcept {
  const std::size_t n = info_bytes * 8 + tail_bits(code);
  switch (code) {
    case InnerCode::conv_r12_k7:
      return 2 * n;
    case InnerCode::conv_r23_k7:
      return n + (n + 1) / 2;  // pattern 11 10: 3 bits per 2 inputs
    case InnerCode::conv_r13_k9:
      return 3 * n;
    case InnerCode::conv_r12_k9:
      return 2 * n;
  }
  return 0;
}

std::size_t coded_position(InnerCode code, std::size_t info_bit) noexcept {
  switch (code) {
    case InnerCode::conv_r12_k7:
    case InnerCode::conv_r12_k9:
      return 2 * info_bit;
    case InnerCode::conv_r23_k7:
      return info_bit + (info_bit + 1) / 2;  // 2 bits on even inputs, 1 on odd ones
    case InnerCode::conv_r13_k9:
      return 3 * info_bit;
  }
  return 0;
}

void conv_encode(InnerCode code, std::span<const std::uint8_t> bytes,
                 std::vector<std::uint8_t>& out) {
  const std::size_t n = bytes.size() * 8 + tail_bits(code);
  unsigned state = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned bit = i < bytes.size() * 8 ? (bytes[i / 8] >> (7 - i % 8)) & 1u : 0u;
    state = (state << 1) | bit;
    if (code == InnerCode::conv_r13_k9) {
      for (unsigned poly : kV39) out.push_back(static_cast<std::uint8_t>(parity_of(state & poly)));
    } else if (code == InnerCode::conv_r12_k9) {
      for (unsigned poly : kV29) out.push_back(static_cast<std::uint8_t>(parity_of(state & poly)));
    } else {
      out.push_back(static_cast<std::uint8_t>(parity_of(state & kV27[0])));
      if (code == InnerCode::conv_r12_k7 || i % 2 == 0)
        out.push_back(static_cast<std::uint8_t>(parity_of(state & kV27[1])));
    }
  }
}

ViterbiDecoder::ViterbiDecoder(InnerCode code, std::size_t max_info_bytes)
    : code_(code), max_info_bytes_(max_info_bytes) {
  const int bits = static_cast<int>(max_info_bytes * 8 + tail_bits(code));
  decoder_ = code == InnerCode::conv_r13_k9   ? create_viterbi39(bits)
             : code == InnerCode::conv_r12_k9 ? create_viterbi29(bits)
                                              : create_viterbi27(bits);
  if (decoder_ == nullptr) throw std::runtime_error("libfec: cannot create Viterbi decoder");
  depunctured_.resize(static_cast<std::size_t>(bits) * (code == InnerCode::conv_r13_k9 ? 3 : 2));
}

ViterbiDecoder::~ViterbiDecoder() {
  if (code_ == InnerCode::conv_r13_k9)
    delete_viterbi39(decoder_);
  else if (code_ == InnerCode::conv_r12_k9)
    delete_viterbi29(decoder_);
  else
    delete_viterbi27(decoder_);
}

bool ViterbiDecoder::decode(std::span<const std::uint8_t> soft, std::size_t info_bytes,
                            std::span<std::uint8_t> out) noexcept {
  if (info_bytes > max_info_bytes_ || out.size() < info_bytes ||
      soft.size() != coded_bits(code_, info_bytes))
    return false;
  const std::size_t n = info_bytes * 8 + tail_bits(code_);
  if (code_ == InnerCode::conv_r23_k7) {
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i) {
      depunctured_[2 * i] = soft[k++];
      depunctured_[2 * i + 1] = i % 2 == 0 ? soft[k++] : 128;
    }
  } else {
    std::copy(soft.begin(), soft.end(), depunctured_.begin());
  }
  if (code_ == InnerCode::conv_r13_k9) {
    init_viterbi39(decoder_, 0);
    update_viterbi39_blk(decoder_, depunctured_.data(), static_cast<int>(n));
    chainback_viterbi39(decoder_, out.data(), static_cast<unsigned>(info_bytes * 8), 0);
  } else if (code_ == InnerCode::conv_r12_k9) {
    init_viterbi29(decoder_, 0);
    update_viterbi29_blk(decoder_, depunctured_.data(), static_cast<int>(n));
    chainback_viterbi29(decoder_, out.data(), static_cast<unsigned>(info_bytes * 8), 0);
  } else {
    init_viterbi27(decoder_, 0);
    update_viterbi27_blk(decoder_, depunctured_.data(), static_cast<int>(n));
    chainback_viterbi27(decoder_, out.data(), static_cast<unsigned>(info_bytes * 8), 0);
  }
  return true;
}

ReedSolomon::ReedSolomon(std::size_t parity_bytes) : parity_(parity_bytes) {
  if (parity_ == 0) return;
  rs_ = init_rs_char(8, 0x11d, 1, 1, static_cast<int>(parity_), 0);
  if (rs_ == nullptr) throw std::runtime_error("libfec: cannot create Reed-Solomon codec");
}

ReedSolomon::~ReedSolomon() {
  if (rs_) free_rs_char(rs_);
}

void ReedSolomon::encode(std::span<const std::uint8_t> data,
                         std::span<std::uint8_t> parity) noexcept {
  if (parity_ == 0) return;
  const std::size_t k = 255 - parity_;
  std::fill(block_, block_ + 255, 0);
  std::copy(data.begin(), data.end(), block_ + (k - data.size()));
  encode_rs_char(rs_, block_, block_ + k);
  std::copy(block_ + k, block_ + 255, parity.begin());
}

int ReedSolomon::decode(std::span<std::uint8_t> codeword, std::span<const int> erasures) noexcept {
  if (parity_ == 0) return 0;
  const std::size_t k = 255 - parity_;
  const std::size_t data = codeword.size() - parity_;
  const std::size_t lead = k - data;  // shortened: known zeros in front
  std::fill(block_, block_ + lead, 0);
  std::copy(codeword.begin(), codeword.end(), block_ + lead);
  int count = 0;
  for (int e : erasures) {
    if (count >= static_cast<int>(parity_)) break;
    erasure_positions_[count++] = e + static_cast<int>(lead);
  }
  const int corrected = decode_rs_char(rs_, block_, count ? erasure_positions_ : nullptr, count);
  if (corrected < 0) return -1;
  // A correction inside the known-zero lead means the decoder found a wrong codeword.
  for (std::size_t i = 0; i < lead; ++i)
    if (block_[i] != 0) return -1;
  std::copy(block_ + lead, block_ + 255, codeword.begin());
  return corrected;
}

std::size_t interleave_step(std::size_t n) noexcept {
  if (n < 3) return 1;
  std::size_t step = static_cast<std::size_t>(0.618 * static_cast<double>(n));
  while (std::gcd(step, n) != 1) ++step;
  return step;
}

unsigned letter_digit_bits(const Profile& p) noexcept {
  unsigned bits = 0;
  while ((std::size_t{1} << (bits + 1)) <= p.tone_count && bits < 5) ++bits;
  return bits;
}

}  // namespace argonaut::phonemes::detail
