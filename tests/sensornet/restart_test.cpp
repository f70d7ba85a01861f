// Sender restarts (boot ids) and many sources (the source table's eviction policy), on a
// ManualClock: issue 11's silent loss after a restart and duplicates past 64 sources.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "argonaut/sensornet.hpp"
#include "manual_time.hpp"
#include "restart_run.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;
using sensornet_test::manual_config;
using sensornet_test::settle;

namespace {
std::vector<std::byte> frame_of(const FrameHeader& h, std::uint32_t id) {
  std::array<std::byte, 4> p{};
  std::memcpy(p.data(), &id, 4);
  std::vector<std::byte> f(kMaxFrameBytes);
  f.resize(encode_frame(h, p, f));
  return f;
}
}  // namespace

// Before: the receiver kept the restarted sender's sequence numbers as duplicates and acked 500
// of 500 frames it never delivered. Now the boot id changes and a new window starts.
TEST(Restart, RestartedSenderIsDeliveredNotAckedAsDuplicate) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io, 1024);
  Node b(io, manual_config(Address::node(2), clock));
  b.add_link(*lb);
  int delivered = 0;
  b.subscribe(5, [&](const Delivery&, std::span<const std::byte>) { ++delivered; });
  b.start();
  for (int boot = 1; boot <= 3; ++boot) {
    NodeConfig ca = manual_config(Address::node(1), clock);
    ca.boot_id = static_cast<std::uint32_t>(boot);
    Node a(io, ca);
    a.add_link(*la);
    a.start();
    int failed = 0;
    a.on_delivery_failed([&](const DeliveryFailure&) { ++failed; });
    PublishOptions o;
    o.dst = b.address();
    o.reliable = true;
    for (int i = 0; i < 500; ++i) {
      ASSERT_FALSE(a.publish(5, std::span<const std::byte>{}, o));
      settle(io);
    }
    // After the announce period only reliable frames and heartbeats carry the boot id: still
    // detected, the reliable frames carry it.
    clock.advance(2s);
    for (int i = 0; i < 200; ++i) {
      ASSERT_FALSE(a.publish(5, std::span<const std::byte>{}, o));
      settle(io);
    }
    EXPECT_EQ(a.pending(), 0u);  // all acked
    EXPECT_EQ(failed, 0);
    EXPECT_EQ(delivered, boot * 700) << "boot " << boot;
  }
  EXPECT_EQ(b.counters().restarts, 2u);
  EXPECT_EQ(b.counters().duplicates, 0u);
}

// Unreliable broadcasts of a restarted sender within its announce period carry the boot id too.
TEST(Restart, BroadcastsAfterARestartAreDelivered) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io, 1024);
  Node b(io, manual_config(Address::node(2), clock));
  b.add_link(*lb);
  int delivered = 0;
  b.subscribe(5, [&](const Delivery&, std::span<const std::byte>) { ++delivered; });
  for (std::uint32_t boot = 1; boot <= 2; ++boot) {
    NodeConfig ca = manual_config(Address::node(1), clock);
    ca.boot_id = boot;
    Node a(io, ca);
    a.add_link(*la);
    a.start();
    for (int i = 0; i < 300; ++i) {
      ASSERT_FALSE(a.publish(5, std::span<const std::byte>{}));
      settle(io);
    }
  }
  EXPECT_EQ(delivered, 600);
  EXPECT_EQ(b.counters().restarts, 1u);
}

// An ack echoes the boot id of the frame it answers: an ack meant for a previous boot of the
// sender acknowledges nothing (it would otherwise ack a new frame with the same seq).
TEST(Restart, AckForAPreviousBootIsIgnoredAndCounted) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io, 64);
  NodeConfig ca = manual_config(Address::node(1), clock);
  ca.boot_id = 77;
  Node a(io, ca);
  a.add_link(*la);
  a.start();
  std::vector<FrameView> seen;
  std::vector<std::vector<std::byte>> raw;
  lb->on_frame([&](std::span<const std::byte> f) { raw.emplace_back(f.begin(), f.end()); });
  PublishOptions o;
  o.dst = Address::node(2);
  o.reliable = true;
  ASSERT_FALSE(a.publish(5, std::span<const std::byte>{}, o));
  settle(io);
  ASSERT_EQ(raw.size(), 1u);
  FrameView v;
  ASSERT_FALSE(decode_frame(raw[0], v));
  EXPECT_EQ(v.header.boot & kBootIdMask, 77u);
  EXPECT_TRUE(v.header.boot & kBootNew);
  FrameHeader ack;
  ack.kind = Kind::ack;
  ack.src = Address::node(2);
  ack.dst = Address::node(1);
  ack.seq = v.header.seq;
  ack.boot = 76;  // a previous boot
  std::array<std::byte, kMaxFrameBytes> f{};
  ASSERT_EQ(lb->push({f.data(), encode_frame(ack, {}, f)}), PushResult::accepted);
  settle(io);
  EXPECT_EQ(a.pending(), 1u);
  EXPECT_EQ(a.counters().stale_acks, 1u);
  ack.boot = 77;
  ASSERT_EQ(lb->push({f.data(), encode_frame(ack, {}, f)}), PushResult::accepted);
  settle(io);
  EXPECT_EQ(a.pending(), 0u);
}

// Before: with 64 or more other sources heard between two copies, the second copy was delivered
// again. Now the table holds max_sources (256) entries: 63, 64, 100 and 255 others in between.
TEST(Duplicates, CopyAfterManyOtherSourcesIsSuppressed) {
  for (const int others : {63, 64, 100, 255}) {
    boost::asio::io_context io;
    ManualClock clock;
    auto [la, lb] = LoopbackLink::make_pair(io, 1024);
    Node b(io, manual_config(Address{0}, clock));
    b.add_link(*lb);
    int delivered = 0;
    b.subscribe_all([&](const Delivery&, std::span<const std::byte>) { ++delivered; });
    FrameHeader h;
    h.src = Address::node(1);
    h.seq = 10;
    const auto first = frame_of(h, 0);
    ASSERT_EQ(la->push(first), PushResult::accepted);
    settle(io);
    for (int s = 0; s < others; ++s) {
      h.src = Address{0x02000000u + (static_cast<std::uint32_t>(s / 200 + 1) << 16) +
                      (static_cast<std::uint32_t>(s % 200 + 1) << 8)};
      ASSERT_EQ(la->push(frame_of(h, static_cast<std::uint32_t>(s + 1))), PushResult::accepted);
      settle(io);
      clock.advance(1ms);
    }
    ASSERT_EQ(la->push(first), PushResult::accepted);  // the copy
    settle(io);
    EXPECT_EQ(delivered, others + 1) << others << " other sources";
    EXPECT_EQ(b.counters().duplicates, 1u) << others << " other sources";
  }
}

// The eviction policy: a full table gives an entry away only after its source was silent for
// dedup_horizon; before that a frame of a new source is refused and counted (sources_full),
// never delivered twice and never acked undelivered; the sender's retries get it in later.
TEST(Duplicates, FullTableRefusesNewSourcesUntilTheHorizonThenEvictsTheOldest) {
  boost::asio::io_context io;
  ManualClock clock;
  auto [la, lb] = LoopbackLink::make_pair(io, 1024);
  NodeConfig cb = manual_config(Address{0}, clock);
  cb.max_sources = 4;
  cb.dedup_horizon = 100ms;
  Node b(io, cb);
  b.add_link(*lb);
  int delivered = 0, acks = 0;
  b.subscribe_all([&](const Delivery&, std::span<const std::byte>) { ++delivered; });
  la->on_frame([&](std::span<const std::byte> f) {
    FrameView v;
    if (!decode_frame(f, v) && v.header.kind == Kind::ack) ++acks;
  });
  FrameHeader h;
  h.flags = kFlagAckRequested;
  h.dst = Address{0};
  h.boot = 5;
  std::vector<std::vector<std::byte>> firsts;
  for (std::uint8_t s = 1; s <= 4; ++s) {
    h.src = Address::node(s);
    firsts.push_back(frame_of(h, s));
    ASSERT_EQ(la->push(firsts.back()), PushResult::accepted);
    settle(io);
    clock.advance(10ms);
  }
  EXPECT_EQ(delivered, 4);
  EXPECT_EQ(acks, 4);
  // Source 5 while every entry was heard within 100 ms: refused, not acked, counted.
  h.src = Address::node(5);
  const auto fifth = frame_of(h, 5);
  ASSERT_EQ(la->push(fifth), PushResult::accepted);
  settle(io);
  EXPECT_EQ(delivered, 4);
  EXPECT_EQ(acks, 4);
  EXPECT_EQ(b.counters().sources_full, 1u);
  // Copies of the four within the horizon: suppressed (acked again, not delivered).
  for (const auto& f : firsts) ASSERT_EQ(la->push(f), PushResult::accepted);
  settle(io);
  EXPECT_EQ(delivered, 4);
  EXPECT_EQ(b.counters().duplicates, 4u);
  // 100 ms after source 1 was last heard (at t0 + 30 ms, the copies): its entry goes to source 5.
  clock.advance(100ms);
  ASSERT_EQ(la->push(fifth), PushResult::accepted);  // the sender's retry
  settle(io);
  EXPECT_EQ(delivered, 5);
  EXPECT_EQ(b.counters().source_evictions, 1u);
}

// The benchmark's short form: 100 sources, restarts, copies of recent frames of any source,
// 5 % loss each way.
TEST(Restart, ShortRunNoAckedUndeliveredNoDuplicates) {
  const auto r = sensornet_test::restart_run(10'000, 100, 20, 1);
  EXPECT_EQ(r.acked_undelivered, 0u);
  EXPECT_EQ(r.duplicates_delivered, 0u);
  EXPECT_EQ(r.restarts_detected, 20u);
  EXPECT_GT(r.acked, 6000u);
  EXPECT_GT(r.retries, 300u);  // 5 % loss each way: about 10 % of the reliable frames retried
  EXPECT_GT(r.copies_injected, 1500u);
  EXPECT_GT(r.duplicates_suppressed, 1500u);
  EXPECT_EQ(r.sources_full, 0u);
}
