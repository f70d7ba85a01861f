// Layer by layer: checksums, COBS, the frame codec, addresses, loopback pub/sub and reliability.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "argonaut/sensornet.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;

namespace {
std::span<const std::byte> bytes(const std::string& s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}
template <class Pred>
bool run_until(boost::asio::io_context& io, Pred pred, std::chrono::milliseconds limit = 2000ms) {
  const auto end = Clock::now() + limit;
  while (!pred() && Clock::now() < end) {
    io.run_for(1ms);
    if (io.stopped()) io.restart();
  }
  return pred();
}
}  // namespace

TEST(Crc, KnownVectors) {
  EXPECT_EQ(crc32c(bytes("123456789")), 0xE3069283u);
  EXPECT_EQ(crc16_modbus(bytes("123456789")), 0x4B37u);
  EXPECT_EQ(crc32c(bytes("")), 0u);
  // Incremental use equals one pass.
  EXPECT_EQ(crc32c(bytes("6789"), crc32c(bytes("12345"))), 0xE3069283u);
}

TEST(Cobs, RoundTripAndNoZeros) {
  std::mt19937 rng(7);
  for (std::size_t n : {1u, 2u, 253u, 254u, 255u, 256u, 508u, 600u}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<std::byte> in(n);
      for (auto& b : in) b = static_cast<std::byte>(rng() % (trial % 2 ? 2 : 256));
      std::vector<std::byte> enc(cobs_max_encoded_size(n)), dec(n);
      const std::size_t m = cobs_encode(in, enc);
      ASSERT_GT(m, 0u);
      ASSERT_LE(m, cobs_max_encoded_size(n));
      for (std::size_t i = 0; i < m; ++i) ASSERT_NE(enc[i], std::byte{0});
      ASSERT_EQ(cobs_decode({enc.data(), m}, dec), n);
      ASSERT_EQ(in, dec);
    }
  }
}

TEST(Cobs, RejectsMalformed) {
  std::array<std::byte, 16> out{};
  const std::array<std::byte, 3> zero_inside{std::byte{3}, std::byte{0}, std::byte{1}};
  EXPECT_EQ(cobs_decode(zero_inside, out), 0u);
  const std::array<std::byte, 2> past_end{std::byte{5}, std::byte{1}};
  EXPECT_EQ(cobs_decode(past_end, out), 0u);
  EXPECT_EQ(cobs_decode({}, out), 0u);
  std::array<std::byte, 2> small{};
  const std::array<std::byte, 4> ok{std::byte{4}, std::byte{1}, std::byte{2}, std::byte{3}};
  EXPECT_EQ(cobs_decode(ok, small), 0u);  // output too small
}

TEST(Frame, RoundTripAndEveryBitFlipDetected) {
  FrameHeader h;
  h.kind = Kind::data;
  h.flags = kFlagAckRequested;
  h.hops = 2;
  h.src = *Address::parse("1.2");
  h.dst = *Address::parse("3.4.5");
  h.subject = 0xBEEF;
  h.seq = 0x1234;
  h.age_us = 123456;
  std::array<std::byte, kMaxFrameBytes> buf{};
  const std::size_t n = encode_frame(h, bytes("hello bearings"), buf);
  ASSERT_EQ(n, kHeaderBytes + 14 + kCrcBytes);
  FrameView v;
  ASSERT_FALSE(decode_frame({buf.data(), n}, v));
  EXPECT_EQ(v.header.src, h.src);
  EXPECT_EQ(v.header.dst, h.dst);
  EXPECT_EQ(v.header.subject, h.subject);
  EXPECT_EQ(v.header.seq, h.seq);
  EXPECT_EQ(v.header.age_us, h.age_us);
  EXPECT_EQ(v.header.hops, 2);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(v.payload.data()), v.payload.size()),
            "hello bearings");
  for (std::size_t bit = 0; bit < n * 8; ++bit) {
    auto copy = buf;
    copy[bit / 8] ^= static_cast<std::byte>(1u << (bit % 8));
    ASSERT_TRUE(decode_frame({copy.data(), n}, v)) << "bit " << bit;
  }
  for (std::size_t len = 0; len < n; ++len) ASSERT_TRUE(decode_frame({buf.data(), len}, v));
  // Version byte is checked (after the CRC): a future version is refused explicitly.
  auto v2 = buf;
  v2[0] = std::byte{2};
  set_hops({v2.data(), n}, 2);
  EXPECT_EQ(decode_frame({v2.data(), n}, v), errc::bad_version);
  std::vector<std::byte> big(kMaxPayloadBytes + 1);
  EXPECT_EQ(encode_frame(h, big, buf), 0u);
}

TEST(Address, ParseAndRelations) {
  EXPECT_EQ(Address::parse("1.2.3")->value, 0x01020300u);
  EXPECT_EQ(Address::parse("root")->depth(), 0);
  EXPECT_TRUE(Address::parse("*")->is_broadcast());
  for (const char* bad : {"0", "255", "1..2", "1.2.3.4.5", "a", "1.", ".1", "1,2", "-1", "1.2x"})
    EXPECT_FALSE(Address::parse(bad).has_value()) << bad;
  const Address a = *Address::parse("1.2");
  EXPECT_TRUE(a.contains(*Address::parse("1.2.7")));
  EXPECT_FALSE(a.contains(*Address::parse("1.3.7")));
  EXPECT_TRUE(Address{0}.contains(a));
  EXPECT_EQ(a.child(9).to_string(), "1.2.9");
  EXPECT_EQ(a.leaf(), 2);
  EXPECT_EQ(Address::parse("4.5.6.7")->to_string(), "4.5.6.7");
}

TEST(Node, PubSubOverLoopbackWithAge) {
  boost::asio::io_context io;
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig ca, cb;
  ca.address = Address::node(1);
  cb.address = Address::node(2);
  cb.stale_after = 5ms;
  Node a(io, ca), b(io, cb);
  a.add_link(*la);
  b.add_link(*lb);
  std::vector<std::string> got;
  std::vector<Delivery> meta;
  b.subscribe(7, [&](const Delivery& d, std::span<const std::byte> p) {
    got.emplace_back(reinterpret_cast<const char*>(p.data()), p.size());
    meta.push_back(d);
  });
  a.start();
  b.start();
  ASSERT_FALSE(a.publish(7, bytes("fresh")));
  PublishOptions old;
  old.event_time = Clock::now() - 50ms;
  ASSERT_FALSE(a.publish(7, bytes("old"), old));
  ASSERT_FALSE(a.publish(8, bytes("other subject")));
  ASSERT_TRUE(run_until(io, [&] { return got.size() == 2; }));
  EXPECT_EQ(got[0], "fresh");
  EXPECT_FALSE(meta[0].stale);
  EXPECT_EQ(got[1], "old");
  EXPECT_TRUE(meta[1].stale);
  EXPECT_GE(meta[1].age, 50ms);
  EXPECT_EQ(meta[1].src, Address::node(1));
  EXPECT_TRUE(run_until(io, [&] { return b.counters().no_subscriber == 1; }));
}

TEST(Node, ReliableAckAndDeliveryFailed) {
  boost::asio::io_context io;
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig ca, cb;
  ca.address = Address::node(1);
  cb.address = Address::node(2);
  Node a(io, ca), b(io, cb);
  a.add_link(*la);
  b.add_link(*lb);
  int got = 0;
  std::vector<DeliveryFailure> failed;
  b.subscribe(1, [&](const Delivery&, std::span<const std::byte>) { ++got; });
  a.on_delivery_failed([&](const DeliveryFailure& f) { failed.push_back(f); });
  a.start();
  b.start();
  PublishOptions o;
  o.dst = Address::node(2);
  o.reliable = true;
  o.ack_timeout = 5ms;
  o.max_retries = 3;
  ASSERT_FALSE(a.publish(1, bytes("x"), o));
  ASSERT_TRUE(run_until(io, [&] { return a.pending() == 0; }));
  EXPECT_EQ(got, 1);
  EXPECT_TRUE(failed.empty());
  // To an absent node: retries exhausted, then reported once.
  o.dst = Address::node(9);
  ASSERT_FALSE(a.publish(1, bytes("y"), o));
  ASSERT_TRUE(run_until(io, [&] { return failed.size() == 1; }));
  EXPECT_EQ(failed[0].dst, Address::node(9));
  EXPECT_EQ(failed[0].reason, FailReason::retries_exhausted);
  EXPECT_EQ(a.counters().retries, 3u);
  // Reliable to broadcast is refused with a clear error.
  PublishOptions bad;
  bad.reliable = true;
  EXPECT_EQ(a.publish(1, bytes("z"), bad), errc::bad_address);
  std::vector<std::byte> big(kMaxPayloadBytes + 1);
  EXPECT_EQ(a.publish(1, big), errc::payload_too_large);
}

TEST(Node, DuplicatesSuppressedAndLivenessReported) {
  boost::asio::io_context io;
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig ca, cb;
  ca.address = Address::node(1);
  cb.address = Address::node(2);
  ca.heartbeat_period = 10ms;
  cb.heartbeat_period = 10ms;
  cb.liveness_timeout = 40ms;
  Node a(io, ca), b(io, cb);
  a.add_link(*la);
  b.add_link(*lb);
  int got = 0;
  std::vector<std::pair<Address, bool>> peers;
  b.subscribe(1, [&](const Delivery&, std::span<const std::byte>) { ++got; });
  b.on_peer([&](Address p, bool alive) { peers.emplace_back(p, alive); });
  a.start();
  b.start();
  // Hand-made duplicates: the same frame pushed three times.
  FrameHeader h;
  h.src = Address::node(1);
  h.dst = Address::node(2);
  h.subject = 1;
  h.seq = 500;
  std::array<std::byte, kMaxFrameBytes> buf{};
  const std::size_t n = encode_frame(h, bytes("d"), buf);
  for (int i = 0; i < 3; ++i) ASSERT_EQ(la->push({buf.data(), n}), PushResult::accepted);
  ASSERT_TRUE(run_until(io, [&] { return b.counters().duplicates == 2; }));
  EXPECT_EQ(got, 1);
  EXPECT_TRUE(b.peer_alive(Address::node(1)));
  // Cut the cable: the peer is reported dead after the liveness timeout.
  const auto t0 = Clock::now();
  la->set_up(false);
  ASSERT_TRUE(run_until(io, [&] { return !peers.empty() && !peers.back().second; }));
  EXPECT_LT(Clock::now() - t0, 200ms);
  la->set_up(true);
  ASSERT_TRUE(run_until(io, [&] { return peers.back().second; }));
  EXPECT_EQ(a.publish(1, bytes("after"), {}), std::error_code{});
  ASSERT_TRUE(run_until(io, [&] { return got == 2; }));
}

TEST(Node, BackPressureIsTryAgainLater) {
  boost::asio::io_context io;
  auto [la, lb] = LoopbackLink::make_pair(io, 4);
  Node a(io, NodeConfig{});
  a.add_link(*la);
  int accepted = 0, would_block = 0;
  for (int i = 0; i < 10; ++i) {
    const auto ec = a.publish(1, bytes("p"));
    if (!ec) ++accepted;
    if (ec == errc::would_block) ++would_block;
  }
  EXPECT_EQ(accepted, 4);
  EXPECT_EQ(would_block, 6);
  EXPECT_EQ(la->counters().tx_would_block, 6u);
}
