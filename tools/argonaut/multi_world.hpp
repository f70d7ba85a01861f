// A simulated room with several robots (issue 14): each has a speaker, a square microphone
// array, two driven wheels and a phonemes::Link. Everything a robot says is rendered through
// the room (audio's ShoeboxRoom: image sources and a diffuse tail to the set RT60) to every
// microphone of every robot, its own included, so a robot hears itself as loudly as a real one
// does. A robot that moves while sound travels gets time-varying delays and Doppler (the direct
// path and the first-order images move, audio's render_moving). Each robot hears through the
// one HearingPipeline (decode, locate), feeds its Link the frames and the channel state
// (carrier sense), and says whatever its Link's poll() returns (synthesised with phonemes'
// synth). Robots drive with the same kinematics as seek_world (exact arcs of the commanded
// wheel speeds, the right wheel's radius off by radius_error; odometry with the nominal
// radius), and one may tow a train of hinged carts (motion's RobotTrain kinematics).
//
// Time is simulated in control periods of control_period_s; nothing waits on the wall clock.
// The same configuration and seed give the same run, sample for sample.
//
// Limits of the model (docs/SIMULATOR.md): an utterance is rendered when it starts, with each
// robot's motion over it predicted from the wheel speeds commanded then (constant over the
// utterance); a listener's rotation and translation during an utterance are rendered as the
// source's motion in the listener's frame (its array stays where it was at the start).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <argonaut/audio/block.hpp>
#include <argonaut/motion/train.hpp>
#include <argonaut/motion/types.hpp>
#include <argonaut/phonemes/frame.hpp>
#include <argonaut/phonemes/link.hpp>

#include "hearing_pipeline.hpp"

namespace argonaut::tools {

struct RobotSpec {
  std::string name = "A";
  std::uint8_t address = 1;  ///< phoneme and link address (distinct per robot)
  motion::Pose start{};
};

struct MultiWorldConfig {
  double room_x_m = 8, room_y_m = 6, room_z_m = 3;
  double rt60_s = 0.4;
  /// White noise at every microphone against a robot's call as emitted, at 1 m (the demo's and
  /// the definition: the call's active power over the noise variance).
  double snr_db = 30;
  std::uint64_t seed = 1;
  double rate_hz = 48000;
  std::string profile = "default";
  double array_side_m = 0.15;     ///< each robot's square 4-mic array, centred on its axle
  double mic_height_m = 1.0;      ///< the array's height
  double speaker_height_m = 0.8;  ///< the speaker, on the axle midpoint below the array
  double control_period_s = 0.02;
  motion::DriveGeometry geometry{0.05, 0.15};
  double radius_error = 0.01;  ///< plant: the right wheel this much larger than nominal
  /// Every robot's footprint for its bumper (MultiWorld::bumped_at_s), in [0, 0.3] m: a robot
  /// never drives into a wall, the world stops it there and says when.
  double robot_radius_m = 0.2;
  /// Every robot's link; address and seed are set per robot (address from RobotSpec, seed
  /// from `seed` and the robot's index).
  phonemes::LinkConfig link{};
  std::vector<RobotSpec> robots;
  /// @throws std::invalid_argument naming the value: fewer than 1 or more than 8 robots, a
  /// robot outside the room (0.3 m from the walls), two robots closer than 0.4 m, repeated
  /// addresses, and the ranges of seek_world's WorldConfig.
  void validate() const;
};

/// Ground truth of who spoke when (on the simulation clock): what the collision figures of
/// the benchmarks are measured from; the robots never see it.
struct Utterance {
  std::size_t robot = 0;
  double start_s = 0, end_s = 0;
  phonemes::Message message;
};

struct TrackPoint {
  double t_s = 0;
  motion::Pose truth, odometry;
};

class MultiWorld {
 public:
  /// @throws std::invalid_argument (MultiWorldConfig::validate, an unknown profile, a link the
  /// profile cannot carry).
  explicit MultiWorld(const MultiWorldConfig& config);
  ~MultiWorld();
  MultiWorld(const MultiWorld&) = delete;
  MultiWorld& operator=(const MultiWorld&) = delete;

  /// One control period: every link's carrier sense and poll (a frame to say starts now and is
  /// rendered to every microphone), every robot's microphones for the period into its hearing
  /// pipeline (frames to its link and to on_heard), link events to on_link_event, then every
  /// robot moves under its wheel command.
  void step();

  [[nodiscard]] double now_s() const noexcept { return now_s_; }
  [[nodiscard]] std::size_t size() const noexcept;
  [[nodiscard]] const MultiWorldConfig& config() const noexcept { return config_; }
  [[nodiscard]] const phonemes::Profile& profile() const noexcept;

  [[nodiscard]] phonemes::Link& link(std::size_t robot);
  [[nodiscard]] const HearingPipeline& hearing(std::size_t robot) const;
  /// The robot's true pose, and its odometry (what its controllers see).
  [[nodiscard]] const motion::Pose& pose(std::size_t robot) const;
  [[nodiscard]] const motion::Pose& odometry(std::size_t robot) const;
  /// Odometry at a past time (the pose a bearing heard then was measured from).
  [[nodiscard]] motion::Pose odometry_at(std::size_t robot, double t_s) const;
  [[nodiscard]] motion::Pose truth_at(std::size_t robot, double t_s) const;
  /// When the robot's bumper first met a wall (it does not move nearer a wall than
  /// robot_radius_m, or its array's half diagonal if larger; moves away are made); nothing if
  /// it never did.
  [[nodiscard]] std::optional<double> bumped_at_s(std::size_t robot) const;
  /// Wheel speeds held from now until changed.
  void command(std::size_t robot, const motion::WheelSpeeds& wheels);
  /// Hitches a train of carts behind the robot (straight behind it, the robot the lead cart):
  /// from now on the carts follow by the hinge kinematics and their poses are recorded.
  void attach_train(std::size_t robot, const motion::TrainGeometry& geometry);

  /// Every decoded frame of every robot, with its bearing as the pipeline found it.
  std::function<void(std::size_t robot, const HeardEvent&)> on_heard;
  /// Every link event of every robot, in order.
  std::function<void(std::size_t robot, const phonemes::LinkEvent&)> on_link_event;
  /// Every period of every robot's microphones as it heard them (noise included).
  std::function<void(std::size_t robot, const audio::BlockView&)> on_audio;
  /// Every utterance as it starts.
  std::function<void(const Utterance&)> on_utterance;

  [[nodiscard]] const std::vector<Utterance>& utterances() const noexcept { return said_; }
  [[nodiscard]] const std::vector<TrackPoint>& track(std::size_t robot) const;
  /// Per recorded sample, per cart (the lead cart first); empty without a train.
  [[nodiscard]] const std::vector<std::vector<motion::Pose>>& train_track(std::size_t robot) const;
  /// The level (direction's level_db, the scale of BearingEvent::level_db) at which a robot
  /// hears `message` from robot `speaker` `distance_m` away in this room, facing it: rendered
  /// without noise and heard through a fresh HearingPipeline (robots of one team know each
  /// other's speaker level). Nothing if it did not decode or locate. @throws
  /// std::invalid_argument if the listening point falls outside the room.
  [[nodiscard]] std::optional<double> calibrate_level_db(std::size_t speaker,
                                                         const phonemes::Message& message,
                                                         double distance_m) const;
  /// Wall seconds spent rendering sound (for the benchmarks' cost lines).
  [[nodiscard]] double render_wall_s() const noexcept { return render_wall_s_; }

 private:
  struct Robot;
  void speak(std::size_t robot, const phonemes::Message& message);
  void hear(std::size_t robot);
  void move(std::size_t robot);

  MultiWorldConfig config_;
  struct Shared;
  std::unique_ptr<Shared> shared_;
  std::vector<std::unique_ptr<Robot>> robots_;
  std::vector<Utterance> said_;
  double now_s_ = 0;
  std::int64_t period_ = 0;
  std::size_t hop_ = 0;
  double render_wall_s_ = 0;
};

/// Airtime lost to collisions, from the ground truth: the time during which two or more
/// utterances overlapped, over the time during which at least one was on the air.
struct AirtimeStats {
  double busy_s = 0;            ///< union of all utterances
  double collided_s = 0;        ///< time covered by two or more at once
  int collided_utterances = 0;  ///< utterances that overlap another one
  [[nodiscard]] double lost_fraction() const noexcept {
    return busy_s > 0 ? collided_s / busy_s : 0;
  }
};
[[nodiscard]] AirtimeStats airtime_stats(const std::vector<Utterance>& said);

}  // namespace argonaut::tools
