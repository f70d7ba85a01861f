// Through the simulated channel: noise, rooms, drift, clipping, interferers, two senders.
// Tolerances are set a few dB inside the thresholds measured by bench_phonemes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/phonemes.hpp>

using namespace argonaut;
using namespace argonaut::phonemes;

namespace {

std::string random_text(std::mt19937& rng, std::size_t n) {
  static const char kChars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += kChars[rng() % 62];
  return s;
}

// Decodes `trials` random messages through `configure`d channels; returns how many came back
// exactly, and fails on any wrong accepted text.
int trials_ok(const std::string& profile_name, int trials, std::uint64_t seed,
              const std::function<void(audio::ChannelConfig&, audio::Emitter&)>& configure) {
  const Profile p = profile_by_name(profile_name);
  std::mt19937 rng(static_cast<unsigned>(seed));
  int ok = 0;
  for (int t = 0; t < trials; ++t) {
    Message m{1, 2, random_text(rng, 16), {}};
    audio::Emitter e;
    e.signal = synthesize(p, m, 48000);
    // One metre apart: the 1/r loss is 0 dB there, so the SNR is the one at the microphone.
    e.position_m = {2.0, 2.5, 1.2};
    audio::ChannelConfig c;
    c.mics = {{3.0, 2.5, 1.2}};
    c.seed = seed * 1000 + static_cast<std::uint64_t>(t);
    configure(c, e);
    const std::vector<audio::Emitter> emitters{e};
    const audio::Buffer heard = audio::simulate(c, emitters);
    for (const auto& f : decode_buffer(p, heard)) {
      if (!f.ok) continue;
      EXPECT_EQ(f.text(), m.text) << "wrong message accepted";
      ok += f.text() == m.text;
    }
  }
  return ok;
}

}  // namespace

TEST(Channel, WhiteNoise) {
  EXPECT_GE(trials_ok("default", 8, 1, [](auto& c, auto&) { c.snr_db = -10; }), 8);
}

TEST(Channel, ReverberantRoomWithDirectPath) {
  EXPECT_GE(trials_ok("default", 6, 2,
                      [](auto& c, auto&) {
                        c.room = audio::RoomConfig{};
                        c.room->rt60_s = 0.6;
                        c.snr_db = 0;
                      }),
            5);
}

TEST(Channel, ClockDriftBothWays) {
  for (double drift : {-0.02, 0.02}) {
    EXPECT_GE(trials_ok("default", 4, 3,
                        [drift](auto& c, auto& e) {
                          c.snr_db = -8;
                          e.clock_drift = drift;
                        }),
              4)
        << drift;
  }
}

TEST(Channel, ClippingAndTwoSendersOnSeparateBands) {
  EXPECT_GE(trials_ok("default", 4, 4, [](auto& c, auto&) { c.clip_db_below_peak = 20; }), 4);
  const Profile a = profile_by_name("default"), b = profile_by_name("default@1");
  Message ma{1, 9, "from robot one", 0}, mb{2, 9, "robot two talks", 0};
  std::vector<audio::Emitter> emitters(2);
  emitters[0].signal = synthesize(a, ma, 48000);
  emitters[0].position_m = {1.5, 1.5, 1.0};
  emitters[1].signal = synthesize(b, mb, 48000);
  emitters[1].position_m = {4.5, 3.5, 1.0};
  emitters[1].start_s = 0.4;  // overlapping in time
  audio::ChannelConfig c;
  c.room = audio::RoomConfig{};
  c.room->rt60_s = 0.3;
  c.mics = {{3.0, 2.5, 1.0}};
  c.snr_db = 0;
  const audio::Buffer heard = audio::simulate(c, emitters);
  auto accepted = [](const std::vector<Frame>& frames) {
    std::vector<std::string> texts;
    for (const auto& f : frames) {
      if (f.ok)
        texts.emplace_back(f.text());
      else
        std::printf("damaged frame at %.3f s, header from %u to %u, length %zu\n", f.start_s(),
                    f.from, f.to, f.length);
    }
    return texts;
  };
  EXPECT_EQ(accepted(decode_buffer(a, heard)), std::vector<std::string>{ma.text});
  EXPECT_EQ(accepted(decode_buffer(b, heard)), std::vector<std::string>{mb.text});
}

namespace {

// Robust-profile messages under an in-band interferer as loud as sir_db says (its mean power
// over the message's active span), starting before the message and outlasting it; returns
// the messages that came back exactly (a wrong accepted one fails the test).
int robust_jammed_ok(int trials, std::uint64_t seed, double sir_db,
                     const std::function<audio::Buffer(double seconds, std::mt19937&)>& jammer) {
  const Profile p = profile_by_name("robust");
  std::mt19937 rng(static_cast<unsigned>(seed));
  int ok = 0;
  for (int t = 0; t < trials; ++t) {
    Message m{1, 2, random_text(rng, 16), {}};
    const audio::Buffer sound = synthesize(p, m, 48000);
    audio::Buffer heard = jammer(sound.duration_s() + 2, rng);
    const auto start = static_cast<std::size_t>(0.7 * 48000);
    const audio::SampleSpan span = audio::active_span(sound.channel[0], 48000);
    double jam = 0;
    for (std::size_t k = span.begin; k < span.end; ++k)
      jam += static_cast<double>(heard.channel[0][start + k]) * heard.channel[0][start + k];
    jam /= static_cast<double>(span.end - span.begin);
    const double gain =
        std::sqrt(jam / audio::active_power(sound.channel[0], 48000) * std::pow(10, sir_db / 10));
    for (std::size_t k = 0; k < sound.channel[0].size(); ++k)
      heard.channel[0][start + k] += static_cast<float>(gain * sound.channel[0][k]);
    for (const auto& f : decode_buffer(p, heard)) {
      if (!f.ok) continue;
      EXPECT_EQ(f.text(), m.text) << "wrong message accepted";
      ok += f.text() == m.text;
    }
  }
  return ok;
}

}  // namespace

// Issue 13: a tone sweeping up and down across the band once per message span, 10 dB louder
// than the message. Before jammed symbols were recognised (receiver_decode.cpp, likelihoods)
// the robust profile decoded none of these (bench_phonemes --section jammers: 0/10); now
// 20/20 there.
TEST(Channel, RobustUnderSlowInBandSweep) {
  const Profile p = profile_by_name("robust");
  const double period_s = synthesize(p, Message{1, 2, "0123456789abcdef", {}}, 48000).duration_s();
  EXPECT_GE(robust_jammed_ok(4, 31, -10,
                             [&](double seconds, std::mt19937&) {
                               return audio::tone_sweep(p.band_low_hz(), p.band_high_hz(), period_s,
                                                        seconds, 48000);
                             }),
            4);
}

// Issue 13: another robot's chirps, 30-80 ms pure-tone bursts at random frequencies in the
// band with 0-30 ms gaps, 10 dB louder than the message: 0/10 before, 20/20 now in the
// bench; here at least 3 of 4.
TEST(Channel, RobustUnderAnotherRobotsChirps) {
  const Profile p = profile_by_name("robust");
  EXPECT_GE(
      robust_jammed_ok(
          4, 32, -10,
          [&](double seconds, std::mt19937& rng) {
            audio::Buffer out(1, static_cast<std::size_t>(seconds * 48000), 48000);
            std::uniform_real_distribution<double> u(0, 1);
            std::size_t at = 0;
            auto& x = out.channel[0];
            while (at < x.size()) {
              const double f = p.band_low_hz() + (p.band_high_hz() - p.band_low_hz()) * u(rng);
              const auto len = static_cast<std::size_t>((0.03 + 0.05 * u(rng)) * 48000);
              for (std::size_t k = 0; k < len && at + k < x.size(); ++k)
                x[at + k] = static_cast<float>(
                    0.5 * std::sin(2 * std::numbers::pi * f * static_cast<double>(k) / 48000));
              at += len + static_cast<std::size_t>(0.03 * u(rng) * 48000);
            }
            return out;
          }),
      3);
}
