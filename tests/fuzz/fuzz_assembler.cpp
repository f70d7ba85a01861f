// fuzz: phonemes
// Fuzzes the text assembler with arbitrary sequences of checked frames (any sender, id, index,
// count, text and time, in any order, with duplicates and conflicts), time steps and ends.
// Nothing may crash, and a complete text must be exactly the pieces of one text, in order:
// the oracle keeps, per sender and id, the last piece pushed at each index.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <tuple>

#include <argonaut/phonemes.hpp>

using namespace argonaut::phonemes;

namespace {
using Key = std::tuple<unsigned, unsigned, unsigned>;  // from, id, count
std::map<Key, std::map<unsigned, std::string>> g_pieces;

struct Check final : TextSink {
  void on_text(const Text& t) override {
    const Key key{t.from, t.segment.message_id, t.segment.count};
    if (!t.complete) {
      if (!t.text.empty()) __builtin_trap();  // an incomplete text never carries text
      g_pieces.erase(key);  // the assembler has let go of it
      return;
    }
    if (!t.segment.segmented()) {
      if (t.frames_received != 1) __builtin_trap();
      return;
    }
    if (t.frames_received != t.segment.count) __builtin_trap();
    const auto pieces = g_pieces[key];
    g_pieces.erase(key);
    std::string expected;
    for (unsigned i = 0; i < t.segment.count; ++i) {
      const auto it = pieces.find(i);
      if (it == pieces.end()) __builtin_trap();  // a piece that was never pushed
      expected += it->second;
    }
    if (expected != t.text) __builtin_trap();
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Profile profile = profile_by_name("default");
  g_pieces.clear();
  Assembler assembler({.max_pending = 3, .gap_timeout_s = 5});
  Check sink;
  double now_s = 0;
  std::size_t i = 0;
  while (i + 6 <= size) {
    const std::uint8_t op = data[i];
    if (op % 16 == 0) {  // time goes on
      now_s += data[i + 1] * 0.1;
      assembler.advance(now_s, sink);
      i += 2;
      continue;
    }
    Frame f;
    f.ok = op % 16 != 1;  // some damaged frames, never part of a text
    f.header_ok = true;
    f.from = data[i + 1] % 4;
    f.to = 255;
    f.profile = &profile;
    const unsigned count = data[i + 2] % 5;  // 0 (single), 1 (invalid), 2..4
    if (count >= 2) {
      f.flags = kFlagSegmented;
      f.segment = {static_cast<std::uint16_t>(data[i + 3] % 3), static_cast<std::uint8_t>(data[i + 4] % count),
                   static_cast<std::uint8_t>(count)};
    }
    const std::size_t length = std::min<std::size_t>(data[i + 5] % 8, size - (i + 6));
    std::memcpy(f.payload.data(), data + i + 6, length);
    f.length = length;
    f.sample_rate_hz = 1000;
    now_s += 0.5;
    f.first_frame = static_cast<std::int64_t>(now_s * 1000);
    f.end_frame = f.first_frame + 500;
    if (f.ok && f.segment.segmented()) {
      auto& pieces = g_pieces[Key{f.from, f.segment.message_id, f.segment.count}];
      // A duplicate of a piece keeps the first; a conflicting one ends the text anyway.
      pieces.try_emplace(f.segment.index, std::string(f.payload.data(), f.length));
    }
    assembler.push(f, sink);
    i += 6 + length;
  }
  assembler.finish(sink);
  return 0;
}
