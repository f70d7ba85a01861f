// The motion node's safety monitor (issue 10 "Safety"): decides, from injected times only, whether
// the wheels must stop now and why. Nothing here reads a clock or sleeps, so every rule is tested
// exactly (tests/tools/robot_motion_test.cpp).
//
// Rules, in priority order (the reported reason is the first that holds):
//   estop               an e-stop message engaged; latched until reset()
//   non_finite_*        a NaN/inf in a pose, bearing or command; latched until reset()
//   driver_fault        the motor driver reports a fault (while it does)
//   link_lost           a bus link is down or the hearing node was declared dead (while so)
//   heartbeat_stale     the hearing node's heartbeats are older than heartbeat_stale_s
//   bearing_stale       moving, and the last bearing is older than bearing_stale_s
// reset() clears the latched ones (an explicit "reset" from the bus or the shell); the others
// clear themselves once their cause is gone.
#pragma once

#include <argonaut/motion/wire.hpp>

namespace argonaut::tools {

struct SafetyTimeouts {
  double bearing_stale_s = 6.0;
  double heartbeat_stale_s = 0.5;
  bool watch_heartbeat = true;  ///< false when no hearing node feeds this motion node
  /// false in teleop: the wheels follow twist commands, not bearings (their own timeout holds)
  bool watch_bearing = true;
};

class Safety {
 public:
  explicit Safety(const SafetyTimeouts& t) : t_(t) {}
  /// The clocks start: heartbeats must arrive within heartbeat_stale_s from now_s.
  void start(double now_s) noexcept { last_heartbeat_s_ = now_s; }
  void bearing(double now_s) noexcept { last_bearing_s_ = now_s, have_bearing_ = true; }
  void heartbeat(double now_s) noexcept { last_heartbeat_s_ = now_s; }
  /// Number of links (or watched peers) currently down; 0 = all up.
  void links_down(int count) noexcept { links_down_ = count; }
  void driver_fault(bool faulty) noexcept { driver_fault_ = faulty; }
  void engage_estop() noexcept { estop_ = true; }
  /// A non-finite value seen (reason: one of the non_finite_* reasons). Latched.
  void non_finite(motion::StopReason reason) noexcept {
    if (latched_fault_ == motion::StopReason::none) latched_fault_ = reason;
  }
  /// The explicit reset: clears the e-stop and the latched faults.
  void reset() noexcept { estop_ = false, latched_fault_ = motion::StopReason::none; }

  /// Why the wheels must stop at now_s (none: they may move). `moving` says whether the
  /// behaviour wants the wheels turning (bearing staleness matters only then).
  [[nodiscard]] motion::StopReason check(double now_s, bool moving) const noexcept;
  [[nodiscard]] bool estop_latched() const noexcept { return estop_; }

 private:
  SafetyTimeouts t_;
  double last_heartbeat_s_ = 0, last_bearing_s_ = 0;
  bool have_bearing_ = false, estop_ = false, driver_fault_ = false;
  int links_down_ = 0;
  motion::StopReason latched_fault_ = motion::StopReason::none;
};

}  // namespace argonaut::tools
