// argonaut listen: sound to messages.
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <tuple>

#include <nlohmann/json.hpp>

#include <argonaut/audio/file.hpp>
#include <argonaut/phonemes.hpp>

#include "command.hpp"
#include "file_source.hpp"
#include "interrupt.hpp"
#include "listen_hooks.hpp"
#include "live_link.hpp"
#include "live_source.hpp"
#include "phoneme_cli.hpp"
#include "text_escape.hpp"

namespace argonaut::tools {
namespace {

struct ListenOptions {
  std::vector<std::string> profiles;
  std::string alphabet;
  bool json = false;
  int channel = -1;  ///< --channel: the only channel listened to; -1: every channel
  std::vector<std::string> files;
  LiveOptions live;        ///< --live and its companions
  std::string array_path;  ///< --array (read from the extras' option): the default --channels
  int ack_as = -1;         ///< --ack-as N: answer link messages to N with an ack on the speaker
  ListenExtras extras;
};

// Frames in, texts out: damaged frames are reported as they come, and texts are printed only
// when the assembler hands them out complete (every frame of a multi-frame text arrived and
// passed its checks, with one message id); an incomplete text is reported on standard error
// with the frames that are missing, and its pieces are never printed as text.
class Printer final : public phonemes::FrameSink, public phonemes::TextSink {
 public:
  Printer(const ListenOptions& o, std::string file) : options_(o), file_(std::move(file)) {}

  void on_frame(const phonemes::Frame& f) override {
    const std::string profile = f.profile ? f.profile->name : "";
    if (!f.ok) {
      if (options_.json) {
        nlohmann::json j = common(f.from, f.to, profile, f.start_s(), f.end_s(), f.snr_db);
        j["ok"] = false;
        j["damaged"] = "frame";
        j["corrected_symbols"] = f.corrected_symbols;
        j["drift"] = round6(f.drift);
        if (options_.extras.annotate) options_.extras.annotate(f, j);
        print_json(j);
      }
      std::fprintf(stderr, "argonaut listen: %s: damaged frame at %.3f s (from %u to %u, %s)\n",
                   file_.c_str(), f.start_s(), f.from, f.to, profile.c_str());
      return;
    }
    // The bearing is measured while the frame's audio is still held: the first frame of a
    // multi-frame text gives the text's bearing.
    if (options_.json && options_.extras.annotate && f.segment.segmented()) {
      const Key key{profile, f.from, f.segment.message_id};
      if (!annotations_.count(key)) {
        nlohmann::json a = nlohmann::json::object();
        options_.extras.annotate(f, a);
        annotations_[key] = std::move(a);
      }
    }
    assembler_.push(f, *this);
  }

  void on_text(const phonemes::Text& t) override {
    const std::string profile = t.profile ? t.profile->name : "";
    const Key key{profile, t.from, t.segment.message_id};
    nlohmann::json annotation;
    if (auto it = annotations_.find(key); it != annotations_.end() && t.segment.segmented()) {
      annotation = std::move(it->second);
      annotations_.erase(it);
    }
    if (!t.complete) {
      std::string have, missing;  // frame numbers from 1, comma-separated
      for (std::size_t i = 0; i < t.segment.count; ++i) {
        std::string& list = t.received.test(i) ? have : missing;
        if (!list.empty()) list += ',';
        list += std::to_string(i + 1);
      }
      std::fprintf(stderr,
                   "argonaut listen: %s: incomplete message at %.3f s (from %u to %u, %s, id %u): "
                   "frames %s of %u arrived, %s missing (%s); not printed\n",
                   file_.c_str(), t.start_s, t.from, t.to, profile.c_str(),
                   t.segment.message_id, have.c_str(), t.segment.count, missing.c_str(),
                   std::string(phonemes::to_string(t.reason)).c_str());
      if (options_.json) {
        nlohmann::json j = common(t.from, t.to, profile, t.start_s, t.end_s, t.snr_db);
        j["ok"] = false;
        j["damaged"] = "incomplete";
        j["reason"] = std::string(phonemes::to_string(t.reason));
        j["message_id"] = t.segment.message_id;
        j["frames"] = t.segment.count;
        nlohmann::json arrived = nlohmann::json::array(), lost = nlohmann::json::array();
        for (std::size_t i = 0; i < t.segment.count; ++i)
          (t.received.test(i) ? arrived : lost).push_back(i + 1);
        j["frames_arrived"] = arrived;
        j["frames_missing"] = lost;
        merge(j, annotation);
        print_json(j);
      }
      return;
    }
    const bool text = valid_utf8(t.text);
    if (!text)
      std::fprintf(stderr,
                   "argonaut listen: %s: message at %.3f s from %u is binary (%zu bytes, not "
                   "UTF-8): printed with \\xHH escapes\n",
                   file_.c_str(), t.start_s, t.from, t.text.size());
    if (!options_.json) {
      const std::string line = escape_text(t.text);
      std::fwrite(line.data(), 1, line.size(), stdout);
      std::fputc('\n', stdout);
      std::fflush(stdout);
      return;
    }
    nlohmann::json j = common(t.from, t.to, profile, t.start_s, t.end_s, t.snr_db);
    j["ok"] = true;
    if (text)
      j["text"] = std::string(t.text);
    else
      j["text"] = nullptr;
    j["binary"] = !text;
    j["hex"] = to_hex(t.text);
    j["corrected_symbols"] = t.corrected_symbols;
    j["rs_corrected_bytes"] = t.rs_corrected_bytes;
    j["drift"] = round6(t.first ? t.first->drift : 0);
    j["frames"] = t.segment.segmented() ? t.segment.count : 1;
    if (t.segment.segmented()) j["message_id"] = t.segment.message_id;
    if (t.segment.segmented())
      merge(j, annotation);
    else if (options_.extras.annotate && t.first)
      options_.extras.annotate(*t.first, j);
    print_json(j);
  }

  void advance(double now_s) { assembler_.advance(now_s, *this); }
  void finish() { assembler_.finish(*this); }

 private:
  using Key = std::tuple<std::string, unsigned, unsigned>;

  nlohmann::json common(unsigned from, unsigned to, const std::string& profile, double start_s,
                        double end_s, float snr_db) const {
    nlohmann::json j;
    j["file"] = file_;
    j["ok"] = false;
    j["from"] = from;
    j["to"] = to;
    j["start_s"] = round3(start_s);
    j["end_s"] = round3(end_s);
    j["snr_db"] = round3(snr_db);
    j["profile"] = profile;
    return j;
  }
  static void merge(nlohmann::json& j, const nlohmann::json& extra) {
    if (extra.is_object())
      for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  }
  static void print_json(const nlohmann::json& j) {
    // Text is valid UTF-8 here (binary payloads go as hex), so nothing is replaced.
    std::puts(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::strict).c_str());
    std::fflush(stdout);
  }
  static double round3(double v) { return std::round(v * 1000) / 1000; }
  static double round6(double v) { return std::round(v * 1e6) / 1e6; }
  const ListenOptions& options_;
  std::string file_;
  phonemes::Assembler assembler_;
  std::map<Key, nlohmann::json> annotations_;
};

// More than one channel: one receiver per channel (and profile) hears every channel, so a
// message on any one of them is heard; a message on several is heard once per channel. Each
// frame is held until the stream has run kHold_s past the block it was heard in, long enough
// for its copies on other channels (they end within milliseconds of it, in the same or the
// next block) to arrive; of the copies that overlap it in time with the same profile, sender,
// receiver, flags and length (and text, when intact) one goes on: the first intact copy, else
// the first. A copy that arrives after its frame went on is dropped, unless it is intact and
// the frame was not.
class ChannelMerge {
 public:
  static constexpr double kHold_s = 0.5;
  static constexpr double kRemember_s = 5.0;

  struct Tap final : phonemes::FrameSink {
    ChannelMerge* merge = nullptr;
    std::size_t channel = 0;
    void on_frame(const phonemes::Frame& f) override { merge->heard(f, channel); }
  };

  ChannelMerge(phonemes::FrameSink& out, std::size_t& current_channel, double rate_hz,
               bool hold)
      : out_(out),
        current_channel_(current_channel),
        hold_frames_(hold ? static_cast<std::int64_t>(kHold_s * rate_hz) : 0),
        remember_frames_(static_cast<std::int64_t>(kRemember_s * rate_hz)) {}

  /// The stream has been read up to `stream_frame`: passes on every frame due.
  void advance(std::int64_t stream_frame) {
    now_ = stream_frame;
    while (!pending_.empty() && pending_.front().heard_at + hold_frames_ <= now_) release();
    while (!done_.empty() && done_.front().frame.end_frame + remember_frames_ < now_)
      done_.pop_front();
  }
  /// End of the stream: passes on everything held.
  void finish() {
    while (!pending_.empty()) release();
  }

 private:
  struct Held {
    phonemes::Frame frame;
    std::size_t channel;
    std::int64_t heard_at;
  };

  static bool same(const phonemes::Frame& a, const phonemes::Frame& b) {
    if (a.from != b.from || a.to != b.to || a.flags != b.flags || a.length != b.length)
      return false;
    if (!(a.first_frame < b.end_frame && b.first_frame < a.end_frame)) return false;
    const std::string_view pa = a.profile ? std::string_view(a.profile->name) : "";
    const std::string_view pb = b.profile ? std::string_view(b.profile->name) : "";
    if (pa != pb) return false;
    return !(a.ok && b.ok) || a.text() == b.text();
  }

  void heard(const phonemes::Frame& f, std::size_t channel) {
    for (Held& h : pending_)
      if (same(h.frame, f)) {
        if (f.ok && !h.frame.ok) {
          h.frame = f;  // an intact copy replaces a damaged one, in its place in the order
          h.channel = channel;
        }
        return;
      }
    for (const Held& h : done_)
      if (same(h.frame, f) && (h.frame.ok || !f.ok)) return;
    pending_.push_back({f, channel, now_});
    if (hold_frames_ == 0) release();
  }

  void release() {
    Held h = pending_.front();
    pending_.pop_front();
    current_channel_ = h.channel;
    out_.on_frame(h.frame);
    done_.push_back(std::move(h));
  }

  phonemes::FrameSink& out_;
  std::size_t& current_channel_;
  std::int64_t hold_frames_;
  std::int64_t remember_frames_;
  std::int64_t now_ = 0;
  std::deque<Held> pending_, done_;
};

// Receivers on more channels than this cost too much CPU (each is a full receiver): a wider
// recording is heard on its first kMaxListenChannels channels, with a warning, unless
// --channel picks one.
constexpr std::size_t kMaxListenChannels = 8;

// `report_counters`: a device or a stream, whose anomalies are the point (--json ends with
// their object); a file has none.
int listen_source(const ListenOptions& options, const std::vector<phonemes::Profile>& profiles,
                  BlockSource& source, bool report_counters) {
  const std::string file = source.name();
  const std::size_t channels = source.channels();
  // The channels listened to: --channel, else channel 0 under --array (the direction path
  // listens on the first microphone), else every channel up to the cap.
  std::vector<std::size_t> heard;
  if (options.channel >= 0) {
    if (static_cast<std::size_t>(options.channel) >= channels)
      throw std::invalid_argument("--channel " + std::to_string(options.channel) +
                                  " but the audio has " + std::to_string(channels) +
                                  " channel(s), numbered from 0");
    heard.push_back(static_cast<std::size_t>(options.channel));
  } else if (options.extras.hear_first_channel) {
    heard.push_back(0);
  } else {
    for (std::size_t c = 0; c < std::min(channels, kMaxListenChannels); ++c) heard.push_back(c);
    if (channels > kMaxListenChannels)
      std::fprintf(stderr,
                   "argonaut listen: %s: warning: %zu channels; listening to channels 0-%zu only "
                   "(--channel N for another)\n",
                   file.c_str(), channels, kMaxListenChannels - 1);
  }
  // The channel of the frame being printed goes into its JSON through the annotate hook.
  std::size_t current_channel = heard.front();
  ListenOptions o = options;
  o.extras.annotate = [&current_channel, inner = options.extras.annotate](
                          const phonemes::Frame& f, nlohmann::json& j) {
    j["channel"] = current_channel;
    if (inner) inner(f, j);
  };
  Printer printer(o, file);
  ChannelMerge merge(printer, current_channel, source.sample_rate_hz(), heard.size() > 1);
  std::vector<std::unique_ptr<phonemes::Receiver>> receivers;
  std::vector<std::unique_ptr<ChannelMerge::Tap>> taps;
  for (const std::size_t c : heard)
    for (const auto& p : profiles) {
      phonemes::ReceiverOptions ro;
      ro.channel = c;
      receivers.push_back(std::make_unique<phonemes::Receiver>(p, source.sample_rate_hz(), ro));
      taps.push_back(std::make_unique<ChannelMerge::Tap>());
      taps.back()->merge = &merge;
      taps.back()->channel = c;
    }
  if (o.extras.begin_file) o.extras.begin_file(source);
  CounterReport report("listen", source);
  while (const audio::BlockView* block = source.next()) {
    if (o.extras.on_block) o.extras.on_block(*block);
    for (std::size_t i = 0; i < receivers.size(); ++i) receivers[i]->process(*block, *taps[i]);
    const std::int64_t read_to = block->first_frame + static_cast<std::int64_t>(block->frames);
    merge.advance(read_to);
    printer.advance(static_cast<double>(read_to) / block->sample_rate_hz);
    report.poll(read_to);
  }
  // The end of the input, --seconds, or Ctrl-C: the frame still in the receivers is decoded.
  for (std::size_t i = 0; i < receivers.size(); ++i) receivers[i]->flush(*taps[i]);
  merge.finish();
  printer.finish();
  if (report_counters) {
    report.finish();
    if (o.json) {
      std::puts(report.json().dump().c_str());
      std::fflush(stdout);
    }
  }
  // A cut file or stream: the messages before the cut were decoded; say what is missing.
  if (const std::string warning = source.warning(); !warning.empty())
    std::fprintf(stderr, "argonaut listen: %s: warning: %s; messages after that are lost\n",
                 file.c_str(), warning.c_str());
  return kOk;
}

// The microphones an array file describes ({"mics": [...]}); the file was read and checked by
// the --array extras already, so this only counts.
std::size_t array_microphones(const std::string& path) {
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_object() && j.contains("mics") && j["mics"].is_array() && !j["mics"].empty())
    return j["mics"].size();
  throw InputError("--array " + path + ": no \"mics\" list to take the channel count from");
}

// listen --live --ack-as N: the link layer answers every link message addressed to N with an
// acknowledgement on the speaker (the output side of --device), and prints each message once
// however many retries it hears; every other frame is printed as listen prints it.
int listen_ack(const ListenOptions& o, const phonemes::Profile& profile, LiveSource& source,
               audio::LiveOutput& speaker) {
  Printer printer(o, source.name());
  phonemes::LinkConfig config;
  config.address = static_cast<std::uint8_t>(o.ack_as);
  config.seed = (static_cast<std::uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}();
  LiveLink live(profile, config, source, speaker,
                [&printer](const phonemes::Frame& f) { printer.on_frame(f); });
  const auto print = [&](const phonemes::LinkEvent& e) {
    if (!o.json) {
      const std::string line = escape_text(e.text);
      std::fwrite(line.data(), 1, line.size(), stdout);
      std::fputc('\n', stdout);
    } else {
      nlohmann::json j;
      j["file"] = source.name();
      j["ok"] = true;
      j["from"] = e.peer;
      j["to"] = o.ack_as;
      const bool text = valid_utf8(e.text);
      if (text)
        j["text"] = e.text;
      else
        j["text"] = nullptr;
      j["binary"] = !text;
      j["hex"] = to_hex(e.text);
      j["message_id"] = e.message_id;
      j["link"] = "received";
      j["profile"] = profile.name;
      std::puts(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::strict).c_str());
    }
    std::fflush(stdout);
  };
  for (bool going = true; going;) {
    going = live.step();
    while (const auto e = live.link().next_event())
      if (e->kind == phonemes::LinkEventKind::received) print(*e);
  }
  live.flush();
  while (const auto e = live.link().next_event())
    if (e->kind == phonemes::LinkEventKind::received) print(*e);
  printer.finish();
  const phonemes::LinkCounters& c = live.link().counters();
  std::fprintf(
      stderr,
      "argonaut listen: link %d: %llu message(s) received, %llu duplicate(s), %llu "
      "ack(s) sent, %llu own frame(s) heard back, %llu refused\n",
      o.ack_as, static_cast<unsigned long long>(c.received),
      static_cast<unsigned long long>(c.duplicates), static_cast<unsigned long long>(c.acks_sent),
      static_cast<unsigned long long>(c.self_heard), static_cast<unsigned long long>(c.refused));
  if (live.underflows() > 0)
    std::fprintf(stderr, "argonaut listen: warning: %llu output underflow(s) while acknowledging\n",
                 static_cast<unsigned long long>(live.underflows()));
  CounterReport report("listen", source);
  report.finish();
  if (o.json) {
    std::puts(report.json().dump().c_str());
    std::fflush(stdout);
  }
  return kOk;
}

int listen_live(const ListenOptions& o, const std::vector<phonemes::Profile>& profiles) {
  const std::size_t channels = o.live.channels > 0        ? o.live.channels
                               : !o.array_path.empty() ? array_microphones(o.array_path)
                                                       : 1;
  install_stop_handler();
  std::unique_ptr<audio::LiveOutput> speaker;
  if (o.ack_as >= 0) {
    if (profiles.size() != 1)
      throw UsageError("--ack-as answers on one profile: give one --profile");
    (void)phonemes::Link(profiles.front(), {});  // a letters profile: exit 2, with the reason
    audio::LiveConfig out;
    out.device = o.live.device;
    out.sample_rate_hz = o.live.rate_hz;
    out.latency_s = 0.5;  // as say --play: a deep buffer rides out a busy machine
    try {
      speaker = std::make_unique<audio::LiveOutput>(out);
    } catch (const audio::DeviceError& e) {
      throw audio::DeviceError(device_hint(e.what()));
    }
  }
  LiveSource source(o.live, channels);
  std::fprintf(stderr, "argonaut listen: listening on %s (%.0f Hz, %zu channel(s)); %s\n",
               source.name().c_str(), source.sample_rate_hz(), source.channels(),
               o.live.seconds > 0 ? "stops after --seconds or Ctrl-C" : "Ctrl-C stops");
  try {
    if (speaker) return listen_ack(o, profiles.front(), source, *speaker);
    return listen_source(o, profiles, source, true);
  } catch (const std::invalid_argument& e) {
    // A refused combination (--channel past the device's channels): an input error, exit 1.
    throw InputError(source.name() + ": " + e.what());
  }
}

int run_listen(const ListenOptions& o) {
  std::vector<phonemes::Profile> profiles;
  for (const auto& list : o.profiles.empty() ? std::vector<std::string>{""} : o.profiles) {
    std::size_t start = 0;
    while (start <= list.size()) {
      const auto comma = list.find(',', start);
      const std::string name =
          list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      profiles.push_back(resolve_profile(name, o.alphabet));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  if (o.live.live) return listen_live(o, profiles);
  int code = kOk;
  for (const auto& file : o.files) {
    try {
      FileSource source(file);
      listen_source(o, profiles, source, source.is_stream());
    } catch (const audio::FileError& e) {
      std::fprintf(stderr, "argonaut listen: %s\n", e.what());
      code = kInputError;
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "argonaut listen: %s: %s\n", file.c_str(), e.what());
      code = kInputError;
    }
  }
  return code;
}

const Registrar registrar{Command{
    "listen", 20, [](CLI::App& app, int& exit_code) {
      auto options = std::make_shared<ListenOptions>();
      auto* cmd = app.add_subcommand("listen", "Listen: decode tonal messages in WAV/FLAC files");
      cmd->footer(
          "Prints one line per message: the text, or with --json one JSON object per line\n"
          "(text, hex, binary, from, to, start_s, end_s, snr_db, frames, profile). A text\n"
          "is printed only when every one of its frames arrived and passed its checks;\n"
          "damaged frames and incomplete texts are reported on standard error (and as\n"
          "\"ok\": false objects with --json), never printed as text. Plain output keeps\n"
          "one message per line: backslash, newline, CR, tab and NUL print as \\\\, \\n,\n"
          "\\r, \\t, \\0, other control bytes and bytes that are not UTF-8 as \\xHH.\n"
          "Every channel is heard (up to 8; a message on several is printed once, --json gives\n"
          "its \"channel\"), or only --channel N. Standard input is decoded as it arrives.\n"
          "A file or stream cut short: the messages before the cut are printed and a warning\n"
          "goes to standard error (exit 0).\n"
          "Exit status: 0 when every input was read, 1 when an input cannot be read as audio,\n"
          "2 on a usage error.\n"
          "Examples:\n"
          "  argonaut listen hello.wav\n"
          "  argonaut listen --json --profile default,default@1 room.wav   (two bands at once)\n"
          "  argonaut say --out - hi | argonaut listen -\n"
          "Live (--live: a microphone through PortAudio, `argonaut devices` lists them):\n"
          "  listen --live [--device D] [--rate HZ] [--channels N] [--array A.json] [--json]\n"
          "Each message is printed as it is decoded; Ctrl-C (or --seconds S of audio) stops:\n"
          "the frame being heard is decoded, the device closed, exit 0. Device overflows and\n"
          "underflows go to standard error as they happen and at the end; with --json (also\n"
          "for standard input) the last line is {\"source\", \"overflows\", \"underflows\",\n"
          "\"frames_lost\"}. A device that cannot be opened or fails: exit 1.\n"
          "  listen --live --ack-as N [--device D]   (answer link messages to N, e.g. from\n"
          "  `say --ack --to N`, with an acknowledgement on the output side of --device; each\n"
          "  is printed once however many retries are heard; one --profile, first channel)");
      // One value per occurrence: the input files are not a required positional any more (none
      // with --live), so a greedy --profile would swallow them.
      cmd->add_option("--profile,-p", options->profiles,
                      "Profile(s) to listen for; several as a comma list or repeated option")
          ->allow_extra_args(false);
      cmd->add_option("--alphabet,-a", options->alphabet, "Letter mode with this alphabet");
      cmd->add_flag("--json", options->json, "One JSON object per line");
      cmd->add_option("--channel", options->channel,
                      "Listen to this channel only (0 = the first, left); default: every "
                      "channel (up to 8), each message printed once")
          ->check(CLI::Range(0, 1023));
      add_listen_extras(*cmd, options->extras);
      add_live_options(*cmd, options->live);
      cmd->add_option("--ack-as", options->ack_as,
                      "With --live: acknowledge link messages addressed to this address 0..254 "
                      "on the speaker (say --ack's peer)")
          ->check(CLI::Range(0, 254));
      cmd->add_option("files", options->files, "Input files (- for standard input); none with --live");
      cmd->callback([options, cmd, &exit_code] {
        exit_code = run_guarded("listen", [&] {
          if (options->live.live && !options->files.empty())
            throw UsageError("--live reads a device: give no input files with it");
          if (!options->live.live && options->files.empty())
            throw UsageError("give input files (- for standard input), or --live");
          if (!options->live.live)
            for (const char* name : {"--device", "--rate", "--channels", "--seconds", "--ack-as"})
              if (cmd->count(name) > 0) throw UsageError(std::string(name) + " needs --live");
          if (const CLI::Option* array = cmd->get_option_no_throw("--array"))
            if (array->count() > 0) options->array_path = array->as<std::string>();
          if (options->extras.prepare) options->extras.prepare();
          return run_listen(*options);
        });
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
