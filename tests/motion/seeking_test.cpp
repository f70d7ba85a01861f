#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "argonaut/motion.hpp"

using namespace argonaut;
using namespace argonaut::motion;

namespace {
struct SeekRun {
  Pose final_pose;
  SeekingCounters counters;
  bool stopped;
  double max_wheel;
};

SeekRun run_seek(bool inject_bad, std::optional<double> level_db = std::nullopt,
                 unsigned seed = 5) {
  SeekingConfig cfg;
  cfg.geometry = {0.05, 0.15};
  cfg.limits = {20};
  cfg.source_level_db = level_db;
  SoundSeeking seek(cfg);
  const Point src{3.0, 2.0};
  Pose truth{};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.02);
  const double dt = cfg.control_period_s;
  SeekRun out{};
  WheelCommand cmd{};
  for (int k = 0; k < 3000; ++k) {
    const double t = k * dt;
    if (k % 25 == 0) {
      direction::BearingEvent ev;
      ev.sample_rate_hz = 48000;
      ev.first_frame = static_cast<std::int64_t>(std::llround(t * 48000));
      const double az = std::atan2(src.y_m - truth.y_m, src.x_m - truth.x_m) - truth.theta_rad;
      ev.azimuth_robot_rad = static_cast<float>(wrap_angle_rad(az + noise(rng)));
      ev.confidence = 0.9f;
      ev.level_db = static_cast<float>(
          -20 * std::log10(std::hypot(src.x_m - truth.x_m, src.y_m - truth.y_m)));
      cmd = seek.update(ev, truth, t);
      if (inject_bad && k % 100 == 0) {
        direction::BearingEvent bad = ev;
        bad.azimuth_robot_rad = static_cast<float>(wrap_angle_rad(az + 1.5));  // contradictory
        (void)seek.update(bad, truth, t);
        direction::BearingEvent weak = ev;
        weak.confidence = 0.05f;
        (void)seek.update(weak, truth, t);
        direction::BearingEvent old = ev;
        old.first_frame -= 48000 * 5;  // five seconds old
        (void)seek.update(old, truth, t);
      }
    }
    cmd = seek.step(truth, t);
    out.max_wheel = std::max(
        {out.max_wheel, std::abs(cmd.wheels.left_rad_s), std::abs(cmd.wheels.right_rad_s)});
    truth = integrate_constant(cfg.geometry, truth, cmd.wheels, dt);
    if (cmd.stop) break;
  }
  out.final_pose = truth;
  out.counters = seek.counters();
  out.stopped = cmd.stop;
  return out;
}
}  // namespace

TEST(MotionSeeking, DrivesToTheSourceAndStopsAtStandOff) {
  const SeekRun r = run_seek(false);
  EXPECT_TRUE(r.stopped);
  const double d = std::hypot(3.0 - r.final_pose.x_m, 2.0 - r.final_pose.y_m);
  EXPECT_NEAR(d, 0.5, 0.2);
  EXPECT_GT(r.counters.replans, 0u);
  EXPECT_LE(r.max_wheel, 20.0);
}

TEST(MotionSeeking, RejectsStaleWeakAndContradictoryBearings) {
  const SeekRun r = run_seek(true);
  EXPECT_TRUE(r.stopped);
  EXPECT_GT(r.counters.stale, 0u);
  EXPECT_GT(r.counters.low_confidence, 0u);
  EXPECT_GT(r.counters.contradictory, 0u);
  const double d = std::hypot(3.0 - r.final_pose.x_m, 2.0 - r.final_pose.y_m);
  EXPECT_NEAR(d, 0.5, 0.2);
}

TEST(MotionSeeking, StandOffAccuracyOverNoiseSeeds) {
  // 0.02 rad bearing noise, 12 noise seeds, a bearing every 0.5 s: bearing-only triangulation
  // stops within 0.5 m of the set distance, 0.26 m RMS; with the source level known (ranging)
  // within 3 cm. These are the real bounds of the issue 14 behaviour (robust, age-weighted rays:
  // ray_memory_s), which trades this scenario (was 0.25 m / 0.12 m RMS with every ray kept
  // forever) for odometry that drifts and one call per 3 s: HomesStraightWithoutLoops and
  // tools/bench-homing.sh; docs/MOTION.md "Homing".)
  double se = 0, worst = 0, worst_ranged = 0;
  const int n = 12;
  for (int s = 1; s <= n; ++s) {
    const SeekRun r = run_seek(false, std::nullopt, static_cast<unsigned>(s));
    EXPECT_TRUE(r.stopped) << "seed " << s;
    const double e = std::hypot(3.0 - r.final_pose.x_m, 2.0 - r.final_pose.y_m) - 0.5;
    se += e * e;
    worst = std::max(worst, std::abs(e));
    const SeekRun q = run_seek(false, 0.0, static_cast<unsigned>(s));
    EXPECT_TRUE(q.stopped) << "seed " << s;
    worst_ranged = std::max(
        worst_ranged, std::abs(std::hypot(3.0 - q.final_pose.x_m, 2.0 - q.final_pose.y_m) - 0.5));
  }
  EXPECT_LE(std::sqrt(se / n), 0.26);
  EXPECT_LE(worst, 0.5);
  EXPECT_LE(worst_ranged, 0.03);
}

TEST(MotionSeeking, RangesFromLevelWhenSourceLevelKnown) {
  const SeekRun r = run_seek(false, 0.0);
  EXPECT_TRUE(r.stopped);
  EXPECT_NEAR(std::hypot(3.0 - r.final_pose.x_m, 2.0 - r.final_pose.y_m), 0.5, 0.03);
}

TEST(MotionSeeking, BadConfigThrows) {
  SeekingConfig c;
  c.stop_distance_m = 0;
  EXPECT_THROW(SoundSeeking{c}, std::invalid_argument);
  c = SeekingConfig{};
  c.cruise_m_s = 100;
  EXPECT_THROW(SoundSeeking{c}, std::invalid_argument);
}

// ---- homing that goes straight (issue 14): bearings every 3 s as the product hears them ------
namespace {
struct HomingRun {
  double final_distance_m = 0, path_m = 0, turning_rad = 0, initial_turn_rad = 0;
  double min_distance_m = 1e9;
  bool stopped = false;
};

// The source at (4, 1); the robot from (0, 0) with `heading`; a bearing (noise 1 degree) from the
// TRUE pose every 3 s, heard 1.6 s after its start (the call's airtime), with the ODOMETRY pose at
// its start; the right wheel 1 % larger than the odometry assumes (heading drift).
HomingRun run_homing(double heading_rad, unsigned seed) {
  SeekingConfig cfg;
  cfg.geometry = {0.05, 0.15};
  cfg.limits = {20};
  cfg.max_age_s = 1.62 + 1.5;  // as seek_world: a bearing is known once the call has ended
  SoundSeeking seek(cfg);
  const Point src{4.0, 1.0};
  Pose truth{0, 0, heading_rad};
  Odometry odo(cfg.geometry, truth);
  double phi_l = 0, phi_r = 0;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 1.0 * M_PI / 180);
  const double dt = cfg.control_period_s;
  HomingRun out;
  out.initial_turn_rad = std::abs(wrap_angle_rad(std::atan2(1.0, 4.0) - heading_rad));
  struct Pending {
    double t_s, az;
    Pose odo;
  };
  std::vector<Pending> pending;
  for (int k = 0; k < 3000; ++k) {
    const double t = k * dt;
    if (k % 150 == 25) {  // a call starts
      const double az = std::atan2(src.y_m - truth.y_m, src.x_m - truth.x_m) - truth.theta_rad;
      pending.push_back({t, wrap_angle_rad(az + noise(rng)), odo.pose()});
    }
    if (!pending.empty() && t >= pending.front().t_s + 1.62) {  // ... and is heard out
      direction::BearingEvent ev;
      ev.sample_rate_hz = 48000;
      ev.first_frame = static_cast<std::int64_t>(std::llround(pending.front().t_s * 48000));
      ev.azimuth_robot_rad = static_cast<float>(pending.front().az);
      ev.confidence = 0.95f;
      (void)seek.update(ev, pending.front().odo, t);
      pending.erase(pending.begin());
    }
    const WheelCommand cmd = seek.step(odo.pose(), t);
    const Pose before = truth;
    truth = integrate_constant({1.0, 0.15}, truth,
                               {0.05 * cmd.wheels.left_rad_s, 0.0505 * cmd.wheels.right_rad_s}, dt);
    phi_l += cmd.wheels.left_rad_s * dt, phi_r += cmd.wheels.right_rad_s * dt;
    odo.update(phi_l, phi_r);
    out.path_m += std::hypot(truth.x_m - before.x_m, truth.y_m - before.y_m);
    out.turning_rad += std::abs(wrap_angle_rad(truth.theta_rad - before.theta_rad));
    out.min_distance_m =
        std::min(out.min_distance_m, std::hypot(src.x_m - truth.x_m, src.y_m - truth.y_m));
    if (cmd.stop) {
      out.stopped = true;
      break;
    }
  }
  out.final_distance_m = std::hypot(src.x_m - truth.x_m, src.y_m - truth.y_m);
  return out;
}
}  // namespace

// Replaces nothing: the older tests above keep the behaviour with frequent bearings. This one
// holds issue 14's targets with the product's call rate, from eight headings and two noise seeds.
TEST(MotionSeeking, HomesStraightWithoutLoops) {
  const double to_drive = std::hypot(4.0, 1.0) - 0.5;
  for (unsigned seed : {1u, 2u})
    for (int h = 0; h < 8; ++h) {
      const double heading = -M_PI + h * M_PI / 4;
      const HomingRun r = run_homing(heading, seed);
      SCOPED_TRACE("heading " + std::to_string(heading) + " seed " + std::to_string(seed));
      EXPECT_TRUE(r.stopped);
      EXPECT_LE(std::abs(r.final_distance_m - 0.5), 0.3);
      EXPECT_LE(r.path_m / to_drive, 1.3);
      EXPECT_LE(r.turning_rad, r.initial_turn_rad + M_PI);
      EXPECT_GE(r.min_distance_m, 0.2);  // never within the robot's radius of the source
    }
}

// The first bearing turns the robot toward the source at once (the first command after it).
TEST(MotionSeeking, FirstBearingTurnsTowardTheSource) {
  for (double deg : {-170.0, -90.0, -30.0, -5.0, 5.0, 30.0, 90.0, 170.0}) {
    SeekingConfig cfg;
    cfg.geometry = {0.05, 0.15};
    cfg.limits = {20};
    cfg.max_age_s = 3;
    SoundSeeking seek(cfg);
    (void)seek.step(Pose{}, 0.0);
    direction::BearingEvent ev;
    ev.sample_rate_hz = 48000;
    ev.first_frame = 0;
    ev.azimuth_robot_rad = static_cast<float>(deg * M_PI / 180);
    ev.confidence = 0.95f;
    (void)seek.update(ev, Pose{}, 1.62);
    const WheelCommand c = seek.step(Pose{}, 1.64);
    EXPECT_GT((c.wheels.right_rad_s - c.wheels.left_rad_s) * deg, 0) << deg << " deg";
  }
}
