// simulate(): composition, SNR definition, determinism.
#include <gtest/gtest.h>
#include <argonaut/audio/channel_sim.hpp>

#include <cmath>
#include <stdexcept>

#include "test_util.hpp"

using namespace argonaut::audio;

namespace {

ChannelConfig free_field_config() {
  ChannelConfig cfg;
  cfg.output_rate_hz = 16000;
  cfg.mics = {{3.0, 2.5, 1.0}};
  cfg.lead_in_s = 0.25;
  cfg.lead_out_s = 0.25;
  return cfg;
}

}  // namespace

TEST(Simulate, FreeFieldDelayGainAndLength) {
  ChannelConfig cfg = free_field_config();
  Emitter e;
  e.signal = test::tone(1000, 0.5, 16000, 0.5);
  e.position_m = {1.0, 2.5, 1.0};  // 2 m from the mic
  e.gain = 2.0;
  e.start_s = 0.1;
  const std::vector<Emitter> emitters{e};
  const Buffer out = simulate(cfg, emitters);
  ASSERT_EQ(out.channels(), 1u);
  EXPECT_EQ(out.sample_rate_hz, 16000);
  const double delay_s = 2.0 / 343;
  // Amplitude 0.5 * gain 2 / r 2 = 0.5; the tone starts at lead_in + start + r / c.
  const SampleSpan s = active_span(out.channel[0], 16000);
  const double start = 0.25 + 0.1 + delay_s;
  EXPECT_NEAR(static_cast<double>(s.begin), start * 16000, 80);  // one 5 ms window
  const auto mid =
      std::span(out.channel[0]).subspan(static_cast<std::size_t>((start + 0.1) * 16000), 4000);
  EXPECT_NEAR(test::rms(mid) * std::sqrt(2.0), 0.5, 0.005);
  EXPECT_GE(out.duration_s(), 0.25 + 0.1 + 0.5 + 0.25);
  EXPECT_LE(out.duration_s(), 0.25 + 0.1 + 0.5 + 0.25 + 0.02);
}

TEST(Simulate, SnrIsAgainstTheCleanEmittedSignalOfEmitterZero) {
  ChannelConfig cfg = free_field_config();
  cfg.snr_db = 10.0;
  cfg.seed = 4;
  Emitter e;
  e.signal = test::tone(1000, 1.0, 16000, 0.5);
  e.gain = 0.5;
  e.position_m = {1, 1, 1};
  const std::vector<Emitter> emitters{e};
  const Buffer out = simulate(cfg, emitters);
  // Noise alone is in the lead-in: variance = 0.125 * 0.25 / 10.
  const auto lead = std::span(out.channel[0]).first(static_cast<std::size_t>(0.24 * 16000));
  const double var = std::pow(test::rms(lead), 2);
  EXPECT_NEAR(var, 0.125 * 0.25 / 10, 0.125 * 0.25 / 10 * 0.08);
}

TEST(Simulate, SeededReproducibleAndSeedChangesTheNoise) {
  ChannelConfig cfg = free_field_config();
  cfg.room = RoomConfig{};
  cfg.room->rt60_s = 0.3;
  cfg.mics = {{3.0, 2.5, 1.0}, {3.1, 2.5, 1.0}};
  cfg.snr_db = 5;
  cfg.clip_db_below_peak = 3;
  cfg.quantise_bits = 12;
  Emitter a;
  a.signal = test::tone(1500, 0.4, 16000, 0.5);
  a.position_m = {1, 1, 1.5};
  a.clock_drift = 0.003;
  Emitter b;
  b.signal = tone_sweep(500, 3000, 0.2, 0.4, 8000, 0.3);  // another rate: resampled
  b.path = {{0, {5, 4, 1}}, {0.4, {4.5, 3.5, 1}}};
  b.start_s = 0.2;
  const std::vector<Emitter> emitters{a, b};
  const Buffer x = simulate(cfg, emitters);
  const Buffer y = simulate(cfg, emitters);
  EXPECT_EQ(x.channel, y.channel);
  cfg.seed = 99;
  const Buffer z = simulate(cfg, emitters);
  ASSERT_EQ(z.frames(), x.frames());
  EXPECT_NE(z.channel, x.channel);
  // Only the noise differs: the difference is noise-like, of twice the noise variance.
  double diff = 0;
  for (std::size_t i = 0; i < 3000; ++i) diff += std::pow(x.channel[0][i] - z.channel[0][i], 2);
  EXPECT_GT(diff, 0.0);
  // Quantised to 12 bits.
  for (float v : x.channel[1]) ASSERT_FLOAT_EQ(v * 2048, std::round(v * 2048));
}

TEST(Simulate, RejectsBadConfigurations) {
  ChannelConfig cfg = free_field_config();
  cfg.snr_db = 0;
  EXPECT_THROW((void)simulate(cfg, {}), std::invalid_argument);
  cfg.snr_db.reset();
  cfg.mics.clear();
  EXPECT_THROW((void)simulate(cfg, {}), std::invalid_argument);
  ChannelConfig ok = free_field_config();
  Emitter stereo;
  stereo.signal = Buffer(2, 10, 16000);
  const std::vector<Emitter> emitters{stereo};
  EXPECT_THROW((void)simulate(ok, emitters), std::invalid_argument);
  const Buffer silent = simulate(ok, {});
  EXPECT_EQ(silent.frames(), 8000u);
}
