// argonaut listen: sound to messages.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>
#include <tuple>

#include <nlohmann/json.hpp>

#include <argonaut/audio/file.hpp>
#include <argonaut/phonemes.hpp>

#include "command.hpp"
#include "listen_hooks.hpp"
#include "phoneme_cli.hpp"
#include "text_escape.hpp"

namespace argonaut::tools {
namespace {

struct ListenOptions {
  std::vector<std::string> profiles;
  std::string alphabet;
  bool json = false;
  std::vector<std::string> files;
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

int listen_file(const ListenOptions& o, const std::vector<phonemes::Profile>& profiles,
                const std::string& file) {
  audio::FileReader reader(file);
  Printer printer(o, file);
  std::vector<std::unique_ptr<phonemes::Receiver>> receivers;
  for (const auto& p : profiles)
    receivers.push_back(std::make_unique<phonemes::Receiver>(p, reader.sample_rate_hz()));
  if (o.extras.begin_file) o.extras.begin_file(reader);
  while (const audio::BlockView* block = reader.read(4096)) {
    if (o.extras.on_block) o.extras.on_block(*block);
    for (auto& rx : receivers) rx->process(*block, printer);
    printer.advance(static_cast<double>(block->first_frame + static_cast<std::int64_t>(block->frames)) /
                    block->sample_rate_hz);
  }
  for (auto& rx : receivers) rx->flush(printer);
  printer.finish();
  return kOk;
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
  int code = kOk;
  for (const auto& file : o.files) {
    try {
      listen_file(o, profiles, file);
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
          "Exit status: 0 when every input was read, 1 when an input cannot be read as audio,\n"
          "2 on a usage error.\n"
          "Examples:\n"
          "  argonaut listen hello.wav\n"
          "  argonaut listen --json --profile default,default@1 room.wav   (two bands at once)\n"
          "  argonaut say --out - hi | argonaut listen -");
      cmd->add_option("--profile,-p", options->profiles,
                      "Profile(s) to listen for; several as a comma list or repeated option");
      cmd->add_option("--alphabet,-a", options->alphabet, "Letter mode with this alphabet");
      cmd->add_flag("--json", options->json, "One JSON object per line");
      add_listen_extras(*cmd, options->extras);
      cmd->add_option("files", options->files, "Input files (- for standard input)")->required();
      cmd->callback([options, &exit_code] {
        try {
          if (options->extras.prepare) options->extras.prepare();
          exit_code = run_listen(*options);
        } catch (const std::invalid_argument& e) {
          std::fprintf(stderr, "argonaut listen: %s\n", e.what());
          exit_code = kUsageError;
        } catch (const std::exception& e) {
          std::fprintf(stderr, "argonaut listen: %s\n", e.what());
          exit_code = kInputError;
        }
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
