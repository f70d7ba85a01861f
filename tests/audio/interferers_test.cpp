// Interferers: sweeps, music-like tones, espeak-ng babble.
#include <gtest/gtest.h>
#include <argonaut/audio/channel_sim.hpp>

#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "test_util.hpp"

using namespace argonaut::audio;

TEST(Interferers, ToneSweepCoversItsRange) {
  const Buffer s = tone_sweep(1000, 2000, 1.0, 1.0, 16000, 0.5);
  ASSERT_EQ(s.frames(), 16000u);
  // At t = 0.25 s the frequency is 1500 Hz, at 0.5 s 2000 Hz.
  const auto at = [&](double t) {
    return test::peak_frequency(
        std::span(s.channel[0]).subspan(static_cast<std::size_t>(t * 16000) - 160, 320), 16000, 900,
        2100);
  };
  EXPECT_NEAR(at(0.25), 1500, 30);
  EXPECT_NEAR(at(0.75), 1500, 30);
  EXPECT_NEAR(test::rms(s.channel[0]) * std::sqrt(2.0), 0.5, 0.01);
}

TEST(Interferers, MusicTonesAreSeeded) {
  const Buffer a = music_tones(1.0, 16000, 1), b = music_tones(1.0, 16000, 1),
               c = music_tones(1.0, 16000, 2);
  EXPECT_EQ(a.channel, b.channel);
  EXPECT_NE(a.channel, c.channel);
  EXPECT_GT(active_power(a.channel[0], 16000), 1e-4);
}

TEST(Interferers, SpeechBabbleFromEspeak) {
  const Buffer a = speech_babble(3, 1.5, 16000, 7);
  ASSERT_EQ(a.frames(), 24000u);
  EXPECT_EQ(a.sample_rate_hz, 16000);
  EXPECT_GT(test::rms(a.channel[0]), 0.01);
  const Buffer b = speech_babble(3, 1.5, 16000, 7);
  EXPECT_EQ(a.channel, b.channel);
  // Speech energy is mostly below 4 kHz.
  double lo = 0, hi = 0;
  for (double f = 100; f < 4000; f += 25) lo += std::norm(test::dtft(a.channel[0], 16000, f));
  for (double f = 4000; f < 7900; f += 25) hi += std::norm(test::dtft(a.channel[0], 16000, f));
  EXPECT_GT(lo, 3 * hi);
}

TEST(Interferers, SpeechBabbleWithoutEspeakNamesIt) {
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  setenv("PATH", "/nonexistent", 1);
  try {
    (void)speech_babble(1, 0.5, 16000, 1);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("espeak-ng"), std::string::npos) << e.what();
  }
  setenv("PATH", saved.c_str(), 1);
}
