// Consumer of argonaut::audio alone: resamples a tone (libsoxr) and writes and reads a WAV
// file (libsndfile), so both private dependencies must link.
#include <argonaut/audio.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

int main() {
  using namespace argonaut::audio;
  Buffer tone(1, 4800, 48000);
  for (std::size_t i = 0; i < tone.frames(); ++i)
    tone.channel[0][i] = static_cast<float>(0.5 * std::sin(2 * std::numbers::pi * 440.0 *
                                                           static_cast<double>(i) / 48000.0));
  const Buffer low = resample(tone, 16000);
  const auto path = std::filesystem::temp_directory_path() / "argonaut_consumer_audio.wav";
  write_file(path, low);
  const Buffer back = read_file(path);
  std::filesystem::remove(path);
  if (back.frames() != low.frames() || back.sample_rate_hz != 16000) {
    std::fprintf(stderr, "consumer_audio: %zu frames at %.0f Hz\n", back.frames(),
                 back.sample_rate_hz);
    return 1;
  }
  std::puts("consumer_audio: ok");
  return 0;
}
