// Serial media on real kernel ttys: openpty pairs in process, socat pty pairs started by the
// test, the LineSim fault injector between two ptys, reconnect, pacing and RS-485 multi-drop.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "fault_run.hpp"
#include "socat.hpp"
#include "unplug_rig.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;
using sensornet_test::have_socat;
using sensornet_test::issue_faults;
using sensornet_test::run_fault_trial;
using sensornet_test::Socat;

namespace {
template <class Pred>
bool run_until(boost::asio::io_context& io, Pred pred,
               std::chrono::milliseconds limit = 15000ms) {  // generous: CI machines are loaded
  const auto end = Clock::now() + limit;
  while (!pred() && Clock::now() < end) io.run_for(1ms);
  return pred();
}

}  // namespace

TEST(StreamLink, OpenptyRoundTripInOrder) {
  boost::asio::io_context io;
  Pty p = Pty::open();
  StreamLink la(io, "m", p.master), lb(io, "s", p.slave);
  NodeConfig ca, cb;
  ca.address = Address::node(1);
  cb.address = Address::node(2);
  Node a(io, ca), b(io, cb);
  a.add_link(la);
  b.add_link(lb);
  std::vector<std::uint32_t> got;
  b.subscribe(3, [&](const Delivery&, std::span<const std::byte> pl) {
    std::uint32_t v = 0;
    std::memcpy(&v, pl.data(), 4);
    got.push_back(v);
  });
  la.start();
  lb.start();
  a.start();
  b.start();
  std::array<std::byte, 32> payload{};
  for (std::uint32_t i = 0; i < 2000;) {
    std::memcpy(payload.data(), &i, 4);
    if (!a.publish(3, payload))
      ++i;
    else
      io.run_for(1ms);
  }
  ASSERT_TRUE(run_until(io, [&] { return got.size() == 2000; }));
  for (std::uint32_t i = 0; i < 2000; ++i) ASSERT_EQ(got[i], i);
  EXPECT_EQ(lb.counters().crc_errors + lb.counters().framing_errors, 0u);
}

TEST(StreamLink, ResynchronisesAfterGarbageAndCountsIt) {
  boost::asio::io_context io;
  Pty p = Pty::open();
  StreamLink lb(io, "s", p.slave);
  int got = 0;
  lb.on_frame([&](std::span<const std::byte>) { ++got; });
  lb.start();
  FrameHeader h;
  std::array<std::byte, kMaxFrameBytes> f{};
  const std::size_t n = encode_frame(h, {}, f);
  std::array<std::byte, kMaxFrameBytes + 8> enc{};
  const std::size_t m = cobs_encode({f.data(), n}, enc);
  std::vector<std::byte> wire(12, std::byte{0x13});
  wire[8] = std::byte{0};  // garbage with a stray delimiter in it
  wire[11] = std::byte{0};
  wire.insert(wire.end(), enc.begin(), enc.begin() + static_cast<std::ptrdiff_t>(m));
  wire.push_back(std::byte{0});
  std::vector<std::byte> big(3000, std::byte{7});  // longer than any frame: oversize, counted
  wire.insert(wire.end(), big.begin(), big.end());
  wire.push_back(std::byte{0});
  wire.insert(wire.end(), enc.begin(), enc.begin() + static_cast<std::ptrdiff_t>(m));
  wire.push_back(std::byte{0});
  ASSERT_EQ(::write(p.master, wire.data(), wire.size()), static_cast<ssize_t>(wire.size()));
  ASSERT_TRUE(run_until(io, [&] { return got == 2; }));
  EXPECT_EQ(lb.counters().framing_errors + lb.counters().crc_errors, 2u);
  EXPECT_EQ(lb.counters().oversize, 1u);
  ::close(p.master);
}

// 115200 baud 8N1 = 11520 bytes/s: the pacer must neither exceed it nor waste the line. It
// makes up at most 10 ms of scheduling latency (PacedWriter's kCatchUp), so on a loaded machine
// the line loses whatever time this thread was off the CPU for longer than that: the test
// measures those stalls (gaps between its 1 ms polls) and holds the pacer to 95 % of the line
// rate over the time it was scheduled. Upwards the bound is exact: the line-free clock starts at
// most 10 ms in the past, never runs more than 3 ms ahead and only ever loses credit, so no
// more than the line rate times (window + 13 ms) can arrive, plus one frame in flight.
// docs/SENSORNET.md "Pacing".
TEST(StreamLink, PacedLineMeetsBaudRate) {
  constexpr double kLineBytesPerS = 11520;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    boost::asio::io_context io;
    Pty p = Pty::open();
    SerialConfig sc;
    sc.pace_baud = 115200;
    StreamLink la(io, "m", p.master, sc), lb(io, "s", p.slave);
    std::uint64_t rx_frames = 0;
    lb.on_frame([&](std::span<const std::byte>) { ++rx_frames; });
    la.start();
    lb.start();
    FrameHeader h;
    std::array<std::byte, 32> payload{};
    std::array<std::byte, kMaxFrameBytes> f{};
    const std::size_t n = encode_frame(h, payload, f);
    const auto t0 = Clock::now();
    const auto window = 300ms;
    auto last = t0;
    std::chrono::duration<double> stalled{0};
    while (Clock::now() - t0 < window) {
      while (la.tx_queued_bytes() < 512 && la.push({f.data(), n}) == PushResult::accepted) {
      }
      io.run_for(1ms);
      const auto now = Clock::now();
      const auto beyond = (now - last) - 1ms - 10ms;  // past the poll and the pacer's catch-up
      if (beyond > 0ms) stalled += beyond;
      last = now;
    }
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    const double scheduled_s = secs - stalled.count();
    const double bytes = static_cast<double>(lb.counters().bytes_rx);
    std::printf("attempt %d: %.0f bytes in %.3f s, %.3f s of it stalled: %.1f %% of line rate "
                "overall, %.1f %% while scheduled\n",
                attempt, bytes, secs, stalled.count(), 100 * bytes / secs / kLineBytesPerS,
                100 * bytes / scheduled_s / kLineBytesPerS);
    if (scheduled_s < 0.5 * secs) continue;  // the machine took more than half the window
    EXPECT_LE(bytes, kLineBytesPerS * (secs + 0.013) + static_cast<double>(n));
    EXPECT_GT(bytes / scheduled_s, kLineBytesPerS * 0.95);
    EXPECT_GT(rx_frames, 40u);
    return;
  }
  FAIL() << "three 300 ms windows each lost more than half their time to the scheduler";
}

TEST(StreamLink, FaultInjectionSmallNoSilentLossNoCorruptionNoDuplicates) {
  for (std::uint32_t seed : {1u, 2u}) {
    const auto r = run_fault_trial(seed, 400, issue_faults());
    EXPECT_EQ(r.sent, 400u);
    EXPECT_EQ(r.silent_lost, 0u) << "seed " << seed;
    EXPECT_EQ(r.corrupt_accepted, 0u) << "seed " << seed;
    EXPECT_EQ(r.duplicates_delivered, 0u) << "seed " << seed;
    EXPECT_GT(r.injected.dropped + r.injected.corrupted + r.injected.bit_errors, 0u);
    EXPECT_GT(r.retries, 0u);
    EXPECT_GT(r.delivered, 390u);
  }
}

// The link must notice the unplug and come back. How fast is a benchmark figure (bench_sensornet:
// reported in 1.0 ms, max 1.5; traffic back in 1.8 ms, max 11.9; targets 10 ms and 100 ms): here,
// on a machine that may be loaded, the bounds are what scheduling delays cannot explain away,
// 250 ms to report and 1 s to resume (the link reopens its path every 5 ms). docs/SENSORNET.md.
TEST(StreamLink, ReconnectsWhenSocatDiesAndReturns) {
  constexpr auto kDetectLimit = 250ms, kResumeLimit = 1000ms;
  if (!have_socat()) {
    // tools/install-deps.sh installs socat; in CI (CI=true) a skip is a failure.
    const char* ci = std::getenv("CI");
    if (ci && std::string(ci) == "true") FAIL() << "socat not installed (CI=true: no skips)";
    GTEST_SKIP() << "socat not installed";
  }
  sensornet_test::UnplugRig rig("/tmp/sensornet_test_" + std::to_string(::getpid()));
  ASSERT_TRUE(rig.start());
  auto& io = rig.io;
  auto& la = *rig.a;
  // Traffic first (one frame a millisecond; on a loaded machine 50 ms may carry fewer than 10).
  for (int i = 0; i < 40 && rig.got <= 10; ++i) rig.pump(50ms);
  ASSERT_GT(rig.got, 10u);
  const auto killed = Clock::now();
  rig.socat.kill();
  ASSERT_TRUE(run_until(
      io, [&] { return rig.down_at != Clock::time_point{}; }, 1000ms));
  const auto detect = rig.down_at - killed;
  EXPECT_LT(detect, 10ms) << "unplug detection took "
                          << std::chrono::duration_cast<std::chrono::microseconds>(detect).count()
                          << " us";
  EXPECT_EQ(la.state(), LinkState::down);
  rig.pump(30ms);
  ASSERT_TRUE(rig.socat.start());
  const auto back = Clock::now();
  const std::uint64_t before = rig.got;
  const auto end = Clock::now() + 2000ms;
  while (rig.got == before && Clock::now() < end) rig.pump(1ms);
  ASSERT_GT(rig.got, before);
  const auto resume = rig.delivered_at - back;
  EXPECT_LT(resume, 100ms) << "resume took "
                           << std::chrono::duration_cast<std::chrono::microseconds>(resume).count()
                           << " us";
  EXPECT_GE(la.counters().reconnects, 1u);
  EXPECT_GE(la.counters().disconnects, 1u);
}

TEST(StreamLink, BadPathIsAClearErrorAndRetries) {
  boost::asio::io_context io;
  SerialConfig c;
  c.path = "/nonexistent/ttyUSB9";
  StreamLink l(io, "bad", c);
  l.start();
  io.run_for(20ms);
  EXPECT_EQ(l.state(), LinkState::down);
  EXPECT_EQ(l.last_error(), std::errc::no_such_file_or_directory);
  EXPECT_EQ(l.push(std::span<const std::byte>{}), PushResult::link_down);
  l.stop();
  EXPECT_THROW(StreamLink(io, "empty", SerialConfig{}), std::invalid_argument);
  SerialConfig bad_baud;
  bad_baud.path = "/dev/null";
  bad_baud.baud = 12345;
  std::error_code ec;
  Rs485Mode mode{};
  EXPECT_LT(detail::open_serial("/dev/ptmx", 12345, false, mode, ec), 0);
  EXPECT_EQ(ec, errc::bad_config);
}

TEST(Rs485, MasterPollingMultiDropDeliversEverywhere) {
  boost::asio::io_context io;
  Pty p1 = Pty::open(), p2 = Pty::open(), p3 = Pty::open();
  LineSim bus(io, {p1.master, p2.master, p3.master}, FaultConfig{});
  SerialConfig sc;
  sc.rs485 = true;
  StreamLink m1(io, "s1", p1.slave, sc), m2(io, "s2", p2.slave, sc), m3(io, "s3", p3.slave, sc);
  Rs485Link::Config cm, c2, c3;
  cm.master = true;
  cm.self = Address::node(1);
  cm.poll_list = {Address::node(2), Address::node(3)};
  c2.self = Address::node(2);
  c3.self = Address::node(3);
  Rs485Link r1(io, "rs485.1", m1, cm), r2(io, "rs485.2", m2, c2), r3(io, "rs485.3", m3, c3);
  NodeConfig n1, n2, n3;
  n1.address = Address::node(1);
  n2.address = Address::node(2);
  n3.address = Address::node(3);
  Node a(io, n1), b(io, n2), c(io, n3);
  a.add_link(r1);
  b.add_link(r2);
  c.add_link(r3);
  int at_a = 0, at_b = 0, at_c = 0;
  a.subscribe(5, [&](const Delivery&, std::span<const std::byte>) { ++at_a; });
  b.subscribe(5, [&](const Delivery&, std::span<const std::byte>) { ++at_b; });
  c.subscribe(5, [&](const Delivery& d, std::span<const std::byte>) {
    if (d.src == Address::node(2)) ++at_c;
  });
  bus.start();
  for (StreamLink* l : {&m1, &m2, &m3}) l->start();
  for (Rs485Link* l : {&r1, &r2, &r3}) l->start();
  for (Node* n : {&a, &b, &c}) n->start();
  const std::byte x{1};
  PublishOptions to1, to2, to3;
  to1.dst = Address::node(1);
  to1.reliable = true;
  to2.dst = Address::node(2);
  to2.reliable = true;
  to3.dst = Address::node(3);
  for (int i = 0; i < 20; ++i) {
    ASSERT_FALSE(b.publish(5, {&x, 1}, to1));  // slave -> master
    ASSERT_FALSE(b.publish(5, {&x, 1}, to3));  // slave -> slave, heard directly on the bus
    ASSERT_FALSE(a.publish(5, {&x, 1}, to2));  // master -> slave
    io.run_for(2ms);
  }
  ASSERT_TRUE(
      run_until(io, [&] { return at_a == 20 && at_b == 20 && at_c == 20 && b.pending() == 0; }));
  EXPECT_GT(r1.polls(), 10u);
  // No collisions: nobody talked out of turn, so no frame was damaged on the shared line.
  for (StreamLink* l : {&m1, &m2, &m3})
    EXPECT_EQ(l->counters().crc_errors + l->counters().framing_errors, 0u);
  // ptys have no RS-485 mode: reported, not hidden.
  EXPECT_EQ(m1.rs485_mode(), Rs485Mode::not_requested);  // adopted fds are not reconfigured
}

TEST(Rs485, SilentStationIsCountedAsPollTimeout) {
  boost::asio::io_context io;
  Pty p1 = Pty::open(), p2 = Pty::open();
  LineSim bus(io, {p1.master, p2.master}, FaultConfig{});
  StreamLink m1(io, "s1", p1.slave);
  Rs485Link::Config cm;
  cm.master = true;
  cm.self = Address::node(1);
  cm.poll_list = {Address::node(7)};
  cm.poll_timeout = 5ms;
  Rs485Link r1(io, "rs485.1", m1, cm);
  bus.start();
  m1.start();
  r1.start();
  ASSERT_TRUE(run_until(io, [&] { return r1.poll_misses() >= 3; }));
  EXPECT_GE(r1.counters().timeouts, 3u);
  Rs485Link::Config empty;
  empty.master = true;
  EXPECT_THROW(Rs485Link(io, "x", m1, empty), std::invalid_argument);
  ::close(p2.slave);
}

TEST(Rs485, KernelModeOnAPtyIsReportedUnsupported) {
  Pty p = Pty::open();
  std::error_code ec;
  Rs485Mode mode{};
  const int fd = detail::open_serial(p.slave_path, 115200, true, mode, ec);
  ASSERT_GE(fd, 0) << ec.message();
  EXPECT_EQ(mode, Rs485Mode::unsupported);
  ::close(fd);
  ::close(p.master);
  ::close(p.slave);
}
