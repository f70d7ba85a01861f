// Layer by layer: checksums, COBS, the frame codec, addresses, loopback pub/sub and reliability.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "argonaut/sensornet.hpp"
#include "manual_time.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;
using sensornet_test::manual_config;
using sensornet_test::settle;

namespace {
std::span<const std::byte> bytes(const std::string& s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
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
  // v2 long form: byte 0, seq (2), ext, src (4), dst (4), subject (2), hops, age (4) = 19.
  ASSERT_EQ(n, 19 + 14 + kCrcBytes);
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
  // Version is checked (after the CRC): byte 0 without bit 7 is another version, refused.
  auto other = buf;
  other[0] = std::byte{2};
  const std::uint32_t crc = crc32c({other.data(), n - kCrcBytes});
  for (int i = 0; i < 4; ++i)
    other[n - kCrcBytes + static_cast<std::size_t>(i)] = static_cast<std::byte>(crc >> (8 * i));
  EXPECT_EQ(decode_frame({other.data(), n}, v), errc::bad_version);
  std::vector<std::byte> big(kMaxPayloadBytes + 1);
  EXPECT_EQ(encode_frame(h, big, buf), 0u);
}

// A frame v1 (20-byte header, byte 0 = 1) as a v1 peer sends it: refused with bad_version and
// counted in version_errors, never taken for a v2 frame.
TEST(Frame, V1FramesAreRefusedWithAVersionErrorAndCounted) {
  std::array<std::byte, 20 + 3 + 4> v1{};
  v1[0] = std::byte{1};      // version 1
  v1[1] = std::byte{1};      // kind data
  v1[4 + 3] = std::byte{2};  // src 2 (u32 LE 0x02000000)
  for (int i = 8; i < 12; ++i) v1[static_cast<std::size_t>(i)] = std::byte{0xFF};  // broadcast
  v1[12] = std::byte{7};                                                           // subject
  v1[20] = std::byte{'a'};
  const std::uint32_t crc = crc32c({v1.data(), 23});
  for (int i = 0; i < 4; ++i)
    v1[23 + static_cast<std::size_t>(i)] = static_cast<std::byte>(crc >> (8 * i));
  FrameView v;
  EXPECT_EQ(decode_frame(v1, v), errc::bad_version);
  EXPECT_NE(make_error_code(errc::bad_version).message().find("v1"), std::string::npos);
  LinkCounters c;
  EXPECT_FALSE(check_frame(v1, c));
  EXPECT_EQ(c.version_errors, 1u);
  EXPECT_EQ(c.framing_errors, 0u);
  EXPECT_EQ(c.crc_errors, 0u);
}

// The compact header: what is common costs nothing. Sizes are the format's, byte by byte.
TEST(Frame, CompactHeaderSizesAndOptionalFieldsRoundTrip) {
  std::array<std::byte, kMaxFrameBytes> buf{};
  const std::vector<std::byte> payload(32, std::byte{0x5A});
  FrameHeader h;
  h.src = Address::node(2);
  h.subject = 7;
  h.seq = 0xABCD;
  // Broadcast event, depth-1 source, subject < 256: 5 header bytes.
  EXPECT_EQ(encode_frame(h, payload, buf), 5u + 32u + kCrcBytes);
  // On a byte stream: + 1 COBS overhead byte + 1 delimiter = 43 bytes, 32/43 = 74.4 %.
  h.subject = 0x0201;  // a 16-bit subject (the robot's) costs one more byte
  EXPECT_EQ(encode_frame(h, payload, buf), 6u + 32u + kCrcBytes);
  h.dst = Address::node(9);  // unicast: one destination byte
  EXPECT_EQ(encode_frame(h, payload, buf), 7u + 32u + kCrcBytes);
  h.flags = kFlagAckRequested;
  h.boot = 0x12345678u | kBootNew;  // ext byte + 4
  const std::size_t n = encode_frame(h, payload, buf);
  ASSERT_EQ(n, 12u + 32u + kCrcBytes);
  FrameView v;
  ASSERT_FALSE(decode_frame({buf.data(), n}, v));
  EXPECT_EQ(v.header.boot, 0x12345678u | kBootNew);
  EXPECT_EQ(v.header.flags, kFlagAckRequested);
  EXPECT_EQ(v.header.dst, Address::node(9));
  EXPECT_EQ(v.header.src, Address::node(2));
  EXPECT_EQ(v.header.seq, 0xABCD);
  EXPECT_EQ(v.header.subject, 0x0201);
  EXPECT_EQ(v.payload.size(), 32u);
  // Root as source and destination is a short address (0).
  FrameHeader r;
  r.kind = Kind::heartbeat;
  r.src = Address{0};
  r.dst = Address{0};
  const std::size_t m = encode_frame(r, {}, buf);
  ASSERT_FALSE(decode_frame({buf.data(), m}, v));
  EXPECT_EQ(v.header.kind, Kind::heartbeat);
  EXPECT_EQ(v.header.src, Address{0});
  EXPECT_EQ(v.header.dst, Address{0});
  // A hub adds the hop count: the frame grows by the ext byte and the hops byte.
  FrameView d;
  h = FrameHeader{};
  h.src = Address::node(2);
  const std::size_t k = encode_frame(h, payload, buf);
  ASSERT_FALSE(decode_frame({buf.data(), k}, d));
  std::array<std::byte, kMaxFrameBytes> fwd{};
  const std::size_t k2 = encode_with_hops(d, 3, fwd);
  EXPECT_EQ(k2, k + 2);
  ASSERT_FALSE(decode_frame({fwd.data(), k2}, v));
  EXPECT_EQ(v.header.hops, 3);
  // A boot field of 0 (with or without kBootNew) is malformed.
  h.boot = kBootNew;
  const std::size_t z = encode_frame(h, payload, buf);
  EXPECT_EQ(decode_frame({buf.data(), z}, v), errc::bad_frame);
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

// The Node tests below run on a ManualClock with no timer (manual_time.hpp): every time
// decision (age, stale, retry, failure, heartbeat, liveness) is asserted at its exact boundary.
TEST(Node, PubSubOverLoopbackWithAge) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig cb = manual_config(Address::node(2), clock);
  cb.stale_after = 5ms;
  Node a(io, manual_config(Address::node(1), clock)), b(io, cb);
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
  old.event_time = clock.now() - 50ms;
  ASSERT_FALSE(a.publish(7, bytes("old"), old));
  ASSERT_FALSE(a.publish(8, bytes("other subject")));
  clock.advance(1h);  // the transport adds no age: it is the sender's, taken at send time
  settle(io);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], "fresh");
  EXPECT_EQ(meta[0].age, 0us);
  EXPECT_FALSE(meta[0].stale);
  EXPECT_EQ(got[1], "old");
  EXPECT_EQ(meta[1].age, 50ms);
  EXPECT_TRUE(meta[1].stale);
  EXPECT_EQ(meta[1].src, Address::node(1));
  EXPECT_EQ(b.counters().no_subscriber, 1u);
  EXPECT_EQ(b.counters().stale, 1u);
}

TEST(Node, StaleExactlyAfterStaleAfterAndRetransmissionsRecomputeTheAge) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig cb = manual_config(Address::node(2), clock);
  cb.stale_after = 5ms;
  Node a(io, manual_config(Address::node(1), clock)), b(io, cb);
  a.add_link(*la);
  b.add_link(*lb);
  std::vector<Delivery> got;
  b.subscribe(7, [&](const Delivery& d, std::span<const std::byte>) { got.push_back(d); });
  a.start();
  b.start();
  PublishOptions o;
  o.event_time = clock.now() - 5ms;  // age == stale_after: not stale
  ASSERT_FALSE(a.publish(7, bytes("at"), o));
  o.event_time = clock.now() - 5001us;  // one microsecond (the wire's resolution) more: stale
  ASSERT_FALSE(a.publish(7, bytes("past"), o));
  settle(io);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].age, 5ms);
  EXPECT_FALSE(got[0].stale);
  EXPECT_EQ(got[1].age, 5001us);
  EXPECT_TRUE(got[1].stale);
  // A reliable event sent into a cut cable is queued; each retransmission carries the age at
  // its own send time, so the copy that finally arrives 3 ms late is 3 ms old.
  la->set_up(false);
  PublishOptions r;
  r.dst = Address::node(2);
  r.reliable = true;
  r.ack_timeout = 3ms;
  ASSERT_FALSE(a.publish(7, bytes("late"), r));
  EXPECT_EQ(a.pending(), 1u);
  la->set_up(true);
  clock.advance(3ms);
  a.poll(clock.now());
  settle(io);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[2].age, 3ms);
  EXPECT_FALSE(got[2].stale);
  EXPECT_EQ(a.pending(), 0u);  // acked
  EXPECT_EQ(a.counters().retries, 1u);
}

TEST(Node, ReliableAckAndDeliveryFailed) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io);
  Node a(io, manual_config(Address::node(1), clock)), b(io, manual_config(Address::node(2), clock));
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
  EXPECT_EQ(a.pending(), 1u);
  settle(io);  // delivered and acked before any time passes
  EXPECT_EQ(a.pending(), 0u);
  EXPECT_EQ(got, 1);
  EXPECT_EQ(a.counters().acks_rx, 1u);
  clock.advance(1s);
  a.poll(clock.now());  // nothing left to retry
  EXPECT_EQ(a.counters().retries, 0u);
  EXPECT_TRUE(failed.empty());
  // To an absent node: retries exhausted, then reported once.
  o.dst = Address::node(9);
  ASSERT_FALSE(a.publish(1, bytes("y"), o));
  for (int i = 0; i < 4; ++i) {
    clock.advance(5ms);
    a.poll(clock.now());
  }
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].dst, Address::node(9));
  EXPECT_EQ(failed[0].reason, FailReason::retries_exhausted);
  EXPECT_EQ(a.counters().retries, 3u);
  EXPECT_EQ(a.pending(), 0u);
  // Reliable to broadcast is refused with a clear error.
  PublishOptions bad;
  bad.reliable = true;
  EXPECT_EQ(a.publish(1, bytes("z"), bad), errc::bad_address);
  std::vector<std::byte> big(kMaxPayloadBytes + 1);
  EXPECT_EQ(a.publish(1, big), errc::payload_too_large);
}

// Retransmission k (1..max_retries) goes out exactly at publish + k * ack_timeout, not a
// nanosecond before; the failure is reported exactly at publish + (max_retries + 1) * ack_timeout.
TEST(Node, RetriesExactlyAtAckTimeoutBoundaries) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io);
  Node a(io, manual_config(Address::node(1), clock));
  a.add_link(*la);
  std::vector<std::uint16_t> wire_seqs;  // every copy that reached the far end of the cable
  lb->on_frame([&](std::span<const std::byte> f) {
    FrameView v;
    ASSERT_FALSE(decode_frame(f, v));
    wire_seqs.push_back(v.header.seq);
  });
  std::vector<std::pair<DeliveryFailure, Clock::time_point>> failed;
  a.on_delivery_failed([&](const DeliveryFailure& f) { failed.emplace_back(f, clock.now()); });
  a.start();
  constexpr auto kAck = 20ms;
  constexpr std::uint8_t kRetries = 3;
  PublishOptions o;
  o.dst = Address::node(9);  // nobody answers
  o.reliable = true;
  o.ack_timeout = kAck;
  o.max_retries = kRetries;
  const Clock::time_point t0 = clock.now();
  ASSERT_FALSE(a.publish(4, bytes("r"), o));
  settle(io);
  ASSERT_EQ(wire_seqs.size(), 1u);
  for (std::uint8_t k = 1; k <= kRetries; ++k) {
    a.poll(t0 + k * kAck - 1ns);
    settle(io);
    EXPECT_EQ(a.counters().retries, k - 1u) << "retry " << int{k} << " went out early";
    a.poll(t0 + k * kAck);
    settle(io);
    EXPECT_EQ(a.counters().retries, k) << "retry " << int{k} << " missed its boundary";
    ASSERT_EQ(wire_seqs.size(), k + 1u);
    EXPECT_EQ(wire_seqs.back(), wire_seqs.front());  // the same frame, same sequence number
  }
  a.poll(t0 + (kRetries + 1) * kAck - 1ns);
  EXPECT_TRUE(failed.empty());
  EXPECT_EQ(a.pending(), 1u);
  clock.set(t0 + (kRetries + 1) * kAck);
  a.poll(clock.now());
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].first.reason, FailReason::retries_exhausted);
  EXPECT_EQ(failed[0].second, t0 + (kRetries + 1) * kAck);
  EXPECT_EQ(a.pending(), 0u);
  settle(io);
  EXPECT_EQ(wire_seqs.size(), kRetries + 1u);  // no copy after the failure
  EXPECT_EQ(la->counters().timeouts, kRetries + 1u);
  EXPECT_EQ(la->counters().delivery_failed, 1u);
  // Polling late does not send a burst: one overdue retry, the next one a timeout after it.
  ASSERT_FALSE(a.publish(4, bytes("s"), o));
  const Clock::time_point t1 = clock.now();
  a.poll(t1 + 10 * kAck);
  a.poll(t1 + 10 * kAck);
  EXPECT_EQ(a.counters().retries, kRetries + 1u);
  a.poll(t1 + 11 * kAck - 1ns);
  EXPECT_EQ(a.counters().retries, kRetries + 1u);
  a.poll(t1 + 11 * kAck);
  EXPECT_EQ(a.counters().retries, kRetries + 2u);
}

TEST(Node, HeartbeatsExactlyEveryPeriodAndPollDoesNothingWhenStopped) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig ca = manual_config(Address::node(1), clock);
  ca.heartbeat_period = 10ms;
  Node a(io, ca);
  a.add_link(*la);
  int heartbeats = 0;
  lb->on_frame([&](std::span<const std::byte> f) {
    FrameView v;
    ASSERT_FALSE(decode_frame(f, v));
    if (v.header.kind == Kind::heartbeat) ++heartbeats;
  });
  const Clock::time_point t0 = clock.now();
  a.poll(t0);  // not started
  settle(io);
  EXPECT_EQ(heartbeats, 0);
  a.start();
  a.poll(t0);  // the first heartbeat goes out at the first poll
  a.poll(t0 + 10ms - 1ns);
  settle(io);
  EXPECT_EQ(heartbeats, 1);
  a.poll(t0 + 10ms);
  a.poll(t0 + 10ms);
  settle(io);
  EXPECT_EQ(heartbeats, 2);
  a.poll(t0 + 20ms - 1ns);
  settle(io);
  EXPECT_EQ(heartbeats, 2);
  a.poll(t0 + 20ms);
  settle(io);
  EXPECT_EQ(heartbeats, 3);
  a.stop();
  a.poll(t0 + 1s);
  settle(io);
  EXPECT_EQ(heartbeats, 3);
}

// A peer heard at t is alive through t + liveness_timeout and reported dead (once) just after.
TEST(Node, PeerDeclaredDeadExactlyAfterLivenessTimeout) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig cb = manual_config(Address::node(2), clock);
  cb.liveness_timeout = 40ms;
  Node a(io, manual_config(Address::node(1), clock)), b(io, cb);
  a.add_link(*la);
  b.add_link(*lb);
  std::vector<std::tuple<Address, bool, Clock::time_point>> peers;
  b.on_peer([&](Address p, bool alive) { peers.emplace_back(p, alive, clock.now()); });
  a.start();
  b.start();
  const Clock::time_point t0 = clock.now();
  ASSERT_FALSE(a.publish(1, bytes("hello")));  // any frame makes the sender heard
  settle(io);
  ASSERT_EQ(peers.size(), 1u);
  EXPECT_EQ(peers[0], std::make_tuple(Address::node(1), true, t0));
  EXPECT_TRUE(b.peer_alive(Address::node(1)));
  clock.set(t0 + 40ms);
  b.poll(clock.now());
  EXPECT_EQ(peers.size(), 1u);
  EXPECT_TRUE(b.peer_alive(Address::node(1)));
  clock.set(t0 + 40ms + 1ns);
  b.poll(clock.now());
  ASSERT_EQ(peers.size(), 2u);
  EXPECT_EQ(peers[1], std::make_tuple(Address::node(1), false, t0 + 40ms + 1ns));
  EXPECT_FALSE(b.peer_alive(Address::node(1)));
  b.poll(t0 + 1s);
  EXPECT_EQ(peers.size(), 2u);  // reported once
  // Heard again: alive again, and the timeout counts from the new frame.
  clock.set(t0 + 2s);
  ASSERT_FALSE(a.publish(1, bytes("back")));
  settle(io);
  ASSERT_EQ(peers.size(), 3u);
  EXPECT_TRUE(std::get<1>(peers[2]));
  b.poll(t0 + 2s + 40ms);
  EXPECT_TRUE(b.peer_alive(Address::node(1)));
  b.poll(t0 + 2s + 40ms + 1ns);
  EXPECT_FALSE(b.peer_alive(Address::node(1)));
}

TEST(Node, DuplicatesSuppressedAndLivenessReported) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig ca = manual_config(Address::node(1), clock);
  NodeConfig cb = manual_config(Address::node(2), clock);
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
  auto step = [&](Clock::duration d) {  // both nodes' periodic work, one millisecond at a time
    for (auto end = clock.now() + d; clock.now() < end;) {
      clock.advance(1ms);
      a.poll(clock.now());
      b.poll(clock.now());
      settle(io);
    }
  };
  // Hand-made duplicates: the same frame pushed three times.
  FrameHeader h;
  h.src = Address::node(1);
  h.dst = Address::node(2);
  h.subject = 1;
  h.seq = 500;
  std::array<std::byte, kMaxFrameBytes> buf{};
  const std::size_t n = encode_frame(h, bytes("d"), buf);
  for (int i = 0; i < 3; ++i) ASSERT_EQ(la->push({buf.data(), n}), PushResult::accepted);
  settle(io);
  EXPECT_EQ(b.counters().duplicates, 2u);
  EXPECT_EQ(got, 1);
  EXPECT_TRUE(b.peer_alive(Address::node(1)));
  // Heartbeats every 10 ms keep the peer alive well past the 40 ms timeout.
  step(200ms);
  EXPECT_TRUE(b.peer_alive(Address::node(1)));
  ASSERT_EQ(peers.size(), 1u);
  // a's heartbeats went out at t0 + 1 ms + k * 10 ms, the last one before the cut at t0 + 191 ms,
  // so at 1 ms steps the peer is reported dead at t0 + 232 ms, the first step past 191 + 40.
  la->set_up(false);
  step(31ms);
  EXPECT_TRUE(b.peer_alive(Address::node(1)));
  ASSERT_EQ(peers.size(), 1u);
  step(1ms);
  ASSERT_EQ(peers.size(), 2u);
  EXPECT_FALSE(peers.back().second);
  la->set_up(true);
  step(8ms);  // the heartbeats of 201..231 ms were refused by the cut link; the next is at 241
  EXPECT_EQ(peers.size(), 2u);
  step(1ms);
  ASSERT_EQ(peers.size(), 3u);
  EXPECT_TRUE(peers.back().second);
  EXPECT_EQ(a.publish(1, bytes("after"), {}), std::error_code{});
  settle(io);
  EXPECT_EQ(got, 2);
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
