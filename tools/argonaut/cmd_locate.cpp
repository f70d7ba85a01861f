// argonaut locate: bearings of the sound sources in a multichannel recording.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "argonaut/audio/file.hpp"
#include "argonaut/direction.hpp"
#include "command.hpp"
#include "file_source.hpp"
#include "interrupt.hpp"
#include "live_source.hpp"
#include "plots.hpp"

namespace argonaut::tools {
namespace {

struct Options {
  std::string input;
  std::string array;
  std::string frame = "robot";
  std::string estimator = "SRP-PHAT";
  std::string svg;
  std::string odometry;  ///< CSV t_s,yaw_deg
  bool json = false;
  std::size_t sources = 2;
  double temperature_c = 20;
  LiveOptions live;
};

struct Point {
  double t_s;
  double az_deg;
  float confidence;
};

void write_svg(const std::string& path, const std::map<int, std::vector<Point>>& tracks,
               double duration_s, const std::string& frame) {
  std::map<int, std::vector<plots::BearingPoint>> plotted;
  for (const auto& [id, pts] : tracks)
    for (const Point& p : pts)
      plotted[id].push_back({p.t_s, p.az_deg, static_cast<double>(p.confidence)});
  plots::write_bearing_tracks(path, plotted, duration_s, frame);
}

struct YawSample {
  double t_s;
  double yaw_rad;
};

/// Reads `t_s,yaw_deg` rows (seconds from the start of the audio; the array's yaw relative to its
/// start, counter-clockwise, degrees). A first line that is not two numbers is a header. Blank
/// lines and lines starting with '#' are skipped. Times must increase. Throws InputError naming
/// the file and line.
std::vector<YawSample> read_odometry(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot open odometry file " + path);
  constexpr std::size_t kMaxRows = 10'000'000;  // 28 hours at 100 Hz
  std::vector<YawSample> rows;
  std::string line;
  std::size_t n = 0;
  auto bad = [&](const std::string& why) {
    return InputError(path + ":" + std::to_string(n) + ": " + why +
                      " (expected rows t_s,yaw_deg: seconds from the start of the audio, "
                      "degrees counter-clockwise)");
  };
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::size_t comma = line.find(',');
    double v[2] = {0, 0};
    bool ok = comma != std::string::npos && line.find(',', comma + 1) == std::string::npos;
    for (int k = 0; k < 2 && ok; ++k) {
      const std::string field = k == 0 ? line.substr(0, comma) : line.substr(comma + 1);
      const char* b = field.c_str();
      char* e = nullptr;
      errno = 0;
      v[k] = std::strtod(b, &e);
      while (*e == ' ' || *e == '\t') ++e;
      ok = e != b && *e == '\0' && errno == 0;
    }
    if (!ok) {
      if (rows.empty() && n == 1) continue;  // a header
      throw bad("not two numbers separated by a comma: '" + line.substr(0, 60) + "'");
    }
    if (!std::isfinite(v[0]) || !std::isfinite(v[1])) throw bad("a value is not finite");
    if (v[0] < 0) throw bad("negative time");
    if (!rows.empty() && !(v[0] > rows.back().t_s)) throw bad("times must increase");
    if (rows.size() >= kMaxRows) throw bad("more than 10 million rows");
    rows.push_back({v[0], direction::deg_to_rad(v[1])});
  }
  if (in.bad()) throw InputError("cannot read odometry file " + path);
  if (rows.empty()) throw InputError(path + ": no odometry rows (t_s,yaw_deg)");
  return rows;
}

int run(const Options& opt) {
  using namespace argonaut::direction;
  // An array file that cannot be read or used is an input error (exit 1), like the audio.
  const ArrayGeometry geo = reading_input([&] { return ArrayGeometry::from_json_file(opt.array); });
  // Read block by block as the audio arrives (a file, or a stream on "-"): memory stays
  // constant but for the points kept for --svg.
  // --live: the array's microphones from a device, one channel each unless --channels says.
  std::unique_ptr<BlockSource> reader;
  bool report_counters = opt.live.live;  // a device or a stream: its anomalies are reported
  if (opt.live.live) {
    install_stop_handler();
    reader = std::make_unique<LiveSource>(opt.live,
                                          opt.live.channels > 0 ? opt.live.channels : geo.size());
    std::fprintf(stderr, "argonaut locate: listening on %s (%.0f Hz, %zu channel(s)); %s\n",
                 reader->name().c_str(), reader->sample_rate_hz(), reader->channels(),
                 opt.live.seconds > 0 ? "stops after --seconds or Ctrl-C" : "Ctrl-C stops");
  } else {
    auto file = reading_input([&] { return std::make_unique<FileSource>(opt.input); });
    report_counters = file->is_stream();
    reader = std::move(file);
  }
  BlockSource& source = *reader;
  const double rate_hz = source.sample_rate_hz();
  if (source.channels() != geo.size()) {
    std::fprintf(stderr, "argonaut locate: %s has %zu channels but %s describes %zu microphones\n",
                 source.name().c_str(), source.channels(), opt.array.c_str(), geo.size());
    return kInputError;
  }
  EstimatorConfig cfg;
  cfg.sample_rate_hz = rate_hz;
  cfg.frame_samples = rate_hz > 24000 ? 1024 : 512;
  cfg.hop_samples = static_cast<std::size_t>(std::lround(0.016 * rate_hz));
  cfg.band_high_hz = std::min(6000.0, 0.45 * rate_hz);
  cfg.max_sources = std::clamp<std::size_t>(opt.sources, 1, kMaxSources);
  cfg.temperature_c = opt.temperature_c;
  // The name was checked when parsing; what is left to refuse is the array (wider than
  // max_aperture_m() for the frame length and rate: exit 1, naming the limit).
  auto est = reading_input([&] { return make_estimator(opt.estimator, geo, cfg); });
  Tracker tracker(geo, TrackerConfig::for_estimator(cfg));
  const std::vector<YawSample> odometry =
      opt.odometry.empty() ? std::vector<YawSample>{} : read_odometry(opt.odometry);
  std::size_t next_yaw = 0;  // odometry rows are handed to the tracker as the audio reaches them
  const bool robot = opt.frame == "robot";
  const bool world = opt.frame == "world";

  // Per track: its event count, summed confidence and last second of events (the final
  // azimuths need no more); every point only when an SVG is asked for.
  struct TrackSummary {
    std::size_t events = 0;
    double score = 0;
    std::deque<Point> last_second;
  };
  struct Sink final : DoaSink {
    Tracker* tracker;
    bool robot, world, json, keep_all, flush;
    std::map<int, std::vector<Point>> tracks;
    std::map<int, TrackSummary> summary;
    BearingEvent ev[kMaxSources];
    void on_estimate(const Estimate& e) noexcept override {
      const std::size_t n = tracker->update(e, ev);
      for (std::size_t i = 0; i < n; ++i) {
        const double t = e.time_s();
        // World: the robot frame turned by the odometry's yaw at the hop's time, so a still
        // source keeps its bearing while the robot turns.
        const double az =
            world ? rad_to_deg(wrap_pi(ev[i].azimuth_robot_rad + tracker->yaw_at(t)))
                  : rad_to_deg(robot ? ev[i].azimuth_robot_rad : ev[i].azimuth_array_rad);
        const Point p{t, az, ev[i].confidence};
        if (keep_all) tracks[ev[i].track].push_back(p);
        TrackSummary& s = summary[ev[i].track];
        ++s.events;
        s.score += p.confidence;
        s.last_second.push_back(p);
        while (s.last_second.front().t_s < t - 1.0) s.last_second.pop_front();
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
        if (flush) std::fflush(stdout);  // a device or a pipe: each bearing as it comes
      }
    }
  } sink;
  sink.tracker = &tracker;
  sink.robot = robot;
  sink.world = world;
  sink.json = opt.json;
  sink.keep_all = !opt.svg.empty();
  sink.flush = report_counters;
  CounterReport report("locate", source);
  std::int64_t frames_read = 0;
  while (const audio::BlockView* v = source.next()) {
    frames_read = v->first_frame + static_cast<std::int64_t>(v->frames);
    // Odometry up to a little past this block's end (the tracker interpolates between samples
    // and keeps the last 256),
    const double horizon_s = static_cast<double>(frames_read) / rate_hz + 0.1;
    // and the first row after it, so that sparse odometry is interpolated, not held.
    while (next_yaw < odometry.size()) {
      const YawSample& y = odometry[next_yaw++];
      tracker.add_yaw(y.t_s, y.yaw_rad);
      if (y.t_s > horizon_s) break;
    }
    if (auto ec = est->process(*v, sink)) {
      std::fprintf(stderr, "argonaut locate: %s\n", ec.message().c_str());
      return kInputError;
    }
    report.poll(frames_read);
  }
  if (report_counters) report.finish();
  // Final azimuths: every track with at least 5 events, most confident first; its azimuth is
  // the confidence-weighted circular mean of its last second of events.
  struct Final {
    double az_deg;
    double score;
  };
  std::vector<Final> finals;
  // Every track with at least 5 events; when none has, the best track there is (most
  // confident), so the last line is never empty; with no bearing at all, nan and why.
  std::size_t min_events = 5;
  bool any_long = false;
  for (const auto& [id, s] : sink.summary) any_long = any_long || s.events >= 5;
  if (!any_long) min_events = 1;
  for (const auto& [id, s] : sink.summary) {
    if (s.events < min_events) continue;
    double sx = 0, sy = 0;
    for (const Point& p : s.last_second) {
      sx += p.confidence * std::cos(deg_to_rad(p.az_deg));
      sy += p.confidence * std::sin(deg_to_rad(p.az_deg));
    }
    finals.push_back({rad_to_deg(std::atan2(sy, sx)), s.score});
  }
  std::sort(finals.begin(), finals.end(),
            [](const Final& a, const Final& b) { return a.score > b.score; });
  if (!any_long && finals.size() > 1) finals.erase(finals.begin() + 1, finals.end());
  std::string reason;
  if (finals.empty())
    reason = est->counters().hops == 0
                 ? "the audio is shorter than one analysis frame"
                 : "no source was heard above the noise (" + std::to_string(est->counters().hops) +
                       " hops analysed, no track confirmed)";
  else if (!any_long)
    reason = "no track had 5 bearings; the final azimuth is the best track's (" +
             std::to_string(sink.summary.size()) + " track(s))";
  if (!reason.empty()) std::fprintf(stderr, "argonaut locate: %s\n", reason.c_str());
  if (opt.json) {
    std::printf("{\"final_azimuths_deg\": [");
    for (std::size_t i = 0; i < finals.size(); ++i)
      std::printf("%s%.2f", i ? ", " : "", finals[i].az_deg);
    std::printf("], \"frame\": \"%s\", \"estimator\": \"%s\"", opt.frame.c_str(),
                std::string(est->name()).c_str());
    if (!reason.empty()) std::printf(", \"note\": %s", nlohmann::json(reason).dump().c_str());
    if (report_counters) {  // the source's anomalies, in the same last object
      const nlohmann::json c = report.json();
      for (auto it = c.begin(); it != c.end(); ++it)
        std::printf(", \"%s\": %s", it.key().c_str(), it.value().dump().c_str());
    }
    std::printf("}\n");
  } else {
    for (std::size_t i = 0; i < finals.size(); ++i)
      std::printf("%s%.1f", i ? " " : "", finals[i].az_deg);
    std::printf("%s\n", finals.empty() ? "nan" : "");
  }
  if (!opt.svg.empty())
    write_svg(opt.svg, sink.tracks, static_cast<double>(frames_read) / rate_hz, opt.frame);
  // A cut file or stream: the bearings before the cut were printed; say what is missing.
  if (const std::string warning = source.warning(); !warning.empty())
    std::fprintf(stderr, "argonaut locate: %s: warning: %s; bearings after that are lost\n",
                 source.name().c_str(), warning.c_str());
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
          "\"yaw_deg\": 0}}\n(metres, x forward, y left, z up; channel order = mic order)\n"
          "Live: locate --live --array A.json [--device D] [--rate HZ] [--seconds S] prints\n"
          "bearings as they come from the array's device (one channel per microphone) until\n"
          "Ctrl-C or --seconds; then the final line, exit 0. With a device or standard input,\n"
          "the final JSON object also holds source, overflows, underflows and frames_lost.");
      cmd->add_option("FILE", opt->input,
                      "multichannel WAV or FLAC, - for standard input; none with --live");
      cmd->add_option("--array", opt->array, "array geometry JSON file")->required();
      cmd->add_option("--frame", opt->frame,
                      "azimuth frame: array, robot (mount applied) or world (robot turned by "
                      "--odometry's yaw: a still source keeps its bearing while the robot turns)")
          ->check(CLI::IsMember({"array", "robot", "world"}))
          ->capture_default_str();
      cmd->add_option("--odometry", opt->odometry,
                      "CSV of the robot's yaw: rows t_s,yaw_deg (seconds from the start of the "
                      "audio; the array's yaw relative to its start, counter-clockwise); the "
                      "tracker takes the turning out");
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
      add_live_options(*cmd, opt->live);
      cmd->callback([opt, cmd, &exit_code] {
        exit_code = run_guarded("locate", [&] {
          if (opt->live.live && !opt->input.empty())
            throw UsageError("--live reads a device: give no input file with it");
          if (!opt->live.live && opt->input.empty())
            throw UsageError("give an input file (- for standard input), or --live");
          if (opt->frame == "world" && opt->odometry.empty())
            throw UsageError("--frame world needs --odometry FILE.csv (the robot's yaw)");
          if (!opt->live.live)
            for (const char* name : {"--device", "--rate", "--channels", "--seconds"})
              if (cmd->count(name) > 0) throw UsageError(std::string(name) + " needs --live");
          return run(*opt);
        });
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
