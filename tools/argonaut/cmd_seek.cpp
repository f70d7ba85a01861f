// argonaut seek: a sound-seeking run in simulation (a calling robot or beacon at one place, the
// robot elsewhere), with bearings from direction on simulated array audio or, with --fast, from
// a bearing model with noise. Prints the run and writes a CSV and an SVG of the path.
#if __has_include(<argonaut/direction.hpp>) && __has_include(<argonaut/motion.hpp>) && \
    __has_include(<argonaut/sensornet.hpp>)
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "command.hpp"
#include "seek_world.hpp"

namespace argonaut::tools {
namespace {

struct SeekOptions {
  WorldConfig world;
  std::string csv = "seek.csv", svg = "seek.svg";
  bool quiet = false;
};

int run_seek(const SeekOptions& o) {
  const WorldResult r = run_world(o.world, [&](const std::string& line) {
    if (!o.quiet) std::printf("%s\n", line.c_str());
  });
  write_path_csv(o.csv, r);
  write_world_svg(o.svg, o.world, r);
  std::printf(
      "seek %s: %d bearing(s), %u re-plan(s), %.2f m from the source after %.1f s; "
      "wrote %s, %s\n",
      r.arrived ? "arrived" : "FAILED", r.bearings, r.replans, r.final_distance_m, r.time_s,
      o.csv.c_str(), o.svg.c_str());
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
          "Exit status 0 when the robot arrived, 1 when not.\n"
          "Examples:\n"
          "  argonaut seek --fast --source 1.5,4.5 --start 6.5,1.5,1.2 --csv run.csv --svg "
          "run.svg\n"
          "  argonaut seek --source 1.5,4.5 --start 3,3.5,1.2 --rt60 0.3");
      auto pair = [](double& x, double& y) {
        return [&x, &y](const std::vector<double>& v) {
          x = v.at(0);
          y = v.at(1);
        };
      };
      cmd->add_option_function<std::vector<double>>(
             "--source", pair(o->world.caller_x_m, o->world.caller_y_m), "Source x,y (m)")
          ->delimiter(',')
          ->expected(2);
      cmd->add_option_function<std::vector<double>>(
             "--start",
             [o](const std::vector<double>& v) {
               o->world.start = {v.at(0), v.at(1), v.size() > 2 ? v[2] : 0.0};
             },
             "Robot start x,y[,heading rad]")
          ->delimiter(',')
          ->expected(2, 3);
      cmd->add_flag("--fast", o->world.fast, "Bearings from a noise model instead of audio");
      cmd->add_option("--noise-deg", o->world.fast_noise_deg, "--fast bearing noise (deg)");
      cmd->add_option("--rt60", o->world.rt60_s, "Room RT60, s")->check(CLI::Range(0.0, 2.0));
      cmd->add_option("--snr", o->world.snr_db, "SNR of the call at 1 m, dB");
      cmd->add_option("--seed", o->world.seed, "Seed");
      cmd->add_option("--stop", o->world.stop_distance_m, "Stop distance, m");
      cmd->add_option("--period", o->world.call_period_s, "Call period, s");
      cmd->add_option("--max-time", o->world.max_time_s, "Time limit (simulated s)");
      cmd->add_option("--csv", o->csv, "Path CSV output");
      cmd->add_option("--svg", o->svg, "Path SVG output");
      cmd->add_flag("--quiet,-q", o->quiet, "Print only the summary");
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
