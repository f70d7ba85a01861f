#include "robot_safety.hpp"

#include <cmath>

namespace argonaut::tools {

motion::StopReason Safety::check(double now_s, bool moving) const noexcept {
  using motion::StopReason;
  if (estop_) return StopReason::estop;
  if (latched_fault_ != StopReason::none) return latched_fault_;
  if (!std::isfinite(now_s)) return StopReason::non_finite_pose;
  if (driver_fault_) return StopReason::driver_fault;
  if (links_down_ > 0) return StopReason::link_lost;
  if (t_.watch_heartbeat && now_s - last_heartbeat_s_ > t_.heartbeat_stale_s)
    return StopReason::heartbeat_stale;
  // Moving on an old bearing: the source may have moved or gone quiet. A robot that has never
  // heard a bearing is not moving towards anything, so this only guards motion.
  if (t_.watch_bearing && moving &&
      (!have_bearing_ || now_s - last_bearing_s_ > t_.bearing_stale_s))
    return StopReason::bearing_stale;
  return StopReason::none;
}

}  // namespace argonaut::tools
