// argonaut locate: bearings of the sound sources in a multichannel recording.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "argonaut/audio/file.hpp"
#include "argonaut/direction.hpp"
#include "command.hpp"

namespace argonaut::tools {
namespace {

struct Options {
  std::string input;
  std::string array;
  std::string frame = "robot";
  std::string estimator = "SRP-PHAT";
  std::string svg;
  bool json = false;
  std::size_t sources = 2;
  double temperature_c = 20;
};

struct Point {
  double t_s;
  double az_deg;
  float confidence;
};

void write_svg(const std::string& path, const std::map<int, std::vector<Point>>& tracks,
               double duration_s, const std::string& frame) {
  std::ofstream o(path);
  if (!o) throw std::runtime_error(path + ": cannot write the SVG");
  const double w = 800, h = 400, l = 50, r = 20, t = 20, b = 40;
  auto x = [&](double s) { return l + (w - l - r) * s / std::max(duration_s, 1e-3); };
  auto y = [&](double deg) { return t + (h - t - b) * (180.0 - deg) / 360.0; };
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h
    << "' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' "
       "fill='white'/>\n";
  for (int d = -180; d <= 180; d += 45)
    o << "<line x1='" << l << "' x2='" << w - r << "' y1='" << y(d) << "' y2='" << y(d)
      << "' stroke='#ddd'/><text x='5' y='" << y(d) + 4 << "'>" << d << "</text>\n";
  o << "<text x='" << w / 2 << "' y='" << h - 8 << "'>time (s), azimuth (deg, " << frame
    << " frame)</text>\n";
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
  std::size_t k = 0;
  for (const auto& [id, pts] : tracks) {
    const char* c = colours[k++ % 6];
    for (const Point& p : pts)
      o << "<circle cx='" << x(p.t_s) << "' cy='" << y(p.az_deg) << "' r='"
        << 1.0 + 2.0 * p.confidence << "' fill='" << c << "'/>\n";
    if (!pts.empty())
      o << "<text x='" << x(pts.back().t_s) + 4 << "' y='" << y(pts.back().az_deg) << "' fill='"
        << c << "'>track " << id << "</text>\n";
  }
  o << "</svg>\n";
}

int run(const Options& opt) {
  using namespace argonaut::direction;
  const ArrayGeometry geo = reading_input([&] { return ArrayGeometry::from_json_file(opt.array); });
  const audio::Buffer buf = reading_input([&] { return audio::read_file(opt.input); });
  if (buf.channels() != geo.size()) {
    std::fprintf(stderr, "argonaut locate: %s has %zu channels but %s describes %zu microphones\n",
                 opt.input.c_str(), buf.channels(), opt.array.c_str(), geo.size());
    return kInputError;
  }
  EstimatorConfig cfg;
  cfg.sample_rate_hz = buf.sample_rate_hz;
  cfg.frame_samples = buf.sample_rate_hz > 24000 ? 1024 : 512;
  cfg.hop_samples = static_cast<std::size_t>(std::lround(0.016 * buf.sample_rate_hz));
  cfg.band_high_hz = std::min(6000.0, 0.45 * buf.sample_rate_hz);
  cfg.max_sources = std::clamp<std::size_t>(opt.sources, 1, kMaxSources);
  cfg.temperature_c = opt.temperature_c;
  // The name was checked when parsing; what is left to refuse is the array or the audio.
  auto est = reading_input([&] { return make_estimator(opt.estimator, geo, cfg); });
  Tracker tracker(geo);
  const bool robot = opt.frame == "robot";

  struct Sink final : DoaSink {
    Tracker* tracker;
    bool robot, json;
    std::map<int, std::vector<Point>> tracks;
    BearingEvent ev[kMaxSources];
    void on_estimate(const Estimate& e) noexcept override {
      const std::size_t n = tracker->update(e, ev);
      for (std::size_t i = 0; i < n; ++i) {
        const double az = rad_to_deg(robot ? ev[i].azimuth_robot_rad : ev[i].azimuth_array_rad);
        const double t = e.time_s();
        tracks[ev[i].track].push_back({t, az, ev[i].confidence});
        if (json)
          std::printf(
              "{\"t_s\": %.4f, \"track\": %d, \"azimuth_deg\": %.2f, \"confidence\": %.3f, "
              "\"mirrored\": %s, \"level_db\": %.1f}\n",
              t, ev[i].track, az, static_cast<double>(ev[i].confidence),
              ev[i].mirrored ? "true" : "false", static_cast<double>(ev[i].level_db));
        else
          std::printf("t=%.3f s  track %d  azimuth %7.2f deg  confidence %.2f%s\n", t, ev[i].track,
                      az, static_cast<double>(ev[i].confidence),
                      ev[i].mirrored ? "  mirrored" : "");
      }
    }
  } sink;
  sink.tracker = &tracker;
  sink.robot = robot;
  sink.json = opt.json;
  audio::BlockCutter cut(buf);
  while (const audio::BlockView* v = cut.next(4096)) {
    if (auto ec = est->process(*v, sink)) {
      std::fprintf(stderr, "argonaut locate: %s\n", ec.message().c_str());
      return kInputError;
    }
  }
  // Final azimuths: every track with at least 5 events, most confident first; its azimuth is
  // the confidence-weighted circular mean of its last second of events.
  struct Final {
    double az_deg;
    double score;
  };
  std::vector<Final> finals;
  for (const auto& [id, pts] : sink.tracks) {
    if (pts.size() < 5) continue;
    double sx = 0, sy = 0, sc = 0;
    const double t_end = pts.back().t_s;
    for (const Point& p : pts) {
      if (p.t_s < t_end - 1.0) continue;
      sx += p.confidence * std::cos(deg_to_rad(p.az_deg));
      sy += p.confidence * std::sin(deg_to_rad(p.az_deg));
    }
    for (const Point& p : pts) sc += p.confidence;
    finals.push_back({rad_to_deg(std::atan2(sy, sx)), sc});
  }
  std::sort(finals.begin(), finals.end(),
            [](const Final& a, const Final& b) { return a.score > b.score; });
  if (opt.json) {
    std::printf("{\"final_azimuths_deg\": [");
    for (std::size_t i = 0; i < finals.size(); ++i)
      std::printf("%s%.2f", i ? ", " : "", finals[i].az_deg);
    std::printf("], \"frame\": \"%s\", \"estimator\": \"%s\"}\n", opt.frame.c_str(),
                std::string(est->name()).c_str());
  } else {
    for (std::size_t i = 0; i < finals.size(); ++i)
      std::printf("%s%.1f", i ? " " : "", finals[i].az_deg);
    std::printf("\n");
  }
  if (!opt.svg.empty()) write_svg(opt.svg, sink.tracks, buf.duration_s(), opt.frame);
  return kOk;
}

const Registrar registrar{Command{
    "locate", 40, [](CLI::App& app, int& exit_code) {
      auto opt = std::make_shared<Options>();
      CLI::App* cmd = app.add_subcommand(
          "locate",
          "Bearings of the sound sources in a multichannel WAV/FLAC file.\n"
          "Prints one line per hop and track (time, track, azimuth in degrees counter-clockwise "
          "from\nforward, confidence); the last line holds the final azimuths of all tracked "
          "sources,\nmost confident first, separated by spaces (with --json: one JSON object "
          "per line, the\nlast one {\"final_azimuths_deg\": [...]}).\n\n"
          "Example: argonaut locate room.wav --array square.json --frame robot --svg tracks.svg\n"
          "Array file: {\"mics\": [[x, y, z], ...], \"mount\": {\"x_m\": 0, \"y_m\": 0, "
          "\"yaw_deg\": 0}}\n(metres, x forward, y left, z up; channel order = mic order)");
      cmd->add_option("FILE", opt->input, "multichannel WAV or FLAC")->required();
      cmd->add_option("--array", opt->array, "array geometry JSON file")->required();
      cmd->add_option("--frame", opt->frame, "azimuth frame: array or robot (mount applied)")
          ->check(CLI::IsMember({"array", "robot"}))
          ->capture_default_str();
      cmd->add_flag("--json", opt->json, "JSON lines instead of text");
      cmd->add_option("--svg", opt->svg, "write an SVG plot of the bearing tracks");
      cmd->add_option("--estimator", opt->estimator, "SRP-PHAT, GCC-PHAT, MUSIC or NormMUSIC")
          ->check(kEstimatorNames)
          ->capture_default_str();
      cmd->add_option("--sources", opt->sources, "most sources per hop (1-8)")
          ->check(CLI::Range(std::size_t{1}, direction::kMaxSources))
          ->capture_default_str();
      cmd->add_option("--temperature", opt->temperature_c, "air temperature, degC")
          ->check(finite_range(-50, 60, "degC"))
          ->capture_default_str();
      cmd->callback(
          [opt, &exit_code] { exit_code = run_guarded("locate", [&] { return run(*opt); }); });
    }}};

}  // namespace
}  // namespace argonaut::tools
