// Frame::snr_db against known white-noise SNRs, defined as docs/PHONEMES.md and the benchmark
// define them (the clean message's mean power over its active span, over the variance of white
// noise added to every sample, 0..fs/2), and a frame's span inside the input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/phonemes.hpp>

using namespace argonaut;
using namespace argonaut::phonemes;

namespace {

constexpr double kToleranceDb = 1.5;

// Gaussian noise from mt19937_64 (whose output the standard fixes) by Box-Muller, so that the
// noise is the same with every standard library (std::normal_distribution is not).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * std::numbers::pi * u2);
    have_spare_ = true;
    return r * std::cos(2 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0;
  bool have_spare_ = false;
};

// The message with `lead_s` of silence before and `tail_s` after.
audio::Buffer padded(const Profile& p, const Message& m, double rate, double lead_s,
                     double tail_s) {
  const audio::Buffer sound = synthesize(p, m, rate);
  audio::Buffer out(1, 0, rate);
  auto& y = out.channel[0];
  y.assign(static_cast<std::size_t>(lead_s * rate), 0.0f);
  y.insert(y.end(), sound.channel[0].begin(), sound.channel[0].end());
  y.resize(y.size() + static_cast<std::size_t>(tail_s * rate), 0.0f);
  return out;
}

// White noise at `snr_db` against the clean signal's active power, as the benchmark adds it.
audio::Buffer with_noise(audio::Buffer clean, double snr_db, std::uint64_t seed) {
  const double power = audio::active_power(clean.channel[0], clean.sample_rate_hz);
  const double sigma = std::sqrt(audio::noise_variance_for_snr(power, snr_db));
  Gaussian g(seed);
  for (float& v : clean.channel[0]) v = static_cast<float>(v + sigma * g());
  return clean;
}

struct Case {
  std::string profile;
  double rate_hz;
  std::vector<double> snrs_db;  // from the profile's decoding threshold at this rate to +30 dB
};

std::string name_of(const Case& c) {
  return c.profile + "_" + std::to_string(static_cast<int>(c.rate_hz));
}

// Names the case in test listings (ctest's names), instead of its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << name_of(c); }

class Snr : public ::testing::TestWithParam<Case> {};

}  // namespace

// The estimate tracks the true SNR within 1.5 dB wherever the frame decodes. The lowest SNR of
// each case is 1-2 dB above the profile's threshold at that rate (bench_phonemes at 48 kHz:
// default -16, robust -24, letters -10 dB; 16 kHz input carries a third of the noise band, so
// 4.8 dB more).
TEST_P(Snr, TracksKnownWhiteNoise) {
  const Case& c = GetParam();
  const Profile p = profile_by_name(c.profile);
  const Message m{5, 9, "SNR test 0123456", {}};
  const audio::Buffer clean = padded(p, m, c.rate_hz, 0.4, 0.3);
  std::uint64_t seed = 9100;
  for (double snr : c.snrs_db) {
    const audio::Buffer noisy = with_noise(clean, snr, ++seed);
    const std::vector<Frame> frames = decode_buffer(p, noisy);
    const std::string where = name_of(c) + " at " + std::to_string(snr) + " dB";
    ASSERT_EQ(frames.size(), 1u) << where;
    ASSERT_TRUE(frames[0].ok) << where;
    EXPECT_EQ(frames[0].text(), m.text) << where;
    EXPECT_NEAR(frames[0].snr_db, snr, kToleranceDb) << where;
    std::printf("%s: true %+.0f dB, reported %+.2f dB\n", name_of(c).c_str(), snr,
                static_cast<double>(frames[0].snr_db));
  }
}

// A clean file has no noise: a high SNR, not a negative one, and a finite one (the cap, 60 dB,
// or what the signal's own splatter into the quiet bins leaves: 36 dB for default at 48 kHz,
// where the resampler's roll-off leaves only bins close to the band; see docs/PHONEMES.md).
TEST_P(Snr, CleanIsHighAndFinite) {
  const Case& c = GetParam();
  const Profile p = profile_by_name(c.profile);
  const Message m{5, 9, "SNR test 0123456", {}};
  audio::Buffer clean = padded(p, m, c.rate_hz, 0.4, 0.3);
  for (int quantised = 0; quantised < 2; ++quantised) {
    if (quantised)
      for (float& v : clean.channel[0]) v = std::round(v * 32767.0f) / 32767.0f;
    const std::vector<Frame> frames = decode_buffer(p, clean);
    const std::string where = name_of(c) + (quantised ? " 16-bit" : " float");
    ASSERT_EQ(frames.size(), 1u) << where;
    ASSERT_TRUE(frames[0].ok) << where;
    EXPECT_GE(frames[0].snr_db, 35.0f) << where;
    std::printf("%s: reported %+.2f dB\n", where.c_str(), static_cast<double>(frames[0].snr_db));
    EXPECT_LE(frames[0].snr_db, 60.0f) << where;
  }
}

// A frame that reaches the end of the input ends there (flush() completes it on silence, which
// is not input): end_s <= the input's duration, with or without its last symbols; a frame cut
// short is reported damaged with the SNR of the part that was heard.
TEST_P(Snr, SpanEndsInsideTheInput) {
  const Case& c = GetParam();
  const Profile p = profile_by_name(c.profile);
  const Message m{5, 9, "SNR test 0123456", {}};
  const audio::Buffer sound = synthesize(p, m, c.rate_hz);
  const double snr = 10;
  for (double kept : {1.0, 0.995, 0.5}) {
    audio::Buffer cut = padded(p, m, c.rate_hz, 0.4, 0.0);
    const auto lost = static_cast<std::size_t>((1 - kept) * static_cast<double>(sound.frames()));
    cut.channel[0].resize(cut.channel[0].size() - lost);
    // The SNR refers to the whole clean message, as if the cut came after the noise.
    const double power = audio::active_power(sound.channel[0], c.rate_hz);
    const double sigma = std::sqrt(audio::noise_variance_for_snr(power, snr));
    Gaussian g(77);
    for (float& v : cut.channel[0]) v = static_cast<float>(v + sigma * g());
    const std::vector<Frame> frames = decode_buffer(p, cut);
    const std::string where = name_of(c) + " keeping " + std::to_string(kept);
    ASSERT_EQ(frames.size(), 1u) << where;
    const Frame& f = frames[0];
    EXPECT_LE(f.end_frame, static_cast<std::int64_t>(cut.frames())) << where;
    EXPECT_LE(f.end_s(), static_cast<double>(cut.frames()) / c.rate_hz) << where;
    EXPECT_LE(f.first_frame, f.end_frame) << where;
    // The frame starts where the message does (within an eighth of a symbol).
    EXPECT_NEAR(f.start_s(), 0.4, p.symbol_duration_s() / 8) << where;
    if (kept == 1.0) {
      EXPECT_TRUE(f.ok) << where;
      EXPECT_NEAR(f.end_s(), static_cast<double>(cut.frames()) / c.rate_hz,
                  p.symbol_duration_s() / 8)
          << where;
    }
    if (kept == 0.5) {
      // Damaged: no text, no correction counts (docs/PHONEMES.md).
      EXPECT_FALSE(f.ok) << where;
      for (char ch : f.text()) EXPECT_EQ(ch, '\0') << where;
      EXPECT_EQ(f.corrected_symbols, 0u) << where;
      EXPECT_EQ(f.rs_corrected_bytes, 0u) << where;
      EXPECT_EQ(f.from, m.from) << where;
      EXPECT_EQ(f.to, m.to) << where;
    }
    EXPECT_NEAR(f.snr_db, snr, kToleranceDb) << where;
    std::printf("%s: %s, end %.4f s of %.4f s, SNR %+.2f dB\n", where.c_str(),
                f.ok ? "ok" : "damaged", f.end_s(), static_cast<double>(cut.frames()) / c.rate_hz,
                static_cast<double>(f.snr_db));
  }
}

INSTANTIATE_TEST_SUITE_P(Profiles, Snr,
                         ::testing::Values(Case{"default", 16000, {-10, -5, 0, 10, 20, 30}},
                                           Case{"default", 48000, {-14, -10, 0, 10, 20, 30}},
                                           Case{"robust", 16000, {-17, -10, 0, 10, 20, 30}},
                                           Case{"robust", 48000, {-22, -15, 0, 10, 20, 30}},
                                           Case{"letters", 16000, {-4, 0, 10, 20, 30}},
                                           Case{"letters", 48000, {-8, 0, 10, 20, 30}}),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           return name_of(param_info.param);
                         });
