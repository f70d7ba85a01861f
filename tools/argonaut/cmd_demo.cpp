// argonaut demo: the main job (DESIGN.md, tools/): in a simulated room robot A calls robot B by
// tonal phonemes; B decodes the call, finds A's bearing from the same audio, sends both over its
// sensor network to its motion-control node and drives to A. docs/DEMO.md describes the run.
#if __has_include(<argonaut/direction.hpp>) && __has_include(<argonaut/motion.hpp>) && \
    __has_include(<argonaut/sensornet.hpp>)
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include <argonaut/audio/file.hpp>

#include "command.hpp"
#include "seek_world.hpp"

namespace argonaut::tools {
namespace {

struct DemoOptions {
  WorldConfig world;
  std::string out_dir = "out";
  bool quiet = false;
};

constexpr double kMaxDemoTimeS = 120;  ///< --max-time limit

int run_demo(const DemoOptions& o) {
  const WorldConfig& w = o.world;
  std::filesystem::create_directories(o.out_dir);
  if (!o.quiet)
    std::printf(
        "argonaut demo: room %.0f x %.0f x %.0f m, RT60 %.2f s, SNR %.0f dB (at 1 m), seed %llu\n"
        "  robot A (address %d) at (%.1f, %.1f); robot B (address %d) at (%.1f, %.1f), heading "
        "%.0f deg,\n  B hears with a square 4-mic array (%.0f cm), %.0f Hz; stop %.2f m from A\n",
        w.room_x_m, w.room_y_m, w.room_z_m, w.rt60_s, w.snr_db,
        static_cast<unsigned long long>(w.seed), w.from, w.caller_x_m, w.caller_y_m, w.to,
        w.start.x_m, w.start.y_m, w.start.theta_rad * 57.29577951308232, w.array_side_m * 100,
        w.rate_hz, w.stop_distance_m);
  const WorldResult r = run_world(w, [&](const std::string& line) {
    if (!o.quiet) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    }
  });
  const auto dir = std::filesystem::path(o.out_dir);
  if (r.heard.frames() > 0) audio::write_file(dir / "heard.wav", r.heard);
  write_world_svg((dir / "path.svg").string(), w, r);
  write_path_csv((dir / "path.csv").string(), r);
  nlohmann::json j;
  j["ok"] = r.decoded && r.arrived;
  j["decoded"] = r.decoded;
  j["arrived"] = r.arrived;
  j["final_distance_m"] = r.final_distance_m;
  j["stop_distance_m"] = w.stop_distance_m;
  j["time_s"] = r.time_s;
  j["calls"] = r.calls;
  j["messages_ok"] = r.messages_ok;
  j["messages_damaged"] = r.messages_damaged;
  j["bearings"] = r.bearings;
  j["replans"] = r.replans;
  j["rejected_bearings"] = r.rejected_bearings;
  j["bus"] = {{"frames", r.bus_frames},
              {"payload_bytes", r.bus_bytes},
              {"max_latency_us", r.bus_max_latency_us}};
  if (r.estimate_x_m) j["caller_estimate_m"] = {*r.estimate_x_m, *r.estimate_y_m};
  j["caller_m"] = {w.caller_x_m, w.caller_y_m};
  j["start"] = {w.start.x_m, w.start.y_m, w.start.theta_rad};
  if (!r.path.empty())
    j["end"] = {r.path.back().truth.x_m, r.path.back().truth.y_m, r.path.back().truth.theta_rad};
  j["room"] = {{"size_m", {w.room_x_m, w.room_y_m, w.room_z_m}},
               {"rt60_s", w.rt60_s},
               {"snr_db", w.snr_db},
               {"seed", w.seed}};
  nlohmann::json msgs = nlohmann::json::array();
  for (const auto& m : r.messages)
    msgs.push_back({{"heard_s", m.heard_s},
                    {"text", m.text},
                    {"from", m.from},
                    {"to", m.to},
                    {"snr_db", m.snr_db}});
  j["messages"] = msgs;
  nlohmann::json bs = nlohmann::json::array();
  for (const auto& b : r.bearing_log)
    bs.push_back({{"t_s", b.t_s},
                  {"event_s", b.event_s},
                  {"azimuth_deg", b.azimuth_robot_deg},
                  {"true_deg", b.true_deg},
                  {"confidence", b.confidence}});
  j["bearing_events"] = bs;
  j["wall_s"] = r.wall_s;
  std::ofstream(dir / "demo.json") << j.dump(2) << '\n';
  const bool ok = r.decoded && r.arrived;
  if (!o.quiet || !ok)
    std::printf(
        "%s: %d call(s), %d decoded, %d bearing(s), B %s %.2f m from A after %.1f s "
        "(simulated; %.1f s of computing)\n  wrote %s/heard.wav, %s/path.svg, "
        "%s/path.csv, %s/demo.json\n",
        ok ? "demo ok" : "demo FAILED", r.calls, r.messages_ok, r.bearings,
        r.arrived ? "stopped" : "ended", r.final_distance_m, r.time_s, r.wall_s, o.out_dir.c_str(),
        o.out_dir.c_str(), o.out_dir.c_str(), o.out_dir.c_str());
  if (!r.decoded) {
    std::fprintf(stderr, "argonaut demo: B never decoded a call addressed to it\n");
    return kInputError;
  }
  if (!r.arrived) {
    std::fprintf(stderr, "argonaut demo: B did not arrive within %.0f s (%.2f m from A)\n",
                 w.max_time_s, r.final_distance_m);
    return kInputError;
  }
  return kOk;
}

const Registrar registrar{Command{
    "demo", 5, [](CLI::App& app, int& exit_code) {
      auto o = std::make_shared<DemoOptions>();
      auto* cmd = app.add_subcommand(
          "demo",
          "The main job: robot A calls robot B in a simulated room; B hears, locates, drives");
      cmd->footer(
          "Robot A says \"B, come to me\" in tonal phonemes (profile default, from 1 to 2) every 3 "
          "s;\n"
          "B decodes it with its 4-mic array, finds A's bearing over exactly the message's span "
          "and\n"
          "tones, sends the bearing and the message over its sensor network to its motion-control\n"
          "node, which runs sound seeking in closed loop and stops B 0.5 m from A. Writes\n"
          "OUT/heard.wav (B's 4 channels), OUT/path.svg, OUT/path.csv and OUT/demo.json.\n"
          "Exit status 0 only if B decoded the call and arrived; 1 otherwise; 2 on a usage error.\n"
          "Examples:\n"
          "  argonaut demo --out-dir out\n"
          "  argonaut demo --rt60 0.6 --snr 20 --seed 3 --out-dir out-hard");
      // (checked as a number first: CLI11 would read "-1" as 2^64 - 1)
      cmd->add_option("--seed", o->world.seed, "Seed of every random choice (room tail, noise)")
          ->check(finite_range(0, 18446744073709551615.0));
      cmd->add_option("--rt60", o->world.rt60_s, "Room reverberation time, s (0: free field)")
          ->check(finite_range(0, 2, "s"));
      cmd->add_option("--snr", o->world.snr_db, "White-noise SNR of A's call at 1 m, dB")
          ->check(finite_range(-30, 100, "dB"));
      cmd->add_option("--out-dir,-o", o->out_dir, "Output directory");
      cmd->add_option("--stop", o->world.stop_distance_m, "Stop distance from A, m")
          ->check(finite_range(0.2, 3, "m"));
      cmd->add_option("--period", o->world.call_period_s, "A calls again after this many s")
          ->check(finite_range(1, 30, "s"));
      cmd->add_option("--profile,-p", o->world.profile, "Phoneme profile of A's call");
      // Positions inside the room (its floor spans [0, room_x_m] x [0, room_y_m]).
      const auto in_x = finite_range(0, o->world.room_x_m, "m");
      const auto in_y = finite_range(0, o->world.room_y_m, "m");
      cmd->add_option("--caller", o->world.caller_x_m, "Robot A's x, m (y with --caller-y)")
          ->check(in_x);
      cmd->add_option("--caller-y", o->world.caller_y_m, "Robot A's y, m")->check(in_y);
      cmd->add_option("--start-x", o->world.start.x_m, "Robot B's start x, m")->check(in_x);
      cmd->add_option("--start-y", o->world.start.y_m, "Robot B's start y, m")->check(in_y);
      // B's heard audio is kept for heard.wav (4 channels at 48 kHz, 0.77 MB per simulated
      // second), so the time limit bounds the memory.
      cmd->add_option("--max-time", o->world.max_time_s, "Give up after this many simulated s")
          ->check(finite_range(1, kMaxDemoTimeS, "s"));
      cmd->add_flag("--fast", o->world.fast, "Bearings from a noisy model instead of audio");
      cmd->add_flag("--ranging", o->world.ranging, "Also range from the received level");
      cmd->add_flag("--quiet,-q", o->quiet, "Print only the verdict on failure");
      cmd->callback(
          [o, &exit_code] { exit_code = run_guarded("demo", [&] { return run_demo(*o); }); });
    }}};

}  // namespace
}  // namespace argonaut::tools
#endif
