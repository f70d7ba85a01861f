// argonaut say: text to sound.
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <argonaut/audio/file.hpp>
#include <argonaut/phonemes.hpp>

#include "command.hpp"
#include "phoneme_cli.hpp"

namespace argonaut::tools {
namespace {

struct SayOptions {
  std::string profile;
  std::string alphabet;
  int from = 0;
  int to = phonemes::kBroadcast;
  double rate_hz = 48000;
  std::string out;
  std::string format = "pcm16";
  double gap_s = 0.2;
  std::string text;
};

constexpr double kMaxGapS = 10;  ///< --gap limit

int run_say(const SayOptions& o) {
  const phonemes::Profile profile = resolve_profile(o.profile, o.alphabet);
  // The same lowest rate as a receiver enforces, so that say never writes what listen refuses.
  if (o.rate_hz < profile.min_sample_rate_hz())
    throw UsageError("profile '" + profile.name + "' needs a sample rate of at least " +
                     std::to_string(static_cast<int>(std::ceil(profile.min_sample_rate_hz()))) +
                     " Hz, got --rate " + std::to_string(static_cast<int>(o.rate_hz)));
  const auto pieces = split_message(profile, o.text);
  audio::Buffer all(1, 0, o.rate_hz);
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    phonemes::Message m;
    m.from = static_cast<std::uint8_t>(o.from);
    m.to = static_cast<std::uint8_t>(o.to);
    m.text = pieces[i];
    m.flags = i + 1 < pieces.size() ? 1 : 0;
    const audio::Buffer sound = phonemes::synthesize(profile, m, o.rate_hz);
    auto& y = all.channel[0];
    if (i > 0) y.resize(y.size() + static_cast<std::size_t>(o.gap_s * o.rate_hz), 0.0f);
    y.insert(y.end(), sound.channel[0].begin(), sound.channel[0].end());
  }
  audio::SampleFormat format = audio::SampleFormat::pcm_16;
  if (o.format == "pcm8")
    format = audio::SampleFormat::pcm_8;
  else if (o.format == "pcm24")
    format = audio::SampleFormat::pcm_24;
  else if (o.format == "pcm32")
    format = audio::SampleFormat::pcm_32;
  else if (o.format == "float")
    format = audio::SampleFormat::float_32;
  audio::write_file(o.out, all, format);
  if (o.out != "-")
    std::fprintf(stderr, "argonaut say: %zu frame(s), %.2f s at %.0f Hz, profile %s -> %s\n",
                 pieces.size(), all.duration_s(), o.rate_hz, profile.name.c_str(), o.out.c_str());
  return kOk;
}

const Registrar registrar{Command{
    "say", 10, [](CLI::App& app, int& exit_code) {
      auto options = std::make_shared<SayOptions>();
      auto* cmd = app.add_subcommand("say", "Say a message: text to tonal phonemes, as a WAV file");
      cmd->footer(
          "Examples:\n"
          "  argonaut say --out hello.wav \"hello robot\"\n"
          "  argonaut say --profile robust --from 3 --to 7 --rate 16000 --out call.wav \"come "
          "here\"\n"
          "  argonaut say --alphabet russian --out privet.wav \"ПРИВЕТ\"     (letter mode)\n"
          "  argonaut say --out - \"hi\" | aplay\n"
          "Text longer than one frame carries is split into several frames (flag 'more follows').");
      cmd->add_option("--profile,-p", options->profile,
                      "Profile: default, robust, letters[:ALPHABET], with @1..@3 for another band");
      cmd->add_option(
          "--alphabet,-a", options->alphabet,
          "Letter mode with this alphabet: binary, hex, latin, russian or a phoneme-set file");
      cmd->add_option("--from", options->from, "Sender address 0..255")->check(CLI::Range(0, 255));
      cmd->add_option("--to", options->to, "Receiver address 0..255 (255: everyone)")
          ->check(CLI::Range(0, 255));
      cmd->add_option("--rate", options->rate_hz,
                      "Output sample rate in Hz, at least the profile's lowest (default 13922, "
                      "robust and letters below 8000)")
          ->check(finite_range(8000, 384000, "Hz"));
      cmd->add_option("--format", options->format, "pcm8, pcm16, pcm24, pcm32 or float")
          ->check(CLI::IsMember({"pcm8", "pcm16", "pcm24", "pcm32", "float"}));
      // Bounded so that the output (and the memory that holds it) grows with the text only.
      cmd->add_option("--gap", options->gap_s, "Silence between frames of a long text, seconds")
          ->check(finite_range(0, kMaxGapS, "s"));
      cmd->add_option("--out,-o", options->out,
                      "Output file (.wav or .flac), - for WAV on standard output")
          ->required();
      cmd->add_option("text", options->text, "The message (UTF-8)")->required();
      cmd->callback(
          [options, &exit_code] { exit_code = run_guarded("say", [&] { return run_say(*options); }); });
    }}};

}  // namespace
}  // namespace argonaut::tools
