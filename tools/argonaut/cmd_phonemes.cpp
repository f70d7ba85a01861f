// argonaut phonemes: list and draw a phoneme set.
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include <argonaut/phonemes.hpp>

#include "command.hpp"
#include "phoneme_cli.hpp"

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
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  const bool letters = p.mode == phonemes::Mode::letters;
  const double cell_w = 18, row_h = 44, left = 90, top = 40, plot_h = row_h - 8;
  std::size_t max_len = 0;
  for (const auto& r : rows) max_len = std::max(max_len, letters ? r.tones.size() : std::size_t{1});
  const double width =
      left + static_cast<double>(letters ? max_len : 1) * cell_w * (letters ? 1 : 8) + 40;
  const double height = top + static_cast<double>(rows.size()) * row_h + 30;
  out << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height
      << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' "
         "fill='white'/>\n";
  out << "<text x='10' y='20' font-size='14'>Phoneme set of profile " << p.name << ": "
      << p.tone_count << " tones, " << p.tone_spacing_hz() << " Hz apart, " << p.band_low_hz()
      << "-" << p.band_high_hz() << " Hz; fragments " << p.symbol_duration_s() * 1000
      << " ms</text>\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double y0 = top + static_cast<double>(i) * row_h;
    out << "<text x='10' y='" << y0 + row_h / 2 << "'>" << rows[i].label << "</text>\n";
    out << "<rect x='" << left << "' y='" << y0 << "' width='" << width - left - 30 << "' height='"
        << plot_h << "' fill='none' stroke='#ccc'/>\n";
    for (std::size_t k = 0; k < rows[i].tones.size(); ++k) {
      const double frac =
          static_cast<double>(rows[i].tones[k]) / static_cast<double>(p.tone_count - 1);
      const double x = left + static_cast<double>(letters ? k : 0) * cell_w +
                       (letters ? 0 : static_cast<double>(k) * 3);
      const double w = letters ? cell_w - 2 : 2;
      out << "<rect x='" << x << "' y='" << y0 + plot_h - 3 - frac * (plot_h - 6) << "' width='"
          << w << "' height='3' fill='#1565c0'/>\n";
    }
  }
  out << "</svg>\n";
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
