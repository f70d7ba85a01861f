// argonaut listen: sound to messages.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include <argonaut/audio/file.hpp>
#include <argonaut/phonemes.hpp>

#include "command.hpp"
#include "listen_hooks.hpp"
#include "phoneme_cli.hpp"

namespace argonaut::tools {
namespace {

struct ListenOptions {
  std::vector<std::string> profiles;
  std::string alphabet;
  bool json = false;
  std::vector<std::string> files;
  ListenExtras extras;
};

class Printer final : public phonemes::FrameSink {
 public:
  Printer(const ListenOptions& o, std::string file) : options_(o), file_(std::move(file)) {}

  void on_frame(const phonemes::Frame& f) override {
    const std::string profile = f.profile ? f.profile->name : "";
    if (options_.json) {
      nlohmann::json j;
      j["file"] = file_;
      j["ok"] = f.ok;
      if (f.ok) j["text"] = std::string(f.text());
      j["from"] = f.from;
      j["to"] = f.to;
      j["start_s"] = round3(f.start_s());
      j["end_s"] = round3(f.end_s());
      j["snr_db"] = round3(f.snr_db);
      j["corrected_symbols"] = f.corrected_symbols;
      j["rs_corrected_bytes"] = f.rs_corrected_bytes;
      j["drift"] = round6(f.drift);
      j["profile"] = profile;
      if (f.flags & 1) j["more"] = true;
      if (options_.extras.annotate) options_.extras.annotate(f, j);
      std::puts(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace).c_str());
      std::fflush(stdout);
      if (!f.ok)
        std::fprintf(stderr, "argonaut listen: %s: damaged frame at %.3f s (from %u to %u, %s)\n",
                     file_.c_str(), f.start_s(), f.from, f.to, profile.c_str());
      return;
    }
    if (!f.ok) {
      std::fprintf(stderr, "argonaut listen: %s: damaged frame at %.3f s (from %u to %u, %s)\n",
                   file_.c_str(), f.start_s(), f.from, f.to, profile.c_str());
      return;
    }
    // Frames flagged "more follows" are joined with the next frame from the same sender.
    auto& pending = pending_[{profile, f.from}];
    pending += std::string(f.text());
    if (f.flags & 1) return;
    std::puts(pending.c_str());
    std::fflush(stdout);
    pending.clear();
  }

  void finish() {
    for (auto& [key, text] : pending_)
      if (!text.empty())
        std::fprintf(stderr,
                     "argonaut listen: %s: message from %u ends without its last frame: %s\n",
                     file_.c_str(), key.second, text.c_str());
  }

 private:
  static double round3(double v) { return std::round(v * 1000) / 1000; }
  static double round6(double v) { return std::round(v * 1e6) / 1e6; }
  const ListenOptions& options_;
  std::string file_;
  std::map<std::pair<std::string, unsigned>, std::string> pending_;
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
          "(text, from, to, start_s, end_s, snr_db, corrected_symbols, profile). Damaged frames\n"
          "are reported on standard error (and as \"ok\": false objects with --json).\n"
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
        exit_code = run_guarded("listen", [&] {
          if (options->extras.prepare) options->extras.prepare();
          return run_listen(*options);
        });
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
