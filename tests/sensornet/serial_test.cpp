// Serial media on real kernel ttys: openpty pairs in process, socat pty pairs started by the
// test, the LineSim fault injector between two ptys, reconnect, pacing and RS-485 multi-drop.
#include <gtest/gtest.h>

#include <signal.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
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

// Everything a saturated writer may write at `now` (the grants it gets until it must wait).
std::size_t grant_all(detail::LinePacer& p, Clock::time_point now) {
  std::size_t total = 0;
  for (;;) {
    const auto g = p.grant(now, 4096);
    if (g.bytes == 0) return total;
    total += g.bytes;
  }
}

}  // namespace

// The emulated line's arithmetic (detail::LinePacer) on exact times: 8N1 = 10 bits a byte, no
// floating point. The wall-clock behaviour over a kernel pty is PacedLineMeetsBaudRate below.
TEST(LinePacer, LineTimeIsExactlyTenBitsPerByte) {
  const detail::LinePacer p115(115200), p9600(9600);
  EXPECT_EQ(p115.line_time(1), 86806ns);     // 86 805.6 ns, rounded up
  EXPECT_EQ(p115.line_time(26), 2256945ns);  // an empty frame on the wire: 2 256 944.4 ns
  EXPECT_EQ(p115.line_time(11520), 1s);
  EXPECT_EQ(p115.line_time(115200), 10s);
  EXPECT_EQ(p9600.line_time(1), 1041667ns);
  EXPECT_EQ(p9600.line_time(8), 8333334ns);
  EXPECT_EQ(p9600.line_time(960), 1s);
  EXPECT_THROW(detail::LinePacer(0), std::invalid_argument);
}

// Byte k (1-based) of a saturated writer that started on an idle line at t0 may be written at t
// exactly when t > t0 + line_time(k - 1) - kAhead: never earlier, and not a nanosecond later.
TEST(LinePacer, ByteKLeavesExactlyKAheadBeforeItsLineSlot) {
  constexpr auto kAhead = detail::LinePacer::kAhead;
  for (const std::uint32_t baud : {9600u, 115200u, 1000000u}) {
    for (const std::size_t k : {1u, 2u, 35u, 36u, 1000u, 11557u, 20000u}) {
      detail::LinePacer p(baud);
      const Clock::time_point t0{10s};
      p.restart_if_idle(t0);
      const Clock::time_point slot = t0 + p.line_time(k - 1) - kAhead;
      std::size_t total = 0;
      for (Clock::time_point t = t0; t < slot; t += 10ms) total += grant_all(p, t);  // keeps up
      total += grant_all(p, slot);
      ASSERT_EQ(total, k - 1) << "baud " << baud << " byte " << k << " early";
      total += grant_all(p, slot + 1ns);
      ASSERT_EQ(total, k) << "baud " << baud << " byte " << k << " late";
    }
  }
}

// Over 10 s of irregular polling (steps up to 13 ms, the most the line makes up), the bytes
// written by t are exactly min{B : line_time(B) >= t - t0 + kAhead}: at t0 + 10 s, 10 s of line
// (115 200 bytes) plus the 3 ms (35 bytes) the writer may run ahead.
TEST(LinePacer, SaturatedWriterRunsAtExactlyTheLineRate) {
  constexpr auto kAhead = detail::LinePacer::kAhead;
  detail::LinePacer p(115200);
  const Clock::time_point t0{10s};
  p.restart_if_idle(t0);
  std::mt19937 rng(5);
  std::uniform_int_distribution<std::int64_t> step_ns(0, 13'000'000);
  std::size_t total = grant_all(p, t0);
  EXPECT_EQ(total, 35u);
  for (Clock::time_point t = t0; t < t0 + 10s;) {
    t = std::min(t + std::chrono::nanoseconds(step_ns(rng)), t0 + 10s);
    total += grant_all(p, t);
    ASSERT_GE(p.line_time(total), t - t0 + kAhead);
    ASSERT_LT(p.line_time(total - 1), t - t0 + kAhead);
  }
  EXPECT_EQ(total, 115235u);
  EXPECT_EQ(p.line_free(), t0 + p.line_time(115235));
}

// A writer that was not scheduled for a second makes up exactly kCatchUp (10 ms) of it, plus
// kAhead: 13 ms of line = 150 bytes at 115200 baud; the rest of the second is lost.
TEST(LinePacer, LateWriterMakesUpExactlyKCatchUp) {
  detail::LinePacer p(115200);
  const Clock::time_point t0{10s};
  p.restart_if_idle(t0);
  EXPECT_EQ(grant_all(p, t0), 35u);
  const Clock::time_point late = t0 + 1s;
  EXPECT_EQ(p.line_time(149), 12934028ns);  // < 13 ms
  EXPECT_EQ(grant_all(p, late), 150u);
  EXPECT_EQ(p.line_free(), late - detail::LinePacer::kCatchUp + p.line_time(150));
}

TEST(LinePacer, IdleLineSavesNoCreditAndShortWritesAreRefunded) {
  detail::LinePacer p(115200);
  const Clock::time_point t0{10s};
  p.restart_if_idle(t0);
  EXPECT_EQ(grant_all(p, t0), 35u);
  p.restart_if_idle(t0 + 1ms);  // still sending: nothing changes
  EXPECT_EQ(p.line_free(), t0 + p.line_time(35));
  p.restart_if_idle(t0 + 1s);  // idle since: the line starts afresh, no burst for the idle time
  EXPECT_EQ(p.line_free(), t0 + 1s);
  EXPECT_EQ(grant_all(p, t0 + 1s), 35u);
  p.refund(5);  // a short write: 5 of those bytes never left
  EXPECT_EQ(p.line_free(), t0 + 1s + p.line_time(30));
  // Across a whole second of line time (where the pacer carries seconds into its anchor).
  detail::LinePacer q(9600);
  q.restart_if_idle(t0);
  std::size_t total = 0;
  for (Clock::time_point t = t0; t <= t0 + 1s; t += 10ms) total += grant_all(q, t);
  EXPECT_EQ(total, 963u);  // min{B : line_time(B) >= 1.003 s}
  q.refund(5);
  EXPECT_EQ(q.line_free(), t0 + q.line_time(958));
}

// The PacedWriter over a kernel pty on a ManualClock: the bytes on the wire follow the clock
// exactly (35 at t0, 150 after 10 ms, ...) however long the io_context runs meanwhile.
TEST(PacedWriter, OnAManualClockBytesLeaveExactlyAsTheClockAdvances) {
  boost::asio::io_context io;
  ManualClock clock;
  Pty p = Pty::open();
  boost::asio::posix::stream_descriptor sd(io, p.master);
  detail::PacedWriter w(io, 4096, 115200, &clock);
  w.attach(&sd);
  detail::LinePacer model(115200);
  const Clock::time_point t0 = clock.now();
  auto expected = [&](Clock::time_point t) {  // min{B : line_time(B) >= t - t0 + kAhead}
    std::size_t b = 0;
    while (model.line_time(b) < t - t0 + detail::LinePacer::kAhead) ++b;
    return std::min<std::size_t>(b, 1000);
  };
  std::vector<std::byte> out(1000);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<std::byte>(i * 7 + 1);
  ASSERT_TRUE(w.write(out));
  std::vector<std::byte> in;
  auto read_slave = [&] {
    std::array<std::byte, 4096> buf{};
    for (;;) {
      pollfd pfd{p.slave, POLLIN, 0};
      if (::poll(&pfd, 1, 0) != 1) return;
      const ssize_t n = ::read(p.slave, buf.data(), buf.size());
      if (n <= 0) return;
      in.insert(in.end(), buf.begin(), buf.begin() + n);
    }
  };
  for (int step = 0; w.bytes_written < out.size(); ++step) {
    ASSERT_LT(step, 200);
    const std::size_t want = expected(clock.now());
    ASSERT_TRUE(run_until(io, [&] { return w.bytes_written >= want; })) << "step " << step;
    io.run_for(2ms);  // time passes on the wall, not on the clock: nothing more may leave
    EXPECT_EQ(w.bytes_written, want) << "step " << step;
    read_slave();
    clock.advance(step == 0 ? 10ms : 13ms);
  }
  for (int i = 0; i < 100 && in.size() < out.size(); ++i) {
    io.run_for(1ms);
    read_slave();
  }
  EXPECT_EQ(in, out);
  ::close(p.slave);
}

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
// makes up at most 10 ms of scheduling latency (LinePacer::kCatchUp), so on a loaded machine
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
  EXPECT_LT(detect, kDetectLimit) << "unplug detection took "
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
  EXPECT_LT(resume, kResumeLimit) << "resume took "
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
