#include <array>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "argonaut/phonemes/wire.hpp"

using namespace argonaut::phonemes;

namespace {
Frame sample_frame() {
  Frame f;
  f.ok = true;
  f.header_ok = true;
  f.from = 1;
  f.to = 2;
  f.flags = kFlagSegmented;
  f.segment = {0xBEEF, 1, 3};
  const char text[] = "B, come to me";
  f.length = sizeof text - 1;
  std::memcpy(f.payload.data(), text, f.length);
  f.snr_db = 12.5f;
  f.first_frame = 24000;
  f.end_frame = 101760;
  f.sample_rate_hz = 48000;
  return f;
}
}  // namespace

TEST(PhonemesWire, RoundTrip) {
  const Frame f = sample_frame();
  std::array<std::byte, kHeardWireMaxSize> buf{};
  const std::size_t n = encode(f, buf);
  ASSERT_EQ(n, kHeardWireHeader + 13);
  EXPECT_EQ(n, heard_wire_size(f));
  const auto m = decode(std::span<const std::byte>(buf.data(), n));
  ASSERT_TRUE(m);
  EXPECT_TRUE(m->ok);
  EXPECT_TRUE(m->header_ok);
  EXPECT_EQ(m->segment, (Segment{0xBEEF, 1, 3}));
  EXPECT_EQ(m->from, 1);
  EXPECT_EQ(m->to, 2);
  EXPECT_EQ(m->text(), "B, come to me");
  EXPECT_FLOAT_EQ(m->snr_db, 12.5f);
  EXPECT_EQ(m->first_frame, 24000);
  EXPECT_EQ(m->end_frame, 101760);
  EXPECT_DOUBLE_EQ(m->sample_rate_hz, 48000);
  EXPECT_DOUBLE_EQ(m->start_s(), 0.5);
}

TEST(PhonemesWire, FullPayloadAndEmptyText) {
  Frame f = sample_frame();
  f.length = Frame::kMaxPayload;
  for (std::size_t i = 0; i < f.length; ++i) f.payload[i] = static_cast<char>(i);
  std::array<std::byte, kHeardWireMaxSize> buf{};
  const std::size_t n = encode(f, buf);
  ASSERT_EQ(n, kHeardWireMaxSize);
  const auto m = decode(std::span<const std::byte>(buf.data(), n));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->length, Frame::kMaxPayload);
  EXPECT_EQ(m->text_bytes[200], static_cast<char>(200));
  f.length = 0;
  const std::size_t e = encode(f, buf);
  ASSERT_EQ(e, kHeardWireHeader);
  EXPECT_TRUE(decode(std::span<const std::byte>(buf.data(), e)));
}

TEST(PhonemesWire, TooSmallOutputWritesNothing) {
  std::array<std::byte, 20> small{};
  EXPECT_EQ(encode(sample_frame(), small), 0u);
}

TEST(PhonemesWire, TruncatedAndExtendedInputIsRejected) {
  std::array<std::byte, kHeardWireMaxSize + 4> buf{};
  const std::size_t n = encode(sample_frame(), buf);
  for (std::size_t len = 0; len < n; ++len)
    EXPECT_FALSE(decode(std::span<const std::byte>(buf.data(), len))) << len;
  EXPECT_FALSE(decode(std::span<const std::byte>(buf.data(), n + 1)));
}

TEST(PhonemesWire, CorruptFieldsAreRejected) {
  std::array<std::byte, kHeardWireMaxSize> good{};
  const std::size_t n = encode(sample_frame(), good);
  auto with = [&](std::size_t at, std::byte v) {
    auto b = good;
    b[at] = v;
    return decode(std::span<const std::byte>(b.data(), n));
  };
  EXPECT_FALSE(with(0, std::byte{0x00}));  // magic
  EXPECT_FALSE(with(1, std::byte{1}));     // version
  EXPECT_FALSE(with(2, std::byte{0x08}));  // unknown flag
  EXPECT_FALSE(with(2, std::byte{0x03}));  // segment fields without the segmented flag
  EXPECT_FALSE(with(5, std::byte{3}));     // length disagrees with size
  EXPECT_FALSE(with(36, std::byte{3}));    // segment index past its count
  EXPECT_FALSE(with(37, std::byte{1}));    // a text of one segment
  EXPECT_FALSE(with(38, std::byte{1}));    // reserved
  // non-finite SNR: exponent all ones
  auto b = good;
  b[10] = std::byte{0x80};
  b[11] = std::byte{0x7F};
  EXPECT_FALSE(decode(std::span<const std::byte>(b.data(), n)));
  // rate 0
  b = good;
  for (std::size_t i = 28; i < 36; ++i) b[i] = std::byte{0};
  EXPECT_FALSE(decode(std::span<const std::byte>(b.data(), n)));
  // end before start
  b = good;
  for (std::size_t i = 20; i < 28; ++i) b[i] = std::byte{0};
  EXPECT_FALSE(decode(std::span<const std::byte>(b.data(), n)));
}

TEST(PhonemesWire, GarbageNeverCrashes) {
  std::mt19937 rng(7);
  std::array<std::byte, kHeardWireMaxSize + 8> b{};
  int accepted = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const std::size_t len = rng() % b.size();
    for (std::size_t i = 0; i < len; ++i) b[i] = static_cast<std::byte>(rng() & 0xFF);
    if (trial % 2 == 0 && len > 1) {  // valid magic and version, the rest random
      b[0] = kHeardWireMagic;
      b[1] = std::byte{kHeardWireVersion};
    }
    if (const auto m = decode(std::span<const std::byte>(b.data(), len))) {
      ++accepted;
      EXPECT_EQ(m->length + kHeardWireHeader, len);
    }
  }
  EXPECT_LT(accepted, 50);
}
