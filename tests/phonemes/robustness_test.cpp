// Bad and hostile input: never a crash, never a wrong message.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <argonaut/phonemes.hpp>

using namespace argonaut;
using namespace argonaut::phonemes;

namespace {
std::size_t ok_frames(const std::vector<Frame>& frames) {
  std::size_t n = 0;
  for (const auto& f : frames) n += f.ok;
  return n;
}
}  // namespace

TEST(Robustness, EmptySilenceAndNoiseGiveNoMessage) {
  const Profile p = profile_by_name("default");
  EXPECT_TRUE(decode_buffer(p, audio::Buffer(1, 0, 48000)).empty());
  EXPECT_TRUE(decode_buffer(p, audio::Buffer(1, 48000 * 3, 48000)).empty());
  audio::Buffer noise(1, 48000 * 20, 48000);
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0, 0.3f);
  for (auto& x : noise.channel[0]) x = g(rng);
  EXPECT_EQ(ok_frames(decode_buffer(p, noise)), 0u);
}

TEST(Robustness, NanAndInfSamplesAreCountedAndDoNotBreakReception) {
  const Profile p = profile_by_name("default");
  Message m{1, 2, "through the NaNs", {}};
  audio::Buffer sound = synthesize(p, m, 16000);
  sound.channel[0].insert(sound.channel[0].begin(), 1600, std::numeric_limits<float>::quiet_NaN());
  sound.channel[0][800] = std::numeric_limits<float>::infinity();
  sound.channel[0].resize(sound.channel[0].size() + 3200, 0.0f);
  Receiver rx(p, 16000);
  struct Collect final : FrameSink {
    std::vector<std::string> texts;
    void on_frame(const Frame& f) override {
      if (f.ok) texts.emplace_back(f.text());
    }
  } sink;
  audio::BlockCutter cut(sound);
  while (const auto* v = cut.next(512)) rx.process(*v, sink);
  rx.flush(sink);
  ASSERT_EQ(sink.texts.size(), 1u);
  EXPECT_EQ(sink.texts[0], m.text);
  EXPECT_EQ(rx.counters().nan_samples, 1600u);
}

TEST(Robustness, WrongRateBlocksAreIgnoredAndBadSetupThrows) {
  const Profile p = profile_by_name("default");
  EXPECT_THROW(Receiver(p, 8000), std::invalid_argument);  // the band does not fit
  EXPECT_THROW(Receiver(p, 0), std::invalid_argument);
  Receiver rx(p, 48000);
  const audio::Buffer other(1, 1000, 44100);
  audio::BlockCutter cut(other);
  struct Null final : FrameSink {
    void on_frame(const Frame&) override {}
  } sink;
  rx.process(*cut.next(1000), sink);
  EXPECT_EQ(rx.counters().detections, 0u);
}

// Corrupting random channel symbols must never produce a wrong accepted message: either the
// exact text or a damaged (ok = false) frame or nothing.
TEST(Robustness, CorruptedSymbolsAreNeverAcceptedAsAnotherMessage) {
  const Profile p = profile_by_name("default");
  std::mt19937 rng(99);
  int exact = 0, rejected = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Message m{5, 6, "integrity " + std::to_string(trial), {}};
    auto symbols = channel_symbols(p, m);
    const std::size_t flips = 2 + 3 * static_cast<std::size_t>(trial % 30);
    for (std::size_t k = 0; k < flips; ++k) {
      const std::size_t j = p.preamble.size() + rng() % (symbols.size() - p.preamble.size());
      symbols[j] = static_cast<std::uint16_t>(rng() % p.tone_count);
    }
    audio::Buffer sound = synthesize_symbols(p, symbols, 16000);
    sound.channel[0].resize(sound.channel[0].size() + 8000, 0.0f);
    for (const auto& f : decode_buffer(p, sound)) {
      if (f.ok) {
        EXPECT_EQ(f.text(), m.text);
        ++exact;
      } else {
        ++rejected;
      }
    }
  }
  EXPECT_GT(exact, 0);
  EXPECT_GT(rejected, 0);
}
