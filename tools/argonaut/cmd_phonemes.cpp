// argonaut phonemes: list and draw a phoneme set.
#include <cstdio>
#include <stdexcept>

#include <argonaut/phonemes.hpp>

#include "command.hpp"
#include "phoneme_cli.hpp"
#include "plots.hpp"

namespace argonaut::tools {
namespace {

struct PhonemesOptions {
  std::string profile, alphabet, svg;
};

// Rows to draw: a label and its fragments (tone index per fragment).
struct Row {
  std::string label;
  std::vector<std::uint16_t> tones;
};

std::vector<Row> rows_of(const phonemes::Profile& p) {
  std::vector<Row> rows;
  if (p.mode == phonemes::Mode::letters) {
    const auto set = phonemes::phoneme_set(p);
    for (std::size_t i = 0; i < set.phonemes.size(); ++i)
      rows.push_back(
          {set.alphabet.letters[i] == " " ? "<space>" : set.alphabet.letters[i], set.phonemes[i]});
  } else {
    rows.push_back({"preamble", p.preamble});
    for (std::size_t band = 0; band < p.subbands(); ++band) {
      Row r{"sub-band " + std::to_string(band), {}};
      for (std::size_t t = 0; t < p.tones_per_symbol; ++t)
        r.tones.push_back(static_cast<std::uint16_t>(band * p.tones_per_symbol + t));
      rows.push_back(r);
    }
  }
  return rows;
}

void write_svg(const phonemes::Profile& p, const std::vector<Row>& rows, const std::string& path) {
  const bool letters = p.mode == phonemes::Mode::letters;
  plots::PhonemeSet set;
  char title[256];
  std::snprintf(
      title, sizeof title,
      "Phoneme set of profile %s: %zu tones %.2f Hz apart, %.1f-%.1f Hz; fragments %.1f ms",
      p.name.c_str(), p.tone_count, p.tone_spacing_hz(), p.band_low_hz(), p.band_high_hz(),
      p.symbol_duration_s() * 1000);
  set.title = title;
  set.x_label = letters ? "letter (\u2423 = space; its fragments left to right in time order)"
                        : "preamble, then the hopping sub-bands";
  set.band_low_hz = p.tone_hz(0);
  set.band_high_hz = p.tone_hz(p.tone_count - 1);
  set.tone_spacing_hz = p.tone_spacing_hz();
  for (const Row& r : rows) {
    plots::PhonemeColumn c;
    c.band = !letters && r.label != "preamble";
    c.label = r.label == "<space>" ? "\u2423"
              : c.band             ? r.label.substr(r.label.rfind(' ') + 1)
                                   : r.label;
    for (auto t : r.tones) c.tones_hz.push_back(p.tone_hz(t));
    set.columns.push_back(std::move(c));
  }
  plots::write_phoneme_set(path, set);
}

int run_phonemes(const PhonemesOptions& o) {
  const phonemes::Profile p = resolve_profile(o.profile, o.alphabet);
  std::printf(
      "profile %s: %s mode, %zu tones from %.1f to %.1f Hz (%.2f Hz apart), %.1f ms per fragment\n",
      p.name.c_str(), p.mode == phonemes::Mode::coded ? "coded" : "letter", p.tone_count,
      p.tone_hz(0), p.tone_hz(p.tone_count - 1), p.tone_spacing_hz(), p.symbol_duration_s() * 1000);
  if (p.mode == phonemes::Mode::coded)
    std::printf("%zu-FSK on %zu hopping sub-bands; 16-byte message: %.3f s airtime, %.1f bit/s\n",
                p.tones_per_symbol, p.subbands(), phonemes::airtime_s(p, 16),
                128 / phonemes::airtime_s(p, 16));
  const auto rows = rows_of(p);
  for (const auto& r : rows) {
    std::printf("%-12s", r.label.c_str());
    for (auto t : r.tones) std::printf(" %4u(%6.1f Hz)", t, p.tone_hz(t));
    std::printf("\n");
  }
  if (!o.svg.empty()) write_svg(p, rows, o.svg);
  return kOk;
}

const Registrar registrar{Command{
    "phonemes", 30, [](CLI::App& app, int& exit_code) {
      auto options = std::make_shared<PhonemesOptions>();
      auto* cmd =
          app.add_subcommand("phonemes", "List a phoneme set (tones of each letter) and draw it");
      cmd->footer(
          "Examples:\n"
          "  argonaut phonemes --alphabet russian --svg russian.svg\n"
          "  argonaut phonemes --profile default");
      auto* prof = cmd->add_option("--profile,-p", options->profile, "Profile");
      cmd->add_option("--alphabet,-a", options->alphabet,
                      "Letter mode with this alphabet or phoneme-set file")
          ->excludes(prof);
      cmd->add_option("--svg", options->svg, "Draw the set into this SVG file");
      cmd->callback([options, &exit_code] {
        exit_code = run_guarded("phonemes", [&] { return run_phonemes(*options); });
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
