#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include <argonaut/phonemes/frame.hpp>
#include <argonaut/phonemes/profile.hpp>

using namespace argonaut::phonemes;

TEST(Profile, KnownNamesAreValid) {
  for (const auto& name : profile_names()) {
    const Profile p = profile_by_name(name);
    EXPECT_NO_THROW(p.validate()) << name;
    EXPECT_EQ(p.name, name);
  }
  EXPECT_THROW((void)profile_by_name("fast"), std::invalid_argument);
  EXPECT_THROW((void)profile_by_name("default@9"), std::invalid_argument);
  EXPECT_THROW((void)profile_by_name("default:latin"), std::invalid_argument);
}

TEST(Profile, ChannelsDoNotOverlapAndKeepSpacing) {
  const Profile a = profile_by_name("default");
  const Profile b = profile_by_name("default@1");
  EXPECT_DOUBLE_EQ(a.tone_spacing_hz(), b.tone_spacing_hz());
  EXPECT_GT(b.band_low_hz(), a.band_high_hz() * 1.03);
  EXPECT_GE(b.internal_rate_hz, 2 * b.band_high_hz());
}

TEST(Profile, DefaultCarries70BitsPerSecondAndRobust20) {
  // 16 payload bytes over the whole airtime, preamble included.
  EXPECT_GE(128.0 / airtime_s(profile_by_name("default"), 16), 70.0);
  EXPECT_GE(128.0 / airtime_s(profile_by_name("robust"), 16), 20.0);
}

TEST(Profile, DefaultFits16kAndRobustFits8k) {
  EXPECT_LE(profile_by_name("default").min_sample_rate_hz(), 16000.0);
  EXPECT_LE(profile_by_name("robust").min_sample_rate_hz(), 8000.0);
  EXPECT_LE(profile_by_name("letters").min_sample_rate_hz(), 8000.0);
}

TEST(Profile, InvalidParametersNameTheProblem) {
  Profile p = profile_by_name("default");
  p.tones_per_symbol = 6;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = profile_by_name("default");
  p.preamble = {1, 2, 3, 200};
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("200"), std::string::npos);
  }
}

static std::size_t distance(const std::vector<std::uint16_t>& a,
                            const std::vector<std::uint16_t>& b) {
  std::size_t d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d += a[i] != b[i];
  return d;
}

TEST(PhonemeSet, DesignedSetsHaveDistance) {
  for (const std::string alphabet : {"binary", "hex", "latin", "russian"}) {
    const Profile p = profile_by_name("letters:" + alphabet);
    const PhonemeSet set = phoneme_set(p);
    ASSERT_EQ(set.phonemes.size(), set.alphabet.size());
    const std::size_t want =
        set.alphabet.size() <= 31 ? p.fragments_per_phoneme : p.fragments_per_phoneme - 1;
    for (std::size_t i = 0; i < set.phonemes.size(); ++i) {
      for (auto t : set.phonemes[i]) EXPECT_LT(t, p.tone_count);
      for (std::size_t j = 0; j < i; ++j)
        EXPECT_GE(distance(set.phonemes[i], set.phonemes[j]), want)
            << alphabet << " " << i << " " << j;
    }
  }
}

TEST(PhonemeSet, ParsesFilesAndReportsLineNumbers) {
  const Profile p = profile_by_name("letters");
  const PhonemeSet set =
      parse_phoneme_set("# robots\nA 1 2 3\nB 4 5 6\n<space> 7 8 9\n", p, "x.txt");
  ASSERT_EQ(set.alphabet.size(), 3u);
  EXPECT_EQ(set.alphabet.letters[2], " ");
  EXPECT_EQ(set.phonemes[1], (std::vector<std::uint16_t>{4, 5, 6}));
  const PhonemeSet designed = parse_phoneme_set("x\ny\nz\n", p, "y.txt");
  EXPECT_EQ(designed.phonemes.size(), 3u);
  try {
    (void)parse_phoneme_set("A 1 2 3\nB 4 99 6\n", p, "bad.txt");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:2"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)parse_phoneme_set("A 1 2 3\nB 1 2 3\n", p, "dup.txt"), std::invalid_argument);
  EXPECT_THROW((void)parse_phoneme_set("A 1 2 3\nA 4 5 6\n", p, "dup.txt"), std::invalid_argument);
  EXPECT_THROW((void)parse_phoneme_set("A 1 2 3\nB\n", p, "mixed.txt"), std::invalid_argument);
  EXPECT_THROW((void)parse_phoneme_set("A\n", p, "one.txt"), std::invalid_argument);
}
