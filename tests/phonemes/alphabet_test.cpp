#include <gtest/gtest.h>

#include <argonaut/phonemes/alphabet.hpp>

using namespace argonaut::phonemes;

TEST(Alphabet, Utf8CodePointsSplitsMultibyteLetters) {
  const auto cps = utf8_code_points("aЖ€😀");
  ASSERT_EQ(cps.size(), 4u);
  EXPECT_EQ(cps[1], "Ж");
  EXPECT_EQ(cps[2], "€");
  EXPECT_EQ(cps[3].size(), 4u);
}

TEST(Alphabet, MalformedUtf8IsRejected) {
  EXPECT_THROW((void)utf8_code_points("\xC3"), std::invalid_argument);
  EXPECT_THROW((void)utf8_code_points("\xFF"), std::invalid_argument);
  EXPECT_THROW((void)utf8_code_points("\xE2\x28\xA1"), std::invalid_argument);
}

TEST(Alphabet, BuiltinSizes) {
  EXPECT_EQ(builtin_alphabet("binary").size(), 2u);
  EXPECT_EQ(builtin_alphabet("hex").size(), 16u);
  // The 33 Russian letters, 10 digits and space.
  EXPECT_EQ(builtin_alphabet("russian").size(), 44u);
  const auto latin = builtin_alphabet("latin");
  EXPECT_GE(latin.size(), 26u + 26u + 10u + 1u + 10u);
  EXPECT_THROW((void)builtin_alphabet("klingon"), std::invalid_argument);
}

TEST(Alphabet, EncodeDecodeRoundTrip) {
  const auto ru = builtin_alphabet("russian");
  const std::string text = "ПРИВЕТ РОБОТ 42 ЁЖ";
  EXPECT_EQ(ru.decode(ru.encode(text)), text);
  EXPECT_THROW((void)ru.encode("hello"), std::invalid_argument);
}
