// The motion-control node of `argonaut robot` (composed in tools/, DESIGN.md section 2): bearings
// in (direction's events, from the bus), sound seeking (motion), wheel commands out to a
// MotorDriver, odometry from its encoders, status and odometry out on the bus (motion/wire.hpp),
// and the safety stops of robot_safety.hpp. Time is injected: every call takes now_s on one
// clock (the runtime's steady clock, or a test's), nothing sleeps or reads a clock.
//
// Latency: a bearing's command is computed and handed to the driver in on_bearing() itself, so
// from a bearing's arrival to its wheel command is zero on this clock (at most one control
// period is the target); tick() then refreshes it every control period.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

#include <argonaut/direction/events.hpp>
#include <argonaut/motion/seeking.hpp>
#include <argonaut/motion/types.hpp>
#include <argonaut/motion/wire.hpp>

#include "motor_driver.hpp"
#include "robot_safety.hpp"

namespace argonaut::tools {

/// Sensor-network subjects of the motion node's messages (hearing's are in hearing_node.hpp).
inline constexpr std::uint16_t kSubjectHearingClock = 0x0203;  ///< robot_bus.hpp HearingClock
inline constexpr std::uint16_t kSubjectEStop = 0x0301;         ///< motion::encode(EStopMsg)
inline constexpr std::uint16_t kSubjectMotionStatus = 0x0302;  ///< motion::encode(MotionStatusMsg)
inline constexpr std::uint16_t kSubjectOdometry = 0x0303;      ///< motion::encode(OdometryMsg)

struct MotionControlOptions {
  bool seek = false;  ///< false: idle (the wheels stay stopped, reason `idle`)
  /// Teleop (seek false): the wheels follow twist() commands, each for twist_valid_s; without
  /// a fresh one they stop (reason `idle`). The safety stops apply as to the seeker's commands,
  /// except bearing staleness (set safety.watch_bearing false).
  bool teleop = false;
  double twist_valid_s = 0.5;
  motion::SeekingConfig seeking;  ///< its geometry is the robot's wheels
  SafetyTimeouts safety;
  double control_period_s = 0.02;
  double command_valid_s = 0.2;
  double odometry_period_s = 0.1;  ///< odometry published this often
  double status_period_s = 1.0;    ///< status published this often, and at every change
  double pose_history_s = 30;      ///< poses kept to place a bearing at its event time
};

struct MotionCounters {
  std::uint64_t bearings = 0, accepted = 0, commands = 0, stops = 0, estops = 0, resets = 0;
  std::uint64_t seeker_restarts = 0;  ///< seeking restarted after a safety stop
};

class MotionControl {
 public:
  /// @throws std::invalid_argument for a bad seeking config or period.
  MotionControl(const MotionControlOptions& options, MotorDriver& driver);

  void start(double now_s);
  /// A bearing from the hearing node; event_local_s is the event's time (its first frame) on
  /// this node's clock. The command for it goes to the driver before this returns.
  void on_bearing(const direction::BearingEvent& event, double event_local_s, double now_s);
  /// The hearing node is alive (its clock heartbeat, or any frame from it).
  void on_heartbeat(double now_s);
  /// Links (or watched peers) down now; 0 when all are up. Applied at once.
  void on_links_down(int count, double now_s);
  void on_estop(const motion::EStopMsg& m, double now_s);
  /// The control period: driver poll, odometry, safety, seeking, command, publishing.
  void tick(double now_s);
  /// Wheels to zero for good (reason `shutdown`), status published.
  void shutdown(double now_s);
  /// A command from outside the seeking behaviour (an external simulator's or a teleop's), put
  /// through the same safety checks as the behaviour's own: a NaN in it stops the robot.
  void command(const motion::WheelCommand& cmd, double now_s) { apply(cmd, now_s); }
  /// Teleop: drive at body speed v_m_s and turn rate omega_rad_s until now_s + twist_valid_s
  /// (scaled down together so that no wheel exceeds its limit). Returns false, changing
  /// nothing, when the node is not in teleop (the caller reports the refusal). A NaN stops the
  /// robot (latched, as any non-finite command).
  bool twist(double v_m_s, double omega_rad_s, double now_s);
  /// The wheels' measured speeds (from the encoders) as body velocities.
  [[nodiscard]] double body_speed_m_s() const noexcept;
  [[nodiscard]] double body_turn_rad_s() const noexcept;

  /// Outputs (setup-time): bus publishing and the event log (one JSON object per event, with
  /// "event" and its fields; the caller adds time and node).
  std::function<void(std::uint16_t subject, std::span<const std::byte> payload)> publish;
  std::function<void(const nlohmann::json& event)> on_event;

  [[nodiscard]] motion::StopReason stop_reason() const noexcept { return reason_; }
  [[nodiscard]] motion::MotionPhase phase() const noexcept;
  [[nodiscard]] const motion::WheelSpeeds& last_command() const noexcept { return last_wheels_; }
  /// When the driver last got a command or stop (on this node's clock); -inf before the first.
  [[nodiscard]] double last_command_s() const noexcept { return last_command_s_; }
  [[nodiscard]] const motion::Pose& pose() const noexcept { return odometry_.pose(); }
  [[nodiscard]] const MotionCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] bool estop_latched() const noexcept { return safety_.estop_latched(); }

 private:
  void apply(motion::WheelCommand cmd, double now_s);
  void emit(nlohmann::json e);
  void publish_status(double now_s);
  void publish_odometry(double now_s);
  void record_pose(double now_s);
  [[nodiscard]] motion::Pose pose_at(double t_s) const noexcept;
  void restart_seeker();

  MotionControlOptions o_;
  MotorDriver& driver_;
  Safety safety_;
  std::unique_ptr<motion::SoundSeeking> seeker_;
  motion::Odometry odometry_;
  bool odometry_primed_ = false;
  double left_rad_ = 0, right_rad_ = 0, last_enc_t_s_ = 0;
  motion::WheelSpeeds wheel_speeds_{};
  struct Stamped {
    double t_s;
    motion::Pose pose;
  };
  std::vector<Stamped> history_;  // ring, preallocated
  std::size_t hist_next_ = 0, hist_count_ = 0;
  motion::StopReason reason_ = motion::StopReason::none;
  motion::MotionPhase last_phase_ = motion::MotionPhase::idle;
  motion::WheelSpeeds last_wheels_{};
  double last_command_s_;
  double next_odometry_s_ = 0, next_status_s_ = 0;
  std::uint32_t status_seq_ = 0;
  MotionCounters counters_;
  motion::WheelSpeeds teleop_wheels_{};
  double teleop_until_s_ = -1;
  bool started_ = false, shut_down_ = false;
};

}  // namespace argonaut::tools
