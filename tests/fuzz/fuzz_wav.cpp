// fuzz: audio
// libFuzzer target: any bytes through libsndfile's virtual-I/O path must give a Buffer or a
// FileError, never a crash, a hang or a sanitizer report. Seeds: tests/fuzz/seeds/fuzz_wav/
// (written by `audio_test --gtest_filter=FuzzSeeds.*` with ARGONAUT_FUZZ_SEEDS_DIR set).
#include <argonaut/audio/file.hpp>

#include <cstddef>
#include <cstdint>
#include <span>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto bytes = std::span(reinterpret_cast<const std::byte*>(data), size);
    const argonaut::audio::Buffer b = argonaut::audio::read_memory(bytes, "fuzz");
    // Touch every sample so a wrong frame count would show up under ASan.
    float acc = 0;
    for (const auto& c : b.channel)
      for (float v : c) acc += v;
    (void)acc;
  } catch (const argonaut::audio::FileError&) {
  }
  return 0;
}
