// argonaut seek: a sound-seeking run in simulation (a calling robot or beacon at one place, the
// robot elsewhere), with bearings from direction on simulated array audio or, with --fast, from
// a bearing model with noise. Prints the run and writes a CSV and an SVG of the path.
#if __has_include(<argonaut/direction.hpp>) && __has_include(<argonaut/motion.hpp>) && \
    __has_include(<argonaut/sensornet.hpp>)
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "command.hpp"
#include "seek_world.hpp"

namespace argonaut::tools {
namespace {

struct SeekOptions {
  WorldConfig world;
  std::string csv, svg;  // written only when given
  bool quiet = false, metrics = false;
};

// "a,b[,c]": between min_n and max_n comma-separated numbers, nothing else (CLI11 turns the
// throw into a usage error, exit 2).
std::vector<double> parse_numbers(const std::string& s, std::size_t min_n, std::size_t max_n,
                                  const char* what) {
  std::vector<double> v;
  std::size_t pos = 0;
  while (pos <= s.size() && v.size() <= max_n) {
    const std::size_t end = std::min(s.find(',', pos), s.size());
    const std::string item = s.substr(pos, end - pos);
    char* stop = nullptr;
    const double x = std::strtod(item.c_str(), &stop);
    if (item.empty() || stop != item.c_str() + item.size() || !std::isfinite(x)) {
      v.clear();
      break;
    }
    v.push_back(x);
    pos = end + 1;
  }
  if (v.size() < min_n || v.size() > max_n)
    throw CLI::ValidationError(what, "expects " + std::to_string(min_n) +
                                         (max_n > min_n ? " or " + std::to_string(max_n) : "") +
                                         " finite comma-separated numbers, got '" + s + "'");
  return v;
}

int run_seek(const SeekOptions& o) {
  const WorldResult r = run_world(o.world, [&](const std::string& line) {
    if (!o.quiet) std::printf("%s\n", line.c_str());
  });
  std::string wrote;
  if (!o.csv.empty()) {
    write_path_csv(o.csv, r);
    wrote += "; wrote " + o.csv;
  }
  if (!o.svg.empty()) {
    write_world_svg(o.svg, o.world, r);
    wrote += (wrote.empty() ? "; wrote " : ", ") + o.svg;
  }
  if (o.metrics) {
    // One line for tools/bench-homing.sh, from the true path (the judge's view, after the run).
    const HomingMetrics m = homing_metrics(o.world, r);
    std::printf(
        "homing: seed %llu room %.2fx%.2fx%.2f rt60 %.2f snr %.1f start %.2f final_error %.3f "
        "path_ratio %.3f turning %.1f initial_turn %.1f min_wall %.3f min_caller %.3f "
        "arrival %.2f budget %.2f latency_ms %.1f stopped %d straight %d\n",
        static_cast<unsigned long long>(o.world.seed), o.world.room_x_m, o.world.room_y_m,
        o.world.room_z_m, o.world.rt60_s, o.world.snr_db, m.start_distance_m, m.final_error_m,
        m.path_ratio, m.turning_deg, m.initial_turn_deg, m.min_wall_m, m.min_caller_m, m.arrival_s,
        m.arrival_budget_s, m.latency_s * 1000, m.stopped ? 1 : 0, m.straight ? 1 : 0);
  }
  std::printf("seek %s: %d bearing(s), %u re-plan(s), %.2f m from the source after %.1f s%s\n",
              r.arrived ? "arrived" : "FAILED", r.bearings, r.replans, r.final_distance_m, r.time_s,
              wrote.c_str());
  return r.arrived ? kOk : kInputError;
}

const Registrar registrar{Command{
    "seek", 70, [](CLI::App& app, int& exit_code) {
      auto o = std::make_shared<SeekOptions>();
      o->world.start = {6.5, 1.5, 1.2};
      auto* cmd =
          app.add_subcommand("seek", "Sound seeking in simulation: drive to a calling source");
      cmd->footer(
          "The source calls in tonal phonemes every --period s; the robot hears it with a square\n"
          "4-mic array in a shoebox room (or, with --fast, gets bearings from a noisy model), and\n"
          "SoundSeeking drives it in closed loop to --stop m from the source.\n"
          "--fast takes each bearing and level from the TRUE pose plus --noise-deg noise (a test\n"
          "of the motion side only): no homing figure is to be quoted from it.\n"
          "The room is 8 x 6 x 3 m unless --room or --scene says otherwise; source and start lie\n"
          "0.2 m or more inside it.\n"
          "Limits: --max-time up to 120 s (3600 s with --fast; the audio is kept in memory),\n"
          "--period 0.5..60 s, --stop 0.05..5 m, --snr -30..120 dB, --noise-deg 0..90.\n"
          "Nothing is written unless --csv or --svg names a file.\n"
          "Exit status 0 when the robot arrived, 1 when not (or a file cannot be written), 2 on\n"
          "a usage error.\n"
          "Examples:\n"
          "  argonaut seek --fast --source 4,3 --start 1,1\n"
          "  argonaut seek --fast --source 1.5,4.5 --start 6.5,1.5,1.2 --csv run.csv --svg "
          "run.svg\n"
          "  argonaut seek --source 1.5,4.5 --start 3,3.5,1.2 --rt60 0.3");
      // --scene first: its callback runs before the other options', which then override it.
      cmd->add_option_function<std::uint64_t>(
             "--scene", [o](std::uint64_t n) { o->world = homing_scene(n); },
             "Issue 14's random homing scene N (room, RT60, SNR, caller, start, seed); other "
             "options override it")
          ->type_name("N")
          ->check(CLI::NonNegativeNumber);
      cmd->add_option_function<std::string>(
             "--room",
             [o](const std::string& s) {
               const std::vector<double> v = parse_numbers(s, 3, 3, "--room");
               o->world.room_x_m = v[0];
               o->world.room_y_m = v[1];
               o->world.room_z_m = v[2];
             },
             "Room size x,y,z (m)")
          ->type_name("X,Y,Z");
      cmd->add_option_function<std::string>(
             "--source",
             [o](const std::string& s) {
               const std::vector<double> v = parse_numbers(s, 2, 2, "--source");
               o->world.caller_x_m = v[0];
               o->world.caller_y_m = v[1];
             },
             "Source x,y (m)")
          ->type_name("X,Y");
      cmd->add_option_function<std::string>(
             "--start",
             [o](const std::string& s) {
               const std::vector<double> v = parse_numbers(s, 2, 3, "--start");
               o->world.start = {v[0], v[1], v.size() > 2 ? v[2] : 0.0};
             },
             "Robot start x,y[,heading] (m, m, rad; heading 0 = +x)")
          ->type_name("X,Y[,HEADING]");
      cmd->add_flag("--fast", o->world.fast,
                    "Bearings from a noise model around the TRUE bearing instead of audio");
      cmd->add_option("--noise-deg", o->world.fast_noise_deg, "--fast bearing noise (deg)");
      cmd->add_option("--rt60", o->world.rt60_s, "Room RT60, s")->check(CLI::Range(0.0, 2.0));
      cmd->add_option("--snr", o->world.snr_db, "SNR of the call at 1 m, dB");
      cmd->add_option("--seed", o->world.seed, "Seed")->check(CLI::NonNegativeNumber);
      cmd->add_option("--stop", o->world.stop_distance_m, "Stop distance, m");
      cmd->add_option("--period", o->world.call_period_s, "Call period, s");
      cmd->add_option("--max-time", o->world.max_time_s, "Time limit (simulated s)");
      cmd->add_option("--csv", o->csv, "Path CSV output");
      cmd->add_option("--svg", o->svg, "Path SVG output");
      cmd->add_flag("--quiet,-q", o->quiet, "Print only the summary");
      cmd->add_flag("--metrics", o->metrics,
                    "Print the homing benchmark's line (from the true path, after the run)");
      cmd->add_flag("--ranging", o->world.ranging,
                    "Range from the received level too (A's level at 1 m calibrated)");
      cmd->callback([o, &exit_code] {
        o->world.keep_audio = false;
        try {
          exit_code = run_seek(*o);
        } catch (const std::invalid_argument& e) {
          std::fprintf(stderr, "argonaut seek: %s\n", e.what());
          exit_code = kUsageError;
        } catch (const std::exception& e) {
          std::fprintf(stderr, "argonaut seek: %s\n", e.what());
          exit_code = kInputError;
        }
      });
    }}};

}  // namespace
}  // namespace argonaut::tools
#endif
