// CAN: identifier codec, segmentation and reassembly, and CanLink over the in-process bus
// (back-pressure, receive-queue drops, error frames, bus-off and restart).
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <random>

#include <boost/asio/executor_work_guard.hpp>

#include "argonaut/sensornet.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;

namespace {
template <class Pred>
bool run_until(boost::asio::io_context& io, Pred pred, std::chrono::milliseconds limit = 5000ms) {
  const auto end = Clock::now() + limit;
  while (!pred() && Clock::now() < end) io.run_for(1ms);
  return pred();
}
}  // namespace

TEST(CanId, RoundTripAndVersion) {
  for (std::uint8_t p = 0; p < 8; ++p)
    for (std::uint16_t t :
         {std::uint16_t{0}, std::uint16_t{1}, std::uint16_t{0x1234}, std::uint16_t{0xFFFF}})
      for (std::uint8_t n : {std::uint8_t{1}, std::uint8_t{77}, std::uint8_t{254}}) {
        const CanId id{p, t, n};
        const std::uint32_t raw = encode_can_id(id);
        ASSERT_LT(raw, 1u << 29);
        ASSERT_EQ(decode_can_id(raw), id);
      }
  EXPECT_FALSE(decode_can_id(0x02000000u).has_value());  // layout version 2
  // Lower priority value wins arbitration (smaller identifier).
  EXPECT_LT(encode_can_id({0, 0xFFFF, 254}), encode_can_id({1, 0, 1}));
}

TEST(CanSegmentation, RoundTripEverySize) {
  CanReassembler r;
  std::mt19937 rng(3);
  for (std::size_t n = 1; n <= kMaxFrameBytes; n += 13) {
    std::vector<std::byte> in(n);
    for (auto& b : in) b = static_cast<std::byte>(rng());
    std::vector<CanFrame> frames;
    const std::size_t k = can_segment(in, 0x1000 | 5, static_cast<std::uint8_t>(n),
                                      [&](const CanFrame& f) { frames.push_back(f); });
    ASSERT_EQ(k, (n + 6) / 7);
    std::span<const std::byte> out;
    for (const auto& f : frames) out = r.feed(f);
    ASSERT_EQ(out.size(), n);
    ASSERT_TRUE(std::equal(in.begin(), in.end(), out.begin()));
  }
  EXPECT_EQ(r.framing_errors, 0u);
}

TEST(CanSegmentation, MissingDuplicatedOrStraySegmentsAreCounted) {
  std::vector<std::byte> in(40, std::byte{9});
  std::vector<CanFrame> f;
  (void)can_segment(in, 7, 3, [&](const CanFrame& x) { f.push_back(x); });
  ASSERT_EQ(f.size(), 6u);
  CanReassembler r;
  EXPECT_TRUE(r.feed(f[0]).empty());
  EXPECT_TRUE(r.feed(f[2]).empty());  // f[1] lost: toggle mismatch
  EXPECT_EQ(r.framing_errors, 1u);
  for (std::size_t i = 3; i < 6; ++i) EXPECT_TRUE(r.feed(f[i]).empty());  // strays after the loss
  EXPECT_GE(r.framing_errors, 2u);
  CanReassembler r2;
  (void)r2.feed(f[0]);
  (void)r2.feed(f[1]);
  EXPECT_TRUE(r2.feed(f[1]).empty());  // duplicated segment
  EXPECT_EQ(r2.framing_errors, 1u);
  CanFrame empty;
  EXPECT_TRUE(r2.feed(empty).empty());
}

namespace {
struct CanPair {
  explicit CanPair(boost::asio::io_context& io, std::size_t tx_q = 64, std::size_t rx_q = 4096)
      : bus(io, tx_q, rx_q),
        la(io, "can.a", bus.add_endpoint(), {1, 4, 1024, 100ms}),
        lb(io, "can.b", bus.add_endpoint(), {2, 4, 1024, 100ms}) {}
  CanBusSim bus;
  CanLink la, lb;
};
}  // namespace

TEST(CanLink, FlatOutEveryFrameDeliveredWithBackPressure) {
  boost::asio::io_context io;
  auto work = boost::asio::make_work_guard(io);  // no timers here: keep run_for() alive
  CanPair p(io, 16);  // a small TX queue: the medium answers ENOBUFS constantly
  NodeConfig ca, cb;
  ca.address = Address::node(1);
  cb.address = Address::node(2);
  ca.heartbeat_period = cb.heartbeat_period = 0ms;
  Node a(io, ca), b(io, cb);
  a.add_link(p.la);
  b.add_link(p.lb);
  std::size_t got = 0;
  b.subscribe(3, [&](const Delivery&, std::span<const std::byte>) { ++got; });
  a.start();
  b.start();
  const std::size_t n = 10000;
  std::array<std::byte, 32> payload{};
  std::size_t sent = 0;
  while (sent < n) {
    if (!a.publish(3, payload))
      ++sent;
    else
      io.run_for(1ms);
  }
  ASSERT_TRUE(run_until(io, [&] { return got == n; }));
  EXPECT_GT(p.la.counters().tx_would_block, 0u);
  EXPECT_EQ(p.lb.counters().framing_errors, 0u);
}

TEST(CanLink, ReceiveQueueDropsAreCountedNeverSilent) {
  boost::asio::io_context io;
  auto work = boost::asio::make_work_guard(io);  // no timers here: keep run_for() alive
  CanPair p(io, 64, 16);                         // receivers hold 16 CAN frames: bursts overflow
  std::size_t got = 0;
  p.lb.on_frame([&](std::span<const std::byte>) { ++got; });
  FrameHeader h;
  std::array<std::byte, 32> payload{};
  std::array<std::byte, kMaxFrameBytes> f{};
  const std::size_t len = encode_frame(h, payload, f);
  const std::size_t n = 2000;
  std::size_t pushed = 0;
  while (pushed < n) {
    if (p.la.push({f.data(), len}) == PushResult::accepted)
      ++pushed;
    else
      io.poll();
  }
  io.run_for(50ms);
  EXPECT_LT(got, n);
  EXPECT_GT(p.lb.counters().rx_overflow, 0u);
  // Every lost event lost at least one CAN frame, and every dropped CAN frame is counted.
  EXPECT_LE(n - got, p.lb.counters().rx_overflow);
}

TEST(CanLink, BusOffReportedAtOnceAndTrafficBackAfterRestart) {
  boost::asio::io_context io;
  auto work = boost::asio::make_work_guard(io);  // no timers here: keep run_for() alive
  CanPair p(io);
  std::vector<std::pair<LinkState, Clock::time_point>> states;
  p.la.on_state([&](LinkState s) { states.emplace_back(s, Clock::now()); });
  Clock::time_point last_rx{};
  p.lb.on_frame([&](std::span<const std::byte>) { last_rx = Clock::now(); });
  FrameHeader h;
  std::array<std::byte, kMaxFrameBytes> f{};
  const std::size_t len = encode_frame(h, {}, f);
  // Controller warnings, then error passive, then bus-off (as a real SJA1000 reports them).
  CanFrame warn;
  warn.id = CAN_ERR_CRTL;
  warn.len = 8;
  warn.data[1] = CAN_ERR_CRTL_TX_WARNING;
  p.bus.inject_error(warn);
  EXPECT_EQ(p.la.counters().bus_state, BusState::warning);
  warn.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  p.bus.inject_error(warn);
  EXPECT_EQ(p.la.counters().bus_state, BusState::passive);
  CanFrame off;
  off.id = CAN_ERR_BUSOFF;
  off.len = 8;
  const auto t_off = Clock::now();
  p.bus.inject_error(off);
  ASSERT_EQ(states.size(), 1u);  // synchronously, inside inject_error: at once, whatever the load
  EXPECT_EQ(states[0].first, LinkState::down);
  EXPECT_EQ(p.la.counters().bus_state, BusState::bus_off);
  EXPECT_EQ(p.la.push({f.data(), len}), PushResult::link_down);
  // Restart after restart_after (100 ms): traffic flows again well within 200 ms.
  while (Clock::now() - t_off < 300ms && p.la.push({f.data(), len}) != PushResult::accepted)
    io.run_for(1ms);
  ASSERT_TRUE(run_until(io, [&] { return last_rx > t_off; }));
  EXPECT_LT(last_rx - t_off, 200ms);
  EXPECT_EQ(p.la.counters().bus_off, 1u);
  EXPECT_EQ(p.la.counters().error_frames, 3u);
  ASSERT_EQ(states.size(), 2u);
  EXPECT_EQ(states[1].first, LinkState::up);
}

TEST(CanLink, BadConfigAndNoSocketCan) {
  boost::asio::io_context io;
  auto work = boost::asio::make_work_guard(io);  // no timers here: keep run_for() alive
  CanBusSim bus(io);
  auto& ep = bus.add_endpoint();
  EXPECT_THROW(CanLink(io, "x", ep, {0, 4, 1024, 100ms}), std::invalid_argument);
  EXPECT_THROW(CanLink(io, "x", ep, {1, 9, 1024, 100ms}), std::invalid_argument);
  // This host's kernel has no SocketCAN (or no such interface): a clear system_error.
  try {
    SocketCanMedia m(io, "sensornet_no_such_if0");
    FAIL() << "expected an error";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("SocketCAN"), std::string::npos) << e.what();
  }
}
