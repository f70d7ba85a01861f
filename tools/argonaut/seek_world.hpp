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
  bool fast = false;           ///< seek --fast: a bearing model instead of audio
  double fast_noise_deg = 3;   ///< its noise
  double radius_error = 0.01;  ///< plant: right wheel 1 % larger than nominal
  bool ranging = false;        ///< range from the received level (A's level at 1 m calibrated)
  bool keep_audio = true;      ///< keep B's 4-channel audio (heard.wav)
};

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
  motion::Pose pose;  ///< B's true pose at the event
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
  unsigned replans = 0, rejected_bearings = 0;
  std::vector<PathSample> path;
  std::vector<BearingRecord> bearing_log;
  std::vector<MessageRecord> messages;
  audio::Buffer heard;  ///< B's microphones (when keep_audio)
  double wall_s = 0;
};

/// Runs the world; `log` gets one human-readable line per event (nullptr: silent).
/// @throws std::invalid_argument for a bad configuration.
[[nodiscard]] WorldResult run_world(const WorldConfig& config,
                                    const std::function<void(const std::string&)>& log);

/// SVG of the room, both robots, B's path and the bearings B heard.
void write_world_svg(const std::string& path, const WorldConfig& config, const WorldResult& r);
/// CSV of B's path (t, true and odometry pose, wheel speeds, phase).
void write_path_csv(const std::string& path, const WorldResult& r);

}  // namespace argonaut::tools
