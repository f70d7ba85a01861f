// argonaut say: text to sound.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <span>
#include <stdexcept>

#include <argonaut/audio/file.hpp>
#include <argonaut/audio/live.hpp>
#include <argonaut/phonemes.hpp>

#include "command.hpp"
#include "interrupt.hpp"
#include "live_link.hpp"
#include "live_source.hpp"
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
  bool play = false;   ///< --play: on the speaker (LiveOutput)
  std::string device;  ///< --device for --play
  std::string format = "pcm16";
  double gap_s = 0.2;
  int message_id = -1;         ///< -1: a random one
  bool ack = false;            ///< --ack: through the link layer, waiting for the acknowledgement
  int attempts = 4;            ///< --attempts: transmissions with --ack (the first and its retries)
  double ack_timeout_s = 3.0;  ///< --ack-timeout
  std::string text;
};

constexpr double kMaxGapS = 10;  ///< --gap limit
/// The speaker's buffer (PortAudio's suggested latency) for --play: a message is not a
/// conversation turn to the millisecond, and a deep buffer rides out a busy machine with fewer
/// output underflows (gaps in the sound that damage the frames). Measured at load 5-6 on 2
/// cores, 100 messages (tools/bench-live.sh loopback, one run each): 23 underflows with 0.2 s,
/// 17 with 0.5 s.
constexpr double kPlayLatencyS = 0.5;

// Opens the speaker: one channel, or two when the device takes no mono stream (many hw:
// devices); the mono sound goes to every channel. @throws audio::DeviceError.
std::unique_ptr<audio::LiveOutput> open_speaker(const SayOptions& o) {
  audio::LiveConfig c;
  c.device = o.device;
  c.channels = 1;
  c.sample_rate_hz = o.rate_hz;
  c.latency_s = kPlayLatencyS;
  try {
    try {
      return std::make_unique<audio::LiveOutput>(c);
    } catch (const audio::DeviceError&) {
      const auto d = audio::find_device(o.device, false);
      if (!d || d->max_output_channels < 2) throw;
      c.channels = 2;
      return std::make_unique<audio::LiveOutput>(c);
    }
  } catch (const audio::DeviceError& e) {
    throw audio::DeviceError(device_hint(e.what()));
  }
}

void write_sound(const SayOptions& o, const phonemes::Profile& profile,
                 const std::vector<phonemes::Message>& frames, audio::SampleFormat format,
                 std::size_t gap, std::size_t total);

// say --ack: one link frame to --to, played on the speaker while the input device listens for
// the acknowledgement (docs/PHONEMES.md, "The link layer"); retried by the link until it comes
// or --attempts ran out. 0 only if it came; 1 if not (or Ctrl-C first).
int run_say_ack(const SayOptions& o, const phonemes::Profile& profile) {
  if (!o.out.empty()) throw UsageError("--ack is live only: no --out with it");
  if (o.to == phonemes::kBroadcast)
    throw UsageError("--ack needs one addressee: --to 0..254 (a broadcast is never acknowledged)");
  if (o.to == o.from) throw UsageError("--ack: --to is our own address (--from)");
  if (o.from == phonemes::kBroadcast)
    throw UsageError("--ack: --from 255 is the broadcast address, not a sender's");
  phonemes::LinkConfig config;
  config.address = static_cast<std::uint8_t>(o.from);
  config.max_attempts = o.attempts;
  config.ack_timeout_s = o.ack_timeout_s;
  config.seed = (static_cast<std::uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}();
  {
    const phonemes::Link probe(profile, config);  // a letters profile: exit 2, with the reason
    if (o.text.size() > probe.max_text())
      throw UsageError("--ack carries one frame: at most " + std::to_string(probe.max_text()) +
                       " bytes on profile '" + profile.name + "', got " +
                       std::to_string(o.text.size()));
  }
  install_stop_handler();
  const auto speaker = open_speaker(o);
  LiveOptions live;
  live.live = true;
  live.device = o.device;
  live.rate_hz = o.rate_hz;
  std::unique_ptr<LiveSource> input;
  try {
    input = std::make_unique<LiveSource>(live, 1);
  } catch (const audio::DeviceError& e) {
    throw audio::DeviceError(device_hint(e.what()));
  }
  LiveLink link(profile, config, *input, *speaker);
  const std::uint16_t id = link.link().send(static_cast<std::uint8_t>(o.to), o.text, link.now_s());
  std::fprintf(stderr,
               "argonaut say: message %u to %d on %s; waiting for the acknowledgement (up to %d "
               "attempt(s), %.1f s each)\n",
               id, o.to, speaker->device().name.c_str(), o.attempts, o.ack_timeout_s);
  std::uint64_t said = 0;
  for (;;) {
    const bool going = link.step();
    if (link.link().counters().transmissions > said) {
      said = link.link().counters().transmissions;
      std::fprintf(stderr, "argonaut say: attempt %llu of %d said at %.2f s\n",
                   static_cast<unsigned long long>(said), o.attempts, link.now_s());
    }
    while (const auto e = link.link().next_event()) {
      if (link.underflows() > 0)
        std::fprintf(stderr,
                     "argonaut say: warning: %llu output underflow(s): the sound played with "
                     "gaps (the machine was too busy), frames may be damaged\n",
                     static_cast<unsigned long long>(link.underflows()));
      if (e->kind == phonemes::LinkEventKind::delivered) {
        std::fprintf(stderr,
                     "argonaut say: acknowledged by %u (message %u, %d attempt(s), %.2f s)\n",
                     e->peer, e->message_id, e->attempts, e->time_s);
        return kOk;
      }
      if (e->kind == phonemes::LinkEventKind::failed) {
        std::fprintf(stderr, "argonaut say: no acknowledgement from %u after %d attempt(s)\n",
                     e->peer, e->attempts);
        return kInputError;
      }
      // A message for us from someone else: say is not a listener; the link acked it.
    }
    if (!going) break;
  }
  std::fprintf(stderr, "argonaut say: stopped before an acknowledgement came (message %u)\n", id);
  return kInputError;
}

int run_say(const SayOptions& o) {
  if (o.ack) return run_say_ack(o, resolve_profile(o.profile, o.alphabet));  // --play implied
  if (o.out.empty() && !o.play)
    throw UsageError("say writes --out FILE, plays with --play, or both: neither was given");
  // Refuse a name write_file cannot write before any work (it would otherwise be WAV data
  // under, say, an .mp3 name).
  if (!o.out.empty() && !audio::container_for(o.out))
    throw std::invalid_argument("--out " + o.out +
                                ": cannot write this kind of file; say writes .wav, .flac or - "
                                "(WAV on standard output)");
  const phonemes::Profile profile = resolve_profile(o.profile, o.alphabet);
  // The same lowest rate as a receiver enforces, so that say never writes what listen refuses.
  if (o.rate_hz < profile.min_sample_rate_hz())
    throw UsageError("profile '" + profile.name + "' needs a sample rate of at least " +
                     std::to_string(static_cast<int>(std::ceil(profile.min_sample_rate_hz()))) +
                     " Hz, got --rate " + std::to_string(static_cast<int>(o.rate_hz)));
  // Every frame of one text carries the same id, so that a receiver never joins frames of two
  // texts; a random one keeps two runs of `say` apart.
  const auto id = static_cast<std::uint16_t>(
      o.message_id >= 0 ? o.message_id : std::random_device{}() & 0xFFFFu);
  const auto frames = phonemes::split_text(profile, static_cast<std::uint8_t>(o.from),
                                           static_cast<std::uint8_t>(o.to), o.text, id);
  audio::SampleFormat format = audio::SampleFormat::pcm_16;
  if (o.format == "pcm8")
    format = audio::SampleFormat::pcm_8;
  else if (o.format == "pcm24")
    format = audio::SampleFormat::pcm_24;
  else if (o.format == "pcm32")
    format = audio::SampleFormat::pcm_32;
  else if (o.format == "float")
    format = audio::SampleFormat::float_32;
  // Streamed a frame at a time: memory stays that of one frame however long the text.
  const auto gap = static_cast<std::size_t>(std::llround(o.gap_s * o.rate_hz));
  std::size_t total = 0;
  for (std::size_t i = 0; i < frames.size(); ++i)
    total += (i > 0 ? gap : 0) + phonemes::synthesized_frames(profile, frames[i], o.rate_hz);
  // The speaker first: a device that cannot be opened fails the command before any output.
  std::unique_ptr<audio::LiveOutput> speaker;
  if (o.play) speaker = open_speaker(o);
  if (!o.out.empty()) write_sound(o, profile, frames, format, gap, total);
  if (speaker) {
    // A frame at a time (the gap before it, then its sound): memory stays that of one frame.
    for (std::size_t i = 0; i < frames.size(); ++i) {
      audio::Buffer sound = phonemes::synthesize(profile, frames[i], o.rate_hz);
      if (i > 0)
        sound.channel[0].insert(sound.channel[0].begin(), gap, 0.0f);
      try {
        speaker->play(sound);
      } catch (const audio::DeviceError& e) {
        throw audio::DeviceError(device_hint(e.what()));
      }
    }
    const audio::LiveCounters c = speaker->counters();
    if (c.output_underflows > 0 || c.output_overflows > 0)
      std::fprintf(stderr,
                   "argonaut say: warning: %llu output underflow(s) on device \"%s\": the sound "
                   "played with gaps (the machine was too busy), frames may be damaged\n",
                   static_cast<unsigned long long>(c.output_underflows + c.output_overflows),
                   speaker->device().name.c_str());
    std::fprintf(stderr, "argonaut say: %zu frame(s), %.2f s at %.0f Hz, profile %s -> device %s\n",
                 frames.size(), static_cast<double>(total) / o.rate_hz, o.rate_hz,
                 profile.name.c_str(), speaker->device().name.c_str());
  }
  return kOk;
}

void write_sound(const SayOptions& o, const phonemes::Profile& profile,
                 const std::vector<phonemes::Message>& frames, audio::SampleFormat format,
                 std::size_t gap, std::size_t total) {
  audio::FileWriter writer(o.out, 1, o.rate_hz, format, total);
  const std::vector<float> silence(std::min<std::size_t>(gap, 65536), 0.0f);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    for (std::size_t left = i > 0 ? gap : 0; left > 0;) {
      const std::size_t n = std::min(left, silence.size());
      const float* p = silence.data();
      writer.write(audio::BlockView{std::span<const float* const>(&p, 1), n, o.rate_hz});
      left -= n;
    }
    const audio::Buffer sound = phonemes::synthesize(profile, frames[i], o.rate_hz);
    audio::BlockCutter cut(sound);
    while (const audio::BlockView* block = cut.next(65536)) writer.write(*block);
  }
  writer.close();
  if (o.out != "-")
    std::fprintf(stderr, "argonaut say: %zu frame(s), %.2f s at %.0f Hz, profile %s -> %s\n",
                 frames.size(), static_cast<double>(total) / o.rate_hz, o.rate_hz,
                 profile.name.c_str(), o.out.c_str());
}

const Registrar registrar{Command{
    "say", 10, [](CLI::App& app, int& exit_code) {
      auto options = std::make_shared<SayOptions>();
      auto* cmd = app.add_subcommand(
          "say", "Say a message: text to tonal phonemes, as a WAV file or on the speaker");
      cmd->footer(
          "Examples:\n"
          "  argonaut say --out hello.wav \"hello robot\"\n"
          "  argonaut say --profile robust --from 3 --to 7 --rate 16000 --out call.wav \"come "
          "here\"\n"
          "  argonaut say --alphabet russian --out privet.wav \"ПРИВЕТ\"     (letter mode)\n"
          "  argonaut say --out - \"hi\" | aplay\n"
          "  say --play \"hello robot\"   (on the speaker; --device picks one)\n"
          "  say --from 1 --to 2 --ack \"come here\"   (plays it, waits for robot 2's ack)\n"
          "Text longer than one frame carries is split into up to 255 frames that carry one\n"
          "message id and their place (index of count): a receiver prints the text only when\n"
          "all of them arrived. At most 11220 bytes (default), 15300 (robust), 16320 letters.\n"
          "With --ack (live: --play implied; one frame, at most 45 bytes on default) it goes\n"
          "through the link layer: it is said, the input device (the same --device) listens for\n"
          "the addressee's acknowledgement, and it is said again after --ack-timeout plus a\n"
          "random back-off, up to --attempts times, never while a frame is heard on the band.\n"
          "Exit status: 0 (output underflows while playing are reported on standard error;\n"
          "with --ack: only if the acknowledgement came), 1 when the file cannot be written or\n"
          "the device cannot be opened or fails (with --ack: also when no acknowledgement came\n"
          "after --attempts, or Ctrl-C came first), 2 on a usage error (neither --out nor\n"
          "--play; --ack with a broadcast or own --to, --out, or a text too long).");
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
      cmd->add_option("--message-id", options->message_id,
                      "Id carried by the frames of a multi-frame text, 0..65535 (default: random)")
          ->check(CLI::Range(0, 65535));
      cmd->add_option("--out,-o", options->out,
                      "Output file (.wav or .flac), - for WAV on standard output");
      cmd->add_flag("--play", options->play,
                    "Play on the speaker (PortAudio's default output, or --device); with --out "
                    "the file is written as well");
      cmd->add_option("--device", options->device,
                      "With --play: the output device, by index or by name (a case-insensitive "
                      "substring); `argonaut devices` lists them");
      cmd->add_flag("--ack", options->ack,
                    "Live (implies --play), with --to: wait for the addressee's acknowledgement, "
                    "retrying; exit 0 only if it came");
      cmd->add_option("--attempts", options->attempts,
                      "With --ack: transmissions, the first and its retries, 1..16 (default 4)")
          ->check(CLI::Range(1, 16));
      cmd->add_option("--ack-timeout", options->ack_timeout_s,
                      "With --ack: seconds to wait for the acknowledgement after each "
                      "transmission ends, 0.5..60 (default 3)")
          ->check(finite_range(0.5, 60, "s"));
      cmd->add_option("text", options->text, "The message (UTF-8)")->required();
      cmd->callback([options, cmd, &exit_code] {
        exit_code = run_guarded("say", [&] {
          if (!options->ack)
            for (const char* name : {"--attempts", "--ack-timeout"})
              if (cmd->count(name) > 0) throw UsageError(std::string(name) + " needs --ack");
          return run_say(*options);
        });
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
