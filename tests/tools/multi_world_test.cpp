// The multi-robot world (tools/argonaut/multi_world.hpp) and the short forms of the link
// benchmarks (world_bench.hpp; the full runs are bench_world, docs/PERFORMANCE.md): two and
// three robots in one room, fixed seeds.
#include <cmath>

#include <gtest/gtest.h>

#include <argonaut/motion.hpp>
#include <argonaut/phonemes.hpp>

#include "multi_world.hpp"
#include "world_bench.hpp"

using namespace argonaut;
using namespace argonaut::tools;

namespace {

Utterance said(std::size_t robot, double a, double b) {
  Utterance u;
  u.robot = robot;
  u.start_s = a;
  u.end_s = b;
  return u;
}

MultiWorldConfig two_robots() {
  MultiWorldConfig c;
  c.room_x_m = 7;
  c.room_y_m = 5;
  c.rt60_s = 0.3;
  c.snr_db = 30;
  c.robots = {{"A", 1, {2.0, 2.5, 0.0}}, {"B", 2, {4.5, 2.5, 3.14159}}};
  return c;
}

}  // namespace

TEST(AirtimeStats, UnionAndOverlapFromTheGroundTruth) {
  // [0, 2) alone, [5, 8) and [7, 9) overlap for 1 s; [9, 10) touches the end of the last.
  const AirtimeStats st =
      airtime_stats({said(0, 0, 2), said(1, 5, 8), said(2, 7, 9), said(0, 9, 10)});
  EXPECT_DOUBLE_EQ(st.busy_s, 2 + 4 + 1);
  EXPECT_DOUBLE_EQ(st.collided_s, 1);
  EXPECT_EQ(st.collided_utterances, 2);
  EXPECT_NEAR(st.lost_fraction(), 1.0 / 7, 1e-12);
  EXPECT_EQ(airtime_stats({}).lost_fraction(), 0);
}

TEST(MultiWorldConfig, RefusesBadWorlds) {
  MultiWorldConfig c = two_robots();
  c.robots[1].address = 1;
  EXPECT_THROW(MultiWorld{c}, std::invalid_argument);  // two robots, one address
  c = two_robots();
  c.robots[1].start = {2.1, 2.5, 0};
  EXPECT_THROW(MultiWorld{c}, std::invalid_argument);  // 0.1 m apart
  c = two_robots();
  c.robots[0].start = {0.1, 2.5, 0};
  EXPECT_THROW(MultiWorld{c}, std::invalid_argument);  // against a wall
  c = two_robots();
  c.robots.clear();
  EXPECT_THROW(MultiWorld{c}, std::invalid_argument);
  c = two_robots();
  c.robots[0].address = phonemes::kBroadcast;
  EXPECT_THROW(MultiWorld{c}, std::invalid_argument);
  c = two_robots();
  c.snr_db = std::nan("");
  EXPECT_THROW(MultiWorld{c}, std::invalid_argument);
}

// A message goes through the room: the addressee decodes it where the sound arrives (the
// direct path's delay), locates the sender, acknowledges; the sender hears itself and knows it.
TEST(MultiWorld, OneAcknowledgedMessageThroughTheRoom) {
  MultiWorld w(two_robots());
  std::vector<std::pair<std::size_t, HeardEvent>> heard;
  std::vector<std::pair<std::size_t, phonemes::LinkEvent>> events;
  w.on_heard = [&](std::size_t i, const HeardEvent& e) { heard.emplace_back(i, e); };
  w.on_link_event = [&](std::size_t i, const phonemes::LinkEvent& e) { events.emplace_back(i, e); };
  (void)w.link(0).send(2, "hello B", 0.0);
  while (w.now_s() < 8) w.step();
  ASSERT_GE(w.utterances().size(), 2u);  // the message and its ack
  EXPECT_EQ(w.utterances()[0].robot, 0u);
  EXPECT_EQ(w.utterances()[1].robot, 1u);
  EXPECT_DOUBLE_EQ(w.utterances()[0].start_s, 0.0);
  // B's frame from A: it starts 2.5 m / 343 m/s after A began (within the receiver's timing)
  bool located = false;
  for (const auto& [i, e] : heard) {
    if (i != 1 || !e.frame.ok || e.frame.from != 1) continue;
    EXPECT_NEAR(e.frame.start_s(), 2.5 / 343.0, 0.004);
    ASSERT_TRUE(e.where.bearing.has_value());
    // A is straight ahead of B (B faces -x, A lies at -x): 0 degrees in B's frame
    EXPECT_NEAR(e.where.bearing->azimuth_robot_rad, 0.0, 0.1);
    located = true;
  }
  EXPECT_TRUE(located);
  int delivered = 0, received = 0;
  for (const auto& [i, e] : events) {
    delivered += i == 0 && e.kind == phonemes::LinkEventKind::delivered;
    received += i == 1 && e.kind == phonemes::LinkEventKind::received && e.text == "hello B";
    EXPECT_FALSE(i == 0 && e.kind == phonemes::LinkEventKind::received) << e.text;
  }
  EXPECT_EQ(delivered, 1);
  EXPECT_EQ(received, 1);
  // each heard its own speaker (its own frame decoded) and took it for its own
  EXPECT_GE(w.link(0).counters().self_heard, 1u);
  EXPECT_GE(w.link(1).counters().self_heard, 1u);
}

// A robot driving toward the speaker hears it compressed (Doppler from the time-varying
// delay); one driving away, stretched. In the free field: in a room the receiver's drift
// estimate itself wanders by up to 0.2 % with the echoes (measured: -0.2 % standing still at
// RT60 0.3 s), which would hide the 0.29 % under test.
TEST(MultiWorld, MovingListenerHearsTheTimeVaryingDelay) {
  double drift[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    MultiWorldConfig c = two_robots();
    c.rt60_s = 0;
    MultiWorld w(c);
    const double v = k == 0 ? 1.0 : -1.0;  // B faces A: +1 m/s toward it, -1 away
    w.command(1, motion::inverse_kinematics(w.config().geometry, {v, 0}));
    w.command(0, {});
    w.on_heard = [&](std::size_t i, const HeardEvent& e) {
      if (i == 1 && e.frame.ok && e.frame.from == 1) drift[k] = e.frame.drift;
    };
    (void)w.link(0).send(phonemes::kBroadcast, "doppler", 0.0);
    while (w.now_s() < 2.5) w.step();
    w.command(1, {});
  }
  // 1 m/s over 343 m/s: +-0.292 %; measured +0.289 % and -0.292 % (the receiver's resolution)
  EXPECT_NEAR(drift[0], 1.0 / 343, 0.0002);
  EXPECT_NEAR(drift[1], -1.0 / 343, 0.0002);
}

TEST(MultiWorld, CartsFollowTheLeadOnAStraightLine) {
  MultiWorld w(two_robots());
  motion::TrainGeometry g;
  g.drive = w.config().geometry;
  g.carts = 3;
  w.attach_train(0, g);
  w.command(0, motion::inverse_kinematics(g.drive, {0.3, 0.15}));  // an arc, then straight
  while (w.now_s() < 3) w.step();
  w.command(0, motion::inverse_kinematics(g.drive, {0.3, 0}));
  while (w.now_s() < 10) w.step();
  const auto& carts = w.train_track(0).back();
  ASSERT_EQ(carts.size(), 3u);
  // after 7 s straight the carts are back behind the lead: headings within 3 degrees
  for (std::size_t c = 1; c < 3; ++c)
    EXPECT_NEAR(motion::wrap_angle_rad(carts[c].theta_rad - carts[0].theta_rad), 0, 0.05);
  // and the hinges keep them 0.4 m apart
  for (std::size_t c = 1; c < 3; ++c)
    EXPECT_NEAR(std::hypot(carts[c].x_m - carts[c - 1].x_m, carts[c].y_m - carts[c - 1].y_m), 0.4,
                0.02);
}

TEST(MultiWorld, BumperStopsARobotAtTheWallAndLetsItMoveAway) {
  // A (at x = 2 m, facing +x) reverses toward the west wall at 0.3 m/s: the bumper stops it
  // 0.2 m from the wall (the room model would throw for a microphone outside the room), and
  // it may drive away again.
  MultiWorld w(two_robots());
  EXPECT_FALSE(w.bumped_at_s(0));
  w.command(0, motion::inverse_kinematics(w.config().geometry, {-0.3, 0}));
  while (w.now_s() < 8) {
    w.step();
    ASSERT_GE(w.pose(0).x_m, w.config().robot_radius_m - 1e-9);
  }
  ASSERT_TRUE(w.bumped_at_s(0));
  // 2.0 - 0.2 = 1.8 m at 0.3 m/s (the right wheel 1 % larger: the same within 1 %)
  EXPECT_NEAR(*w.bumped_at_s(0), 1.8 / 0.3, 0.2);
  EXPECT_NEAR(w.pose(0).x_m, w.config().robot_radius_m, 0.01);
  EXPECT_FALSE(w.bumped_at_s(1));
  w.command(0, motion::inverse_kinematics(w.config().geometry, {0.3, 0}));
  const double x0 = w.pose(0).x_m;
  while (w.now_s() < 10) w.step();
  EXPECT_GT(w.pose(0).x_m, x0 + 0.5);
}

// The short forms of the benchmarks (fixed seeds): two robots at SNR 0 dB, RT60 0.5 s.
TEST(LinkInTheRoom, TwoRobotsAcknowledgedMessagesAtSnr0) {
  PairConfig c;
  c.messages = 6;
  c.snr_db = 0;
  c.rt60_s = 0.5;
  c.seed = 3;
  const LinkScore s = run_pair(c);
  SCOPED_TRACE(s.summary());
  EXPECT_EQ(s.sent, 6);
  EXPECT_EQ(s.delivered, 6);
  EXPECT_EQ(s.received_once, 6);
  EXPECT_EQ(s.received_twice, 0);
  EXPECT_EQ(s.self_decoded, 0);
  EXPECT_EQ(s.misdelivered, 0);
  EXPECT_GE(s.self_heard, 6u);  // every robot heard itself, and knew it
}

// Three robots calling at random times: nothing lost unreported, collisions <= 10 % of airtime.
TEST(LinkInTheRoom, ThreeRobotsAtRandomTimes) {
  CrowdConfig c;
  c.robots = 3;
  c.messages = 9;
  c.mean_interval_s = 15;  // the benchmark's load (a short run at a heavier load measures the
                           // luck of a few collisions, not the 10 % target)
  c.seed = 1;              // a seed whose run has collisions (5.6 % of the airtime)
  const LinkScore s = run_crowd(c);
  SCOPED_TRACE(s.summary());
  EXPECT_EQ(s.sent, 9);
  EXPECT_EQ(s.unreported, 0);
  EXPECT_EQ(s.delivered + s.failed, 9);
  EXPECT_EQ(s.received_twice, 0);
  EXPECT_EQ(s.self_decoded, 0);
  EXPECT_EQ(s.delivered_unheard, 0);
  EXPECT_LE(s.airtime.lost_fraction(), 0.10);
}
