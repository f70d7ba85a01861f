// Resampling: block-size independence of the streaming resampler, whole-buffer alignment.
#include <gtest/gtest.h>
#include <argonaut/audio/resample.hpp>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "test_util.hpp"

using namespace argonaut::audio;

namespace {

std::vector<float> stream(double in_rate, double out_rate, const std::vector<float>& x,
                          std::size_t block, std::size_t* max_burst = nullptr) {
  Resampler r(in_rate, out_rate);
  std::vector<float> out;
  std::vector<float> buf(r.max_output(block));
  for (std::size_t pos = 0; pos < x.size(); pos += block) {
    const std::size_t n = std::min(block, x.size() - pos);
    const std::size_t got = r.process(std::span(x).subspan(pos, n), buf);
    if (max_burst) *max_burst = std::max(*max_burst, got);
    out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(got));
  }
  for (;;) {
    const std::size_t got = r.flush(buf);
    if (got == 0) break;
    out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(got));
  }
  return out;
}

}  // namespace

TEST(Resampler, RejectsBadRates) {
  EXPECT_THROW(Resampler(0, 16000), std::invalid_argument);
  EXPECT_THROW(Resampler(48000, -1), std::invalid_argument);
}

TEST(Resampler, OutputDoesNotDependOnBlockCutting) {
  std::mt19937_64 rng(3);
  std::normal_distribution<float> n(0.0f, 0.2f);
  std::vector<float> x(20000);
  for (float& v : x) v = n(rng);
  for (const auto& [a, b] : {std::pair{48000.0, 16000.0}, std::pair{16000.0, 44100.0},
                             std::pair{44100.0, 48000.0}, std::pair{1.0, 1.0 / 1.013}}) {
    const std::vector<float> ref = stream(a, b, x, 4096);
    EXPECT_NEAR(static_cast<double>(ref.size()), static_cast<double>(x.size()) * b / a, 2.0)
        << a << "->" << b;
    for (std::size_t block : {1u, 7u, 256u}) {
      std::size_t burst = 0;
      const std::vector<float> got = stream(a, b, x, block, &burst);
      ASSERT_EQ(got.size(), ref.size()) << a << "->" << b << " block " << block;
      double worst = 0;
      for (std::size_t i = 0; i < ref.size(); ++i)
        worst = std::max(worst, static_cast<double>(std::abs(got[i] - ref[i])));
      EXPECT_LE(worst, 1e-6) << a << "->" << b << " block " << block;
      Resampler r(a, b);
      EXPECT_LE(burst, r.max_output(block)) << a << "->" << b << " block " << block;
    }
  }
}

TEST(Resample, ToneKeepsFrequencyAndPhaseThroughTwoConversions) {
  const double f = 1000.0, phase = 0.3;
  const Buffer a = test::tone(f, 1.0, 48000, 0.5, phase);
  const Buffer b = resample(a, 16000);
  EXPECT_EQ(b.frames(), 16000u);
  const Buffer c = resample(b, 44100);
  EXPECT_EQ(c.frames(), 44100u);
  EXPECT_EQ(c.sample_rate_hz, 44100);
  // The middle half, away from the edges of the filter.
  const std::span<const float> mid = std::span(c.channel[0]).subspan(11025, 22050);
  const double fe = test::peak_frequency(mid, 44100, 900, 1100);
  EXPECT_NEAR(fe, f, 0.05);
  const std::complex<double> z = test::dtft(mid, 44100, f);
  EXPECT_NEAR(std::abs(z), 0.5, 0.005);
  const double expected_phase =
      phase - std::numbers::pi / 2 + 2 * std::numbers::pi * f * 11025 / 44100;
  double err = std::arg(z) - expected_phase;
  err = std::remainder(err, 2 * std::numbers::pi);
  const double err_samples = err / (2 * std::numbers::pi * f) * 44100;
  EXPECT_LT(std::abs(err_samples), 1.0) << "phase error " << err_samples << " samples";
  EXPECT_LT(std::abs(err_samples), 0.05) << "phase error " << err_samples << " samples";
  // Sample-wise: the output is the tone itself.
  const Buffer ideal = test::tone(f, 1.0, 44100, 0.5, phase);
  double worst = 0;
  for (std::size_t i = 2000; i < 42000; ++i)
    worst = std::max(worst, static_cast<double>(std::abs(c.channel[0][i] - ideal.channel[0][i])));
  EXPECT_LT(worst, 2e-3);
}

TEST(Resample, ImpulseStaysAtItsTime) {
  Buffer a(1, 48000, 48000);
  a.channel[0][24000] = 1.0f;  // t = 0.5 s
  const Buffer b = resample(a, 16000);
  std::size_t peak = 0;
  for (std::size_t i = 0; i < b.frames(); ++i)
    if (std::abs(b.channel[0][i]) > std::abs(b.channel[0][peak])) peak = i;
  EXPECT_EQ(peak, 8000u);
}
