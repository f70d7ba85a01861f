// The conversation behind `argonaut demo` (issue 14), in the multi-robot world (multi_world.hpp):
//   1. A calls B by name with an acknowledged message;
//   2. B answers (acknowledged);
//   3. B drives to A by sound seeking on A's calls (motion's SoundSeeking, through its public
//      API, on the bearings B's hearing pipeline finds) and stops beside it;
//   4. B tells A it has arrived, and A acknowledges;
//   5. B, towing a train of hinged carts, drives back to its start (motion's planner and
//      tracking controller on B's odometry); the carts' tracks are recorded.
// Each stage has a verdict; the run is ok only if every stage is.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <argonaut/motion/types.hpp>

#include "multi_world.hpp"

namespace argonaut::tools {

struct DemoConfig {
  double room_x_m = 8, room_y_m = 6, room_z_m = 3;
  double rt60_s = 0.4;
  double snr_db = 30;  ///< white noise against a call as emitted (1 m)
  std::uint64_t seed = 1;
  std::string profile = "default";
  motion::Pose a{1.5, 4.5, -0.6};  ///< robot A (address 1); it never moves
  motion::Pose b{5.5, 2.0, 1.2};   ///< robot B (address 2): 4.7 m from A
  double call_period_s = 3.0;      ///< A's homing calls (stage 3), one per period
  double stop_distance_m = 0.5;
  /// Stage 3's judge, on the true pose: |distance to A - stop| <= this (seek_world's bound).
  double arrival_tolerance_m = 0.4;
  std::size_t carts = 3;  ///< carts B tows in stage 5 (behind B, the lead cart)
  /// Stage 5: B ends this close to its start (true pose). B returns by dead reckoning alone
  /// (nothing calls from its start), so the bound is its odometry's drift over the round trip
  /// with the plant's 1 % wheel radius error (docs/DEMO.md: 0.4 to 0.7 m measured).
  double home_tolerance_m = 1.0;
  double max_time_s = 150;  ///< simulated time for the whole conversation
  /// @throws std::invalid_argument naming the value (positions are checked by MultiWorld).
  void validate() const;
};

struct DemoStage {
  std::string name;  ///< "call", "answer", "homing", "arrival", "home"
  bool ok = false;
  double done_s = 0;  ///< when its verdict came (simulated)
  std::string line;   ///< the stage's line as printed
};

struct BearingLog {
  double t_s = 0, event_s = 0;
  double azimuth_robot_deg = 0, true_deg = 0, confidence = 0;
  motion::Pose pose;  ///< B's true pose at the event
};

struct DemoResult {
  bool ok = false;
  std::vector<DemoStage> stages;
  std::vector<BearingLog> bearings;
  std::vector<Utterance> said;
  std::vector<std::vector<TrackPoint>> tracks;   ///< per robot (A, B)
  std::vector<std::vector<motion::Pose>> carts;  ///< per sample, per cart (lead first)
  std::size_t home_start_sample = 0;             ///< B's track index where stage 5 began
  double final_distance_m = 0;                   ///< B to A at the end of stage 3
  double home_miss_m = 0;                        ///< B to its start at the end
  double max_offtrack_m = 0;                     ///< carts off B's own path in stage 5
  double home_odometry_miss_m = 0;               ///< B to its start by its own odometry
  double min_clearance_a_m = 0;     ///< stage 5: closest axle midpoint of the train to A
  double min_wall_clearance_m = 0;  ///< stage 5: closest axle midpoint of the train to a wall
  std::optional<double> estimate_x_m, estimate_y_m;
  phonemes::LinkCounters link_a, link_b;
  double time_s = 0, wall_s = 0, render_wall_s = 0;
};

/// Runs the five stages. `log` gets a line per stage (and, when `verbose`, per event).
/// `on_audio` gets every robot's microphone blocks (robot 0 is A, 1 is B).
/// @throws std::invalid_argument for a bad configuration; std::runtime_error when the world
/// fails (a robot leaving the room).
[[nodiscard]] DemoResult run_demo_world(
    const DemoConfig& config, const std::function<void(const std::string&)>& log, bool verbose,
    const std::function<void(std::size_t, const audio::BlockView&)>& on_audio = {});

/// The run as SVG: the room (metre grid, labelled axes), A, B's path, the bearings B heard,
/// the carts' tracks.
void write_demo_svg(const std::string& path, const DemoConfig& config, const DemoResult& r);

}  // namespace argonaut::tools
