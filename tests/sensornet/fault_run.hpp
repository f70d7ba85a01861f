// Shared by serial_test.cpp and bench_sensornet.cpp: one fault-injection trial over two kernel
// pty pairs with a LineSim between their masters; node A sends `events` reliable events to B.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>

#include "argonaut/sensornet.hpp"

namespace sensornet_test {

using namespace argonaut::sensornet;

struct TrialResult {
  std::size_t sent = 0, delivered = 0, failed_reported = 0, silent_lost = 0;
  std::size_t duplicates_delivered = 0, corrupt_accepted = 0, failed_but_delivered = 0;
  std::uint64_t duplicates_suppressed = 0, retries = 0, crc_errors = 0, framing_errors = 0;
  FaultCounters injected;
  double seconds = 0;
};

inline void fill_payload(std::uint32_t index, std::span<std::byte> p) {
  std::uint32_t x = index * 2654435761u + 12345u;
  std::memcpy(p.data(), &index, 4);
  for (std::size_t i = 4; i < p.size(); ++i) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    p[i] = static_cast<std::byte>(x & 0xFF);
  }
}

inline TrialResult run_fault_trial(std::uint32_t seed, std::size_t events, const FaultConfig& base,
                                   std::uint8_t max_retries = 12) {
  using namespace std::chrono_literals;
  boost::asio::io_context io;
  Pty p1 = Pty::open(), p2 = Pty::open();
  FaultConfig fc = base;
  fc.seed = seed;
  LineSim sim(io, {p1.master, p2.master}, fc);
  StreamLink la(io, "a", p1.slave), lb(io, "b", p2.slave);
  NodeConfig ca, cb;
  ca.address = Address::node(1);
  cb.address = Address::node(2);
  ca.heartbeat_period = cb.heartbeat_period = 0ms;
  ca.tick = cb.tick = 1ms;
  Node a(io, ca), b(io, cb);
  a.add_link(la);
  b.add_link(lb);
  std::vector<std::uint8_t> delivered(events, 0), failed(events, 0);
  std::vector<std::uint32_t> seq_to_index(65536, 0);
  TrialResult r;
  b.subscribe(1, [&](const Delivery&, std::span<const std::byte> pl) {
    std::array<std::byte, 32> expect{};
    std::uint32_t idx = 0;
    if (pl.size() != 32) {
      ++r.corrupt_accepted;
      return;
    }
    std::memcpy(&idx, pl.data(), 4);
    if (idx >= events) {
      ++r.corrupt_accepted;
      return;
    }
    fill_payload(idx, expect);
    if (!std::equal(expect.begin(), expect.end(), pl.begin())) {
      ++r.corrupt_accepted;
      return;
    }
    if (delivered[idx]++) ++r.duplicates_delivered;
  });
  a.on_delivery_failed([&](const DeliveryFailure& f) { failed[seq_to_index[f.seq]] = 1; });
  sim.start();
  la.start();
  lb.start();
  a.start();
  b.start();
  PublishOptions o;
  o.dst = Address::node(2);
  o.reliable = true;
  o.ack_timeout = 4ms;
  o.max_retries = max_retries;
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::seconds(60);
  std::array<std::byte, 32> payload{};
  while ((r.sent < events || a.pending() > 0) && std::chrono::steady_clock::now() < deadline) {
    while (r.sent < events && a.pending() < 48) {
      fill_payload(static_cast<std::uint32_t>(r.sent), payload);
      const std::uint16_t seq = static_cast<std::uint16_t>(a.counters().published);
      if (a.publish(1, payload, o)) break;
      seq_to_index[seq] = static_cast<std::uint32_t>(r.sent);
      ++r.sent;
    }
    io.run_for(1ms);
  }
  io.run_for(20ms);  // late deliveries
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (std::size_t i = 0; i < r.sent; ++i) {
    if (delivered[i]) ++r.delivered;
    if (failed[i]) ++r.failed_reported;
    if (failed[i] && delivered[i]) ++r.failed_but_delivered;
    if (!delivered[i] && !failed[i]) ++r.silent_lost;
  }
  r.duplicates_suppressed = b.counters().duplicates;
  r.retries = a.counters().retries;
  r.crc_errors = la.counters().crc_errors + lb.counters().crc_errors;
  r.framing_errors = la.counters().framing_errors + lb.counters().framing_errors;
  r.injected = sim.counters();
  sim.stop();
  la.stop();
  lb.stop();
  return r;
}

inline FaultConfig issue_faults() {
  FaultConfig f;
  f.drop = f.corrupt = f.truncate = f.duplicate = f.garbage = 0.01;
  f.bit_error_rate = 1e-3;
  return f;
}

}  // namespace sensornet_test
