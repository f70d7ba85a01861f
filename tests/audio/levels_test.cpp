// Levels and impairments: active span/power, noise, clipping, quantisation, drift, delay, mixing.
#include <gtest/gtest.h>
#include <argonaut/audio/channel_sim.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "test_util.hpp"

using namespace argonaut::audio;

TEST(ActiveSpan, FirstToLastWindowWithin40dBOfTheLoudest) {
  const double fs = 16000;  // 5 ms windows of 80 samples
  std::vector<float> x(16000, 0.0f);
  // -50 dB burst at [800, 1600): ignored. -30 dB burst at [2400, 2480): included.
  for (std::size_t i = 800; i < 1600; ++i) x[i] = 0.5f * 0.00316f;
  for (std::size_t i = 2400; i < 2480; ++i) x[i] = 0.5f * 0.0316f;
  for (std::size_t i = 4000; i < 8000; ++i) x[i] = 0.5f;  // loudest, power 0.25
  // A burst starting mid-window: its window [9600, 9680) holds 20 loud samples, power 1/16 of
  // full: within 40 dB, so the span ends at that window's end.
  for (std::size_t i = 9660; i < 9680; ++i) x[i] = 0.5f;
  const SampleSpan s = active_span(x, fs);
  EXPECT_EQ(s.begin, 2400u);
  EXPECT_EQ(s.end, 9680u);
  double sum = 0;
  for (std::size_t i = s.begin; i < s.end; ++i) sum += static_cast<double>(x[i]) * x[i];
  EXPECT_DOUBLE_EQ(active_power(x, fs), sum / static_cast<double>(s.end - s.begin));
  EXPECT_EQ(active_power(std::vector<float>(100, 0.0f), fs), 0.0);
  const SampleSpan z = active_span(std::vector<float>(100, 0.0f), fs);
  EXPECT_EQ(z.begin, z.end);
  // A tone alone: the power of a sine.
  const Buffer t = test::tone(1000, 1.0, 48000, 0.5);
  EXPECT_NEAR(active_power(t.channel[0], 48000), 0.125, 1e-4);
}

TEST(Noise, VarianceWithin2PercentForEveryColour) {
  for (NoiseColour colour : {NoiseColour::white, NoiseColour::pink, NoiseColour::brown}) {
    Buffer b(2, 96000, 48000);
    add_noise(b, 0.01, colour, 5);
    for (const auto& c : b.channel) {
      double m = 0, v = 0;
      for (float s : c) m += s;
      m /= static_cast<double>(c.size());
      for (float s : c) v += (s - m) * (s - m);
      v /= static_cast<double>(c.size());
      EXPECT_NEAR(v, 0.01, 0.0002) << static_cast<int>(colour);
    }
    // Channels are independent.
    double xy = 0;
    for (std::size_t i = 0; i < b.frames(); ++i) xy += b.channel[0][i] * b.channel[1][i];
    EXPECT_LT(std::abs(xy / static_cast<double>(b.frames()) / 0.01), 0.05)
        << static_cast<int>(colour);
  }
}

TEST(Noise, ColoursHaveTheirSpectralSlopes) {
  // Power in two octave bands (500-1000 Hz and 4-8 kHz): white +9 dB for the higher band
  // (8x the bandwidth), pink 0 dB, brown -9 dB.
  auto band_ratio_db = [](NoiseColour colour) {
    Buffer b(1, 48000, 48000);
    add_noise(b, 1.0, colour, 11);
    double lo = 0, hi = 0;
    for (double f = 500; f < 1000; f += 10) lo += std::norm(test::dtft(b.channel[0], 48000, f));
    for (double f = 4000; f < 8000; f += 10) hi += std::norm(test::dtft(b.channel[0], 48000, f));
    return 10 * std::log10(hi / lo);
  };
  EXPECT_NEAR(band_ratio_db(NoiseColour::white), 9.0, 1.0);
  EXPECT_NEAR(band_ratio_db(NoiseColour::pink), 0.0, 1.0);
  EXPECT_NEAR(band_ratio_db(NoiseColour::brown), -9.0, 1.0);
}

TEST(Noise, SeededAndSnrHelper) {
  Buffer a(1, 1000, 8000), b(1, 1000, 8000), c(1, 1000, 8000);
  add_noise(a, 1, NoiseColour::white, 1);
  add_noise(b, 1, NoiseColour::white, 1);
  add_noise(c, 1, NoiseColour::white, 2);
  EXPECT_EQ(a.channel, b.channel);
  EXPECT_NE(a.channel, c.channel);
  EXPECT_DOUBLE_EQ(noise_variance_for_snr(0.5, 10), 0.05);
  EXPECT_DOUBLE_EQ(noise_variance_for_snr(0.5, -3), 0.5 / std::pow(10, -0.3));
  EXPECT_THROW(add_noise(a, -1, NoiseColour::white, 1), std::invalid_argument);
}

TEST(Impairments, ClipBelowPeakAndQuantise) {
  Buffer b = test::tone(100, 0.1, 8000, 0.8);
  clip_below_peak(b, 20);
  float peak = 0;
  for (float v : b.channel[0]) peak = std::max(peak, std::abs(v));
  EXPECT_NEAR(peak, 0.08, 1e-4);
  Buffer q = test::tone(100, 0.1, 8000, 0.9);
  quantise(q, 4);  // 16 levels: multiples of 1/8
  for (float v : q.channel[0]) EXPECT_FLOAT_EQ(v * 8, std::round(v * 8));
  Buffer one(1, 1, 8000);
  one.channel[0][0] = 1.0f;
  quantise(one, 8);
  EXPECT_FLOAT_EQ(one.channel[0][0], 127.0f / 128.0f);
  EXPECT_THROW(quantise(q, 1), std::invalid_argument);
  EXPECT_THROW(quantise(q, 33), std::invalid_argument);
}

TEST(ClockDrift, TwoKilohertzWithPlus2PercentMeasures2040) {
  const Buffer in = test::tone(2000, 1.0, 48000, 0.5);
  const Buffer out = apply_clock_drift(in, 0.02);
  EXPECT_EQ(out.frames(), static_cast<std::size_t>(std::llround(48000 / 1.02)));
  const auto mid = std::span(out.channel[0]).subspan(4000, 36000);
  EXPECT_NEAR(test::peak_frequency(mid, 48000, 1900, 2200), 2040.0, 1.0);
  EXPECT_NEAR(test::rms(mid), 0.5 / std::sqrt(2.0), 0.005);
}

TEST(ClockDrift, WorksUpToTenPercentBothWays) {
  const Buffer in = test::tone(1000, 0.5, 16000, 0.5);
  for (double d : {-0.1, -0.005, 0.001, 0.1}) {
    const Buffer out = apply_clock_drift(in, d);
    EXPECT_NEAR(static_cast<double>(out.frames()), 8000 / (1 + d), 1.0);
    const auto mid = std::span(out.channel[0]).subspan(1000, out.frames() - 2000);
    EXPECT_NEAR(test::peak_frequency(mid, 16000, 800, 1200), 1000 * (1 + d), 0.5) << d;
  }
  EXPECT_THROW((void)apply_clock_drift(in, 0.2), std::invalid_argument);
}

TEST(Delay, FractionalDelayShiftsATone) {
  const Buffer in = test::tone(500, 0.2, 8000, 0.5);
  const Buffer out = delay(in, 10.25 / 8000);
  EXPECT_GE(out.frames(), in.frames() + 11);
  // Compare against the analytically delayed tone away from the edges.
  double worst = 0;
  for (std::size_t i = 200; i < 1400; ++i) {
    const double t = (static_cast<double>(i) - 10.25) / 8000;
    worst = std::max(worst,
                     std::abs(out.channel[0][i] - 0.5 * std::sin(2 * std::numbers::pi * 500 * t)));
  }
  EXPECT_LT(worst, 2e-3);
  const Buffer whole = delay(in, 3.0 / 8000);
  EXPECT_EQ(whole.frames(), in.frames() + 3);
  EXPECT_EQ(whole.channel[0][3], in.channel[0][0]);
  EXPECT_EQ(whole.channel[0][100], in.channel[0][97]);
}

TEST(Mix, GrowsAndScales) {
  Buffer a(2, 10, 8000);
  Buffer b(1, 5, 8000);
  for (float& v : b.channel[0]) v = 1.0f;
  mix_into(a, b, 8, 0.5);
  EXPECT_EQ(a.frames(), 13u);
  EXPECT_FLOAT_EQ(a.channel[1][8], 0.5f);
  EXPECT_FLOAT_EQ(a.channel[0][12], 0.5f);
  EXPECT_FLOAT_EQ(a.channel[0][7], 0.0f);
  Buffer empty;
  mix_into(empty, b, 0);
  EXPECT_EQ(empty.channels(), 1u);
  EXPECT_EQ(empty.sample_rate_hz, 8000);
  Buffer three(3, 5, 8000);
  EXPECT_THROW(mix_into(a, three, 0), std::invalid_argument);
}
