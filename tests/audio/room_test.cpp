// The shoebox room: RT60, direct path against distance / c and 1/r, tail coherence, Doppler.
#include <gtest/gtest.h>
#include <argonaut/audio/channel_sim.hpp>

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "test_util.hpp"

using namespace argonaut::audio;

namespace {

double dist(const Vec3& a, const Vec3& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) +
                   (a.z - b.z) * (a.z - b.z));
}

}  // namespace

TEST(Room, ReflectionCoefficientFollowsEyring) {
  RoomConfig cfg;
  cfg.rt60_s = 0.6;
  const ShoeboxRoom room(cfg);
  const double v = 90, s = 2 * (30 + 15 + 18);
  const double alpha = 1 - std::exp(-24 * std::log(10.0) * v / (343 * s * 0.6));
  EXPECT_NEAR(room.reflection_coefficient(), std::sqrt(1 - alpha), 1e-12);
  EXPECT_THROW(ShoeboxRoom(RoomConfig{{0, 1, 1}}), std::invalid_argument);
  RoomConfig neg;
  neg.rt60_s = -1;
  EXPECT_THROW((ShoeboxRoom{neg}), std::invalid_argument);
  const std::vector<Vec3> outside{{7, 1, 1}};
  EXPECT_THROW((void)room.impulse_responses({1, 1, 1}, outside, 16000), std::invalid_argument);
}

class Rt60 : public ::testing::TestWithParam<double> {};

TEST_P(Rt60, MeasuredWithin10PercentOfTheSetValue) {
  RoomConfig cfg;
  cfg.rt60_s = GetParam();
  cfg.seed = 3;
  const ShoeboxRoom room(cfg);
  const std::vector<Vec3> mics{{4.2, 3.1, 1.6}, {4.3, 3.1, 1.6}};
  const auto t0 = std::chrono::steady_clock::now();
  const auto irs = room.impulse_responses({1.5, 1.2, 1.3}, mics, 48000);
  const double build_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("RT60 %.1f s: 2-mic response built in %.3f s, %zu samples\n", cfg.rt60_s, build_s,
              irs[0].size());
  for (const auto& ir : irs) {
    const double measured = measure_rt60(ir, 48000);
    std::printf("  measured RT60 %.3f s\n", measured);
    EXPECT_NEAR(measured, cfg.rt60_s, 0.1 * cfg.rt60_s) << "measured " << measured;
  }
}

INSTANTIATE_TEST_SUITE_P(Room, Rt60, ::testing::Values(0.3, 0.6, 1.0));

TEST(Room, MeasureRt60OfASyntheticDecay) {
  std::vector<float> ir(48000);
  std::mt19937_64 rng(1);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (std::size_t i = 0; i < ir.size(); ++i)
    ir[i] = n(rng) * static_cast<float>(
                         std::exp(-3 * std::log(10.0) * static_cast<double>(i) / 48000.0 / 0.5));
  EXPECT_NEAR(measure_rt60(ir, 48000), 0.5, 0.02);
  EXPECT_EQ(measure_rt60(std::vector<float>(100, 0.0f), 48000), 0.0);
}

TEST(Room, DirectPathDelayAndLevelMatchDistanceOverCAndOneOverR) {
  RoomConfig with;
  with.rt60_s = 0.4;
  RoomConfig without = with;
  without.direct_path = false;
  const Vec3 src{1.0, 1.3, 1.2};
  const std::vector<Vec3> mics{{3.7, 2.2, 1.5}, {5.1, 4.0, 0.7}, {1.2, 1.4, 1.25}};
  const double fs = 48000;
  const auto a = ShoeboxRoom(with).impulse_responses(src, mics, fs);
  const auto b = ShoeboxRoom(without).impulse_responses(src, mics, fs);
  for (std::size_t m = 0; m < mics.size(); ++m) {
    ASSERT_EQ(a[m].size(), b[m].size());
    double sum = 0, moment = 0, peak = 0;
    std::size_t at = 0;
    for (std::size_t i = 0; i < a[m].size(); ++i) {
      const double d = static_cast<double>(a[m][i]) - b[m][i];  // only the direct sound differs
      sum += d;
      moment += d * static_cast<double>(i);
      if (std::abs(d) > peak) peak = std::abs(d), at = i;
    }
    const double r = dist(src, mics[m]);
    EXPECT_NEAR(sum, 1.0 / r, 1e-3 / r) << "mic " << m;
    EXPECT_NEAR(moment / sum, r / 343.0 * fs, 0.05) << "mic " << m;
    EXPECT_EQ(at, static_cast<std::size_t>(std::llround(r / 343.0 * fs))) << "mic " << m;
  }
  // Free field: exactly the direct sound.
  RoomConfig free_field;
  free_field.rt60_s = 0;
  const auto f = ShoeboxRoom(free_field).impulse_responses(src, mics, fs);
  for (std::size_t m = 0; m < mics.size(); ++m) {
    double sum = 0, energy_after = 0;
    const auto direct = static_cast<std::size_t>(dist(src, mics[m]) / 343.0 * fs);
    for (std::size_t i = 0; i < f[m].size(); ++i) {
      sum += f[m][i];
      if (i > direct + 40) energy_after += f[m][i] * f[m][i];
    }
    EXPECT_NEAR(sum, 1.0 / dist(src, mics[m]), 1e-4);
    EXPECT_EQ(energy_after, 0.0);
  }
}

TEST(Room, FirstReflectionFromTheFloorArrivesOnTime) {
  RoomConfig cfg;
  cfg.rt60_s = 0.3;
  cfg.max_order = 1;
  cfg.direct_path = false;
  const Vec3 src{2, 2.5, 1.0};
  const std::vector<Vec3> mics{{4, 2.5, 1.0}};
  const auto ir = ShoeboxRoom(cfg).impulse_responses(src, mics, 48000)[0];
  // Floor image at z = -1: distance sqrt(4 + 4); earliest first-order image.
  const double r = std::sqrt(8.0);
  std::size_t at = 0;
  for (std::size_t i = 0; i < ir.size(); ++i)
    if (std::abs(ir[i]) > std::abs(ir[at])) at = i;
  EXPECT_EQ(at, static_cast<std::size_t>(std::llround(r / 343 * 48000)));
  // The peak sample of the windowed-sinc impulse (reflections are high-passed at 50 Hz, which
  // leaves the peak within 1 %).
  const double t = static_cast<double>(at) - r / 343 * 48000;
  const double h = 0.5 * (1 + std::cos(std::numbers::pi * t / 32)) *
                   std::sin(std::numbers::pi * t) / (std::numbers::pi * t);
  EXPECT_NEAR(ir[at], ShoeboxRoom(cfg).reflection_coefficient() / r * h, 0.01 / r);
}

TEST(Room, TailCoherenceFollowsTheDiffuseField) {
  RoomConfig cfg;
  cfg.rt60_s = 1.0;
  const ShoeboxRoom room(cfg);
  const std::vector<Vec3> mics{{3.0, 2.5, 1.2}, {3.1, 2.5, 1.2}, {4.0, 2.5, 1.2}};
  const double fs = 16000;
  const auto irs = room.impulse_responses({1.2, 1.0, 1.4}, mics, fs);
  // The late part, after the hand-over (0.3 s at most): 0.35 .. 0.85 s.
  const std::size_t b = static_cast<std::size_t>(0.35 * fs), n = static_cast<std::size_t>(0.5 * fs);
  auto coherence = [&](std::size_t i, std::size_t j, double lo, double hi) {
    std::complex<double> xy = 0;
    double xx = 0, yy = 0;
    // Normalise out the decay with the envelope exp(+ln(1e3) t / RT60).
    std::vector<float> x(n), y(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double env = std::exp(3 * std::log(10.0) * (static_cast<double>(k) / fs));
      x[k] = static_cast<float>(irs[i][b + k] * env);
      y[k] = static_cast<float>(irs[j][b + k] * env);
    }
    for (double f = lo; f <= hi; f += 2) {
      const auto X = test::dtft(x, fs, f), Y = test::dtft(y, fs, f);
      xy += X * std::conj(Y);
      xx += std::norm(X);
      yy += std::norm(Y);
    }
    return xy.real() / std::sqrt(xx * yy);
  };
  auto sinc = [](double f, double d) {
    const double kd = 2 * std::numbers::pi * f * d / 343;
    return std::sin(kd) / kd;
  };
  // 10 cm apart at 300-700 Hz: sinc(kd) ~ 0.87 on average; 1 m apart: ~0.
  EXPECT_NEAR(coherence(0, 1, 300, 700), sinc(500, 0.1), 0.12);
  EXPECT_NEAR(coherence(0, 2, 300, 700), 0.0, 0.2);
  // 10 cm at 1.5-2 kHz: first zero of the sinc at 1715 Hz.
  EXPECT_NEAR(coherence(0, 1, 1500, 2000), 0.0, 0.2);
}

TEST(Room, RenderIsConvolutionWithTheResponse) {
  RoomConfig cfg;
  cfg.rt60_s = 0.2;
  const ShoeboxRoom room(cfg);
  const std::vector<Vec3> mics{{3, 2, 1}, {3.1, 2, 1}};
  Buffer impulse(1, 100, 16000);
  impulse.channel[0][10] = 1.0f;
  const Buffer out = room.render(impulse, {1, 1, 1}, mics);
  const auto irs = room.impulse_responses({1, 1, 1}, mics, 16000);
  ASSERT_EQ(out.channels(), 2u);
  ASSERT_EQ(out.frames(), 100 + irs[0].size() - 1);
  for (std::size_t m = 0; m < 2; ++m)
    for (std::size_t i = 0; i < irs[m].size(); ++i)
      ASSERT_NEAR(out.channel[m][i + 10], irs[m][i], 1e-5);
}

TEST(Room, DopplerOfASourceApproachingAndReceding) {
  RoomConfig cfg;
  cfg.rt60_s = 0;  // free field: the direct path alone
  const ShoeboxRoom room(cfg);
  const double fs = 16000, f = 2000, v = 10, c = 343;
  const Buffer tone = test::tone(f, 2.0, fs, 0.5);
  const std::vector<Vec3> mics{{0, 0, 0}};
  // Approaching along x from 30 m at 10 m/s; then receding.
  const std::vector<Waypoint> in{{0, {30, 0, 0}}, {2, {10, 0, 0}}};
  const std::vector<Waypoint> out{{0, {10, 0, 0}}, {2, {30, 0, 0}}};
  const Buffer a = room.render_moving(tone, in, mics);
  const Buffer r = room.render_moving(tone, out, mics);
  // The middle of the received tone (it arrives 58-88 ms late).
  const auto seg_a = std::span(a.channel[0]).subspan(static_cast<std::size_t>(0.6 * fs), 12000);
  const auto seg_r = std::span(r.channel[0]).subspan(static_cast<std::size_t>(0.6 * fs), 12000);
  EXPECT_NEAR(test::peak_frequency(seg_a, fs, 1800, 2200), f / (1 - v / c), 1.0);
  EXPECT_NEAR(test::peak_frequency(seg_r, fs, 1800, 2200), f / (1 + v / c), 1.0);
  // Level follows 1/r: at t = 1 s of emission the source is at 20 m.
  const double t_rx = 1.0 + 20.0 / c;
  const auto around =
      std::span(a.channel[0]).subspan(static_cast<std::size_t>(t_rx * fs) - 400, 800);
  EXPECT_NEAR(test::rms(around) * std::sqrt(2.0), 0.5 / 20, 0.5 / 20 * 0.03);
}

TEST(Room, StationaryPathRendersLikeAFixedSource) {
  RoomConfig cfg;
  cfg.rt60_s = 0.25;
  const ShoeboxRoom room(cfg);
  const std::vector<Vec3> mics{{3, 2, 1}, {3.15, 2, 1}};
  const Buffer sig = test::tone(700, 0.3, 16000, 0.5);
  const std::vector<Waypoint> still{{0, {1, 1, 1}}, {1, {1, 1, 1}}};
  const Buffer moving = room.render_moving(sig, still, mics);
  const Buffer fixed = room.render(sig, {1, 1, 1}, mics);
  ASSERT_GE(moving.frames(), fixed.frames());
  for (std::size_t m = 0; m < 2; ++m) {
    double err = 0, ref = 0;
    for (std::size_t i = 0; i < fixed.frames(); ++i) {
      err += std::pow(moving.channel[m][i] - fixed.channel[m][i], 2);
      ref += std::pow(fixed.channel[m][i], 2);
    }
    EXPECT_LT(err / ref, 1e-5) << "mic " << m;
  }
  EXPECT_THROW((void)room.render_moving(sig, std::vector<Waypoint>{}, mics), std::invalid_argument);
  const std::vector<Waypoint> backwards{{1, {1, 1, 1}}, {0, {2, 1, 1}}};
  EXPECT_THROW((void)room.render_moving(sig, backwards, mics), std::invalid_argument);
}
