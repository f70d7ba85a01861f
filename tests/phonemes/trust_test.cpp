// Never a wrong text: multi-frame texts are printed only whole, and a frame heard with another
// alphabet, phoneme set or profile fails its check.
#include <gtest/gtest.h>

#include <set>
#include <utility>
#include <string>
#include <vector>

#include <argonaut/phonemes.hpp>

using namespace argonaut;
using namespace argonaut::phonemes;

namespace {

constexpr double kRate = 16000;

// The frames' sound one after another, with `gap_s` of silence between and around them.
audio::Buffer sound_of(const Profile& p, const std::vector<Message>& frames, double gap_s = 0.2) {
  audio::Buffer out(1, static_cast<std::size_t>(gap_s * kRate), kRate);
  for (const auto& m : frames) {
    const audio::Buffer s = synthesize(p, m, kRate);
    out.channel[0].insert(out.channel[0].end(), s.channel[0].begin(), s.channel[0].end());
    out.channel[0].resize(out.channel[0].size() + static_cast<std::size_t>(gap_s * kRate), 0.0f);
  }
  return out;
}

struct Collect final : TextSink {
  std::vector<Text> texts;
  std::vector<std::string> strings;
  void on_text(const Text& t) override {
    texts.push_back(t);
    texts.back().text = {};
    texts.back().first = nullptr;
    strings.emplace_back(t.text);
  }
  [[nodiscard]] std::size_t complete() const {
    std::size_t n = 0;
    for (const auto& t : texts) n += t.complete;
    return n;
  }
};

Collect assemble(const std::vector<Frame>& frames) {
  Collect c;
  Assembler a;
  for (const auto& f : frames) a.push(f, c);
  a.finish(c);
  return c;
}

const std::string kFox =
    "The quick brown fox jumps over the lazy dog. The quick brown fox jumps over the lazy dog. "
    "The quick brown fox jumps over the lazy dog. ";

}  // namespace

TEST(Segments, ShortTextIsOneFrameWithoutSegmentHeader) {
  const Profile p = profile_by_name("default");
  const auto frames = split_text(p, 1, 2, std::string(48, 'x'), 7);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_FALSE(frames[0].segment.segmented());
  // A single-frame message keeps its size: no segment header on air.
  EXPECT_EQ(frame_shape(p, 48).total(), frame_shape(p, 48, false).total());
  EXPECT_LT(frame_shape(p, 44, false).total(), frame_shape(p, 44, true).total());
}

TEST(Segments, LongTextIsCutOnCodePointsWithIdIndexAndCount) {
  const Profile p = profile_by_name("default");
  std::string text;
  for (int i = 0; i < 40; ++i) text += "жёлтый ";  // two-byte code points
  const auto frames = split_text(p, 3, 4, text, 0xABCD);
  ASSERT_GT(frames.size(), 1u);
  std::string joined;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].segment.message_id, 0xABCD);
    EXPECT_EQ(frames[i].segment.index, i);
    EXPECT_EQ(frames[i].segment.count, frames.size());
    EXPECT_LE(frames[i].text.size(), text_capacity(p, true));
    // Each piece is whole code points: it starts on a lead byte.
    EXPECT_NE(static_cast<unsigned char>(frames[i].text[0]) & 0xC0, 0x80);
    joined += frames[i].text;
  }
  EXPECT_EQ(joined, text);
}

TEST(Segments, TextLongerThan255FramesIsRefused) {
  const Profile p = profile_by_name("default");
  EXPECT_NO_THROW((void)split_text(p, 1, 2, std::string(max_text_length(p), 'a'), 1));
  EXPECT_THROW((void)split_text(p, 1, 2, std::string(max_text_length(p) + 1, 'a'), 1),
               std::invalid_argument);
  EXPECT_THROW((void)split_text(p, 1, 2, std::string(126000, 'a'), 1), std::invalid_argument);
}

TEST(Segments, MultiFrameTextRoundTripsInEveryMode) {
  for (const auto& [name, length] : {std::pair{"default", 80}, {"robust", 100}, {"letters", 70}}) {
    const Profile p = profile_by_name(name);
    const std::string text = kFox.substr(0, static_cast<std::size_t>(length));
    const auto frames = split_text(p, 5, 6, text, 4242);
    ASSERT_EQ(frames.size(), 2u) << name;
    const auto heard = decode_buffer(p, sound_of(p, frames));
    ASSERT_EQ(heard.size(), 2u) << name;
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_TRUE(heard[i].ok) << name;
      EXPECT_EQ(heard[i].segment, frames[i].segment) << name;
      EXPECT_EQ(heard[i].text(), frames[i].text) << name;
    }
    const Collect c = assemble(heard);
    ASSERT_EQ(c.texts.size(), 1u) << name;
    EXPECT_TRUE(c.texts[0].complete) << name;
    EXPECT_EQ(c.strings[0], text) << name;
    EXPECT_EQ(c.texts[0].from, 5);
    EXPECT_EQ(c.texts[0].segment.count, 2);
  }
}

// The case: the middle frame of three cut out of the recording.
TEST(Segments, CutMiddleFrameGivesNoText) {
  const Profile p = profile_by_name("default");
  auto frames = split_text(p, 1, 255, kFox, 99);
  ASSERT_EQ(frames.size(), 4u);
  frames.erase(frames.begin() + 1);
  const auto heard = decode_buffer(p, sound_of(p, frames));
  ASSERT_EQ(heard.size(), 3u);
  const Collect c = assemble(heard);
  ASSERT_EQ(c.texts.size(), 1u);
  EXPECT_FALSE(c.texts[0].complete);
  EXPECT_EQ(c.texts[0].reason, Incomplete::ended);
  EXPECT_EQ(c.texts[0].frames_received, 3u);
  EXPECT_FALSE(c.texts[0].received.test(1));
  EXPECT_TRUE(c.strings[0].empty());
}

// First frame of one text, last frame of another from the same sender.
TEST(Segments, FramesOfTwoTextsAreNeverJoined) {
  const Profile p = profile_by_name("default");
  const auto a = split_text(p, 1, 255, kFox.substr(0, 80), 1000);
  const auto b = split_text(p, 1, 255, std::string(80, 'Z'), 1001);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  const auto heard = decode_buffer(p, sound_of(p, {a[0], b[1]}));
  ASSERT_EQ(heard.size(), 2u);
  const Collect c = assemble(heard);
  ASSERT_EQ(c.texts.size(), 2u);
  EXPECT_EQ(c.complete(), 0u);
  EXPECT_EQ(c.texts[0].reason, Incomplete::superseded);
}

// Overlapping frames (`say --gap -1`): each is damaged or lost; never a spliced text.
TEST(Segments, OverlappedFramesGiveNoText) {
  const Profile p = profile_by_name("default");
  const auto frames = split_text(p, 1, 255, kFox, 5);
  audio::Buffer all(1, 0, kRate);
  std::size_t at = 0;
  for (const auto& m : frames) {
    const audio::Buffer s = synthesize(p, m, kRate);
    all.channel[0].resize(std::max(all.channel[0].size(), at + s.frames()), 0.0f);
    for (std::size_t i = 0; i < s.frames(); ++i) all.channel[0][at + i] += s.channel[0][i];
    at += s.frames() - static_cast<std::size_t>(1.0 * kRate);  // a second of overlap
  }
  all.channel[0].resize(all.channel[0].size() + 8000, 0.0f);
  const Collect c = assemble(decode_buffer(p, all));
  for (std::size_t i = 0; i < c.texts.size(); ++i)
    if (c.texts[i].complete) {
      EXPECT_EQ(c.strings[i], kFox);
    }
}

// Every decodable span of a recording: cut anywhere, the texts printed are only whole ones.
TEST(Segments, EveryCutGivesOnlyWholeTexts) {
  const Profile p = profile_by_name("default");
  const auto frames = split_text(p, 2, 255, kFox, 77);
  const audio::Buffer all = sound_of(p, frames);
  const std::size_t total = all.frames();
  int whole = 0;
  for (std::size_t cut = 0; cut < 8; ++cut) {
    // Drop [a, b): a quarter of the recording at eight places.
    const std::size_t a = cut * total / 10, b = a + total / 4;
    audio::Buffer x(1, 0, kRate);
    x.channel[0].assign(all.channel[0].begin(), all.channel[0].begin() + static_cast<long>(a));
    x.channel[0].insert(x.channel[0].end(), all.channel[0].begin() + static_cast<long>(b),
                        all.channel[0].end());
    const Collect c = assemble(decode_buffer(p, x));
    for (std::size_t i = 0; i < c.texts.size(); ++i) {
      if (!c.texts[i].complete) continue;
      EXPECT_EQ(c.strings[i], kFox) << "cut " << cut;
      ++whole;
    }
  }
  EXPECT_EQ(whole, 0);  // a quarter of the recording always holds part of a frame
}

TEST(Assembler, DuplicatesConflictsTimeoutsAndEviction) {
  Profile p = profile_by_name("default");
  auto frame = [&p](std::uint8_t from, std::uint16_t id, std::uint8_t i, std::uint8_t n,
                    const std::string& text, double t_s) {
    Frame f;
    f.ok = f.header_ok = true;
    f.from = from;
    f.to = 255;
    f.flags = kFlagSegmented;
    f.segment = {id, i, n};
    f.length = text.size();
    std::copy(text.begin(), text.end(), f.payload.begin());
    f.sample_rate_hz = 1000;
    f.first_frame = static_cast<std::int64_t>(t_s * 1000);
    f.end_frame = f.first_frame + 1000;
    f.profile = &p;
    return f;
  };
  {  // the same frame twice, out of order: one whole text
    Collect c;
    Assembler a;
    a.push(frame(1, 9, 1, 2, "world", 2), c);
    a.push(frame(1, 9, 1, 2, "world", 2), c);
    a.push(frame(1, 9, 0, 2, "hello ", 0), c);
    ASSERT_EQ(c.texts.size(), 1u);
    EXPECT_TRUE(c.texts[0].complete);
    EXPECT_EQ(c.strings[0], "hello world");
    EXPECT_DOUBLE_EQ(c.texts[0].start_s, 0);
    EXPECT_DOUBLE_EQ(c.texts[0].end_s, 3);
  }
  {  // two different frames at one index
    Collect c;
    Assembler a;
    a.push(frame(1, 9, 0, 2, "hello ", 0), c);
    a.push(frame(1, 9, 0, 2, "HELLO ", 2), c);
    ASSERT_EQ(c.texts.size(), 1u);
    EXPECT_EQ(c.texts[0].reason, Incomplete::conflict);
  }
  {  // a damaged frame is no part of a text; a single frame from the sender supersedes
    Collect c;
    Assembler a;
    a.push(frame(1, 9, 0, 2, "hello ", 0), c);
    Frame bad = frame(1, 9, 1, 2, "world", 2);
    bad.ok = false;
    a.push(bad, c);
    Frame single = frame(1, 0, 0, 0, "hi", 4);
    single.segment = {};
    single.flags = 0;
    a.push(single, c);
    ASSERT_EQ(c.texts.size(), 2u);
    EXPECT_EQ(c.texts[0].reason, Incomplete::superseded);
    EXPECT_TRUE(c.texts[1].complete);
    EXPECT_EQ(c.strings[1], "hi");
  }
  {  // other senders interleave freely; a text waits at most the timeout
    Collect c;
    Assembler a({.max_pending = 8, .gap_timeout_s = 10});
    a.push(frame(1, 9, 0, 2, "a", 0), c);
    a.push(frame(2, 9, 0, 2, "b", 0.5), c);
    a.push(frame(2, 9, 1, 2, "B", 1), c);
    a.advance(11.5, c);  // 1's last frame ended at 1 s: 10 s + a 1 s frame not yet over
    ASSERT_EQ(c.texts.size(), 1u);
    EXPECT_EQ(c.strings[0], "bB");
    a.advance(12.5, c);
    ASSERT_EQ(c.texts.size(), 2u);
    EXPECT_EQ(c.texts[1].reason, Incomplete::timed_out);
    EXPECT_EQ(c.texts[1].from, 1);
  }
  {  // more texts at once than slots: the oldest is given up, and said so
    Collect c;
    Assembler a({.max_pending = 2, .gap_timeout_s = 10});
    for (std::uint8_t s = 0; s < 3; ++s) a.push(frame(s, 1, 0, 2, "x", s), c);
    ASSERT_EQ(c.texts.size(), 1u);
    EXPECT_EQ(c.texts[0].reason, Incomplete::evicted);
    EXPECT_EQ(c.texts[0].from, 0);
    a.finish(c);
    EXPECT_EQ(c.texts.size(), 3u);
  }
  EXPECT_THROW(Assembler({.max_pending = 0}), std::invalid_argument);
  EXPECT_THROW(Assembler({.max_pending = 1, .gap_timeout_s = -1}), std::invalid_argument);
}

// Letter frames bind the alphabet and phoneme set into their CRC-24.
TEST(Identity, WrongAlphabetOrProfileIsRejected) {
  struct Pair {
    const char* sent_with;
    const char* heard_with;
    const char* text;
  };
  for (const Pair& c : {Pair{"letters", "letters:russian", "HELLO"},
                        Pair{"letters:russian", "letters", "ПРИВЕТ"},
                        Pair{"letters:hex", "letters:binary", "0110"},
                        Pair{"letters:binary", "letters:hex", "0110"}}) {
    const Profile tx = profile_by_name(c.sent_with);
    const Profile rx = profile_by_name(c.heard_with);
    const auto frames = split_text(tx, 1, 2, c.text, 3);
    const auto own = decode_buffer(tx, sound_of(tx, frames));
    ASSERT_EQ(own.size(), 1u) << c.sent_with;
    EXPECT_TRUE(own[0].ok) << c.sent_with;
    for (const auto& f : decode_buffer(rx, sound_of(tx, frames)))
      EXPECT_FALSE(f.ok) << c.sent_with << " heard as " << c.heard_with << ": " << f.text();
  }
}

TEST(Identity, EveryBuiltInLanguageHasItsOwnTag) {
  std::set<std::uint32_t> tags;
  std::size_t n = 0;
  for (const char* name :
       {"default", "default@1", "default@2", "default@3", "robust", "robust@1", "letters",
        "letters:russian", "letters:binary", "letters:hex", "letters@1", "letters@1:russian"}) {
    tags.insert(language_tag(profile_by_name(name)));
    ++n;
  }
  EXPECT_EQ(tags.size(), n);
  // The tag depends on what is on the wire, not on the name.
  Profile renamed = profile_by_name("default");
  renamed.name = "mine";
  EXPECT_EQ(language_tag(renamed), language_tag(profile_by_name("default")));
}
