// Every SVG the CLI writes is well-formed XML (xmllint, libxml2-utils) and a readable plot: tick
// marks with labels on both axes, axis labels, a legend whose entries match what is drawn.
// Unit part: svg.hpp's escaping, ticks and styles. CLI part: phonemes, locate, plan and seek
// --fast run by the argonaut binary on small inputs.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include <argonaut/audio/file.hpp>
#include <argonaut/phonemes.hpp>

#include "../direction/synth.hpp"
#include "plots.hpp"
#include "svg.hpp"

namespace fs = std::filesystem;
namespace svg = argonaut::tools::svg;
namespace plots = argonaut::tools::plots;

namespace {

fs::path out_dir() {
  const fs::path d = fs::current_path() / "svg-out";
  fs::create_directories(d);
  return d;
}

struct Proc {
  int status;
  std::string out;
};

Proc run(const std::string& cmd) {
  Proc r{-1, {}};
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  r.status = pclose(p);
  return r;
}

std::string quote(const fs::path& p) {
  return "'" + p.string() + "'";
}

// xmllint --noout: the file is well-formed XML.
void expect_valid_xml(const fs::path& f) {
  const Proc r = run("xmllint --noout " + quote(f));
  EXPECT_EQ(r.status, 0) << f << ": " << r.out;
}

// An XPath count over the file (namespace-agnostic: * and @class).
int count(const fs::path& f, const std::string& xpath) {
  const Proc r = run("xmllint --xpath \"count(" + xpath + ")\" " + quote(f));
  EXPECT_EQ(r.status, 0) << xpath << ": " << r.out;
  return std::atoi(r.out.c_str());
}

int legend_entries(const fs::path& f) {
  return count(f, "//*[@class='legend-entry']");
}

// A readable plot: a title, ticks and labelled axes on both axes of every panel, a legend.
void expect_plot(const fs::path& f, int panels = 1) {
  expect_valid_xml(f);
  EXPECT_GE(count(f, "//*[@class='title']"), 1) << f;
  EXPECT_GE(count(f, "//*[@class='x-ticks']/*[@class='tick']"), 2 * panels) << f;
  EXPECT_GE(count(f, "//*[@class='y-ticks']/*[@class='tick']"), 3 * panels) << f;
  EXPECT_EQ(count(f, "//*[@class='x-ticks']/*[@class='tick']"),
            count(f, "//*[@class='x-ticks']/*[@class='tick-label']"))
      << f;
  EXPECT_GE(count(f, "//*[@class='axis-label']"), 2 * panels) << f;
  EXPECT_EQ(count(f, "//*[@class='axis-label']") % 2, 0) << f;  // two per panel
  EXPECT_GE(count(f, "//*[@class='legend']"), 1) << f;
}

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kArgonaut = ARGONAUT_BIN;

}  // namespace

// ---- svg.hpp

TEST(Svg, EscapesTextAndAttributes) {
  EXPECT_EQ(svg::escape("<space> & \"q\" 'a'"), "&lt;space&gt; &amp; &quot;q&quot; &apos;a&apos;");
  EXPECT_EQ(svg::escape("ПРИВЕТ"), "ПРИВЕТ");                 // UTF-8 kept
  EXPECT_EQ(svg::escape(std::string("a\xff\x01z")), "a??z");  // not UTF-8 / not XML: replaced
}

TEST(Svg, NiceTicksAreRoundAndCoverTheRange) {
  const auto t = svg::nice_ticks(0, 7.3, 6);
  ASSERT_GE(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t.front(), 0);
  EXPECT_DOUBLE_EQ(t[1] - t[0], 1);
  EXPECT_LE(t.back(), 7.3);
  const auto u = svg::nice_ticks(2100.5, 4990, 5);  // step 500
  EXPECT_DOUBLE_EQ(u.front(), 2500);
  EXPECT_DOUBLE_EQ(u[1] - u[0], 500);
  const auto v = svg::nice_ticks(-0.37, 0.41, 8);  // step 0.1, a clean zero
  EXPECT_EQ(svg::tick_label(v[3], v[1] - v[0]), "0");
  EXPECT_EQ(svg::tick_label(-0.3, 0.1), "-0.3");
  EXPECT_EQ(svg::tick_label(2500, 500), "2500");
  EXPECT_EQ(svg::nice_ticks(1, 1).size(), 2u);  // empty range: its ends
}

TEST(Svg, StylesAreDistinct) {
  std::set<std::pair<std::string, int>> marks;
  std::set<std::pair<std::string, std::string>> dashes;
  for (std::size_t i = 0; i < svg::kDistinctMarkerStyles; ++i) {
    const svg::Style s = svg::style(i);
    marks.insert({s.colour, static_cast<int>(s.marker)});
    if (i < svg::kDistinctDashStyles) dashes.insert({s.colour, s.dash});
    if (i > 0) {  // neighbours differ in colour and in marker
      EXPECT_NE(s.colour, svg::style(i - 1).colour);
      EXPECT_NE(s.marker, svg::style(i - 1).marker);
    }
  }
  EXPECT_EQ(marks.size(), svg::kDistinctMarkerStyles);
  EXPECT_EQ(dashes.size(), svg::kDistinctDashStyles);
}

TEST(Svg, LabelsWithMarkupCharactersStayValid) {
  const fs::path f = out_dir() / "escape.svg";
  plots::PhonemeSet set;
  set.title = "a <title> & \"quotes\"";
  set.x_label = "x <unit> & more";
  set.band_low_hz = 1000, set.band_high_hz = 2000, set.tone_spacing_hz = 100;
  for (std::string l : {"<", "&", "\"", "'", ">"})
    set.columns.push_back({l, {1000, 1500, 2000}, false});
  plots::write_phoneme_set(f, set);
  expect_plot(f);
  EXPECT_EQ(count(f, "//*[@class='x-ticks']/*[@class='tick']"), 5);
  const std::string text = slurp(f);
  EXPECT_NE(text.find("&lt;title&gt; &amp; &quot;quotes&quot;"), std::string::npos);
  EXPECT_NE(text.find(">&amp;</text>"), std::string::npos);
  EXPECT_NE(text.find(">&lt;</text>"), std::string::npos);
  EXPECT_NE(text.find(">&quot;</text>"), std::string::npos);
}

TEST(Svg, ManyTracksEachGetALegendEntry) {
  const fs::path f = out_dir() / "tracks.svg";
  std::map<int, std::vector<plots::BearingPoint>> tracks;
  for (int k = 0; k < 25; ++k)
    for (int i = 0; i < 10; ++i) tracks[k + 1].push_back({0.1 * i + k * 0.2, -170.0 + 14 * k, 0.5});
  plots::write_bearing_tracks(f, tracks, 6, "robot");
  expect_plot(f);
  EXPECT_EQ(legend_entries(f), 25);
}

TEST(Svg, UnwritablePathThrows) {
  plots::PhonemeSet set;
  EXPECT_THROW(plots::write_phoneme_set("/nonexistent-dir/x.svg", set), std::runtime_error);
}

// ---- the CLI

class CliSvg : public ::testing::Test {};

TEST_F(CliSvg, PhonemesLetterSets) {
  for (const std::string alphabet : {"latin", "russian"}) {
    const fs::path f = out_dir() / ("phonemes-" + alphabet + ".svg");
    const Proc r = run(kArgonaut + " phonemes --alphabet " + alphabet + " --svg " + quote(f));
    ASSERT_EQ(r.status, 0) << r.out;
    expect_plot(f);
    const auto set =
        argonaut::phonemes::phoneme_set(argonaut::phonemes::profile_by_name("letters:" + alphabet));
    std::size_t most = 0;
    for (const auto& ph : set.phonemes) most = std::max(most, ph.size());
    // one column per letter, one legend entry per fragment position
    EXPECT_EQ(count(f, "//*[@class='x-ticks']/*[@class='tick']"),
              static_cast<int>(set.phonemes.size()))
        << alphabet;
    EXPECT_EQ(legend_entries(f), static_cast<int>(most)) << alphabet;
  }
}

TEST_F(CliSvg, PhonemesCodedProfiles) {
  for (const std::string profile : {"default", "robust"}) {
    const fs::path f = out_dir() / ("phonemes-" + profile + ".svg");
    const Proc r = run(kArgonaut + " phonemes --profile " + profile + " --svg " + quote(f));
    ASSERT_EQ(r.status, 0) << r.out;
    expect_plot(f);
    const auto p = argonaut::phonemes::profile_by_name(profile);
    EXPECT_EQ(count(f, "//*[@class='x-ticks']/*[@class='tick']"),
              static_cast<int>(p.subbands() + 1))  // the preamble and each sub-band
        << profile;
    EXPECT_EQ(legend_entries(f), 2) << profile;  // preamble fragment, sub-band
  }
}

TEST_F(CliSvg, LocateOnThreeSources) {
  using namespace argonaut::direction;
  const double rate = 48000;
  const ArrayGeometry geo = ArrayGeometry::square(0.15);
  const auto n = static_cast<std::size_t>(2.0 * rate);
  argonaut::audio::Buffer mix(geo.size(), n + 256, rate);
  const double az_deg[] = {30, -100, 150};
  for (int s = 0; s < 3; ++s) {
    const auto b = test::plane_wave(geo, test::white(n, 100 + s, 0.1f),
                                    az_deg[s] * std::numbers::pi / 180, rate);
    for (std::size_t m = 0; m < geo.size(); ++m)
      for (std::size_t i = 0; i < std::min(b.frames(), mix.frames()); ++i)
        mix.channel[m][i] += b.channel[m][i];
  }
  const fs::path wav = out_dir() / "three.wav", array = out_dir() / "square.json",
                 f = out_dir() / "locate.svg";
  argonaut::audio::write_file(wav, mix);
  std::ofstream(array) << geo.to_json();
  const Proc r = run(kArgonaut + " locate " + quote(wav) + " --array " + quote(array) +
                     " --sources 3 --json --svg " + quote(f));
  ASSERT_EQ(r.status, 0) << r.out;
  expect_plot(f);
  std::set<int> ids;
  const std::regex track_re("\"track\": (-?[0-9]+)");
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), track_re);
       it != std::sregex_iterator(); ++it)
    ids.insert(std::stoi((*it)[1]));
  ASSERT_GE(ids.size(), 3u) << r.out.substr(0, 2000);
  EXPECT_EQ(legend_entries(f), static_cast<int>(ids.size()));
  // time ticks: the file is 2 s long
  EXPECT_GE(count(f, "//*[@class='x-ticks']/*[@class='tick']"), 3);
}

TEST_F(CliSvg, PlanWithTrainAndObstacle) {
  const fs::path f = out_dir() / "plan.svg", csv = out_dir() / "plan.csv";
  const Proc r = run(kArgonaut +
                     " plan --start 0,0,0 --goal 1,0.4,0.8 --goal 2,1.2,0.4 --goal 3,1.2,0"
                     " --train 3 --csv " +
                     quote(csv) + " --svg " + quote(f));
  ASSERT_EQ(r.status, 0) << r.out;
  expect_plot(f, 2);
  const std::string text = slurp(f);
  EXPECT_NE(text.find(">cart 2</text>"), std::string::npos);
  EXPECT_NE(text.find(">cart 3</text>"), std::string::npos);
  EXPECT_EQ(text.find(">cart 4</text>"), std::string::npos);
  EXPECT_NE(text.find("reachable region (8)"), std::string::npos);  // the region is explained
  // path, goals, region, 2 carts; left wheel, right wheel, limit
  EXPECT_EQ(legend_entries(f), 8);

  const fs::path g = out_dir() / "plan-obstacle.svg";
  const Proc r2 = run(kArgonaut +
                      " plan --goal 3,0,0 --obstacle '1,-0.5;2,-0.5;2,0.5;1,0.5' --clearance 0.2"
                      " --csv " +
                      quote(csv) + " --svg " + quote(g));
  ASSERT_EQ(r2.status, 0) << r2.out;
  expect_plot(g, 2);
  EXPECT_NE(slurp(g).find(">obstacles</text>"), std::string::npos);
}

TEST_F(CliSvg, SeekFast) {
  const fs::path f = out_dir() / "seek.svg", csv = out_dir() / "seek.csv";
  const Proc r = run(kArgonaut + " seek --fast --quiet --csv " + quote(csv) + " --svg " + quote(f));
  ASSERT_EQ(r.status, 0) << r.out;
  expect_plot(f);
  EXPECT_GE(legend_entries(f), 7);
}
