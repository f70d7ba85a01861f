// fuzz: audio
// libFuzzer target: any bytes through the readers must give audio or a FileError, never a
// crash, a hang or a sanitizer report: read_memory() (seekable virtual I/O, the whole-file path)
// and FileReader over a stream (the path of standard input and pipes: bounded header, streaming
// WAV headers, truncation), handed out in pieces whose sizes come from the input's first byte.
// Seeds: tests/fuzz/seeds/fuzz_wav/ (written by `audio_test --gtest_filter=FuzzSeeds.*` with
// ARGONAUT_FUZZ_SEEDS_DIR set).
#include <argonaut/audio/file.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>

namespace {

class Pieces final : public argonaut::audio::ByteSource {
 public:
  Pieces(std::span<const std::byte> bytes, std::size_t piece) : bytes_(bytes), piece_(piece) {}
  std::size_t read(std::span<std::byte> out) override {
    const std::size_t n = std::min({out.size(), piece_, bytes_.size() - pos_});
    std::memcpy(out.data(), bytes_.data() + pos_, n);
    pos_ += n;
    return n;
  }

 private:
  std::span<const std::byte> bytes_;
  std::size_t piece_, pos_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::span(reinterpret_cast<const std::byte*>(data), size);
  float acc = 0;
  try {
    const argonaut::audio::Buffer b = argonaut::audio::read_memory(bytes, "fuzz");
    // Touch every sample so a wrong frame count would show up under ASan.
    for (const auto& c : b.channel)
      for (float v : c) acc += v;
  } catch (const argonaut::audio::FileError&) {
  }
  try {
    // Piece sizes 1..256 and 4096: every boundary of the header walk and of the samples.
    const std::size_t piece = size == 0 ? 1 : (data[0] == 0 ? 4096 : data[0]);
    argonaut::audio::FileReader r(std::make_unique<Pieces>(bytes, piece), "fuzz-stream");
    std::size_t block = 1 + (size > 1 ? data[1] : 0) * 4;
    while (const argonaut::audio::BlockView* v = r.read(block)) {
      for (std::size_t c = 0; c < v->channels(); ++c)
        for (std::size_t i = 0; i < v->frames; ++i) acc += v->channel[c][i];
      block = block % 1000 + 1;
    }
    (void)r.truncated();
  } catch (const argonaut::audio::FileError&) {
  }
  volatile float sink = acc;
  (void)sink;
  return 0;
}
