// listen's one-line form of any payload (tools/argonaut/text_escape.hpp).
#include <gtest/gtest.h>

#include <string>

#include "text_escape.hpp"

using namespace argonaut::tools;
using namespace std::string_literals;

TEST(TextEscape, PlainTextIsUntouched) {
  EXPECT_EQ(escape_text("hello robot"), "hello robot");
  EXPECT_EQ(escape_text("ПРИВЕТ, робот ✓ 🤖"), "ПРИВЕТ, робот ✓ 🤖");
  EXPECT_TRUE(valid_utf8("ПРИВЕТ 🤖"));
}

TEST(TextEscape, LineBreaksNulAndControlsAreEscaped) {
  EXPECT_EQ(escape_text("a\nb\rc\td\\e"), "a\\nb\\rc\\td\\\\e");
  EXPECT_EQ(escape_text("a\0b"s), "a\\0b");
  EXPECT_EQ(escape_text("\x1b[2J\x7f"), "\\x1b[2J\\x7f");
  EXPECT_EQ(escape_text("\u0085|\u009b|\u2028|\u2029"), "\\u0085|\\u009b|\\u2028|\\u2029");
  EXPECT_EQ(escape_text("a\0b"s).find('\0'), std::string::npos);
}

TEST(TextEscape, InvalidUtf8IsBinaryAndEscapedBytewise) {
  for (const std::string& bad : {"\xff"s, "\xc0\xaf"s /* overlong */, "\xed\xa0\x80"s /* surrogate */,
                                "\xf4\x90\x80\x80"s /* > U+10FFFF */, "\xe2\x82"s /* cut */}) {
    EXPECT_FALSE(valid_utf8(bad)) << to_hex(bad);
    const std::string e = escape_text(bad);
    EXPECT_EQ(e.size(), 4 * bad.size()) << e;
    EXPECT_EQ(e.find("\xef\xbf\xbd"), std::string::npos);
  }
  EXPECT_EQ(escape_text("a\xff" "b"), "a\\xffb");
  EXPECT_EQ(to_hex("a\xff" "b"), "61ff62");
}

// Escaping is reversible: every escaped line maps back to exactly one payload.
TEST(TextEscape, DistinctPayloadsStayDistinct) {
  EXPECT_NE(escape_text("\\n"), escape_text("\n"));
  EXPECT_NE(escape_text("\\xff"), escape_text("\xff"));
  EXPECT_NE(escape_text("\\0"), escape_text("\0"s));
}
