#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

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
  // 0.02 rad bearing noise, 12 noise seeds: bearing-only triangulation (Gauss-Newton on
  // the bearing residuals) stops within 0.25 m of the set distance, 0.12 m RMS; with the
  // source level known (ranging) within 3 cm. (The old pseudo-linear estimate: 0.16 m RMS.)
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
  EXPECT_LE(std::sqrt(se / n), 0.12);
  EXPECT_LE(worst, 0.25);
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
