// The external-simulator protocol's codec (docs/EXTSIM.md): every message round-trips, a stream
// fed byte by byte parses the same, and every malformed message fails with its code, never
// reading past its bytes.
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "extsim_protocol.hpp"

namespace {
using namespace argonaut::tools::extsim;

void set_u32(std::vector<std::byte>& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b.at(at + i) = static_cast<std::byte>((v >> (8 * i)) & 0xFF);
}

std::vector<std::byte> step_bytes(std::uint32_t frames, std::uint16_t channels,
                                  float fill = 0.25f) {
  std::vector<float> s(static_cast<std::size_t>(frames) * channels);
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = fill * static_cast<float>(i % 7);
  Step m;
  m.time_s = 1.5;
  m.first_frame = 4800;
  m.frames = frames;
  m.channels = channels;
  m.left_wheel_rad = 3.25;
  m.right_wheel_rad = -1.0;
  m.samples = s;
  std::vector<std::byte> out;
  encode(m, out);
  return out;
}

TEST(Extsim, StepRoundTripsFedByteByByte) {
  const auto bytes = step_bytes(480, 4);
  Decoder d;
  const Message* got = nullptr;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    ASSERT_EQ(d.feed(std::span<const std::byte>(&bytes[i], 1)), 1u);
    got = d.next();
    if (i + 1 < bytes.size()) {
      ASSERT_EQ(got, nullptr) << "a message before its last byte, at " << i;
    }
  }
  ASSERT_NE(got, nullptr);
  ASSERT_EQ(got->type, Type::step);
  EXPECT_EQ(got->step.first_frame, 4800);
  EXPECT_EQ(got->step.frames, 480u);
  EXPECT_EQ(got->step.channels, 4u);
  EXPECT_DOUBLE_EQ(got->step.left_wheel_rad, 3.25);
  EXPECT_FLOAT_EQ(got->step.channel(2)[5], 0.25f * static_cast<float>((2 * 480 + 5) % 7));
  EXPECT_EQ(d.buffered(), 0u);
}

TEST(Extsim, EveryMessageRoundTrips) {
  std::vector<std::byte> s;
  encode(Hello{48000, 4, 2.0}, s);
  encode(Estop{true, 3.0}, s);
  Welcome w;
  w.sample_rate_hz = 48000;
  w.control_period_s = 0.02;
  w.wheel_radius_m = 0.05;
  w.axle_length_m = 0.3;
  w.mics = {{0.075f, 0.075f, 0}, {-0.075f, 0.075f, 0}};
  w.name = "B";
  encode(w, s);
  const std::byte ev[3] = {std::byte{1}, std::byte{2}, std::byte{3}};
  Reply r;
  r.time_s = 4;
  r.left_rad_s = 1.5;
  r.right_rad_s = 2.5;
  r.flags = kReplyEstop | kReplyStop;
  r.status = 3;
  r.events = {{0x0201, ev}, {0x0202, {}}};
  encode(r, s);
  encode(Goodbye{7, 3360, 2}, s);
  encode(Error{ErrorCode::out_of_order, "step before hello"}, s);
  encode_bye(s);
  Decoder d;
  ASSERT_EQ(d.feed(s), s.size());
  const Message* m = d.next();
  ASSERT_TRUE(m && m->type == Type::hello);
  EXPECT_EQ(m->hello.channels, 4u);
  EXPECT_DOUBLE_EQ(m->hello.start_time_s, 2.0);
  m = d.next();
  ASSERT_TRUE(m && m->type == Type::estop && m->estop.engage);
  m = d.next();
  ASSERT_TRUE(m && m->type == Type::welcome);
  ASSERT_EQ(m->welcome.mics.size(), 2u);
  EXPECT_FLOAT_EQ(m->welcome.mics[1].x_m, -0.075f);
  EXPECT_EQ(m->welcome.name, "B");
  m = d.next();
  ASSERT_TRUE(m && m->type == Type::reply);
  EXPECT_EQ(m->reply.flags, kReplyEstop | kReplyStop);
  ASSERT_EQ(m->reply.events.size(), 2u);
  EXPECT_EQ(m->reply.events[0].subject, 0x0201);
  ASSERT_EQ(m->reply.events[0].payload.size(), 3u);
  EXPECT_EQ(m->reply.events[0].payload[2], std::byte{3});
  EXPECT_TRUE(m->reply.events[1].payload.empty());
  m = d.next();
  ASSERT_TRUE(m && m->type == Type::goodbye);
  EXPECT_EQ(m->goodbye.frames, 3360u);
  m = d.next();
  ASSERT_TRUE(m && m->type == Type::error);
  EXPECT_EQ(m->error.code, ErrorCode::out_of_order);
  EXPECT_EQ(m->error.text, "step before hello");
  m = d.next();
  ASSERT_TRUE(m && m->type == Type::bye);
  EXPECT_EQ(d.next(), nullptr);
  EXPECT_FALSE(d.failed());
}

TEST(Extsim, MalformedMessagesFailWithTheirCode) {
  auto expect_fail = [](std::vector<std::byte> b, ErrorCode code) {
    Decoder d;
    (void)d.feed(b);
    EXPECT_EQ(d.next(), nullptr);
    EXPECT_TRUE(d.failed());
    EXPECT_EQ(d.error_code(), code) << d.error_text();
    EXPECT_FALSE(d.error_text().empty());
  };
  auto good = step_bytes(16, 2);
  {
    auto b = good;
    b[0] = std::byte{'X'};
    expect_fail(b, ErrorCode::bad_magic);
  }
  {
    auto b = good;
    b[5] = std::byte{2};  // version
    expect_fail(b, ErrorCode::bad_version);
  }
  {
    auto b = good;
    b[4] = std::byte{0x7E};  // type
    expect_fail(b, ErrorCode::bad_type);
  }
  {
    auto b = good;  // length field one sample short: the frames*channels no longer match
    const std::uint32_t len = static_cast<std::uint32_t>(b.size() - kHeaderBytes - 4);
    set_u32(b, 8, len);
    b.resize(b.size() - 4);
    expect_fail(b, ErrorCode::bad_length);
  }
  {
    auto b = good;  // a length over the limit is refused from the header alone
    const std::uint32_t len = 0xFFFFFFF0u;
    set_u32(b, 8, len);
    expect_fail(b, ErrorCode::bad_length);
  }
  {
    auto b = good;  // a NaN sample
    set_u32(b, b.size() - 4, std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN()));
    expect_fail(b, ErrorCode::bad_value);
  }
  {
    std::vector<std::byte> b;
    encode(Hello{0, 4, 0}, b);  // rate 0
    expect_fail(b, ErrorCode::bad_value);
  }
  {
    std::vector<std::byte> b;
    encode(Hello{48000, 17, 0}, b);  // too many channels
    expect_fail(b, ErrorCode::bad_value);
  }
}

TEST(Extsim, EncoderRefusesWhatTheDecoderWould) {
  std::vector<float> s(10);
  Step m;
  m.frames = 4;
  m.channels = 2;
  m.samples = s;  // 10 != 8
  std::vector<std::byte> out;
  EXPECT_THROW(encode(m, out), std::invalid_argument);
  m.frames = kMaxBlockFrames + 1;
  EXPECT_THROW(encode(m, out), std::invalid_argument);
  EXPECT_TRUE(out.empty());
}

TEST(Extsim, ALargeBlockAfterSmallOnesStillFits) {
  // The buffer compacts: many small steps, then the largest block the protocol allows.
  Decoder d;
  for (int i = 0; i < 50; ++i) {
    const auto b = step_bytes(100, 4);
    ASSERT_EQ(d.feed(b), b.size());
    ASSERT_NE(d.next(), nullptr);
  }
  const auto half = step_bytes(100, 4);
  (void)d.feed(std::span<const std::byte>(half.data(), 30));  // a partial message waits
  const auto big = step_bytes(static_cast<std::uint32_t>(kMaxBlockFrames), kMaxChannels);
  std::size_t taken = d.feed(std::span<const std::byte>(half.data() + 30, half.size() - 30));
  ASSERT_EQ(taken, half.size() - 30);
  ASSERT_NE(d.next(), nullptr);
  taken = d.feed(big);
  ASSERT_EQ(taken, big.size());
  const Message* m = d.next();
  ASSERT_TRUE(m && m->type == Type::step);
  EXPECT_EQ(m->step.frames, kMaxBlockFrames);
}

}  // namespace
