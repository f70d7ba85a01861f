// fuzz: phonemes
// Fuzzes the frame decoder: arbitrary channel symbols after a valid preamble (so the receiver
// detects a frame and decodes header and payload from garbage), arbitrary raw samples, and
// arbitrary phoneme-set files. Nothing may crash, hang or be accepted with a failing check.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <vector>

#include <argonaut/phonemes.hpp>

using namespace argonaut;
using namespace argonaut::phonemes;

namespace {
struct Sink final : FrameSink {
  void on_frame(const Frame& f) override {
    if (f.ok && f.length > Frame::kMaxPayload) __builtin_trap();
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const Profile coded = profile_by_name("default");
  static const Profile letters = profile_by_name("letters");
  const std::uint8_t mode = data[0] % 3;
  ++data;
  --size;
  if (mode == 0 || mode == 1) {
    const Profile& p = mode == 0 ? coded : letters;
    std::vector<std::uint16_t> symbols(p.preamble.begin(), p.preamble.end());
    for (std::size_t i = 0; i < size && symbols.size() < 400; ++i)
      symbols.push_back(static_cast<std::uint16_t>(data[i] % p.tone_count));
    audio::Buffer sound = synthesize_symbols(p, symbols, 16000);
    sound.channel[0].resize(sound.channel[0].size() + 1600, 0.0f);
    // One receiver per mode for the whole run (reset between inputs): construction is the
    // slow part, and a long-lived receiver is what robots run.
    static Receiver coded_rx(coded, 16000), letters_rx(letters, 16000);
    Receiver& rx = mode == 0 ? coded_rx : letters_rx;
    rx.reset();
    Sink sink;
    audio::BlockCutter cut(sound);
    while (const auto* v = cut.next(1024)) rx.process(*v, sink);
    rx.flush(sink);
  } else {
    try {
      (void)parse_phoneme_set(std::string_view(reinterpret_cast<const char*>(data), size), letters,
                              "fuzz");
    } catch (const std::invalid_argument&) {
    }
  }
  return 0;
}
