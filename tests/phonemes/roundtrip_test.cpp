// Round trips over every profile, alphabet, sample rate and block size: the receiver must give
// exactly the message the sender said, and the same messages whatever the block size.
#include <gtest/gtest.h>

#include <random>

#include <argonaut/phonemes.hpp>

using namespace argonaut;
using namespace argonaut::phonemes;

namespace {

audio::Buffer with_silence(const audio::Buffer& sound, double lead_s, double tail_s) {
  audio::Buffer out(1, 0, sound.sample_rate_hz);
  out.channel[0].assign(static_cast<std::size_t>(lead_s * sound.sample_rate_hz), 0.0f);
  out.channel[0].insert(out.channel[0].end(), sound.channel[0].begin(), sound.channel[0].end());
  out.channel[0].resize(
      out.channel[0].size() + static_cast<std::size_t>(tail_s * sound.sample_rate_hz), 0.0f);
  return out;
}

void expect_one(const std::vector<Frame>& frames, const Message& m, const std::string& where) {
  ASSERT_EQ(frames.size(), 1u) << where;
  EXPECT_TRUE(frames[0].ok) << where;
  EXPECT_EQ(frames[0].text(), m.text) << where;
  EXPECT_EQ(frames[0].from, m.from) << where;
  EXPECT_EQ(frames[0].to, m.to) << where;
}

}  // namespace

struct Case {
  std::string profile;
  std::string text;
};

class RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(RoundTrip, EveryRateFromTheLowestThatFits) {
  const Profile p = profile_by_name(GetParam().profile);
  Message m{3, 7, GetParam().text, {}};
  for (double rate : {8000.0, 11025.0, 16000.0, 22050.0, 44100.0, 48000.0, 96000.0}) {
    if (rate < p.min_sample_rate_hz()) {
      EXPECT_THROW(Receiver(p, rate), std::invalid_argument);
      continue;
    }
    const audio::Buffer sound = with_silence(synthesize(p, m, rate), 0.3, 0.2);
    expect_one(decode_buffer(p, sound), m, p.name + " at " + std::to_string(rate));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Profiles, RoundTrip,
    ::testing::Values(Case{"default", "Hello, robot 42!"}, Case{"default@1", "second band"},
                      Case{"robust", "slow and sure"}, Case{"letters", "Letter mode, as in 2006."},
                      Case{"letters:russian", "ПРИВЕТ РОБОТ 33"}, Case{"letters:binary", "0110"},
                      Case{"letters:hex", "deadbeef"}),
    [](const ::testing::TestParamInfo<Case>& param_info) {
      std::string name = param_info.param.profile;
      for (auto& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return name;
    });

TEST(RoundTrip, SameMessagesForAnyBlockSize) {
  const Profile p = profile_by_name("default");
  Message a{1, 2, "first message", 0}, b{2, 1, "second one, later", 0};
  audio::Buffer sound = with_silence(synthesize(p, a, 44100), 0.1, 0.4);
  const audio::Buffer second = synthesize(p, b, 44100);
  sound.channel[0].insert(sound.channel[0].end(), second.channel[0].begin(),
                          second.channel[0].end());
  sound.channel[0].resize(sound.channel[0].size() + 4410, 0.0f);
  std::vector<std::int64_t> reference;
  for (std::size_t block : {1u, 7u, 160u, 1000u, 4096u}) {
    const auto frames = decode_buffer(p, sound, {}, block);
    ASSERT_EQ(frames.size(), 2u) << block;
    EXPECT_EQ(frames[0].text(), a.text);
    EXPECT_EQ(frames[1].text(), b.text);
    if (reference.empty()) reference = {frames[0].first_frame, frames[1].first_frame};
    EXPECT_EQ(frames[0].first_frame, reference[0]) << block;
    EXPECT_EQ(frames[1].first_frame, reference[1]) << block;
  }
}

TEST(RoundTrip, EveryPayloadLengthAndAllByteValues) {
  const Profile p = profile_by_name("default");
  std::mt19937 rng(11);
  for (std::size_t length : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{15},
                             std::size_t{16}, std::size_t{33}, p.max_payload_bytes}) {
    Message m{9, 255, std::string(length, '\0'), {}};
    for (auto& c : m.text) c = static_cast<char>(rng());
    const auto frames = decode_buffer(p, with_silence(synthesize(p, m, 16000), 0.2, 0.2));
    expect_one(frames, m, "length " + std::to_string(length));
  }
  Message too_long{0, 0, std::string(p.max_payload_bytes + 1, 'x'), 0};
  EXPECT_THROW((void)synthesize(p, too_long, 16000), std::invalid_argument);
}

TEST(RoundTrip, FrameTimesAreInInputSamples) {
  const Profile p = profile_by_name("default");
  Message m{1, 2, "timing", {}};
  const double rate = 48000, lead = 0.75;
  const auto frames = decode_buffer(p, with_silence(synthesize(p, m, rate), lead, 0.2));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_NEAR(frames[0].start_s(), lead, 0.003);
  EXPECT_NEAR(frames[0].end_s(), lead + airtime_s(p, m.text.size()), 0.003);
  // Ramped symbols make the timing optimum flat-topped: drift is known to about 0.1 %.
  EXPECT_NEAR(frames[0].drift, 0.0, 1e-3);
}

TEST(Synthesis, IsDeterministicClickFreeAndWithinFullScale) {
  const Profile p = profile_by_name("default");
  Message m{1, 2, "click", {}};
  const auto a = synthesize(p, m, 48000), b = synthesize(p, m, 48000);
  EXPECT_EQ(a.channel[0], b.channel[0]);
  float peak = 0, max_step = 0;
  for (std::size_t i = 1; i < a.frames(); ++i) {
    peak = std::max(peak, std::abs(a.channel[0][i]));
    max_step = std::max(max_step, std::abs(a.channel[0][i] - a.channel[0][i - 1]));
  }
  EXPECT_LE(peak, p.amplitude + 1e-6f);
  // The steepest step is that of the highest tone's sine: 2 pi f / fs * amplitude.
  const auto top_hz = static_cast<float>(p.tone_hz(p.tone_count - 1));
  EXPECT_LE(max_step, 2 * 3.1416f * top_hz / 48000.0f * p.amplitude * 1.05f);
  EXPECT_NEAR(a.duration_s(), airtime_s(p, 5), 1.0 / 48000);
}
