// The simulated world behind `argonaut demo` and `argonaut seek`: a shoebox room, a calling robot
// A (or a beacon) and robot B with a microphone array. B's hearing node (hearing_node.hpp) hears
// A's tonal calls through the room, publishes the bearing and the message on B's sensor network
// (sensornet Node over an in-process loopback), and B's motion-control node runs SoundSeeking
// and drives B (closed loop: controller commands -> wheels with radius errors -> odometry) to A.
// Every call is rendered from B's pose at the moment A starts it, so re-planning uses bearings
// heard from B's moving position. Time is simulated: nothing waits on the wall clock.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <argonaut/audio/block.hpp>
#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/direction/geometry.hpp>
#include <argonaut/motion/types.hpp>

namespace argonaut::tools {

struct WorldConfig {
  double room_x_m = 8, room_y_m = 6, room_z_m = 3;
  double rt60_s = 0.4;
  double snr_db = 30;  ///< white noise against A's call as emitted (at 1 m), as audio defines it
  std::uint64_t seed = 1;
  double caller_x_m = 1.5, caller_y_m = 4.5;  ///< robot A (its speaker)
  motion::Pose start{5.5, 2.0, 1.2};          ///< robot B (axle midpoint, heading): 4.7 m from A
  double speaker_height_m = 1.0, mic_height_m = 1.0;
  double array_side_m = 0.15;  ///< B's square 4-mic array, centred on B
  double rate_hz = 48000;
  std::string profile = "default";
  std::string text = "B, come to me";
  int from = 1, to = 2;  ///< A's and B's phoneme addresses
  double first_call_s = 0.5;
  double call_period_s = 3.0;  ///< A calls again this long after each call starts
  int max_calls = 0;           ///< 0: until B arrives or time runs out
  double stop_distance_m = 0.5;
  /// The judge, on the true pose: arrived iff |distance to A - stop| <= this (two-sided: B
  /// driving into A fails too). 0.4 m is the real bound of bearing-only triangulation with
  /// --fast's 3 degree bearing noise, see docs/MOTION.md "Sound seeking: the arrival judge".
  double arrival_tolerance_m = 0.4;
  double max_time_s = 80;
  bool fast = false;            ///< seek --fast: a bearing model instead of audio
  double fast_noise_deg = 3;    ///< its noise
  double radius_error = 0.01;   ///< plant: right wheel 1 % larger than nominal
  bool ranging = false;         ///< range from the received level (A's level at 1 m calibrated)
  bool keep_audio = true;       ///< keep B's 4-channel audio (heard.wav)
  double robot_radius_m = 0.2;  ///< B's footprint (half track 0.15 m + wheels): wall clearance
};

/// Issue 14's homing scene number `n` (the homing benchmark, tools/bench-homing.sh): a shoebox
/// room 5-9 x 4-7 x 2.5-3.2 m, RT60 0.2-0.6 s, caller and robot >= 0.8 m from every wall and
/// 2-6 m apart, robot heading uniform, SNR 20-30 dB at 1 m, calls every 3 s, stop at 0.5 m.
/// Drawn from mt19937_64(n) with hand-made uniforms (the same on every standard library); the
/// world's own seed is n too.
[[nodiscard]] WorldConfig homing_scene(std::uint64_t n);

struct PathSample {
  double t_s;
  motion::Pose truth, odometry;
  double left_rad_s, right_rad_s;
  int phase;
};

struct BearingRecord {
  double t_s;      ///< when the motion node received it
  double event_s;  ///< the event's own time (start of the message)
  double azimuth_robot_deg, confidence, true_deg;
  motion::Pose pose;                       ///< B's true pose at the event
  double level_db = 0, level_range_m = 0;  ///< received level; the range it implies (calibrated)
  double true_range_m = 0;
};

struct MessageRecord {
  double said_s, heard_s;
  std::string text;
  int from, to;
  double snr_db;
  bool ok;
};

struct WorldResult {
  bool decoded = false;  ///< B decoded at least one call addressed to it
  bool arrived = false;  ///< the seeking behaviour stopped
  double final_distance_m = 0;
  double time_s = 0;
  int calls = 0, messages_ok = 0, messages_damaged = 0, bearings = 0;
  std::uint64_t bus_frames = 0, bus_bytes = 0;
  double bus_max_latency_us = 0;
  std::optional<double> estimate_x_m, estimate_y_m;
  unsigned replans = 0, rejected_bearings = 0, plan_failures = 0;
  std::vector<PathSample> path;
  std::vector<BearingRecord> bearing_log;
  std::vector<MessageRecord> messages;
  audio::Buffer heard;  ///< B's microphones (when keep_audio)
  double wall_s = 0;
  double airtime_s = 0;        ///< one call's duration
  bool bumped = false;         ///< B's bumper met a wall (it stopped there; a failed run)
  std::vector<double> call_s;  ///< when A started each call
};

/// The homing benchmark's figures of one run, computed afterwards from the true path (the judge's
/// view: nothing of this reaches the seeker).
struct HomingMetrics {
  double start_distance_m = 0;                 ///< B's axle midpoint to A at the start
  double final_error_m = 0;                    ///< |distance to A - stop distance| at the end
  double path_m = 0, path_ratio = 0;           ///< true path length; / (start distance - stop)
  double initial_turn_deg = 0;                 ///< |bearing of A| in B's frame at the start
  double turning_deg = 0;                      ///< total |heading change| of the true path
  double min_wall_m = 0;                       ///< closest approach of B's centre to a wall
  double min_caller_m = 0;                     ///< closest approach of B's centre to A
  double arrival_s = 0, arrival_budget_s = 0;  ///< stop time; (start - stop) / cruise + 2 periods
  /// From the last sample of A's first call at B's array (call end + propagation, on the sample
  /// clock) to the first wheel command that turns B toward A (or drives it ahead when A is
  /// within 10 degrees of the heading); negative: never.
  double latency_s = -1;
  bool stopped = false, straight = false;  ///< straight: ratio, turning, wall and time targets
  bool bumped = false;                     ///< B drove into a wall (WorldResult::bumped)
};
[[nodiscard]] HomingMetrics homing_metrics(const WorldConfig& config, const WorldResult& r);

/// Where the array's microphones are in the room for a robot at pose p (array centred on the
/// axle midpoint, turned with the heading), at `height` plus each microphone's own z.
[[nodiscard]] std::vector<audio::Vec3> mic_positions(const direction::ArrayGeometry& geo,
                                                     const motion::Pose& p, double height);

/// Runs the world; `log` gets one human-readable line per event (nullptr: silent).
/// @throws std::invalid_argument for a bad configuration.
[[nodiscard]] WorldResult run_world(const WorldConfig& config,
                                    const std::function<void(const std::string&)>& log);

/// SVG of the room, both robots, B's path and the bearings B heard.
void write_world_svg(const std::string& path, const WorldConfig& config, const WorldResult& r);
/// CSV of B's path (t, true and odometry pose, wheel speeds, phase).
void write_path_csv(const std::string& path, const WorldResult& r);

}  // namespace argonaut::tools
