// Consumer of argonaut::phonemes (with audio through it): round-trips a message (libfec).
#include <argonaut/audio.hpp>
#include <argonaut/phonemes.hpp>
#include <cstdio>

int main() {
  using namespace argonaut;
  const auto profile = phonemes::profile_by_name("default");
  phonemes::Message message;
  message.from = 1;
  message.to = 2;
  message.text = "consumer";
  const audio::Buffer sound = phonemes::synthesize(profile, message, 16000.0);
  const auto heard = phonemes::decode_buffer(profile, sound);
  if (heard.size() != 1 || !heard[0].ok || heard[0].text() != "consumer") {
    std::fprintf(stderr, "consumer_phonemes: round trip failed\n");
    return 1;
  }
  std::puts("consumer_phonemes: ok");
  return 0;
}
