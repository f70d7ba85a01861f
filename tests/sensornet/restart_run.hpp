// Restarts and many sources, on a ManualClock (no wall-clock waits): `sources` sender Nodes each
// publish to one receiver Node through a relay that also re-sends copies of recent frames (of any
// source, so many other sources are heard between two copies), and `restarts` times a sender is
// destroyed and made again at the same address (a new boot id, sequence numbers from 0).
// The relay also loses 5 % of the frames each way (data and acks), so senders retry and
// receivers see retransmissions. Physical assumption, stated: a copy never outlives its sender's
// restart (the relay forgets a source's frames when it restarts). Shared by sensornet_restart_test
// (short) and bench_sensornet.
#pragma once

#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "argonaut/sensornet.hpp"
#include "manual_time.hpp"

namespace sensornet_test {

struct RestartRunResult {
  std::uint64_t published = 0, reliable = 0, acked = 0, delivered = 0;
  std::uint64_t acked_undelivered = 0, duplicates_delivered = 0, copies_injected = 0;
  std::uint64_t restarts_detected = 0, duplicates_suppressed = 0, sources_full = 0;
  std::uint64_t retries = 0;
};

inline RestartRunResult restart_run(std::size_t frames, std::size_t sources, std::size_t restarts,
                                    std::uint32_t seed, std::size_t max_sources = 256) {
  namespace sn = argonaut::sensornet;
  using namespace std::chrono_literals;
  boost::asio::io_context io;
  sn::ManualClock clock;
  std::mt19937 rng(seed);
  sn::NodeConfig rc = manual_config(sn::Address::node(254), clock);
  rc.max_sources = max_sources;
  sn::Node receiver(io, rc);
  struct Src {
    std::unique_ptr<sn::LoopbackLink> end, mid, mid2, rx;
    std::unique_ptr<sn::Node> node;
    std::uint32_t boot = 0;
    std::map<std::uint64_t, bool> pending;  // message id -> reliable, not yet acked or failed
  };
  std::vector<Src> src(sources);
  struct Copy {
    std::size_t source;
    std::vector<std::byte> bytes;
  };
  std::vector<Copy> history;  // recent data frames from every source, for copies
  std::uint32_t next_boot = 1;
  std::mt19937 loss_rng(seed + 1);
  std::bernoulli_distribution lost(0.05);
  RestartRunResult r;
  std::map<std::uint64_t, int> delivered;  // message id -> times delivered
  std::map<std::uint64_t, bool> acked;     // message id -> acked (reliable, no failure)
  receiver.subscribe_all([&](const sn::Delivery&, std::span<const std::byte> p) {
    std::uint64_t id = 0;
    std::memcpy(&id, p.data(), sizeof id);
    ++delivered[id];
  });
  auto make_node = [&](std::size_t i) {
    Src& s = src[i];
    sn::NodeConfig c = manual_config(sn::Address::node(static_cast<std::uint8_t>(i + 1)), clock);
    c.boot_id = s.boot = next_boot++;
    s.node = std::make_unique<sn::Node>(io, c);
    s.node->add_link(*s.end);
    s.node->on_delivery_failed([&, i](const sn::DeliveryFailure& f) {
      // Failures name (dst, seq); the harness maps seq back through the node's own order.
      (void)f;
      (void)i;
    });
    s.node->start();
  };
  for (std::size_t i = 0; i < sources; ++i) {
    auto [a, b] = sn::LoopbackLink::make_pair(io, 1024);
    auto [c, d] = sn::LoopbackLink::make_pair(io, 1024);
    src[i].end = std::move(a);
    src[i].mid = std::move(b);
    src[i].mid2 = std::move(c);
    src[i].rx = std::move(d);
    sn::LoopbackLink* mid = src[i].mid.get();
    sn::LoopbackLink* mid2 = src[i].mid2.get();
    mid->on_frame([&, mid2, i](std::span<const std::byte> f) {
      if (lost(loss_rng)) return;
      (void)mid2->push(f);
      sn::FrameView v;
      if (!sn::decode_frame(f, v) && v.header.kind == sn::Kind::data) {
        history.push_back({i, {f.begin(), f.end()}});
        if (history.size() > 512) history.erase(history.begin());
      }
    });
    mid2->on_frame([&, mid](std::span<const std::byte> f) {
      if (!lost(loss_rng)) (void)mid->push(f);
    });
    receiver.add_link(*src[i].rx);
    make_node(i);
  }
  receiver.start();
  // Message ids: source in the top bits, a global counter below. Per node, seq order = publish
  // order, so the pending reliable message for (node, seq) is kept by the harness.
  std::vector<std::map<std::uint16_t, std::uint64_t>> by_seq(sources);
  for (std::size_t i = 0; i < sources; ++i) {
    src[i].node->on_delivery_failed([&, i](const sn::DeliveryFailure& f) {
      const auto it = by_seq[i].find(f.seq);
      if (it != by_seq[i].end()) {
        src[i].pending.erase(it->second);
        by_seq[i].erase(it);
      }
    });
  }
  std::uniform_int_distribution<std::size_t> pick(0, sources - 1);
  std::uniform_real_distribution<double> u(0, 1);
  const std::size_t restart_every = restarts ? frames / (restarts + 1) : frames + 1;
  std::vector<std::uint16_t> seq_of(sources, 0);
  auto retire = [&](std::size_t i) {  // frames still pending at a restart: neither acked nor lost
    src[i].pending.clear();
    by_seq[i].clear();
  };
  for (std::size_t k = 0; k < frames; ++k) {
    if (k > 0 && k % restart_every == 0 && r.restarts_detected < restarts) {
      const std::size_t i = pick(rng);
      retire(i);
      src[i].node.reset();
      std::erase_if(history, [i](const Copy& c) { return c.source == i; });
      make_node(i);
      seq_of[i] = 0;
      src[i].node->on_delivery_failed([&, i](const sn::DeliveryFailure& f) {
        const auto it = by_seq[i].find(f.seq);
        if (it != by_seq[i].end()) {
          src[i].pending.erase(it->second);
          by_seq[i].erase(it);
        }
      });
      ++r.restarts_detected;  // restarts made; the receiver's own count is checked below
    }
    const std::size_t i = pick(rng);
    const std::uint64_t id = (std::uint64_t{i} << 40) | k;
    std::array<std::byte, 32> payload{};
    std::memcpy(payload.data(), &id, sizeof id);
    sn::PublishOptions o;
    o.reliable = u(rng) < 0.7;
    if (o.reliable) o.dst = receiver.address();
    const std::uint16_t seq = seq_of[i];
    if (!src[i].node->publish(9, payload, o)) {
      ++r.published;
      ++seq_of[i];
      if (o.reliable) {
        ++r.reliable;
        src[i].pending[id] = true;
        by_seq[i][seq] = id;
      }
    }
    if (!history.empty() && u(rng) < 0.2) {  // a copy of a recent frame of any source
      const Copy& c =
          history[std::uniform_int_distribution<std::size_t>(0, history.size() - 1)(rng)];
      (void)src[c.source].mid2->push(c.bytes);
      ++r.copies_injected;
    }
    settle(io);
    // An ack removes the message from the node's pending table: read it from the node.
    for (std::size_t j = 0; j < sources; ++j) {
      if (src[j].pending.empty()) continue;
      if (src[j].node->pending() == 0) {  // everything acked
        for (auto& [mid_id, rel] : src[j].pending) acked[mid_id] = true;
        src[j].pending.clear();
        by_seq[j].clear();
      }
    }
    clock.advance(1ms);
    if (k % 8 == 0)
      for (auto& s : src) s.node->poll(clock.now());
  }
  for (int n = 0; n < 50; ++n) {  // let retries finish
    clock.advance(20ms);
    for (auto& s : src) s.node->poll(clock.now());
    settle(io);
  }
  for (std::size_t j = 0; j < sources; ++j)
    if (src[j].node->pending() == 0)
      for (auto& [mid_id, rel] : src[j].pending) acked[mid_id] = true;
  r.acked = acked.size();
  for (const auto& [id, yes] : acked)
    if (!delivered.count(id)) ++r.acked_undelivered;
  for (const auto& [id, n] : delivered) {
    r.delivered += 1;
    if (n > 1) r.duplicates_delivered += static_cast<std::uint64_t>(n - 1);
  }
  r.restarts_detected = receiver.counters().restarts;
  for (auto& s : src) r.retries += s.node->counters().retries;
  r.duplicates_suppressed = receiver.counters().duplicates;
  r.sources_full = receiver.counters().sources_full;
  return r;
}

}  // namespace sensornet_test
