// bench-main: sensornet
// Figures for issue 5 (docs/SENSORNET.md). Usage:
//   bench_sensornet [--quick]      (--quick: CI-sized fault runs, 2 seeds x 500 events)
//   bench_sensornet --modbus       (issue 11: paced Modbus RTU against the line's formula)
//   bench_sensornet --modbus-vs-libmodbus [rounds]   (issue 13: unpaced Modbus RTU over a socat
//                                   pty pair, our master and slave against libmodbus's,
//                                   interleaved)
//   bench_sensornet --restarts     (issue 11: 1e5 frames, 100 sources, 20 restarts; and the
//                                   frame v2 payload share on a paced line)
#include <modbus.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "../sensornet/fault_run.hpp"
#include "../sensornet/restart_run.hpp"
#include "../sensornet/socat.hpp"
#include "../sensornet/unplug_rig.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;

namespace {
double us(Clock::duration d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

void throughput_unpaced() {
  boost::asio::io_context io;
  Pty p = Pty::open();
  SerialConfig sc;
  sc.tx_queue_bytes = 256 * 1024;
  StreamLink la(io, "m", p.master, sc), lb(io, "s", p.slave, sc);
  NodeConfig ca, cb;
  ca.address = Address::node(1);
  cb.address = Address::node(2);
  ca.heartbeat_period = cb.heartbeat_period = 0ms;
  Node a(io, ca), b(io, cb);
  a.add_link(la);
  b.add_link(lb);
  std::uint64_t got = 0;
  b.subscribe(1, [&](const Delivery&, std::span<const std::byte>) { ++got; });
  la.start();
  lb.start();
  a.start();
  b.start();
  std::array<std::byte, 32> payload{};
  const auto t0 = Clock::now();
  std::uint64_t sent = 0;
  while (Clock::now() - t0 < 2s) {
    for (int i = 0; i < 256; ++i) {
      if (a.publish(1, payload)) break;
      ++sent;
    }
    io.poll();
  }
  io.run_for(50ms);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count() - 0.05;
  std::printf(
      "unpaced openpty, 32-byte payloads: %.0f frames/s delivered (%llu sent, %llu received, crc "
      "%llu) [target >= 200000]\n",
      static_cast<double>(got) / s, static_cast<unsigned long long>(sent),
      static_cast<unsigned long long>(got),
      static_cast<unsigned long long>(lb.counters().crc_errors));
}

void paced_efficiency(std::size_t payload_bytes, std::uint16_t subject = 0) {
  boost::asio::io_context io;
  Pty p = Pty::open();
  SerialConfig sc;
  sc.pace_baud = 115200;
  StreamLink la(io, "m", p.master, sc), lb(io, "s", p.slave);
  std::uint64_t frames = 0;
  lb.on_frame([&](std::span<const std::byte>) { ++frames; });
  la.start();
  lb.start();
  FrameHeader h;  // a broadcast event of a fresh event from a depth-1 node
  h.src = Address::node(2);
  h.subject = subject;
  std::vector<std::byte> payload(payload_bytes, std::byte{0x5A});
  std::array<std::byte, kMaxFrameBytes> f{};
  const std::size_t n = encode_frame(h, payload, f);
  io.run_for(5ms);
  const std::uint64_t b0 = lb.counters().bytes_rx;
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < 2s) {
    while (la.tx_queued_bytes() < 1024 && la.push({f.data(), n}) == PushResult::accepted) {
    }
    io.run_for(1ms);
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double line = 11520.0;  // 115200 baud, 8N1
  const double wire = static_cast<double>(lb.counters().bytes_rx - b0) / s;
  const double good = static_cast<double>(frames) * static_cast<double>(payload_bytes) / s;
  std::printf(
      "paced 115200 baud, %3zu-byte payloads, subject 0x%04x: line use %.1f %% of line rate, "
      "payload goodput %.1f %% (%.0f B/s), payload share of the wire bytes %.1f %% "
      "[target >= 95 %% line use]\n",
      payload_bytes, subject, 100 * wire / line, 100 * good / line, good, 100 * good / wire);
}

template <class Setup>
void latency(const char* what, Setup setup) {
  boost::asio::io_context io;
  auto links = setup(io);
  NodeConfig ca, cb;
  ca.address = Address::node(1);
  cb.address = Address::node(2);
  ca.heartbeat_period = cb.heartbeat_period = 0ms;
  Node a(io, ca), b(io, cb);
  a.add_link(*links.first);
  b.add_link(*links.second);
  std::vector<double> lat;
  lat.reserve(20000);
  Clock::time_point sent_at{};
  bool got = false;
  b.subscribe(1, [&](const Delivery&, std::span<const std::byte>) {
    lat.push_back(us(Clock::now() - sent_at));
    got = true;
  });
  a.start();
  b.start();
  std::array<std::byte, 32> payload{};
  for (int i = 0; i < 20000; ++i) {
    got = false;
    sent_at = Clock::now();
    if (a.publish(1, payload)) continue;
    const auto end = Clock::now() + 100ms;
    while (!got && Clock::now() < end) io.run_one_for(1ms);
  }
  std::sort(lat.begin(), lat.end());
  const auto pct = [&](double q) {
    return lat[static_cast<std::size_t>(q * static_cast<double>(lat.size() - 1))];
  };
  std::printf(
      "latency %s: p50 %.1f us, p99 %.1f us, max %.1f us over %zu events [target p50 <= 100 us, "
      "p99 <= 1000 us]\n",
      what, pct(0.5), pct(0.99), lat.back(), lat.size());
}

struct PtyLinks {
  Pty p = Pty::open();
  std::unique_ptr<StreamLink> a, b;
};

void faults(int seeds, std::size_t events) {
  std::size_t sent = 0, delivered = 0, failed = 0, silent = 0, dup = 0, corrupt = 0, both = 0;
  std::uint64_t injected_drop = 0, injected_corrupt = 0, injected_trunc = 0, injected_dup = 0,
                injected_garbage = 0, bit_errors = 0, suppressed = 0, retries = 0, crc = 0;
  double secs = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto r = sensornet_test::run_fault_trial(static_cast<std::uint32_t>(seed), events,
                                                   sensornet_test::issue_faults());
    sent += r.sent;
    delivered += r.delivered;
    failed += r.failed_reported;
    silent += r.silent_lost;
    dup += r.duplicates_delivered;
    corrupt += r.corrupt_accepted;
    both += r.failed_but_delivered;
    injected_drop += r.injected.dropped;
    injected_corrupt += r.injected.corrupted;
    injected_trunc += r.injected.truncated;
    injected_dup += r.injected.duplicated;
    injected_garbage += r.injected.garbage;
    bit_errors += r.injected.bit_errors;
    suppressed += r.duplicates_suppressed;
    retries += r.retries;
    crc += r.crc_errors;
    secs += r.seconds;
  }
  std::printf(
      "fault injection, %d seeds x %zu events (1 %% drop/corrupt/truncate/duplicate/garbage, BER "
      "1e-3, 12 retries):\n"
      "  sent %zu, delivered %zu, reported failed %zu (of which delivered but unacked %zu), SILENT "
      "LOSS %zu,\n"
      "  corrupt accepted %zu, duplicates delivered %zu, duplicates suppressed %llu, retries %llu, "
      "crc errors %llu,\n"
      "  injected: drops %llu corrupt %llu truncated %llu duplicated %llu garbage %llu bit errors "
      "%llu; %.1f s\n",
      seeds, events, sent, delivered, failed, both, silent, corrupt, dup,
      static_cast<unsigned long long>(suppressed), static_cast<unsigned long long>(retries),
      static_cast<unsigned long long>(crc), static_cast<unsigned long long>(injected_drop),
      static_cast<unsigned long long>(injected_corrupt),
      static_cast<unsigned long long>(injected_trunc),
      static_cast<unsigned long long>(injected_dup),
      static_cast<unsigned long long>(injected_garbage),
      static_cast<unsigned long long>(bit_errors), secs);
}

// A port unplugged and plugged back: socat (the pty pair) killed and restarted while one frame
// per millisecond is pushed. Detection = kill -> on_state(down); resume = socat back (its ptys
// exist) -> first frame delivered on the other side.
void unplug(int rounds) {
  using sensornet_test::Socat;
  if (!sensornet_test::have_socat()) {
    std::printf("unplug/resume: socat not installed, not measured\n");
    return;
  }
  std::vector<double> detect, resume;
  for (int r = 0; r < rounds; ++r) {
    sensornet_test::UnplugRig rig("/tmp/sensornet_bench_" + std::to_string(::getpid()));
    if (!rig.start()) continue;
    rig.pump(50ms);
    const auto killed = Clock::now();
    rig.socat.kill();
    while (rig.down_at == Clock::time_point{} && Clock::now() - killed < 1s) rig.io.run_for(1ms);
    if (rig.down_at == Clock::time_point{}) continue;
    detect.push_back(us(rig.down_at - killed) / 1000.0);
    rig.pump(30ms);
    if (!rig.socat.start()) continue;
    const auto back = Clock::now();
    const std::uint64_t before = rig.got;
    while (rig.got == before && Clock::now() - back < 2s) rig.pump(1ms);
    if (rig.got > before) resume.push_back(us(rig.delivered_at - back) / 1000.0);
  }
  auto show = [](const char* what, std::vector<double> v, double target) {
    if (v.empty()) return std::printf("  %s: not measured\n", what), void();
    std::sort(v.begin(), v.end());
    std::printf("  %s: %zu rounds, median %.2f ms, max %.2f ms (target < %.0f ms)\n", what,
                v.size(), v[v.size() / 2], v.back(), target);
  };
  std::printf("unplug/resume (socat pty pair killed and restarted, 1 frame/ms):\n");
  show("unplug reported after", detect, 10);
  show("traffic resumed after the port returned", resume, 100);
}
}  // namespace

// Our master polling our slave over a kernel pty, both paced at `baud`: transactions per second
// against the line's own figure, 1 / ((q + p) x 11 / baud + 2 x t3.5 + turnaround).
void modbus_paced(std::uint32_t baud, std::uint16_t registers, std::chrono::microseconds turn) {
  boost::asio::io_context io;
  Pty p = Pty::open();
  RegisterBank bank(registers, 0);
  ModbusConfig cs, cm;
  cs.fd = p.slave;
  cm.fd = p.master;
  cs.baud = cm.baud = 0;
  cs.pace_baud = cm.pace_baud = baud;
  cs.turnaround = cm.turnaround = turn;
  cs.unit = 1;
  cm.response_timeout = 200ms;
  ModbusRtuSlave slave(io, cs, bank);
  ModbusRtuMaster master(io, cm);
  slave.start();
  master.start();
  std::uint64_t done = 0, errors = 0;
  std::vector<double> latency_ms;
  Clock::time_point sent;
  std::function<void()> next = [&] {
    sent = Clock::now();
    (void)master.read_holding(
        1, 0, registers, [&](std::error_code ec, std::span<const std::uint16_t>) {
          if (ec) ++errors;
          ++done;
          latency_ms.push_back(
              std::chrono::duration<double, std::milli>(Clock::now() - sent).count());
          next();
        });
  };
  io.run_for(5ms);
  next();
  const auto t0 = Clock::now();
  const std::uint64_t d0 = done;
  io.run_for(3s);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double rate = static_cast<double>(done - d0) / s;
  const detail::ModbusLineTime line(baud, turn);
  const double formula =
      1.0 / std::chrono::duration<double>(line.transaction(8, 5u + 2u * registers)).count();
  std::sort(latency_ms.begin(), latency_ms.end());
  std::printf(
      "modbus paced %u baud, FC03 x %u registers, turnaround %lld us: %.1f transactions/s, line "
      "formula %.1f/s (%.1f %%), median latency %.2f ms, errors %llu [target within 5 %%]\n",
      baud, registers, static_cast<long long>(turn.count()), rate, formula, 100 * rate / formula,
      latency_ms.empty() ? 0.0 : latency_ms[latency_ms.size() / 2],
      static_cast<unsigned long long>(errors));
}

// Unpaced Modbus RTU over one socat pty pair (the independent measurement's setup): FC03 x 10
// registers, master on one end and slave on the other, each in its own thread. The four
// pairings (our / libmodbus's master x our / libmodbus's slave) run in turn, `window` each, in
// every round, so that machine load falls on all of them alike; the medians over rounds are
// printed with their ranges. Each pairing gets a fresh socat (no bytes left from the previous).
struct MbRun {
  double rate = 0;
  double master_cpu_us = 0;  // the master thread's CPU time (user + system) per transaction
  std::uint64_t errors = 0;
};
double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}
MbRun modbus_pairing(bool our_master, bool our_slave, std::chrono::milliseconds window) {
  sensornet_test::Socat socat("/tmp/bench_modbus_" + std::to_string(::getpid()));
  if (!socat.start()) return {};
  constexpr std::uint8_t kUnit = 1;
  constexpr std::uint16_t kRegs = 10;
  std::atomic<bool> stop{false}, slave_ready{false};
  std::thread slave_thread([&] {
    if (our_slave) {
      boost::asio::io_context io;
      RegisterBank bank(kRegs, 0);
      ModbusConfig cs;
      cs.path = socat.b();
      cs.baud = 115200;
      cs.unit = kUnit;
      ModbusRtuSlave slave(io, cs, bank);
      slave.start();
      slave_ready = true;
      while (!stop) io.run_for(20ms);
      slave.stop();
    } else {
      modbus_t* ctx = modbus_new_rtu(socat.b().c_str(), 115200, 'N', 8, 1);
      modbus_mapping_t* map = modbus_mapping_new(0, 0, kRegs, 0);
      modbus_set_slave(ctx, kUnit);
      modbus_connect(ctx);
      modbus_set_indication_timeout(ctx, 0, 20000);
      slave_ready = true;
      std::uint8_t q[MODBUS_RTU_MAX_ADU_LENGTH];
      while (!stop) {
        const int rc = modbus_receive(ctx, q);
        if (rc > 0) modbus_reply(ctx, q, rc, map);
      }
      modbus_mapping_free(map);
      modbus_close(ctx);
      modbus_free(ctx);
    }
  });
  while (!slave_ready) std::this_thread::sleep_for(1ms);
  std::this_thread::sleep_for(5ms);
  MbRun out;
  std::uint64_t done = 0;
  double s = 0, cpu = 0;
  if (our_master) {
    boost::asio::io_context io;
    ModbusConfig cm;
    cm.path = socat.a();
    cm.baud = 115200;
    cm.response_timeout = 200ms;
    ModbusRtuMaster master(io, cm);
    master.start();
    bool counting = false;
    std::function<void()> next = [&] {
      (void)master.read_holding(kUnit, 0, kRegs,
                                [&](std::error_code ec, std::span<const std::uint16_t>) {
                                  if (counting) ec ? ++out.errors : ++done;
                                  next();
                                });
    };
    next();
    io.run_for(20ms);  // warm-up
    counting = true;
    const auto t0 = Clock::now();
    const double c0 = thread_cpu_us();
    io.run_for(window);
    cpu = thread_cpu_us() - c0;
    s = std::chrono::duration<double>(Clock::now() - t0).count();
    counting = false;
    master.stop();
  } else {
    modbus_t* ctx = modbus_new_rtu(socat.a().c_str(), 115200, 'N', 8, 1);
    modbus_set_slave(ctx, kUnit);
    modbus_connect(ctx);
    modbus_set_response_timeout(ctx, 0, 200000);
    std::uint16_t r[kRegs];
    const auto w0 = Clock::now();
    while (Clock::now() - w0 < 20ms) (void)modbus_read_registers(ctx, 0, kRegs, r);
    const auto t0 = Clock::now();
    const double c0 = thread_cpu_us();
    while (Clock::now() - t0 < window)
      modbus_read_registers(ctx, 0, kRegs, r) == kRegs ? ++done : ++out.errors;
    cpu = thread_cpu_us() - c0;
    s = std::chrono::duration<double>(Clock::now() - t0).count();
    modbus_close(ctx);
    modbus_free(ctx);
  }
  stop = true;
  slave_thread.join();
  out.rate = static_cast<double>(done) / s;
  out.master_cpu_us = done ? cpu / static_cast<double>(done) : 0;
  return out;
}

void modbus_vs_libmodbus(int rounds) {
  const char* names[4] = {"our master      / our slave      ", "libmodbus master / our slave      ",
                          "our master      / libmodbus slave",
                          "libmodbus master / libmodbus slave"};
  std::vector<double> rates[4], cpu[4];
  std::uint64_t errors[4] = {};
  for (int r = 0; r < rounds; ++r)
    for (int k = 0; k < 4; ++k) {
      const MbRun m = modbus_pairing(k % 2 == 0, k < 2, 500ms);
      rates[k].push_back(m.rate);
      cpu[k].push_back(m.master_cpu_us);
      errors[k] += m.errors;
    }
  std::printf(
      "modbus RTU unpaced over a socat pty pair, FC03 x 10 registers, %d interleaved rounds "
      "of 0.5 s per pairing (transactions/s, median [min, max]; the master thread's CPU "
      "per transaction, median):\n",
      rounds);
  for (int k = 0; k < 4; ++k) {
    std::vector<double>& v = rates[k];
    std::sort(v.begin(), v.end());
    std::sort(cpu[k].begin(), cpu[k].end());
    std::printf("  %s  %7.0f [%6.0f, %6.0f]  master CPU %5.1f us  errors %llu\n", names[k],
                v[v.size() / 2], v.front(), v.back(), cpu[k][cpu[k].size() / 2],
                static_cast<unsigned long long>(errors[k]));
  }
}

void restarts() {
  const auto t0 = Clock::now();
  const auto r = sensornet_test::restart_run(100'000, 100, 20, 11);
  std::printf(
      "restarts and many sources: %llu frames published (%llu reliable, %llu acked), 100 sources, "
      "%llu retries (5 %% loss each way), %llu restarts detected, %llu copies of recent frames "
      "injected, %llu suppressed; "
      "acked-undelivered %llu, duplicates delivered %llu, refused (table full) %llu; %.1f s "
      "[target: 0 acked-undelivered, 0 duplicates]\n",
      static_cast<unsigned long long>(r.published), static_cast<unsigned long long>(r.reliable),
      static_cast<unsigned long long>(r.acked), static_cast<unsigned long long>(r.retries),
      static_cast<unsigned long long>(r.restarts_detected),
      static_cast<unsigned long long>(r.copies_injected),
      static_cast<unsigned long long>(r.duplicates_suppressed),
      static_cast<unsigned long long>(r.acked_undelivered),
      static_cast<unsigned long long>(r.duplicates_delivered),
      static_cast<unsigned long long>(r.sources_full),
      std::chrono::duration<double>(Clock::now() - t0).count());
}

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::string(argv[1]) == "--quick";
  if (argc > 1 && std::string(argv[1]) == "--modbus") {
    modbus_paced(115200, 10, 0us);
    modbus_paced(115200, 10, 500us);
    modbus_paced(115200, 125, 0us);
    modbus_paced(19200, 10, 0us);
    modbus_paced(9600, 10, 0us);
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--modbus-vs-libmodbus") {
    modbus_vs_libmodbus(argc > 2 ? std::max(1, std::atoi(argv[2])) : 7);
    return 0;
  }
  if (argc > 1 && std::string(argv[1]) == "--restarts") {
    paced_efficiency(32);
    paced_efficiency(32, 0x0201);
    restarts();
    return 0;
  }
  throughput_unpaced();
  paced_efficiency(32);
  paced_efficiency(240);
  paced_efficiency(kMaxPayloadBytes);
  latency("in process (loopback link)",
          [](boost::asio::io_context& io) { return LoopbackLink::make_pair(io); });
  PtyLinks pl;
  latency("unpaced openpty", [&](boost::asio::io_context& io) {
    pl.a = std::make_unique<StreamLink>(io, "m", pl.p.master);
    pl.b = std::make_unique<StreamLink>(io, "s", pl.p.slave);
    pl.a->start();
    pl.b->start();
    return std::pair<Link*, Link*>{pl.a.get(), pl.b.get()};
  });
  if (quick)
    faults(2, 500);
  else
    faults(20, 5000);
  unplug(quick ? 3 : 10);
  return 0;
}
