// Star hubs with hierarchical path addresses (multi-level and single-level with a central
// core), cut frames, and the TCP telemetry server with remote subscribers on loopback.
#include <gtest/gtest.h>

#include <boost/asio/write.hpp>

#include "argonaut/sensornet.hpp"
#include "manual_time.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;
using sensornet_test::manual_config;
using sensornet_test::settle;

namespace {
template <class Pred>
bool run_until(boost::asio::io_context& io, Pred pred,
               std::chrono::milliseconds limit = 15000ms) {  // generous: CI machines are loaded
  const auto end = Clock::now() + limit;
  while (!pred() && Clock::now() < end) io.run_for(1ms);
  return pred();
}
Address A(const char* s) {
  return *Address::parse(s);
}
using Pair = std::pair<std::unique_ptr<LoopbackLink>, std::unique_ptr<LoopbackLink>>;
}  // namespace

// Routing over loopback links with the nodes on a ManualClock: no retry happens unless the test
// steps past an ack timeout, so every forwarding counter below is exact.
TEST(Star, MultiLevelRoutingAcrossLevelsAndCutFrames) {
  boost::asio::io_context io;
  ManualClock clock;
  Hub root({A("root")}), h1({A("1")}), h2({A("2")});
  Pair r1 = LoopbackLink::make_pair(io), r2 = LoopbackLink::make_pair(io);
  Pair l11 = LoopbackLink::make_pair(io), l12 = LoopbackLink::make_pair(io),
       l21 = LoopbackLink::make_pair(io);
  root.add_child(1, *r1.first);
  h1.add_uplink(*r1.second);
  root.add_child(2, *r2.first);
  h2.add_uplink(*r2.second);
  h1.add_child(1, *l11.first);
  h1.add_child(2, *l12.first);
  h2.add_child(1, *l21.first);
  Node n11(io, manual_config(A("1.1"), clock)), n12(io, manual_config(A("1.2"), clock)),
      n21(io, manual_config(A("2.1"), clock));
  n11.add_link(*l11.second);
  n12.add_link(*l12.second);
  n21.add_link(*l21.second);
  std::vector<Address> at21, at12;
  n21.subscribe(9, [&](const Delivery& d, std::span<const std::byte>) { at21.push_back(d.src); });
  n12.subscribe(9, [&](const Delivery& d, std::span<const std::byte>) { at12.push_back(d.src); });
  std::vector<DeliveryFailure> failed;
  n11.on_delivery_failed([&](const DeliveryFailure& f) { failed.push_back(f); });
  for (Node* n : {&n11, &n12, &n21}) n->start();
  auto step = [&](Clock::duration d) {
    clock.advance(d);
    for (Node* n : {&n11, &n12, &n21}) n->poll(clock.now());
    settle(io);
  };
  const std::byte x{42};
  PublishOptions o;
  o.dst = A("2.1");
  o.reliable = true;
  o.ack_timeout = 5ms;
  o.max_retries = 2;
  ASSERT_FALSE(n11.publish(9, {&x, 1}, o));  // up two levels, down two levels
  PublishOptions sib;
  sib.dst = A("1.2");
  ASSERT_FALSE(n11.publish(9, {&x, 1}, sib));  // sibling: through h1 only
  settle(io);
  ASSERT_EQ(at21.size(), 1u);
  ASSERT_EQ(at12.size(), 1u);
  EXPECT_EQ(n11.pending(), 0u);
  EXPECT_EQ(at21[0], A("1.1"));
  EXPECT_EQ(h1.counters().forwarded, 3u);  // 1.1->up, ->1.2, the ack coming back down
  EXPECT_EQ(root.counters().forwarded, 2u);
  EXPECT_EQ(n11.counters().retries, 0u);
  EXPECT_TRUE(failed.empty());
  // Broadcast reaches every leaf once.
  ASSERT_FALSE(n21.publish(9, {&x, 1}));
  settle(io);
  EXPECT_EQ(at12.size(), 2u);
  // Cut the link to 2.1: an unreliable frame is marked cut and reported at once.
  l21.first->set_up(false);
  PublishOptions u;
  u.dst = A("2.1");
  ASSERT_FALSE(n11.publish(9, {&x, 1}, u));
  settle(io);
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].reason, FailReason::cut);
  EXPECT_EQ(failed[0].dst, A("2.1"));
  EXPECT_EQ(h2.counters().cut, 1u);
  // A reliable one keeps retrying (2 retries, each cut again), then fails with reason `cut`
  // exactly at the third ack timeout.
  ASSERT_FALSE(n11.publish(9, {&x, 1}, o));
  settle(io);
  step(5ms);
  step(5ms);
  step(5ms - 1ns);
  EXPECT_EQ(failed.size(), 1u);
  EXPECT_EQ(n11.counters().retries, 2u);
  EXPECT_EQ(h2.counters().cut, 4u);  // the first copy and both retries
  step(1ns);
  ASSERT_EQ(failed.size(), 2u);
  EXPECT_EQ(failed[1].reason, FailReason::cut);
  EXPECT_EQ(at21.size(), 1u);  // nothing was delivered through the cut
  // An address outside any subtree: no route, cut at the root.
  PublishOptions nowhere;
  nowhere.dst = A("7.7");
  ASSERT_FALSE(n11.publish(9, {&x, 1}, nowhere));
  settle(io);
  ASSERT_EQ(failed.size(), 3u);
  EXPECT_EQ(root.counters().cut, 1u);
  // The link returns: traffic flows again.
  l21.first->set_up(true);
  ASSERT_FALSE(n11.publish(9, {&x, 1}, o));
  settle(io);
  EXPECT_EQ(at21.size(), 2u);
  EXPECT_EQ(n11.pending(), 0u);
}

TEST(Star, SingleLevelWithCentralCore) {
  boost::asio::io_context io;
  ManualClock clock;
  Hub hub({A("root")});
  Pair core = LoopbackLink::make_pair(io), p1 = LoopbackLink::make_pair(io),
       p2 = LoopbackLink::make_pair(io);
  hub.add_local(*core.first);
  hub.add_child(1, *p1.first);
  hub.add_child(2, *p2.first);
  Node central(io, manual_config(A("root"), clock)), s1(io, manual_config(A("1"), clock)),
      s2(io, manual_config(A("2"), clock));
  central.add_link(*core.second);
  s1.add_link(*p1.second);
  s2.add_link(*p2.second);
  int at_core = 0, at_s2 = 0;
  central.subscribe(1, [&](const Delivery&, std::span<const std::byte>) { ++at_core; });
  s2.subscribe(1, [&](const Delivery&, std::span<const std::byte>) { ++at_s2; });
  for (Node* n : {&central, &s1, &s2}) n->start();
  const std::byte x{1};
  PublishOptions to_core, to_s2;
  to_core.dst = A("root");
  to_core.reliable = true;
  to_s2.dst = A("2");
  to_s2.reliable = true;
  for (int i = 0; i < 10; ++i) {
    ASSERT_FALSE(s1.publish(1, {&x, 1}, to_core));
    ASSERT_FALSE(s1.publish(1, {&x, 1}, to_s2));
  }
  settle(io);
  EXPECT_EQ(at_core, 10);
  EXPECT_EQ(at_s2, 10);
  EXPECT_EQ(s1.pending(), 0u);
  EXPECT_EQ(hub.counters().local, 10u);
  EXPECT_EQ(hub.counters().forwarded, 30u);  // 10 to s2, 20 acks back to s1
}

TEST(Star, BadHubConfigurationIsRefused) {
  EXPECT_THROW(Hub({A("1.2.3.4")}), std::invalid_argument);
  EXPECT_THROW(Hub({kBroadcast}), std::invalid_argument);
  boost::asio::io_context io;
  Hub h({A("1")});
  Pair p = LoopbackLink::make_pair(io);
  EXPECT_THROW(h.add_child(0, *p.first), std::invalid_argument);
  h.add_child(3, *p.first);
  EXPECT_THROW(h.add_child(3, *p.second), std::invalid_argument);
}

TEST(Telemetry, RemoteClientsSubscribeOverLoopbackTcp) {
  boost::asio::io_context io;
  TelemetryServer server(io, "127.0.0.1", 0, 2);
  ASSERT_GT(server.port(), 0);
  std::vector<std::uint16_t> got_a, got_b;
  TelemetryClient a(io, server.port(), {5}, [&](const Delivery& d, std::span<const std::byte>) {
    got_a.push_back(d.subject);
  });
  TelemetryClient b(io, server.port(), {}, [&](const Delivery& d, std::span<const std::byte>) {
    got_b.push_back(d.subject);
  });
  ASSERT_TRUE(run_until(io, [&] { return server.counters().subscriptions == 2; }));
  EXPECT_EQ(server.clients(), 2u);
  const std::byte x{3};
  server.publish(A("1"), 5, {&x, 1});
  server.publish(A("1"), 6, {&x, 1}, 2ms);
  ASSERT_TRUE(run_until(io, [&] { return got_a.size() == 1 && got_b.size() == 2; }));
  EXPECT_EQ(got_a[0], 5);
  // A third client is over the limit: refused and counted.
  TelemetryClient c(io, server.port(), {}, nullptr);
  ASSERT_TRUE(run_until(io, [&] { return server.counters().rejected == 1; }));
  // Events a node receives are forwarded too.
  auto [la, lb] = LoopbackLink::make_pair(io);
  NodeConfig ca, cb;
  ca.address = A("1");
  cb.address = A("2");
  Node na(io, ca), nb(io, cb);
  na.add_link(*la);
  nb.add_link(*lb);
  server.attach(nb);
  na.start();
  nb.start();
  ASSERT_FALSE(na.publish(5, {&x, 1}));
  ASSERT_TRUE(run_until(io, [&] { return got_a.size() == 2; }));
}

TEST(Telemetry, NonLoopbackOrMalformedAddressIsRefused) {
  boost::asio::io_context io;
  EXPECT_THROW(TelemetryServer(io, "0.0.0.0", 0), std::invalid_argument);
  EXPECT_THROW(TelemetryServer(io, "192.168.1.10", 0), std::invalid_argument);
  EXPECT_THROW(TelemetryServer(io, "not-an-ip", 0), std::invalid_argument);
  TelemetryServer s(io, "127.0.0.1", 0);
  EXPECT_THROW(TelemetryServer(io, "127.0.0.1", s.port()), std::system_error);
}

// Remote telemetry (issue 11): a server that requires a token serves a client that sends it
// first, and refuses and counts one that sends a wrong token or none; a non-loopback bind
// without a token is refused at construction. Loopback only here (the token path is the same).
TEST(Telemetry, TokenRequiredRefusesAndCountsWrongTokens) {
  boost::asio::io_context io;
  TelemetryOptions o;
  o.token = "s3cret-token";
  TelemetryServer server(io, "127.0.0.1", 0, o);
  std::vector<std::uint16_t> good, wrong, none;
  TelemetryClient g(
      io, server.port(), {},
      [&](const Delivery& d, std::span<const std::byte>) { good.push_back(d.subject); },
      "s3cret-token");
  TelemetryClient w(
      io, server.port(), {},
      [&](const Delivery& d, std::span<const std::byte>) { wrong.push_back(d.subject); },
      "s3cret-tokeN");
  TelemetryClient n(io, server.port(), {}, [&](const Delivery& d, std::span<const std::byte>) {
    none.push_back(d.subject);
  });
  ASSERT_TRUE(run_until(io, [&] {
    const auto c = server.counters();
    return c.subscriptions == 1 && c.auth_failed == 2;
  }));
  EXPECT_EQ(server.clients(), 1u);
  const std::byte x{1};
  server.publish(A("1"), 5, {&x, 1});
  ASSERT_TRUE(run_until(io, [&] { return good.size() == 1; }));
  io.run_for(20ms);
  EXPECT_TRUE(wrong.empty());
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(server.counters().forwarded, 1u);
  EXPECT_EQ(server.counters().auth_failed, 2u);
  TelemetryOptions no_token;
  EXPECT_THROW(TelemetryServer(io, "0.0.0.0", 0, no_token), std::invalid_argument);
}

// Before: the hub cut broadcast copies under a flood and nothing counted them. Every copy a
// port refuses is counted (HubCounters::broadcast_dropped and the port's cut_frames).
TEST(Star, FloodDropsOfBroadcastCopiesAreCounted) {
  boost::asio::io_context io;
  Hub hub(Hub::Config{A("1"), 16});
  Pair up = LoopbackLink::make_pair(io, 256), child = LoopbackLink::make_pair(io, 8);
  hub.add_uplink(*up.second);
  hub.add_child(2, *child.first);
  std::uint64_t arrived = 0;
  child.second->on_frame([&](std::span<const std::byte>) { ++arrived; });
  FrameHeader h;
  h.src = A("5");
  std::array<std::byte, kMaxFrameBytes> f{};
  const std::size_t n = encode_frame(h, {}, f);
  constexpr int kSent = 200;
  for (int i = 0; i < kSent; ++i) {
    // The uplink delivers in batches; the child's 8-frame queue overflows.
    while (up.first->push({f.data(), n}) != PushResult::accepted) io.poll_one();
  }
  settle(io);
  EXPECT_EQ(hub.counters().broadcast, static_cast<std::uint64_t>(kSent));
  EXPECT_GT(hub.counters().broadcast_dropped, 0u);
  EXPECT_EQ(arrived + hub.counters().broadcast_dropped, static_cast<std::uint64_t>(kSent));
  EXPECT_EQ(child.first->counters().cut_frames, hub.counters().broadcast_dropped);
}

// Before: garbage on the TCP telemetry port left no counter. Now every kind of abuse counts.
TEST(Telemetry, AbuseOfThePortIsCounted) {
  boost::asio::io_context io;
  TelemetryServer server(io, "127.0.0.1", 0, 2);
  boost::asio::ip::tcp::socket s(io);
  s.connect({boost::asio::ip::address_v4::loopback(), server.port()});
  ASSERT_TRUE(run_until(io, [&] { return server.clients() == 1; }));
  std::vector<std::uint8_t> junk = {0x11, 0x22, 0x33, 0x00};  // not COBS of a frame
  junk.insert(junk.end(), 3000, 0x41);                        // longer than any frame
  junk.push_back(0x00);
  // A frame of another kind (a heartbeat, valid) is a bad request, not a subscription.
  FrameHeader h;
  h.kind = Kind::heartbeat;
  h.src = A("9");
  std::array<std::byte, kMaxFrameBytes> f{};
  const std::size_t n = encode_frame(h, {}, f);
  std::array<std::byte, kMaxFrameBytes + 8> enc{};
  const std::size_t m = cobs_encode({f.data(), n}, enc);
  for (std::size_t i = 0; i < m; ++i) junk.push_back(std::to_integer<std::uint8_t>(enc[i]));
  junk.push_back(0x00);
  boost::asio::write(s, boost::asio::buffer(junk));
  ASSERT_TRUE(run_until(io, [&] {
    return server.counters().garbage_frames >= 2 && server.counters().bad_requests == 1;
  }));
  EXPECT_EQ(server.counters().garbage_frames, 2u);  // one framing error, one oversize
  s.close();
  ASSERT_TRUE(run_until(io, [&] { return server.counters().disconnects == 1; }));
  // Kept after the client went away.
  TelemetryClient again(io, server.port(), {}, nullptr);
  ASSERT_TRUE(run_until(io, [&] { return server.counters().subscriptions == 1; }));
  EXPECT_EQ(server.counters().garbage_frames, 2u);
  std::vector<std::byte> big(kMaxPayloadBytes + 1);
  server.publish(A("1"), 5, big);
  EXPECT_EQ(server.counters().too_large, 1u);
}
