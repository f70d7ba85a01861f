// Tracker identity and rotation compensation, bad input, the wire codec and the cue locator.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "argonaut/direction.hpp"
#include "synth.hpp"

namespace argonaut::direction {
namespace {

constexpr double kRate = 48000;
double err_deg(double a, double b) {
  return rad_to_deg(angle_distance(a, b));
}

audio::BlockView view_of(const audio::Buffer& b, std::vector<const float*>& ptrs) {
  ptrs.clear();
  for (const auto& ch : b.channel) ptrs.push_back(ch.data());
  return {std::span<const float* const>(ptrs.data(), ptrs.size()), b.frames(), b.sample_rate_hz};
}

Estimate hop(double t_s, std::initializer_list<Doa> doas, std::vector<Doa>& storage) {
  storage.assign(doas);
  Estimate e;
  e.sample_rate_hz = kRate;
  e.frame_samples = 0;
  e.first_frame = static_cast<std::int64_t>(t_s * kRate);
  e.doas = storage;
  return e;
}

TEST(Tracker, KeepsIdentitiesOfTwoSources) {
  Tracker tr(ArrayGeometry::square(0.15));
  std::vector<Doa> st;
  BearingEvent out[4];
  std::uint8_t id_a = 0, id_b = 0;
  for (int k = 0; k < 200; ++k) {
    const double t = k * 0.016;
    const float a = static_cast<float>(deg_to_rad(30 + 20 * t));  // moving 20 deg/s
    const float b = static_cast<float>(deg_to_rad(-100));
    // Alternate the order so identity does not depend on it.
    const auto e = k % 2 ? hop(t, {{a, 0.9f}, {b, 0.8f}}, st) : hop(t, {{b, 0.8f}, {a, 0.9f}}, st);
    const std::size_t n = tr.update(e, out);
    for (std::size_t i = 0; i < n; ++i) {
      const bool is_a = err_deg(out[i].azimuth_array_rad, a) < 5;
      const bool is_b = err_deg(out[i].azimuth_array_rad, b) < 5;
      ASSERT_TRUE(is_a || is_b) << k;
      std::uint8_t& id = is_a ? id_a : id_b;
      if (id == 0) id = out[i].track;
      EXPECT_EQ(out[i].track, id) << k;
    }
  }
  EXPECT_NE(id_a, id_b);
  EXPECT_EQ(tr.tracks_started(), 2u);
}

TEST(Tracker, NewIdentityAfterSilence) {
  Tracker tr(ArrayGeometry::square(0.15));
  std::vector<Doa> st;
  BearingEvent out[4];
  std::uint8_t first = 0, second = 0;
  for (int k = 0; k < 20; ++k)
    if (tr.update(hop(k * 0.016, {{0.5f, 0.9f}}, st), out) == 1) first = out[0].track;
  for (int k = 20; k < 80; ++k) (void)tr.update(hop(k * 0.016, {}, st), out);  // ~1 s silence
  for (int k = 80; k < 100; ++k)
    if (tr.update(hop(k * 0.016, {{0.5f, 0.9f}}, st), out) == 1) second = out[0].track;
  EXPECT_NE(first, 0);
  EXPECT_NE(second, 0);
  EXPECT_NE(first, second);
}

TEST(Tracker, CompensatesRobotRotation) {
  // A still source at 50 deg in the odometry frame; the robot turns at 90 deg/s; the array is
  // mounted at 10 deg yaw. The array sees 40 - yaw(t); the tracker must keep one identity, and
  // the robot-frame event must equal 50 - yaw(t).
  auto geo = ArrayGeometry::square(0.15);
  geo.set_mount({0.1, 0, deg_to_rad(10)});
  TrackerConfig cfg;
  cfg.accel_noise_rad_s2 = 0.2;  // expects still sources
  cfg.measurement_delay_s = 0;   // these hops see the array as it is at their time stamp
  Tracker tr(geo, cfg);
  std::vector<Doa> st;
  BearingEvent out[2];
  for (int k = 0; k < 300; ++k) {
    const double t = k * 0.016;
    const double yaw = deg_to_rad(90 * t);
    tr.add_yaw(t, yaw);
    const auto z = static_cast<float>(wrap_pi(deg_to_rad(40) - yaw));
    if (tr.update(hop(t, {{z, 0.9f}}, st), out) == 1) {
      EXPECT_LT(err_deg(out[0].azimuth_robot_rad, deg_to_rad(50) - yaw), 1.0) << k;
      EXPECT_LT(err_deg(out[0].azimuth_array_rad, z), 1.0) << k;
    }
  }
  EXPECT_EQ(tr.tracks_started(), 1u);
  ASSERT_EQ(tr.tracks().size(), 1u);
  EXPECT_LT(err_deg(tr.tracks()[0].azimuth_w_rad, deg_to_rad(50)), 0.5);
  EXPECT_NEAR(tr.tracks()[0].rate_rad_s, 0.0, 0.05);
}

// Issue 13: no bearing in silence. Diffuse noise gives SRP-PHAT peaks at confidence 0.3-0.75
// (a pair) at random azimuths; its level stays within +-1.5 dB of -40 dBFS. A source at
// -25 dBFS sounds from 1 s to 3 s. Every hop while it sounds must carry its bearing (after the
// 2 confirming hops), none from 0.3 s after it stops.
TEST(Tracker, NoBearingsInSilenceAndEveryHopWhileASourceSounds) {
  Tracker tr(ArrayGeometry::pair(0.2));
  std::vector<Doa> st;
  BearingEvent out[4];
  std::mt19937_64 rng(5);
  int sounding_hops = 0, sounding_events = 0, silent_events = 0, silent_hops = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = k * 0.016;
    const bool on = t >= 1.0 && t < 3.0;
    const double level = on ? -25 + test::unit_normal(rng) : -40 + 0.7 * test::unit_normal(rng);
    const auto noise_az =
        static_cast<float>(wrap_pi(2 * std::numbers::pi * test::unit_uniform(rng)));
    const auto noise_conf = static_cast<float>(0.3 + 0.45 * test::unit_uniform(rng));
    Estimate e = on ? hop(t, {{0.6f, 0.8f, 0.5f, true}}, st)
                    : hop(t, {{noise_az, noise_conf, 0.2f, true}}, st);
    e.level_db = static_cast<float>(level);
    const std::size_t n = tr.update(e, out);
    if (on && t >= 1.05) {
      ++sounding_hops;
      sounding_events += n > 0 && err_deg(out[0].azimuth_array_rad, 0.6) < 2;
    }
    if (t >= 3.3) ++silent_hops, silent_events += static_cast<int>(n);
  }
  EXPECT_TRUE(tr.noise_floor_known());
  EXPECT_NEAR(tr.noise_floor_db(), -40, 3);
  EXPECT_EQ(sounding_events, sounding_hops);
  EXPECT_GT(silent_hops, 100);
  EXPECT_EQ(silent_events, 0);
}

// Lag: the estimator's covariance averages over about measurement_delay_s, so a source moving
// at 90 deg/s is seen where it was then; the tracker reports where it is at the hop's time.
TEST(Tracker, ReportsAMovingSourceAtTheHopsTimeNotTheEstimatorsDelay) {
  TrackerConfig cfg;
  cfg.measurement_delay_s = 0.05;
  Tracker tr(ArrayGeometry::square(0.15), cfg);
  std::vector<Doa> st;
  BearingEvent out[2];
  std::vector<double> err;
  for (int k = 0; k < 300; ++k) {
    const double t = k * 0.016;
    const auto seen = static_cast<float>(wrap_pi(deg_to_rad(90 * (t - 0.05))));
    if (tr.update(hop(t, {{seen, 0.9f}}, st), out) == 1 && t > 1)
      err.push_back(rad_to_deg(wrap_pi(out[0].azimuth_array_rad - deg_to_rad(90 * t))));
  }
  ASSERT_GT(err.size(), 200u);
  std::sort(err.begin(), err.end());
  EXPECT_LT(std::abs(err[err.size() / 2]), 0.5);
  EXPECT_EQ(tr.tracks_started(), 1u);
  // for_estimator: the default estimator's mean covariance age (hop 16 ms, 60 ms time constant).
  EXPECT_NEAR(TrackerConfig::for_estimator(EstimatorConfig{}).measurement_delay_s, 0.052, 0.002);
}

TEST(Tracker, YawInterpolationUnwraps) {
  Tracker tr(ArrayGeometry::square(0.1));
  tr.add_yaw(0, deg_to_rad(170));
  tr.add_yaw(1, deg_to_rad(-170));
  EXPECT_NEAR(std::abs(tr.yaw_at(0.5)), std::numbers::pi, 1e-9);
  EXPECT_NEAR(tr.yaw_at(0.25), deg_to_rad(175), 1e-9);
}

// ---- bad input -------------------------------------------------------------------------

struct CountSink final : DoaSink {
  std::size_t estimates = 0, doas = 0;
  float max_conf = 0;
  std::vector<Doa> all;
  void on_estimate(const Estimate& e) noexcept override {
    ++estimates;
    doas += e.doas.size();
    for (const Doa& d : e.doas) max_conf = std::max(max_conf, d.confidence), all.push_back(d);
  }
};

TEST(BadInput, WrongChannelCountAndRate) {
  const auto geo = ArrayGeometry::square(0.15);
  SrpPhat est(geo);
  audio::Buffer three(3, 2048, kRate);
  std::vector<const float*> p;
  CountSink sink;
  EXPECT_EQ(est.process(view_of(three, p), sink), make_error_code(errc::wrong_channel_count));
  audio::Buffer slow(4, 2048, 44100);
  EXPECT_EQ(est.process(view_of(slow, p), sink), make_error_code(errc::sample_rate_mismatch));
  EXPECT_EQ(est.counters().refused_blocks, 2u);
  EXPECT_EQ(sink.estimates, 0u);
  EXPECT_THROW((void)est.locate(view_of(three, p), 0, 2048), std::invalid_argument);
  EXPECT_THROW((void)est.locate(view_of(slow, p), 0, 2048), std::invalid_argument);
  EXPECT_FALSE(make_error_code(errc::wrong_channel_count).message().empty());
  EXPECT_THROW(SrpPhat(geo, EstimatorConfig{.hop_samples = 0}), std::invalid_argument);
  EXPECT_THROW(SrpPhat(geo, EstimatorConfig{.band_high_hz = 30000}), std::invalid_argument);
  EXPECT_THROW((void)make_estimator("beamformer", geo), std::invalid_argument);
}

TEST(BadInput, SilenceGivesNoBearing) {
  const auto geo = ArrayGeometry::square(0.15);
  SrpPhat est(geo);
  audio::Buffer zero(4, 48000, kRate);
  std::vector<const float*> p;
  CountSink sink;
  ASSERT_FALSE(est.process(view_of(zero, p), sink));
  EXPECT_GT(sink.estimates, 0u);
  EXPECT_EQ(sink.doas, 0u);
  EXPECT_TRUE(est.locate(view_of(zero, p), 0, 48000).empty());
}

TEST(BadInput, DeadMicrophoneIsLeftOut) {
  const auto geo = ArrayGeometry::square(0.15);
  const double az = deg_to_rad(70);
  auto buf = test::plane_wave(geo, test::white(24000, 11), az, kRate);
  std::fill(buf.channel[2].begin(), buf.channel[2].end(), 0.0f);
  for (const char* name : {"SRP-PHAT", "GCC-PHAT", "NormMUSIC"}) {
    auto est = make_estimator(name, geo);
    std::vector<const float*> p;
    const auto doas = est->locate(view_of(buf, p), 0, buf.frames());
    ASSERT_FALSE(doas.empty()) << name;
    EXPECT_LT(err_deg(doas[0].azimuth_rad, az), 2.0) << name;
  }
  // A pair with one dead microphone: nothing.
  const auto pr = ArrayGeometry::pair(0.2);
  auto b2 = test::plane_wave(pr, test::white(24000, 12), az, kRate);
  std::fill(b2.channel[1].begin(), b2.channel[1].end(), 0.0f);
  SrpPhat est(pr);
  std::vector<const float*> p;
  EXPECT_TRUE(est.locate(view_of(b2, p), 0, b2.frames()).empty());
  CountSink sink;
  ASSERT_FALSE(est.process(view_of(b2, p), sink));
  EXPECT_EQ(sink.doas, 0u);
  EXPECT_GT(est.counters().dead_channel_hops, 0u);
}

TEST(BadInput, NanFramesGiveNothingAndDoNotPoison) {
  const auto geo = ArrayGeometry::square(0.15);
  const double az = deg_to_rad(-30);
  auto buf = test::plane_wave(geo, test::white(48000, 13), az, kRate);
  for (std::size_t i = 10000; i < 12000; ++i)
    buf.channel[1][i] = std::numeric_limits<float>::quiet_NaN();
  buf.channel[3][30000] = std::numeric_limits<float>::infinity();
  for (const char* name : {"SRP-PHAT", "GCC-PHAT", "NormMUSIC"}) {
    auto est = make_estimator(name, geo);
    std::vector<const float*> p;
    CountSink sink;
    ASSERT_FALSE(est->process(view_of(buf, p), sink));
    EXPECT_GT(est->counters().nan_frames, 0u);
    for (const Doa& d : sink.all) {
      EXPECT_TRUE(std::isfinite(d.azimuth_rad));
      if (d.confidence > 0.5f) {
        EXPECT_LT(err_deg(d.azimuth_rad, az), 5.0) << name;
      }
    }
    EXPECT_GT(sink.doas, 20u);
    const auto doas = est->locate(view_of(buf, p), 0, buf.frames());
    ASSERT_FALSE(doas.empty());
    EXPECT_LT(err_deg(doas[0].azimuth_rad, az), 2.0);
  }
}

TEST(BadInput, ClippedChannelsNeverConfidentlyWrong) {
  const auto geo = ArrayGeometry::square(0.15);
  const double az = deg_to_rad(120);
  auto buf = test::plane_wave(geo, test::white(48000, 14, 1.0f), az, kRate);
  for (auto& ch : buf.channel)
    for (float& v : ch) v = std::clamp(v * 4.0f, -1.0f, 1.0f);
  SrpPhat est(geo);
  std::vector<const float*> p;
  CountSink sink;
  ASSERT_FALSE(est.process(view_of(buf, p), sink));
  EXPECT_GT(est.counters().clipped_frames, 0u);
  for (const Doa& d : sink.all)
    if (d.confidence > 0.3f) {
      EXPECT_LT(err_deg(d.azimuth_rad, az), 10.0);
    }
  EXPECT_LE(sink.max_conf, 0.5f);  // clipping halves the confidence
}

TEST(BadInput, DiffuseNoiseAloneIsNotConfident) {
  const auto geo = ArrayGeometry::circle(8, 0.1);
  const auto noise = audio::diffuse_noise(geo.mics(), 48000, kRate, 15);
  SrpPhat est(geo);
  std::vector<const float*> p;
  CountSink sink;
  ASSERT_FALSE(est.process(view_of(noise, p), sink));
  EXPECT_LT(sink.max_conf, 0.5f);
}

// ---- wire -----------------------------------------------------------------------------

TEST(Wire, RoundTripAndRejects) {
  BearingEvent e;
  e.first_frame = 123456789012;
  e.sample_rate_hz = 48000;
  e.has_t = true;
  e.t = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(987654321));
  e.azimuth_array_rad = -1.25f;
  e.azimuth_robot_rad = 3.14159f;
  e.confidence = 0.75f;
  e.track = 42;
  e.mirrored = true;
  e.level_db = -23.5f;
  std::byte buf[64];
  ASSERT_EQ(encode(e, buf), kBearingWireSize);
  const auto d = decode(std::span<const std::byte>(buf, kBearingWireSize));
  ASSERT_TRUE(d);
  EXPECT_EQ(d->first_frame, e.first_frame);
  EXPECT_EQ(d->sample_rate_hz, e.sample_rate_hz);
  EXPECT_EQ(d->t, e.t);
  EXPECT_EQ(d->azimuth_array_rad, e.azimuth_array_rad);
  EXPECT_EQ(d->azimuth_robot_rad, e.azimuth_robot_rad);
  EXPECT_EQ(d->confidence, e.confidence);
  EXPECT_EQ(d->track, e.track);
  EXPECT_TRUE(d->mirrored);
  EXPECT_EQ(d->level_db, e.level_db);
  EXPECT_EQ(encode(e, std::span<std::byte>(buf, 10)), 0u);
  EXPECT_FALSE(decode(std::span<const std::byte>(buf, kBearingWireSize - 1)));
  std::byte bad[kBearingWireSize];
  for (std::size_t i = 0; i < kBearingWireSize; ++i) {
    std::copy_n(buf, kBearingWireSize, bad);
    bad[i] ^= std::byte{0xFF};
    const auto r = decode(bad);
    if (i <= 2) {
      EXPECT_FALSE(r) << i;  // magic, version, flags
    }
    if (r) {
      EXPECT_TRUE(std::isfinite(r->azimuth_array_rad));
      EXPECT_LE(std::abs(r->azimuth_array_rad), 3.1416f);
      EXPECT_GE(r->confidence, 0.0f);
      EXPECT_LE(r->confidence, 1.0f);
    }
  }
}

// ---- cue ------------------------------------------------------------------------------

TEST(Cue, LocatesOverExactlyTheSpanAndTones) {
  const auto geo = ArrayGeometry::square(0.15);
  std::vector<float> tones;
  const auto msg = test::tone_sequence(10, 0.04, 1500, 3500, kRate, 21, &tones);
  const double az_msg = deg_to_rad(-60), az_other = deg_to_rad(100);
  // The message from -60 deg in [24000, 24000 + len); a louder noise from 100 deg elsewhere.
  auto a = test::plane_wave(geo, msg, az_msg, kRate, 343.2, 0, 0);
  auto other = test::plane_wave(geo, test::white(96000, 22, 0.3f), az_other, kRate, 343.2, 0, 0);
  audio::Buffer mix(4, 96000, kRate);
  for (std::size_t c = 0; c < 4; ++c)
    for (std::size_t i = 0; i < 96000; ++i) {
      const bool in_msg = i >= 24000 && i - 24000 < a.frames();
      mix.channel[c][i] =
          (in_msg ? a.channel[c][i - 24000] : 0.0f) +
          ((i < 20000 || i > 24000 + a.frames() + 4000) ? other.channel[c][i] : 0.0f);
    }
  Cue cue;
  cue.first_frame = 1'000'000 + 24000;
  cue.end_frame = cue.first_frame + static_cast<std::int64_t>(a.frames());
  cue.sample_rate_hz = kRate;
  cue.band_low_hz = 1400;
  cue.band_high_hz = 3600;
  cue.tone_count = tones.size();
  std::copy(tones.begin(), tones.end(), cue.tones_hz);
  auto g2 = geo;
  g2.set_mount({0, 0, deg_to_rad(90)});
  CueLocator loc(g2, CueLocator::default_config(kRate));
  const auto b = loc.locate(mix, cue, 1'000'000);
  ASSERT_TRUE(b);
  EXPECT_LT(err_deg(b->azimuth_array_rad, az_msg), 3.0);
  EXPECT_LT(err_deg(b->azimuth_robot_rad, az_msg + deg_to_rad(90)), 3.0);
  EXPECT_EQ(b->first_frame, cue.first_frame);
  EXPECT_GT(b->confidence, 0.5f);
  // Without tones (band only) as well.
  cue.tone_count = 0;
  const auto b2 = locate_cue(mix, cue, geo, 1'000'000);
  ASSERT_TRUE(b2);
  EXPECT_LT(err_deg(b2->azimuth_array_rad, az_msg), 3.0);
  // Errors: span outside the audio, rate mismatch.
  Cue far = cue;
  far.first_frame = 0;
  far.end_frame = 100;
  EXPECT_THROW((void)loc.locate(mix, far, 1'000'000), std::invalid_argument);
  Cue rate = cue;
  rate.sample_rate_hz = 44100;
  EXPECT_THROW((void)loc.locate(mix, rate, 1'000'000), std::invalid_argument);
}

}  // namespace
}  // namespace argonaut::direction
