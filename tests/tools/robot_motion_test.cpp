// The motion-control node of `argonaut robot` and its safety monitor, on an injected clock with
// a fake motor driver (no sleeps, no bus): every stop rule fires exactly at its threshold and
// reports its reason (a status message and an event), the e-stop and non-finite faults stay
// latched until a reset, and a bearing's wheel command is issued on arrival.
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "robot_bus.hpp"
#include "robot_motion.hpp"
#include "robot_safety.hpp"

using namespace argonaut;
using namespace argonaut::tools;
using motion::StopReason;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPeriod = 1.0 / 64;  // binary-exact: thresholds land exactly on ticks

/// Ideal wheels: the encoders integrate the last command; every call is recorded.
class FakeDriver final : public MotorDriver {
 public:
  void command(const motion::WheelSpeeds& w) noexcept override {
    wheels = w;
    ++counters_.commands_sent;
    last_was_stop = false;
  }
  void stop() noexcept override {
    wheels = {};
    ++counters_.stops;
    last_was_stop = true;
  }
  void poll(double now_s) noexcept override {
    if (have_t) {
      left += wheels.left_rad_s * (now_s - t);
      right += wheels.right_rad_s * (now_s - t);
    }
    t = now_s;
    have_t = true;
  }
  [[nodiscard]] std::optional<EncoderReading> encoders() const noexcept override {
    if (!have_t) return std::nullopt;
    return EncoderReading{poison ? kNaN : left, right, t};
  }
  [[nodiscard]] std::string fault() const override { return fault_text; }
  [[nodiscard]] MotorDriverCounters counters() const noexcept override { return counters_; }

  motion::WheelSpeeds wheels{};
  bool last_was_stop = false, poison = false, have_t = false;
  double left = 0, right = 0, t = 0;
  std::string fault_text;
  MotorDriverCounters counters_;
};

struct Rig {
  FakeDriver driver;
  MotionControlOptions options = [] {
    MotionControlOptions o;
    o.seek = true;
    o.control_period_s = kPeriod;
    o.safety.bearing_stale_s = 2.0;
    o.safety.heartbeat_stale_s = 0.5;
    return o;
  }();
  std::unique_ptr<MotionControl> node;
  std::vector<nlohmann::json> events;
  std::vector<motion::MotionStatusMsg> statuses;
  double now = 0;

  explicit Rig(bool seek = true) {
    options.seek = seek;
    node = std::make_unique<MotionControl>(options, driver);
    node->on_event = [this](const nlohmann::json& e) { events.push_back(e); };
    node->publish = [this](std::uint16_t subject, std::span<const std::byte> b) {
      if (subject == kSubjectMotionStatus) {
        const auto s = motion::decode_status(b);
        ASSERT_TRUE(s) << "the status message must decode";
        statuses.push_back(*s);
      }
    };
    node->start(now);
  }
  /// Ticks every control period up to t (heartbeats each tick unless told not to).
  void run_until(double t, bool heartbeats = true) {
    while (now + kPeriod <= t) {
      now += kPeriod;
      if (heartbeats) node->on_heartbeat(now);
      node->tick(now);
    }
  }
  direction::BearingEvent bearing(float azimuth_rad = 0.8f) const {
    direction::BearingEvent e;
    e.azimuth_robot_rad = azimuth_rad;
    e.azimuth_array_rad = azimuth_rad;
    e.confidence = 0.9f;
    e.level_db = -30;
    e.sample_rate_hz = 48000;
    return e;
  }
  /// A bearing heard 0.5 s ago, arriving now.
  void hear(float azimuth_rad = 0.8f) { node->on_bearing(bearing(azimuth_rad), now - 0.5, now); }
  [[nodiscard]] bool moving() const {
    return driver.wheels.left_rad_s != 0 || driver.wheels.right_rad_s != 0;
  }
  [[nodiscard]] std::string last_stop_event() const {
    for (auto it = events.rbegin(); it != events.rend(); ++it)
      if ((*it)["event"] == "stop") return (*it)["reason"].get<std::string>();
    return "";
  }
  /// The robot stopped for `reason`: the driver was told to stop, the status on the bus says
  /// why, the event log says why.
  void expect_stopped(StopReason reason) const {
    EXPECT_EQ(node->stop_reason(), reason) << motion::to_string(node->stop_reason());
    EXPECT_TRUE(driver.last_was_stop);
    EXPECT_FALSE(moving());
    ASSERT_FALSE(statuses.empty());
    EXPECT_EQ(statuses.back().reason, reason);
    EXPECT_TRUE(statuses.back().stopped);
    EXPECT_EQ(last_stop_event(), motion::to_string(reason));
  }
};

}  // namespace

TEST(Safety, RulesFireExactlyAtTheirThresholdsInPriorityOrder) {
  SafetyTimeouts t;
  t.bearing_stale_s = 2.0;
  t.heartbeat_stale_s = 0.5;
  Safety s(t);
  s.start(10.0);
  EXPECT_EQ(s.check(10.5, false), StopReason::none);  // exactly at the limit: fresh
  EXPECT_EQ(s.check(10.5001, false), StopReason::heartbeat_stale);
  s.heartbeat(10.5);
  EXPECT_EQ(s.check(10.6, true), StopReason::bearing_stale);  // moving, never a bearing
  EXPECT_EQ(s.check(10.6, false), StopReason::none);          // standing still: no matter
  s.bearing(10.6);
  EXPECT_EQ(s.check(10.6, true), StopReason::none);
  s.heartbeat(12.6);
  EXPECT_EQ(s.check(12.6, true), StopReason::none);
  EXPECT_EQ(s.check(12.6001, true), StopReason::bearing_stale);
  s.bearing(12.6);
  s.links_down(1);
  EXPECT_EQ(s.check(12.6, true), StopReason::link_lost);
  s.driver_fault(true);
  EXPECT_EQ(s.check(12.6, true), StopReason::driver_fault);
  s.non_finite(StopReason::non_finite_bearing);
  s.non_finite(StopReason::non_finite_pose);  // the first fault is the one reported
  EXPECT_EQ(s.check(12.6, true), StopReason::non_finite_bearing);
  s.engage_estop();
  EXPECT_EQ(s.check(12.6, true), StopReason::estop);
  s.reset();
  s.driver_fault(false);
  s.links_down(0);
  EXPECT_EQ(s.check(12.6, true), StopReason::none);
  EXPECT_EQ(s.check(kNaN, false), StopReason::non_finite_pose);
}

TEST(MotionSafety, StaleBearingStopsTheWheels) {
  Rig r;
  r.run_until(0.125);
  r.hear();
  r.run_until(0.5);
  ASSERT_TRUE(r.moving()) << "a bearing makes the seeker turn towards it";
  r.run_until(2.125);  // bearing at 0.125 s; stale after 2.0 s: still fresh at 2.125
  EXPECT_TRUE(r.moving());
  r.run_until(2.125 + kPeriod);
  r.expect_stopped(StopReason::bearing_stale);
  EXPECT_EQ(r.node->counters().seeker_restarts, 1u);
  r.run_until(3.0);  // it stays stopped for that reason until a fresh bearing
  r.expect_stopped(StopReason::bearing_stale);
  r.hear();
  r.run_until(3.25);
  EXPECT_TRUE(r.moving());
  EXPECT_EQ(r.node->stop_reason(), StopReason::none);
}

TEST(MotionSafety, StaleHeartbeatStopsTheWheels) {
  Rig r;
  r.run_until(0.125);
  r.hear();
  r.run_until(0.25);
  ASSERT_TRUE(r.moving());
  r.run_until(0.25 + 0.5, /*heartbeats=*/false);
  EXPECT_TRUE(r.moving()) << "0.5 s without a heartbeat is still fresh";
  r.run_until(0.25 + 0.5 + kPeriod, false);
  r.expect_stopped(StopReason::heartbeat_stale);
  // it clears once heartbeats come back (not latched)
  r.run_until(1.0);
  EXPECT_NE(r.node->stop_reason(), StopReason::heartbeat_stale);
}

TEST(MotionSafety, LostLinkStopsAtOnce) {
  Rig r;
  r.run_until(0.1);
  r.hear();
  r.run_until(0.3);
  ASSERT_TRUE(r.moving());
  const auto stops_before = r.driver.counters_.stops;
  const double t_down = r.now + kPeriod / 3;  // between two ticks
  r.node->on_links_down(1, t_down);
  r.expect_stopped(StopReason::link_lost);
  EXPECT_GT(r.driver.counters_.stops, stops_before);
  EXPECT_EQ(r.node->last_command_s(), t_down);
  r.run_until(0.6);
  r.expect_stopped(StopReason::link_lost);
  r.node->on_links_down(0, r.now);
  EXPECT_EQ(r.node->stop_reason(), StopReason::none);
}

TEST(MotionSafety, EStopIsLatchedUntilAnExplicitReset) {
  Rig r;
  r.run_until(0.1);
  r.hear();
  r.run_until(0.3);
  ASSERT_TRUE(r.moving());
  motion::EStopMsg m{motion::EStopAction::engage, motion::EStopReason::operator_request, 0x02000000,
                     1};
  r.node->on_estop(m, 0.31);
  r.expect_stopped(StopReason::estop);
  EXPECT_TRUE(r.statuses.back().estop_latched);
  // fresh bearings and heartbeats do not release it
  r.run_until(0.5);
  r.hear();
  r.run_until(3.0);
  r.hear();
  r.run_until(3.2);
  r.expect_stopped(StopReason::estop);
  m.action = motion::EStopAction::reset;
  r.node->on_estop(m, 3.21);
  EXPECT_NE(r.node->stop_reason(), StopReason::estop);
  EXPECT_FALSE(r.node->estop_latched());
  r.hear();  // seeking resumes on the next bearing
  r.run_until(3.5);
  EXPECT_TRUE(r.moving());
  EXPECT_EQ(r.node->counters().estops, 1u);
  EXPECT_EQ(r.node->counters().resets, 1u);
}

TEST(MotionSafety, NonFiniteBearingStopsAndLatches) {
  Rig r;
  r.run_until(0.1);
  r.hear();
  r.run_until(0.3);
  ASSERT_TRUE(r.moving());
  direction::BearingEvent e = r.bearing();
  e.azimuth_robot_rad = std::numeric_limits<float>::quiet_NaN();
  r.node->on_bearing(e, r.now - 0.5, r.now);
  r.expect_stopped(StopReason::non_finite_bearing);
  r.hear();
  r.run_until(0.6);
  r.expect_stopped(StopReason::non_finite_bearing);
  r.node->on_estop({motion::EStopAction::reset, motion::EStopReason::operator_request, 0, 2}, 0.61);
  EXPECT_EQ(r.node->stop_reason(), StopReason::none);
}

TEST(MotionSafety, NonFiniteEventTimeStops) {
  Rig r;
  r.run_until(0.1);
  r.node->on_bearing(r.bearing(), kNaN, r.now);
  r.expect_stopped(StopReason::non_finite_bearing);
}

TEST(MotionSafety, NonFinitePoseStops) {
  Rig r;
  r.run_until(0.1);
  r.hear();
  r.run_until(0.3);
  ASSERT_TRUE(r.moving());
  r.driver.poison = true;  // the left encoder reads NaN
  r.run_until(0.32);
  r.expect_stopped(StopReason::non_finite_pose);
  r.driver.poison = false;
  r.run_until(0.5);
  r.expect_stopped(StopReason::non_finite_pose);  // latched
}

TEST(MotionSafety, NonFiniteCommandStops) {
  Rig r;
  r.run_until(0.1);
  motion::WheelCommand c;
  c.wheels = {1.0, kNaN};
  r.node->command(c, 0.11);
  r.expect_stopped(StopReason::non_finite_command);
  EXPECT_EQ(r.driver.wheels.right_rad_s, 0.0) << "the NaN never reaches the driver";
}

TEST(MotionSafety, DriverFaultStops) {
  Rig r;
  r.run_until(0.1);
  r.hear();
  r.run_until(0.3);
  r.driver.fault_text = "no answer for 3 polls";
  r.run_until(0.32);
  r.expect_stopped(StopReason::driver_fault);
  r.driver.fault_text.clear();
  r.run_until(0.34);
  EXPECT_NE(r.node->stop_reason(), StopReason::driver_fault);
}

TEST(MotionSafety, ShutdownCommandsZero) {
  Rig r;
  r.run_until(0.1);
  r.hear();
  r.run_until(0.3);
  ASSERT_TRUE(r.moving());
  r.node->shutdown(0.31);
  r.expect_stopped(StopReason::shutdown);
  r.node->tick(0.4);  // nothing moves after a shutdown
  EXPECT_FALSE(r.moving());
}

TEST(MotionControl, IdleNeverMoves) {
  Rig r(/*seek=*/false);
  r.run_until(0.1);
  r.hear();
  r.run_until(0.5);
  EXPECT_FALSE(r.moving());
  EXPECT_EQ(r.node->stop_reason(), StopReason::idle);
  EXPECT_EQ(r.node->phase(), motion::MotionPhase::idle);
}

// Target: from a bearing arriving at the motion node to the next wheel command, at most one
// control period. The node commands on arrival, so on the injected clock it is exactly zero,
// wherever between two ticks the bearing lands.
TEST(MotionLatency, BearingToWheelCommandWithinOneControlPeriod) {
  for (double offset : {0.0, 0.001, 0.0099, kPeriod * 0.999}) {
    Rig r;
    r.run_until(0.2);
    const auto sent_before = r.driver.counters_.commands_sent;
    const double arrival = r.now + offset;
    r.node->on_bearing(r.bearing(), arrival - 0.5, arrival);
    EXPECT_GT(r.driver.counters_.commands_sent, sent_before) << "offset " << offset;
    EXPECT_TRUE(r.moving()) << "the command for the bearing went out on arrival";
    const double latency_s = r.node->last_command_s() - arrival;
    EXPECT_GE(latency_s, 0.0);
    EXPECT_LE(latency_s, kPeriod);
    EXPECT_EQ(latency_s, 0.0);
  }
}

TEST(MotionControl, PublishesOdometryFromTheEncoders) {
  Rig r;
  r.options.odometry_period_s = kPeriod;
  r.node = std::make_unique<MotionControl>(r.options, r.driver);
  r.node->start(0);
  std::vector<motion::OdometryMsg> odo;
  r.node->publish = [&](std::uint16_t subject, std::span<const std::byte> b) {
    if (subject == kSubjectOdometry) odo.push_back(*motion::decode_odometry(b));
  };
  r.run_until(0.1);
  r.hear(0.0f);  // straight ahead: it drives forward (with the 0.4 rad offset for baseline)
  r.run_until(2.0);
  ASSERT_GE(odo.size(), 15u);
  EXPECT_EQ(odo.back().t_s, 2.0);
  EXPECT_GT(std::hypot(odo.back().pose.x_m, odo.back().pose.y_m), 0.05);
  EXPECT_EQ(odo.back().left_rad, r.driver.left);
}

/// A motion node in teleop (the runtime's "teleop" behaviour: no seeker, no bearing watch).
std::unique_ptr<Rig> teleop_rig(double twist_valid_s = 0.5) {
  auto r = std::make_unique<Rig>(/*seek=*/false);
  r->options.teleop = true;
  r->options.twist_valid_s = twist_valid_s;
  r->options.safety.watch_bearing = false;
  r->node = std::make_unique<MotionControl>(r->options, r->driver);
  r->node->on_event = [p = r.get()](const nlohmann::json& e) { p->events.push_back(e); };
  r->node->publish = [p = r.get()](std::uint16_t subject, std::span<const std::byte> b) {
    if (subject == kSubjectMotionStatus) p->statuses.push_back(*motion::decode_status(b));
  };
  r->node->start(0);
  return r;
}

TEST(MotionTeleop, TwistDrivesForItsValidForThenStops) {
  auto r = teleop_rig(0.5);
  r->run_until(0.25);
  r->expect_stopped(StopReason::idle);
  const motion::DriveGeometry g = r->options.seeking.geometry;
  ASSERT_TRUE(r->node->twist(0.2, 0.5, r->now));
  // v = r (wl + wr) / 2, omega = r (wr - wl) / (2 a): the wheel speeds of that twist, at once
  EXPECT_NEAR(r->driver.wheels.left_rad_s, (0.2 - 0.5 * g.half_track_m) / g.wheel_radius_m, 1e-12);
  EXPECT_NEAR(r->driver.wheels.right_rad_s, (0.2 + 0.5 * g.half_track_m) / g.wheel_radius_m, 1e-12);
  EXPECT_EQ(r->node->stop_reason(), StopReason::none);
  const double t_twist = r->now;
  // No bearing ever came, yet no bearing_stale stop: teleop does not watch bearings.
  r->run_until(t_twist + 0.5 - kPeriod);
  EXPECT_TRUE(r->moving());
  EXPECT_GT(r->node->body_speed_m_s(), 0.19);
  EXPECT_NEAR(r->node->body_turn_rad_s(), 0.5, 1e-9);
  r->run_until(t_twist + 0.5);  // the valid-for ran out: stopped, reason idle
  r->expect_stopped(StopReason::idle);
}

TEST(MotionTeleop, ScaledToTheWheelLimitKeepingTheCurvature) {
  auto r = teleop_rig();
  const double limit = r->options.seeking.limits.max_rad_s;
  ASSERT_TRUE(r->node->twist(10.0, 5.0, 0));  // far beyond the wheels
  const motion::WheelSpeeds w = r->driver.wheels;
  EXPECT_NEAR(std::max(std::abs(w.left_rad_s), std::abs(w.right_rad_s)), limit, 1e-9);
  const motion::DriveGeometry g = r->options.seeking.geometry;
  const double v = g.wheel_radius_m * (w.left_rad_s + w.right_rad_s) / 2;
  const double omega = g.wheel_radius_m * (w.right_rad_s - w.left_rad_s) / (2 * g.half_track_m);
  EXPECT_NEAR(omega / v, 5.0 / 10.0, 1e-9);
}

TEST(MotionTeleop, EStopAndNaNStopAndStayStopped) {
  auto r = teleop_rig();
  r->run_until(0.1);
  motion::EStopMsg m;
  m.action = motion::EStopAction::engage;
  r->node->on_estop(m, r->now);
  EXPECT_TRUE(r->node->twist(0.2, 0, r->now));
  r->run_until(0.3);
  r->expect_stopped(StopReason::estop);
  m.action = motion::EStopAction::reset;
  r->node->on_estop(m, r->now);
  EXPECT_TRUE(r->node->twist(kNaN, 0, r->now));
  r->run_until(0.4);
  r->expect_stopped(StopReason::non_finite_command);
  EXPECT_TRUE(r->node->twist(0.2, 0, r->now));  // latched until a reset
  r->run_until(0.5);
  EXPECT_FALSE(r->moving());
}

TEST(MotionTeleop, RefusedOutsideTeleop) {
  Rig seek;
  EXPECT_FALSE(seek.node->twist(0.2, 0, 0));
  Rig idle(/*seek=*/false);
  EXPECT_FALSE(idle.node->twist(0.2, 0, 0));
  idle.run_until(0.2);
  EXPECT_FALSE(idle.moving());
}

TEST(RobotBus, HearingClockRoundTripAndRefusals) {
  std::array<std::byte, kHearingClockWireSize> b{};
  ASSERT_EQ(encode(HearingClock{12.5}, b), kHearingClockWireSize);
  ASSERT_TRUE(decode_hearing_clock(b));
  EXPECT_EQ(decode_hearing_clock(b)->stream_s, 12.5);
  auto bad = b;
  bad[1] = std::byte{2};
  EXPECT_FALSE(decode_hearing_clock(bad));
  EXPECT_FALSE(decode_hearing_clock(std::span<const std::byte>(b.data(), 11)));
  EXPECT_EQ(encode(HearingClock{-1.0}, b), kHearingClockWireSize);
  EXPECT_FALSE(decode_hearing_clock(b)) << "a negative stream time";
  EXPECT_EQ(encode(HearingClock{kNaN}, b), kHearingClockWireSize);
  EXPECT_FALSE(decode_hearing_clock(b));
}

// The audio clock placed on the motion node's clock by the least-delayed heartbeat: a bearing
// whose message started 1.5 s of audio before the latest heartbeat lands 1.5 s before it.
TEST(RobotBus, StreamClockMapUsesTheLeastDelayedHeartbeat) {
  StreamClockMap m;
  EXPECT_FALSE(m.known());
  EXPECT_EQ(m.to_local(3.0, 99.0), 99.0);  // no heartbeat yet: the arrival time
  m.heartbeat(10.25, 0.0, 2.0);            // audio at 2 s when we were at 10.25 s
  m.heartbeat(10.5, 0.125, 2.125);         // 125 ms late in a queue: offset 8.25 all the same
  m.heartbeat(11.5, 0.0, 2.5);             // a slow one (1 s of lag): ignored
  ASSERT_TRUE(m.known());
  EXPECT_EQ(m.to_local(1.0, 0.0), 9.25);
  m.heartbeat(10.5, 0.0, 2.5);  // a faster one: the offset shrinks to 8.0
  EXPECT_EQ(m.to_local(1.0, 0.0), 9.0);
  m.heartbeat(kNaN, 0.0, 1.0);  // refused
  EXPECT_EQ(m.to_local(1.0, 0.0), 9.0);
}
