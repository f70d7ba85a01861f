#include <gtest/gtest.h>

#include <random>

#include <argonaut/phonemes/frame.hpp>

#include "coding.hpp"

using namespace argonaut::phonemes;
using namespace argonaut::phonemes::detail;

TEST(Crc, KnownCheckValues) {
  const std::string check = "123456789";
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(check.data()),
                                            check.size());
  EXPECT_EQ(crc24(bytes), 0x21CF02u);  // CRC-24/OPENPGP check value
  EXPECT_EQ(crc8(bytes), 0xF4u);       // CRC-8 (poly 0x07) check value
}

class ConvCodes : public ::testing::TestWithParam<InnerCode> {};

TEST_P(ConvCodes, CleanRoundTripAndErrorCorrection) {
  const InnerCode code = GetParam();
  std::mt19937 rng(7);
  std::vector<std::uint8_t> data(40);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  std::vector<std::uint8_t> bits;
  conv_encode(code, data, bits);
  ASSERT_EQ(bits.size(), coded_bits(code, data.size()));
  ViterbiDecoder decoder(code, 64);
  std::vector<std::uint8_t> soft(bits.size()), out(data.size());
  for (std::size_t i = 0; i < bits.size(); ++i) soft[i] = bits[i] ? 255 : 0;
  ASSERT_TRUE(decoder.decode(soft, data.size(), out));
  EXPECT_EQ(out, data);
  // A few spread hard errors are corrected.
  for (std::size_t i = 10; i < soft.size(); i += 60)
    soft[i] = static_cast<std::uint8_t>(255 - soft[i]);
  ASSERT_TRUE(decoder.decode(soft, data.size(), out));
  EXPECT_EQ(out, data);
  // Wrong sizes are refused, not overrun.
  EXPECT_FALSE(decoder.decode(soft, 65, out));
}

INSTANTIATE_TEST_SUITE_P(All, ConvCodes,
                         ::testing::Values(InnerCode::conv_r12_k7, InnerCode::conv_r23_k7,
                                           InnerCode::conv_r13_k9, InnerCode::conv_r12_k9));

TEST(ReedSolomon, CorrectsUpToHalfTheParityAndRefusesMore) {
  ReedSolomon rs(4);
  std::vector<std::uint8_t> word(24);
  for (std::size_t i = 0; i < 20; ++i) word[i] = static_cast<std::uint8_t>(i * 13 + 1);
  rs.encode(std::span<const std::uint8_t>(word.data(), 20),
            std::span<std::uint8_t>(word.data() + 20, 4));
  auto damaged = word;
  damaged[3] ^= 0x55;
  damaged[17] ^= 0x01;
  EXPECT_EQ(rs.decode(damaged), 2);
  EXPECT_EQ(damaged, word);
  // Four known erasures are repaired too.
  damaged = word;
  for (int e : {1, 5, 9, 13}) damaged[static_cast<std::size_t>(e)] = 0;
  const int erasures[] = {1, 5, 9, 13};
  EXPECT_GE(rs.decode(damaged, erasures), 0);
  EXPECT_EQ(damaged, word);
  // Three errors with 4 parity bytes: either refused or, rarely, a different codeword, but
  // never reported as a 0- to 2-byte correction yielding the original.
  damaged = word;
  damaged[0] ^= 1;
  damaged[8] ^= 2;
  damaged[16] ^= 3;
  const int r = rs.decode(damaged);
  EXPECT_TRUE(r < 0 || damaged != word);
}

TEST(Interleaver, StepIsAPermutation) {
  for (std::size_t n : {3u, 7u, 8u, 69u, 330u, 1024u}) {
    const std::size_t step = interleave_step(n);
    std::vector<bool> seen(n);
    for (std::size_t j = 0; j < n; ++j) seen[(j * step) % n] = true;
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](bool b) { return b; })) << n;
  }
}

TEST(Gray, AdjacentTonesDifferInOneBit) {
  for (unsigned t = 0; t + 1 < 32; ++t) {
    EXPECT_EQ(__builtin_popcount(gray(t) ^ gray(t + 1)), 1);
    EXPECT_EQ(gray_inverse(gray(t)), t);
  }
}
