// argonaut demo: the main job (DESIGN.md, tools/; issue 14): two robots in one simulated room
// hold a conversation over the acoustic link and B homes on A's calls, then tows a train of
// carts home (demo_world.hpp). docs/DEMO.md describes the run.
#if __has_include(<argonaut/direction.hpp>) && __has_include(<argonaut/motion.hpp>) && \
    __has_include(<argonaut/sensornet.hpp>)
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include <argonaut/audio/file.hpp>
#include <argonaut/phonemes.hpp>
#include <argonaut/phonemes/link.hpp>

#include "command.hpp"
#include "demo_world.hpp"

namespace argonaut::tools {
namespace {

struct DemoOptions {
  DemoConfig demo;
  std::string out_dir = "out";
  bool quiet = false, verbose = false;
};

nlohmann::json counters_json(const phonemes::LinkCounters& c) {
  return {{"messages_queued", c.messages_queued},
          {"transmissions", c.transmissions},
          {"retries", c.retries},
          {"acks_sent", c.acks_sent},
          {"acks_received", c.acks_received},
          {"delivered", c.delivered},
          {"failed", c.failed},
          {"received", c.received},
          {"duplicates", c.duplicates},
          {"self_heard", c.self_heard},
          {"deferred_busy", c.deferred_busy},
          {"not_for_us", c.not_for_us},
          {"refused", c.refused}};
}

void write_csv(const std::filesystem::path& path, const DemoResult& r) {
  std::ofstream o(path);
  if (!o) throw std::runtime_error(path.string() + ": cannot write the CSV");
  o << "robot,t_s,x_m,y_m,theta_rad,odo_x_m,odo_y_m,odo_theta_rad\n";
  for (std::size_t i = 0; i < r.tracks.size(); ++i)
    for (const TrackPoint& p : r.tracks[i])
      o << (i == 0 ? "A" : "B") << ',' << p.t_s << ',' << p.truth.x_m << ',' << p.truth.y_m << ','
        << p.truth.theta_rad << ',' << p.odometry.x_m << ',' << p.odometry.y_m << ','
        << p.odometry.theta_rad << '\n';
  o.close();
  if (!o) throw std::runtime_error(path.string() + ": cannot write the CSV");
}

int run_demo(const DemoOptions& o) {
  const DemoConfig& c = o.demo;
  c.validate();
  const auto dir = std::filesystem::path(o.out_dir);
  // The profile must carry the link header before anything is written (a usage error).
  (void)phonemes::Link(phonemes::profile_by_name(c.profile), phonemes::LinkConfig{});
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(o.out_dir + ": cannot create the output directory: " + ec.message());
  if (!o.quiet)
    std::printf(
        "argonaut demo: room %.0f x %.0f x %.0f m, RT60 %.2f s, SNR %.0f dB (at 1 m), seed %llu\n"
        "  robot A (address 1) at (%.1f, %.1f); robot B (address 2) at (%.1f, %.1f), heading "
        "%.0f deg;\n  each has a speaker and a square 4-mic array; B stops %.2f m from A\n",
        c.room_x_m, c.room_y_m, c.room_z_m, c.rt60_s, c.snr_db,
        static_cast<unsigned long long>(c.seed), c.a.x_m, c.a.y_m, c.b.x_m, c.b.y_m,
        c.b.theta_rad * 57.29577951308232, c.stop_distance_m);
  // What each robot heard, streamed to its WAV file as it is heard (opened with the first
  // block, so that a configuration the world refuses writes nothing).
  std::array<std::unique_ptr<audio::FileWriter>, 2> wav;
  const char* wav_names[] = {"heard-A.wav", "heard-B.wav"};
  const DemoResult r = run_demo_world(
      c,
      [&](const std::string& line) {
        if (!o.quiet) {
          std::printf("%s\n", line.c_str());
          std::fflush(stdout);
        }
      },
      o.verbose && !o.quiet,
      [&](std::size_t robot, const audio::BlockView& v) {
        if (!wav[robot])
          wav[robot] = std::make_unique<audio::FileWriter>(dir / wav_names[robot], v.channels(),
                                                           v.sample_rate_hz);
        wav[robot]->write(v);
      });
  for (auto& w : wav)
    if (w) w->close();
  write_demo_svg((dir / "path.svg").string(), c, r);
  write_csv(dir / "path.csv", r);
  nlohmann::json j;
  j["ok"] = r.ok;
  nlohmann::json st = nlohmann::json::array();
  for (const DemoStage& s : r.stages)
    st.push_back({{"name", s.name}, {"ok", s.ok}, {"done_s", s.done_s}, {"line", s.line}});
  j["stages"] = st;
  j["final_distance_m"] = r.final_distance_m;
  j["stop_distance_m"] = c.stop_distance_m;
  j["home_miss_m"] = r.home_miss_m;
  j["carts_max_offtrack_m"] = r.max_offtrack_m;
  j["time_s"] = r.time_s;
  j["wall_s"] = r.wall_s;
  j["render_wall_s"] = r.render_wall_s;
  if (r.estimate_x_m) j["caller_estimate_m"] = {*r.estimate_x_m, *r.estimate_y_m};
  j["a"] = {c.a.x_m, c.a.y_m, c.a.theta_rad};
  j["b_start"] = {c.b.x_m, c.b.y_m, c.b.theta_rad};
  j["room"] = {{"size_m", {c.room_x_m, c.room_y_m, c.room_z_m}},
               {"rt60_s", c.rt60_s},
               {"snr_db", c.snr_db},
               {"seed", c.seed}};
  j["link"] = {{"A", counters_json(r.link_a)}, {"B", counters_json(r.link_b)}};
  nlohmann::json said = nlohmann::json::array();
  for (const Utterance& u : r.said)
    said.push_back({{"robot", u.robot == 0 ? "A" : "B"},
                    {"start_s", u.start_s},
                    {"end_s", u.end_s},
                    {"to", u.message.to}});
  j["utterances"] = said;
  nlohmann::json bs = nlohmann::json::array();
  for (const BearingLog& b : r.bearings)
    bs.push_back({{"t_s", b.t_s},
                  {"event_s", b.event_s},
                  {"azimuth_deg", b.azimuth_robot_deg},
                  {"true_deg", b.true_deg},
                  {"confidence", b.confidence}});
  j["bearing_events"] = bs;
  std::ofstream(dir / "demo.json") << j.dump(2) << '\n';
  if (!o.quiet || !r.ok) {
    std::printf("%s: %zu of 5 stages ok after %.1f s simulated (%.1f s of computing)\n",
                r.ok ? "demo ok" : "demo FAILED",
                static_cast<std::size_t>(std::count_if(r.stages.begin(), r.stages.end(),
                                                       [](const DemoStage& s) { return s.ok; })),
                r.time_s, r.wall_s);
    if (!o.quiet)
      std::printf(
          "  wrote %s/heard-A.wav, %s/heard-B.wav, %s/path.svg, %s/path.csv, "
          "%s/demo.json\n",
          o.out_dir.c_str(), o.out_dir.c_str(), o.out_dir.c_str(), o.out_dir.c_str(),
          o.out_dir.c_str());
  }
  if (!r.ok) {
    for (const DemoStage& s : r.stages)
      if (!s.ok) std::fprintf(stderr, "argonaut demo: %s\n", s.line.c_str());
    return kInputError;
  }
  return kOk;
}

const Registrar registrar{Command{
    "demo", 5, [](CLI::App& app, int& exit_code) {
      auto o = std::make_shared<DemoOptions>();
      auto* cmd = app.add_subcommand(
          "demo",
          "The main job: two robots in a simulated room talk over the acoustic link; B homes on "
          "A, then tows carts home");
      cmd->footer(
          "Five stages, a line each: 1. A calls B by name (an acknowledged message); 2. B "
          "answers;\n"
          "3. B drives to A by sound seeking on A's calls (every --period s) and stops --stop m\n"
          "from it; 4. B says it has arrived and A acknowledges; 5. B tows a train of 3 hinged\n"
          "carts back to its start. Each robot has a speaker and a square 4-mic array; each hears\n"
          "the other and itself through the room. Writes OUT/heard-A.wav and OUT/heard-B.wav\n"
          "(each robot's 4 microphones), OUT/path.svg, OUT/path.csv and OUT/demo.json.\n"
          "Exit status 0 only if every stage is ok; 1 otherwise; 2 on a usage error.\n"
          "Examples:\n"
          "  argonaut demo --out-dir out\n"
          "  argonaut demo --rt60 0.6 --snr 20 --seed 3 --out-dir out-hard");
      // (checked as a number first: CLI11 would read "-1" as 2^64 - 1)
      cmd->add_option("--seed", o->demo.seed, "Seed of every random choice (room tail, noise)")
          ->check(finite_range(0, 18446744073709551615.0));
      cmd->add_option("--rt60", o->demo.rt60_s, "Room reverberation time, s (0: free field)")
          ->check(finite_range(0, 2, "s"));
      cmd->add_option("--snr", o->demo.snr_db, "White-noise SNR of a call at 1 m, dB")
          ->check(finite_range(-30, 100, "dB"));
      cmd->add_option("--out-dir,-o", o->out_dir, "Output directory");
      cmd->add_option("--stop", o->demo.stop_distance_m, "Stop distance from A, m")
          ->check(finite_range(0.2, 3, "m"));
      cmd->add_option("--period", o->demo.call_period_s, "A calls B every this many s (stage 3)")
          ->check(finite_range(1, 30, "s"));
      cmd->add_option("--profile,-p", o->demo.profile, "Phoneme profile of every robot");
      // Positions inside the room (its floor spans [0, room_x_m] x [0, room_y_m]).
      const auto in_x = finite_range(0, o->demo.room_x_m, "m");
      const auto in_y = finite_range(0, o->demo.room_y_m, "m");
      cmd->add_option("--caller", o->demo.a.x_m, "Robot A's x, m (y with --caller-y)")->check(in_x);
      cmd->add_option("--caller-y", o->demo.a.y_m, "Robot A's y, m")->check(in_y);
      cmd->add_option("--start-x", o->demo.b.x_m, "Robot B's start x, m")->check(in_x);
      cmd->add_option("--start-y", o->demo.b.y_m, "Robot B's start y, m")->check(in_y);
      cmd->add_option("--max-time", o->demo.max_time_s, "Give up after this many simulated s")
          ->check(finite_range(1, 300, "s"));
      cmd->add_flag("--quiet,-q", o->quiet, "Print only the verdict on failure");
      cmd->add_flag("--verbose,-v", o->verbose, "Also a line per utterance, bearing, link event");
      cmd->callback(
          [o, &exit_code] { exit_code = run_guarded("demo", [&] { return run_demo(*o); }); });
    }}};

}  // namespace
}  // namespace argonaut::tools
#endif
