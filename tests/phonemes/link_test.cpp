// The link layer's state machine (link.hpp) between two or three Links over an ideal in-memory
// channel with an injected clock: acknowledgements, retries and their back-off, duplicates,
// failure, carrier sense, self-hearing, broadcast, bad configurations and malformed headers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <argonaut/phonemes.hpp>

using namespace argonaut::phonemes;

namespace {

const Profile& profile() {
  static const Profile p = profile_by_name("default");
  return p;
}

/// What a receiver hands out for `m` heard intact.
Frame frame_of(const Message& m) {
  Frame f;
  f.ok = f.header_ok = true;
  f.version = kFrameVersion;
  f.from = m.from;
  f.to = m.to;
  f.length = m.text.size();
  std::copy(m.text.begin(), m.text.end(), f.payload.begin());
  f.profile = &profile();
  return f;
}

Frame frame_text(std::uint8_t from, std::uint8_t to, const std::string& text) {
  return frame_of(Message{from, to, text, {}});
}

LinkConfig config_for(std::uint8_t address, std::uint64_t seed = 1) {
  LinkConfig c;
  c.address = address;
  c.seed = seed;
  return c;
}

/// An ideal shared channel: every frame reaches every link (its sender too) at its end, unless
/// it overlapped another (a collision: lost for everyone) or `drop` says so. Carrier sense sees
/// a frame from `sense_latency_s` after its start to its end (a receiver needs the preamble).
struct Net {
  struct Air {
    std::size_t sender = 0;
    Message message;
    double start_s = 0, end_s = 0;
    bool done = false;
    bool collided = false;
  };
  std::vector<Link> links;
  std::vector<std::vector<LinkEvent>> events;
  std::vector<Air> air;
  double now_s = 0;
  double sense_latency_s = 0.12;
  double step_s = 0.01;
  /// Return true to lose `a` for receiver `r`.
  std::function<bool(const Air& a, std::size_t r)> drop = [](const Air&, std::size_t) {
    return false;
  };

  explicit Net(std::vector<LinkConfig> configs) {
    for (const auto& c : configs) links.emplace_back(profile(), c);
    events.resize(links.size());
  }

  void step() {
    now_s += step_s;
    for (auto& a : air) {
      if (a.done || a.end_s > now_s) continue;
      a.done = true;
      for (std::size_t r = 0; r < links.size(); ++r) {
        if (a.collided || drop(a, r)) continue;
        links[r].on_frame(frame_of(a.message), a.end_s);
      }
    }
    for (std::size_t r = 0; r < links.size(); ++r) {
      bool busy = false;
      for (const auto& a : air) {
        busy = busy || (now_s >= a.start_s + sense_latency_s && now_s < a.end_s);
      }
      links[r].set_channel_busy(busy, now_s);
    }
    for (std::size_t r = 0; r < links.size(); ++r) {
      if (auto m = links[r].poll(now_s)) {
        EXPECT_EQ(m->from, links[r].config().address);
        const double end_s = now_s + airtime_s(profile(), m->text.size());
        for (auto& a : air) {
          if (!a.done && a.end_s > now_s) a.collided = true;
        }
        const bool collided = std::any_of(air.begin(), air.end(),
                                          [&](const Air& a) { return !a.done && a.end_s > now_s; });
        air.push_back({r, *m, now_s, end_s, false, collided});
        links[r].transmitted(now_s, end_s);
      }
      while (auto e = links[r].next_event()) events[r].push_back(*e);
    }
  }
  void run_for(double seconds) {
    const double until = now_s + seconds;
    while (now_s < until) step();
  }
  bool idle() const {
    return std::all_of(links.begin(), links.end(), [](const Link& l) {
      return l.pending() == 0 && l.state() == LinkState::idle;
    });
  }
  void run_until_idle(double limit_s = 120) {
    const double until = now_s + limit_s;
    do {
      step();
    } while (!idle() && now_s < until);
    run_for(3);  // let the last acks and echoes settle
  }
  std::vector<LinkEvent> of_kind(std::size_t r, LinkEventKind kind) const {
    std::vector<LinkEvent> out;
    for (const auto& e : events[r]) {
      if (e.kind == kind) out.push_back(e);
    }
    return out;
  }
  /// Start times of the data frames `sender` said.
  std::vector<double> data_starts(std::size_t sender) const {
    std::vector<double> out;
    for (const auto& a : air) {
      const auto h = parse_link_header(a.message.text);
      if (a.sender == sender && h && h->kind == LinkKind::data) out.push_back(a.start_s);
    }
    return out;
  }
};

bool is_data(const Net::Air& a) {
  const auto h = parse_link_header(a.message.text);
  return h && h->kind == LinkKind::data;
}

}  // namespace

TEST(LinkWire, HeaderIsVersionKindAndBigEndianId) {
  const std::string data = link_frame_text(LinkKind::data, 0x1234, "hi");
  ASSERT_EQ(data.size(), 5U);
  EXPECT_EQ(static_cast<unsigned char>(data[0]), 0x10);
  EXPECT_EQ(static_cast<unsigned char>(data[1]), 0x12);
  EXPECT_EQ(static_cast<unsigned char>(data[2]), 0x34);
  EXPECT_EQ(data.substr(3), "hi");
  const std::string ack = link_frame_text(LinkKind::ack, 0xbeef, {});
  EXPECT_EQ(ack, std::string("\x11\xbe\xef", 3));
  const auto h = parse_link_header(data);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->kind, LinkKind::data);
  EXPECT_EQ(h->message_id, 0x1234);
  EXPECT_EQ(h->text, "hi");
  const auto a = parse_link_header(ack);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->kind, LinkKind::ack);
  EXPECT_EQ(a->message_id, 0xbeef);
  // Not link headers: too short, another version, an unknown kind, an ack with text.
  EXPECT_FALSE(parse_link_header(std::string("\x10\x00", 2)));
  EXPECT_FALSE(parse_link_header(std::string("\x20\x00\x01", 3)));
  EXPECT_FALSE(parse_link_header(std::string("\x00\x00\x01", 3)));
  EXPECT_FALSE(parse_link_header(std::string("\x12\x00\x01", 3)));
  EXPECT_FALSE(parse_link_header(std::string("\x11\x00\x01x", 4)));
  EXPECT_FALSE(parse_link_header("hello"));
}

TEST(Link, AckedMessageIsDeliveredOnceAndReported) {
  Net net({config_for(1), config_for(2)});
  const std::uint16_t id = net.links[0].send(2, "come here", net.now_s);
  net.run_until_idle();
  const auto delivered = net.of_kind(0, LinkEventKind::delivered);
  ASSERT_EQ(delivered.size(), 1U);
  EXPECT_EQ(delivered[0].peer, 2);
  EXPECT_EQ(delivered[0].message_id, id);
  EXPECT_EQ(delivered[0].text, "come here");
  EXPECT_EQ(delivered[0].attempts, 1);
  const auto received = net.of_kind(1, LinkEventKind::received);
  ASSERT_EQ(received.size(), 1U);
  EXPECT_EQ(received[0].peer, 1);
  EXPECT_EQ(received[0].message_id, id);
  EXPECT_EQ(received[0].text, "come here");
  const auto& a = net.links[0].counters();
  const auto& b = net.links[1].counters();
  EXPECT_EQ(a.messages_queued, 1U);
  EXPECT_EQ(a.transmissions, 1U);
  EXPECT_EQ(a.retries, 0U);
  EXPECT_EQ(a.acks_received, 1U);
  EXPECT_EQ(a.delivered, 1U);
  EXPECT_EQ(a.failed, 0U);
  EXPECT_EQ(a.self_heard, 1U);  // its own data frame, heard back, not delivered
  EXPECT_EQ(b.acks_sent, 1U);
  EXPECT_EQ(b.received, 1U);
  EXPECT_EQ(b.self_heard, 1U);  // its own ack
  EXPECT_EQ(a.refused + b.refused, 0U);
  EXPECT_TRUE(net.events[0].size() == 1 && net.events[1].size() == 1);
  // The ack is addressed to the sender.
  ASSERT_EQ(net.air.size(), 2U);
  EXPECT_EQ(net.air[1].message.from, 2);
  EXPECT_EQ(net.air[1].message.to, 1);
  EXPECT_EQ(net.air[1].message.text, link_frame_text(LinkKind::ack, id, {}));
}

TEST(Link, LostAckMeansRetryAndTheDuplicateIsAckedAgainNotDeliveredAgain) {
  Net net({config_for(1), config_for(2)});
  int acks_lost = 0;
  net.drop = [&](const Net::Air& a, std::size_t r) {
    if (r == 0 && a.sender == 1 && acks_lost < 2) return ++acks_lost, true;  // first two acks
    return false;
  };
  net.links[0].send(2, "once", net.now_s);
  net.run_until_idle();
  const auto delivered = net.of_kind(0, LinkEventKind::delivered);
  ASSERT_EQ(delivered.size(), 1U);
  EXPECT_EQ(delivered[0].attempts, 3);
  EXPECT_EQ(net.of_kind(1, LinkEventKind::received).size(), 1U);
  EXPECT_EQ(net.links[1].counters().duplicates, 2U);
  EXPECT_EQ(net.links[1].counters().acks_sent, 3U);
  EXPECT_EQ(net.links[0].counters().transmissions, 3U);
  EXPECT_EQ(net.links[0].counters().retries, 2U);
}

TEST(Link, LostDataIsRetriedAndDelivered) {
  Net net({config_for(1), config_for(2)});
  int lost = 0;
  net.drop = [&](const Net::Air& a, std::size_t r) {
    if (r == 1 && is_data(a) && lost < 3) return ++lost, true;
    return false;
  };
  net.links[0].send(2, "fourth time lucky", net.now_s);
  net.run_until_idle();
  const auto delivered = net.of_kind(0, LinkEventKind::delivered);
  ASSERT_EQ(delivered.size(), 1U);
  EXPECT_EQ(delivered[0].attempts, 4);
  EXPECT_EQ(net.links[1].counters().duplicates, 0U);
  EXPECT_EQ(net.of_kind(1, LinkEventKind::received).size(), 1U);
}

TEST(Link, FailsAfterMaxAttemptsWithBackoffWithinItsWindows) {
  // Nobody answers: max_attempts transmissions, each retry after the ack timeout plus a back-off
  // below its window (0.3, 0.6, 1.2 s), then one failed event.
  LinkConfig c = config_for(1);
  Net net({c});
  net.links[0].send(7, "anyone?", net.now_s);
  net.run_until_idle();
  const auto failed = net.of_kind(0, LinkEventKind::failed);
  ASSERT_EQ(failed.size(), 1U);
  EXPECT_EQ(failed[0].peer, 7);
  EXPECT_EQ(failed[0].attempts, c.max_attempts);
  EXPECT_EQ(failed[0].text, "anyone?");
  EXPECT_EQ(net.links[0].counters().failed, 1U);
  EXPECT_EQ(net.links[0].counters().transmissions, static_cast<std::uint64_t>(c.max_attempts));
  const auto starts = net.data_starts(0);
  ASSERT_EQ(starts.size(), static_cast<std::size_t>(c.max_attempts));
  const double air = airtime_s(profile(), kLinkHeaderBytes + 7);
  for (std::size_t k = 1; k < starts.size(); ++k) {
    const double wait_s = starts[k] - (starts[k - 1] + air) - c.ack_timeout_s;
    const double window_s =
        std::min(c.backoff_min_s * std::pow(2.0, static_cast<double>(k) - 1.0), c.backoff_max_s);
    EXPECT_GE(wait_s, -1e-9) << k;
    EXPECT_LT(wait_s, window_s + net.step_s + 1e-9) << k;  // polled every step_s
  }
  // The failure is reported at the last attempt's ack timeout.
  EXPECT_NEAR(failed[0].time_s, starts.back() + air + c.ack_timeout_s, net.step_s + 1e-9);
}

TEST(Link, BackoffWindowsDoubleAndAreCappedOverManySeeds) {
  // Over 300 seeds, the k-th retry's back-off lies in [0, min(0.3 * 2^(k-1), 0.9)) and fills
  // its window: the largest seen is above 90 % of it, so the window really doubles (then caps).
  const double step_s = 0.005;
  std::vector<double> largest(5, 0.0);
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    LinkConfig c = config_for(1, seed);
    c.max_attempts = 6;
    c.backoff_min_s = 0.3;
    c.backoff_max_s = 0.9;
    c.ack_timeout_s = 0.5;
    Link link(profile(), c);
    link.send(9, "x", 0);
    double t = 0, last_end = 0;
    int attempt = 0;
    while (link.pending() > 0 && t < 60) {
      if (auto m = link.poll(t)) {
        if (attempt > 0) {
          const double backoff_s = t - last_end - c.ack_timeout_s;
          const double window_s = std::min(c.backoff_min_s * std::pow(2.0, attempt - 1.0), 0.9);
          ASSERT_GE(backoff_s, -1e-9);
          ASSERT_LT(backoff_s, window_s + step_s + 1e-9) << "seed " << seed << " retry " << attempt;
          largest[static_cast<std::size_t>(attempt - 1)] =
              std::max(largest[static_cast<std::size_t>(attempt - 1)], backoff_s);
        }
        last_end = t + 0.5;
        link.transmitted(t, last_end);
        ++attempt;
      }
      t += step_s;
    }
    ASSERT_EQ(attempt, 6);
  }
  const double windows[] = {0.3, 0.6, 0.9, 0.9, 0.9};
  for (std::size_t k = 0; k < 5; ++k) EXPECT_GT(largest[k], 0.9 * windows[k]) << k;
}

TEST(Link, SameSeedSameScheduleOtherSeedAnother) {
  const auto schedule = [](std::uint64_t seed) {
    Net net({config_for(1, seed)});
    net.links[0].send(5, "x", 0);
    net.run_until_idle();
    return net.data_starts(0);
  };
  EXPECT_EQ(schedule(3), schedule(3));
  EXPECT_NE(schedule(3), schedule(4));
}

TEST(Link, CarrierSenseNeverStartsWhileBusyAndBacksOffAfter) {
  Link link(profile(), config_for(1));
  link.set_channel_busy(true, 0);
  link.send(2, "wait your turn", 0);
  for (double t = 0; t < 5; t += 0.01) EXPECT_FALSE(link.poll(t)) << t;
  EXPECT_EQ(link.counters().deferred_busy, 1U);  // one deferral, however long it lasted
  EXPECT_EQ(link.state(), LinkState::backoff);
  link.set_channel_busy(false, 5);
  double started = -1;
  for (double t = 5; t < 8; t += 0.001) {
    if (link.poll(t)) {
      started = t;
      break;
    }
  }
  // Data waits data_idle_s of idle channel, then a back-off below the window, doubled once by
  // the deferral.
  ASSERT_GE(started, 5 + link.config().data_idle_s - 1e-9);
  EXPECT_LT(started, 5 + link.config().data_idle_s + 2 * link.config().backoff_min_s + 0.002);
  EXPECT_EQ(link.state(), LinkState::transmitting);
}

TEST(Link, AcksWaitForTheChannelToo) {
  Link b(profile(), config_for(2));
  b.set_channel_busy(true, 0);
  b.on_frame(frame_text(1, 2, link_frame_text(LinkKind::data, 7, "hi")), 0);
  EXPECT_FALSE(b.poll(0.5));
  EXPECT_EQ(b.counters().deferred_busy, 1U);
  b.set_channel_busy(false, 1);
  std::optional<Message> ack;
  for (double t = 1; t < 2 && !ack; t += 0.001) ack = b.poll(t);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->to, 1);
  EXPECT_EQ(ack->text, link_frame_text(LinkKind::ack, 7, {}));
}

TEST(Link, OwnSpeakerIsSelfHeardAndAnImpostorIsAnAddressConflict) {
  Link a(profile(), config_for(1));
  a.send(2, "mine", 0);
  const auto m = a.poll(0);
  ASSERT_TRUE(m);
  // Heard by its own receiver before transmitted() was called: still its own.
  a.on_frame(frame_of(*m), 0.3);
  a.transmitted(0, 1.0);
  a.on_frame(frame_of(*m), 1.2);  // an echo, within self_hearing_s of its end
  EXPECT_EQ(a.counters().self_heard, 2U);
  EXPECT_FALSE(a.next_event());
  // Another robot with our address: a text we never said, or ours long after we said it.
  a.on_frame(frame_text(1, 2, link_frame_text(LinkKind::data, 99, "not mine")), 1.5);
  a.on_frame(frame_of(*m), 1.0 + a.config().self_hearing_s + 0.5);
  a.on_frame(frame_text(1, 3, m->text), 1.2);  // our text to someone else
  EXPECT_EQ(a.counters().address_conflicts, 3U);
  EXPECT_EQ(a.counters().refused, 3U);
  EXPECT_EQ(a.counters().self_heard, 2U);
  EXPECT_EQ(a.counters().received, 0U);
  EXPECT_FALSE(a.next_event());
  EXPECT_FALSE(a.poll(1.6));  // and no ack for any of them
  EXPECT_EQ(a.counters().acks_sent, 0U);
}

TEST(Link, BroadcastIsSentOnceNeverAckedAndReceivedByAll) {
  Net net({config_for(1), config_for(2), config_for(3)});
  const std::uint16_t id = net.links[0].send(kBroadcast, "hello all", 0);
  net.run_until_idle();
  ASSERT_EQ(net.air.size(), 1U);  // no ack, no retry
  const auto sent = net.of_kind(0, LinkEventKind::sent);
  ASSERT_EQ(sent.size(), 1U);
  EXPECT_EQ(sent[0].message_id, id);
  EXPECT_EQ(sent[0].attempts, 1);
  EXPECT_EQ(net.links[0].counters().broadcasts, 1U);
  EXPECT_EQ(net.links[0].counters().delivered + net.links[0].counters().failed, 0U);
  for (std::size_t r : {1U, 2U}) {
    const auto got = net.of_kind(r, LinkEventKind::received);
    ASSERT_EQ(got.size(), 1U) << r;
    EXPECT_EQ(got[0].text, "hello all");
    EXPECT_EQ(net.links[r].counters().acks_sent, 0U);
  }
  // Heard twice (two channels, an echo decoded again): delivered once.
  net.links[1].on_frame(frame_of(net.air[0].message), net.now_s);
  EXPECT_EQ(net.links[1].counters().duplicates, 1U);
  EXPECT_FALSE(net.links[1].next_event());
}

TEST(Link, ThirdRobotIgnoresWhatIsNotForIt) {
  Net net({config_for(1), config_for(2), config_for(3)});
  net.links[0].send(2, "for B", 0);
  net.run_until_idle();
  EXPECT_EQ(net.of_kind(0, LinkEventKind::delivered).size(), 1U);
  EXPECT_TRUE(net.events[2].empty());
  EXPECT_EQ(net.links[2].counters().not_for_us, 2U);  // the data and the ack
  EXPECT_EQ(net.links[2].counters().acks_sent, 0U);
}

TEST(Link, ThreeRobotsTalkingAtOnceLoseNothingSilently) {
  // A->B, B->C, C->A, several each, queued at once: carrier sense and back-off sort it out; every
  // message is delivered once or reported failed, never received twice.
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Net net({config_for(1, seed), config_for(2, seed + 100), config_for(3, seed + 200)});
    for (int i = 0; i < 4; ++i) {
      for (std::size_t r = 0; r < 3; ++r) {
        const auto to = static_cast<std::uint8_t>((r + 1) % 3 + 1);
        net.links[r].send(to, "m" + std::to_string(r) + "-" + std::to_string(i), 0);
      }
    }
    net.run_until_idle(600);
    std::multiset<std::string> received, delivered;
    std::size_t failed = 0;
    for (std::size_t r = 0; r < 3; ++r) {
      for (const auto& e : net.events[r]) {
        if (e.kind == LinkEventKind::received) received.insert(e.text);
        if (e.kind == LinkEventKind::delivered) delivered.insert(e.text);
        failed += e.kind == LinkEventKind::failed;
      }
    }
    EXPECT_EQ(delivered.size() + failed, 12U) << seed;
    EXPECT_GE(delivered.size(), 11U) << seed;  // 4 attempts each: collisions rarely beat that
    for (const auto& text : received) EXPECT_EQ(received.count(text), 1U) << text;
    for (const auto& text : delivered) EXPECT_EQ(received.count(text), 1U) << text;
    std::uint64_t deferred = 0;
    for (const auto& l : net.links) deferred += l.counters().deferred_busy;
    EXPECT_GT(deferred, 0U) << seed;  // carrier sense did its job
  }
}

TEST(Link, DuplicateMemoryIsBoundedInTimeAndPerPeer) {
  Link b(profile(), config_for(2));
  const auto data = [](std::uint16_t id) {
    return frame_text(1, 2, link_frame_text(LinkKind::data, id, "x"));
  };
  b.on_frame(data(5), 0);
  b.on_frame(data(5), 10);  // a retry: acked, not delivered
  EXPECT_EQ(b.counters().received, 1U);
  EXPECT_EQ(b.counters().duplicates, 1U);
  // After duplicate_memory_s since it was last heard, the id is new again (a restarted sender).
  b.on_frame(data(5), 10 + b.config().duplicate_memory_s + 1);
  EXPECT_EQ(b.counters().received, 2U);
  // At most kDuplicateMemoryPerPeer ids per sender: the oldest is forgotten first.
  for (std::uint16_t id = 100; id < 100 + Link::kDuplicateMemoryPerPeer; ++id)
    b.on_frame(data(id), 80);
  b.on_frame(data(100 + Link::kDuplicateMemoryPerPeer - 1), 80);  // still remembered
  EXPECT_EQ(b.counters().duplicates, 2U);
  b.on_frame(data(5), 80);  // pushed out by the 32 newer ones
  EXPECT_EQ(b.counters().duplicates, 2U);
}

TEST(Link, LateAckDuringARetryStillDelivers) {
  Link a(profile(), config_for(1));
  const auto id = a.send(2, "slow", 0);
  ASSERT_TRUE(a.poll(0));
  a.transmitted(0, 1);
  std::optional<Message> retry;
  for (double t = 1; t < 10 && !retry; t += 0.01) retry = a.poll(t);
  ASSERT_TRUE(retry);
  a.on_frame(frame_text(2, 1, link_frame_text(LinkKind::ack, id, {})), 3.4);  // the first's ack
  a.transmitted(3.3, 4.3);
  const auto e = a.next_event();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->kind, LinkEventKind::delivered);
  EXPECT_EQ(a.pending(), 0U);
  EXPECT_EQ(a.counters().transmissions, 2U);
  for (double t = 4.3; t < 20; t += 0.1) EXPECT_FALSE(a.poll(t));
  EXPECT_FALSE(a.next_event());  // no failure reported afterwards
}

TEST(Link, AckForAnotherMessageOrFromAnotherPeerDoesNotDeliver) {
  Link a(profile(), config_for(1));
  const auto id = a.send(2, "x", 0);
  ASSERT_TRUE(a.poll(0));
  a.transmitted(0, 1);
  a.on_frame(frame_text(2, 1, link_frame_text(LinkKind::ack, id + 1, {})), 1.1);
  a.on_frame(frame_text(3, 1, link_frame_text(LinkKind::ack, id, {})), 1.1);
  EXPECT_EQ(a.counters().delivered, 0U);
  EXPECT_EQ(a.state(), LinkState::awaiting_ack);
  a.on_frame(frame_text(2, 1, link_frame_text(LinkKind::ack, id, {})), 1.2);
  EXPECT_EQ(a.counters().delivered, 1U);
}

TEST(Link, MalformedLinkHeadersAreRefusedNeverDeliveredNeverAcked) {
  Link b(profile(), config_for(2));
  Frame damaged = frame_text(1, 2, link_frame_text(LinkKind::data, 1, "x"));
  damaged.ok = false;
  Frame segmented = frame_text(1, 2, link_frame_text(LinkKind::data, 2, "x"));
  segmented.segment = {9, 0, 2};
  const std::vector<Frame> bad = {
      damaged,
      segmented,
      frame_text(1, 2, "plain text"),                                      // not a link frame
      frame_text(1, 2, std::string("\x20\x00\x01hi", 5)),                  // link version 2
      frame_text(1, 2, std::string("\x1f\x00\x01hi", 5)),                  // unknown kind
      frame_text(1, 2, std::string("\x11\x00\x01hi", 5)),                  // ack carrying text
      frame_text(1, 2, std::string("\x10\x00", 2)),                        // short
      frame_text(1, 2, ""),                                                // empty
      frame_text(1, kBroadcast, link_frame_text(LinkKind::ack, 3, {})),    // broadcast ack
      frame_text(kBroadcast, 2, link_frame_text(LinkKind::data, 4, "x")),  // sender 255
  };
  for (const auto& f : bad) b.on_frame(f, 1);
  EXPECT_EQ(b.counters().refused, bad.size());
  EXPECT_EQ(b.counters().received, 0U);
  EXPECT_FALSE(b.next_event());
  EXPECT_FALSE(b.poll(2));
  b.on_frame(frame_text(1, 2, link_frame_text(LinkKind::data, 5, "x")),
             std::nan(""));  // no usable time
  EXPECT_EQ(b.counters().refused, bad.size() + 1);
}

TEST(Link, BadConfigurationsNameTheField) {
  const auto rejects = [](LinkConfig c, const std::string& field) {
    try {
      Link l(profile(), c);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  LinkConfig c;
  c.address = kBroadcast;
  rejects(c, "address");
  c = {};
  c.max_attempts = 0;
  rejects(c, "max_attempts");
  for (double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    c = {};
    c.ack_timeout_s = bad;
    rejects(c, "ack_timeout_s");
    c = {};
    c.backoff_min_s = bad;
    rejects(c, "backoff_min_s");
    c = {};
    c.self_hearing_s = bad;
    rejects(c, "self_hearing_s");
    c = {};
    c.duplicate_memory_s = bad;
    rejects(c, "duplicate_memory_s");
  }
  for (double bad : {-0.1, std::nan(""), HUGE_VAL}) {
    c = {};
    c.data_idle_s = bad;
    rejects(c, "data_idle_s");
  }
  c = {};
  c.data_idle_s = 0;  // allowed: no inter-frame space
  EXPECT_NO_THROW(Link(profile(), c));
  c = {};
  c.backoff_max_s = 0.1;  // below backoff_min_s
  rejects(c, "backoff_max_s");
  c = {};
  c.max_queued = 0;
  rejects(c, "max_queued");
  EXPECT_THROW(Link(profile_by_name("letters"), LinkConfig{}), std::invalid_argument);
}

TEST(Link, SendRefusesOwnAddressTooLongAndAFullQueue) {
  LinkConfig c = config_for(4);
  c.max_queued = 2;
  Link l(profile(), c);
  EXPECT_EQ(l.max_text(), text_capacity(profile(), false) - kLinkHeaderBytes);
  EXPECT_THROW(l.send(4, "me", 0), std::invalid_argument);
  EXPECT_THROW(l.send(1, std::string(l.max_text() + 1, 'x'), 0), std::invalid_argument);
  const auto first = l.send(1, std::string(l.max_text(), 'x'), 0);
  const auto second = l.send(1, "y", 0);
  EXPECT_EQ(static_cast<std::uint16_t>(first + 1), second);
  EXPECT_THROW(l.send(1, "z", 0), std::length_error);
  EXPECT_EQ(l.pending(), 2U);
  EXPECT_EQ(l.counters().messages_queued, 2U);
}

TEST(Link, StateAndWakeFollowTheTimers) {
  Link a(profile(), config_for(1));
  EXPECT_EQ(a.state(), LinkState::idle);
  EXPECT_FALSE(a.next_wake_s());
  a.send(2, "x", 0);
  ASSERT_EQ(a.next_wake_s().value_or(-1), 0);
  ASSERT_TRUE(a.poll(0));
  EXPECT_EQ(a.state(), LinkState::transmitting);
  EXPECT_FALSE(a.poll(0.1));  // one frame at a time, until transmitted()
  a.transmitted(0, 1);
  EXPECT_EQ(a.state(), LinkState::awaiting_ack);
  EXPECT_DOUBLE_EQ(a.next_wake_s().value_or(-1), 1 + a.config().ack_timeout_s);
  EXPECT_FALSE(a.poll(2.9));
  EXPECT_FALSE(a.poll(3.0));  // timeout: now backing off
  EXPECT_EQ(a.state(), LinkState::backoff);
  const double wake = a.next_wake_s().value_or(-1);
  EXPECT_GE(wake, 3.0);
  EXPECT_LT(wake, 3.0 + a.config().backoff_min_s);
}

TEST(Link, EventsWaitingUnreadAreCappedAndCounted) {
  Link b(profile(), config_for(2));
  for (std::size_t i = 0; i < Link::kMaxEvents + 5; ++i) {
    const auto from = static_cast<std::uint8_t>(10 + i % 200);
    b.on_frame(frame_text(from, kBroadcast,
                          link_frame_text(LinkKind::data, static_cast<std::uint16_t>(i), "x")),
               0);
  }
  EXPECT_EQ(b.counters().received, Link::kMaxEvents + 5);
  EXPECT_EQ(b.counters().events_dropped, 5U);
  std::size_t n = 0;
  while (b.next_event()) ++n;
  EXPECT_EQ(n, Link::kMaxEvents);
}
