#include "robot_motion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace argonaut::tools {

namespace {
using motion::StopReason;
constexpr double kRadToDeg = 57.29577951308232;
bool finite3(const motion::Pose& p) noexcept {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.theta_rad);
}
/// Stops that the safety monitor imposes (the behaviour did not ask for them).
bool safety_stop(StopReason r) noexcept {
  return r != StopReason::none && r != StopReason::finished && r != StopReason::idle &&
         r != StopReason::shutdown;
}
}  // namespace

MotionControl::MotionControl(const MotionControlOptions& o, MotorDriver& driver)
    : o_(o),
      driver_(driver),
      safety_(o.safety),
      odometry_(o.seeking.geometry),
      last_command_s_(-std::numeric_limits<double>::infinity()) {
  if (!(o_.control_period_s > 0 && o_.control_period_s <= 1))
    throw std::invalid_argument("control period must be in (0, 1] s");
  if (!(o_.command_valid_s >= o_.control_period_s))
    throw std::invalid_argument("command valid-for must be >= the control period");
  if (!(o_.pose_history_s > 0 && o_.pose_history_s <= 3600))
    throw std::invalid_argument("pose history must be in (0, 3600] s");
  o_.seeking.control_period_s = o_.control_period_s;
  if (o_.seek) seeker_ = std::make_unique<motion::SoundSeeking>(o_.seeking);
  history_.resize(static_cast<std::size_t>(std::ceil(o_.pose_history_s / o_.control_period_s)) + 2);
}

motion::MotionPhase MotionControl::phase() const noexcept {
  if (!seeker_) return motion::MotionPhase::idle;
  return static_cast<motion::MotionPhase>(static_cast<int>(seeker_->phase()) + 1);
}

void MotionControl::emit(nlohmann::json e) {
  if (on_event) on_event(e);
}

void MotionControl::start(double now_s) {
  started_ = true;
  safety_.start(now_s);
  last_phase_ = phase();
  next_odometry_s_ = now_s;
  next_status_s_ = now_s;
  tick(now_s);
}

void MotionControl::record_pose(double now_s) {
  history_[hist_next_] = {now_s, odometry_.pose()};
  hist_next_ = (hist_next_ + 1) % history_.size();
  if (hist_count_ < history_.size()) ++hist_count_;
}

motion::Pose MotionControl::pose_at(double t_s) const noexcept {
  // newest first: the latest pose recorded at or before t_s (the oldest kept if t_s is older)
  motion::Pose best = odometry_.pose();
  for (std::size_t k = 0; k < hist_count_; ++k) {
    const Stamped& s = history_[(hist_next_ + history_.size() - 1 - k) % history_.size()];
    best = s.pose;
    if (s.t_s <= t_s) break;
  }
  return best;
}

void MotionControl::restart_seeker() {
  if (!seeker_) return;
  seeker_ = std::make_unique<motion::SoundSeeking>(o_.seeking);
  ++counters_.seeker_restarts;
}

void MotionControl::on_bearing(const direction::BearingEvent& event, double event_local_s,
                               double now_s) {
  if (shut_down_) return;
  ++counters_.bearings;
  const bool finite = std::isfinite(event.azimuth_robot_rad) && std::isfinite(event.confidence) &&
                      std::isfinite(event.level_db) && std::isfinite(event_local_s) &&
                      std::isfinite(now_s);
  if (!finite) {
    safety_.non_finite(StopReason::non_finite_bearing);
    emit({{"event", "bearing"}, {"accepted", false}, {"why", "non_finite"}});
    motion::WheelCommand stop;
    stop.stop = true;
    apply(stop, now_s);
    return;
  }
  safety_.bearing(now_s);
  nlohmann::json e{{"event", "bearing"},
                   {"azimuth_deg",
                    std::round(static_cast<double>(event.azimuth_robot_rad) * kRadToDeg * 10) / 10},
                   {"confidence", std::round(static_cast<double>(event.confidence) * 100) / 100},
                   {"track", event.track}};
  if (!seeker_) {
    e["accepted"] = false;
    e["why"] = "idle";
    emit(e);
    return;
  }
  // The seeker runs on this node's clock: the event is placed there (microsecond ticks).
  direction::BearingEvent ev = event;
  ev.sample_rate_hz = 1e6;
  ev.first_frame = std::llround(event_local_s * 1e6);
  ev.has_t = false;
  const unsigned before = seeker_->counters().accepted;
  const motion::WheelCommand cmd = seeker_->update(ev, pose_at(event_local_s), now_s);
  const bool accepted = seeker_->counters().accepted != before;
  if (accepted) ++counters_.accepted;
  e["accepted"] = accepted;
  e["phase"] = motion::to_string(phase());
  emit(e);
  apply(cmd, now_s);
}

void MotionControl::on_heartbeat(double now_s) {
  safety_.heartbeat(now_s);
}

void MotionControl::on_links_down(int count, double now_s) {
  safety_.links_down(count);
  if (!started_ || shut_down_) return;
  motion::WheelCommand hold;  // re-evaluate now with the last command (or zero if stopped)
  hold.wheels = last_wheels_;
  apply(hold, now_s);
}

void MotionControl::on_estop(const motion::EStopMsg& m, double now_s) {
  if (shut_down_) return;
  const bool engage = m.action == motion::EStopAction::engage;
  if (engage) {
    safety_.engage_estop();
    ++counters_.estops;
  } else {
    safety_.reset();
    ++counters_.resets;
  }
  emit({{"event", engage ? "estop" : "reset"},
        {"reason", motion::to_string(m.reason)},
        {"source", m.source}});
  motion::WheelCommand hold;
  hold.wheels = engage ? motion::WheelSpeeds{} : last_wheels_;
  apply(hold, now_s);
}

void MotionControl::tick(double now_s) {
  if (shut_down_) return;
  driver_.poll(now_s);
  if (const auto enc = driver_.encoders()) {
    if (!std::isfinite(enc->left_rad) || !std::isfinite(enc->right_rad) ||
        !std::isfinite(enc->t_s)) {
      safety_.non_finite(StopReason::non_finite_pose);
    } else if (!odometry_primed_) {
      odometry_ =
          motion::Odometry(o_.seeking.geometry, odometry_.pose(), enc->left_rad, enc->right_rad);
      odometry_primed_ = true;
      left_rad_ = enc->left_rad, right_rad_ = enc->right_rad, last_enc_t_s_ = enc->t_s;
    } else if (enc->t_s > last_enc_t_s_) {
      const double dt = enc->t_s - last_enc_t_s_;
      wheel_speeds_ = {(enc->left_rad - left_rad_) / dt, (enc->right_rad - right_rad_) / dt};
      odometry_.update(enc->left_rad, enc->right_rad);
      left_rad_ = enc->left_rad, right_rad_ = enc->right_rad, last_enc_t_s_ = enc->t_s;
    }
  }
  if (!finite3(odometry_.pose())) safety_.non_finite(StopReason::non_finite_pose);
  record_pose(now_s);
  safety_.driver_fault(!driver_.fault().empty());
  motion::WheelCommand cmd;
  if (seeker_) {
    cmd = seeker_->step(odometry_.pose(), now_s);
  } else if (o_.teleop && now_s < teleop_until_s_) {
    cmd.wheels = teleop_wheels_;
  } else {
    cmd.stop = true;
    cmd.status = motion::CommandStatus::finished;
  }
  apply(cmd, now_s);
  if (now_s >= next_odometry_s_) {
    publish_odometry(now_s);
    next_odometry_s_ = now_s + o_.odometry_period_s;
  }
  if (now_s >= next_status_s_) publish_status(now_s);
}

void MotionControl::apply(motion::WheelCommand cmd, double now_s) {
  if (shut_down_) return;
  switch (cmd.status) {
    case motion::CommandStatus::invalid_pose:
    case motion::CommandStatus::invalid_time:
      safety_.non_finite(StopReason::non_finite_pose);
      break;
    case motion::CommandStatus::invalid_reference:
      safety_.non_finite(StopReason::non_finite_command);
      break;
    default:
      break;
  }
  if (!std::isfinite(cmd.wheels.left_rad_s) || !std::isfinite(cmd.wheels.right_rad_s))
    safety_.non_finite(StopReason::non_finite_command);
  const bool moving = !cmd.stop && (cmd.wheels.left_rad_s != 0 || cmd.wheels.right_rad_s != 0);
  StopReason r = safety_.check(now_s, moving);
  // Stopped for stale bearings, the seeker restarted and waits: it stays stopped for that
  // reason (not a silent "none") until a fresh bearing moves it on.
  if (r == StopReason::none && reason_ == StopReason::bearing_stale &&
      phase() == motion::MotionPhase::waiting)
    r = StopReason::bearing_stale;
  if (r == StopReason::none && !seeker_ && !(o_.teleop && now_s < teleop_until_s_))
    r = StopReason::idle;
  if (r == StopReason::none && cmd.stop) r = StopReason::finished;
  if (r != StopReason::none) {
    driver_.stop();
    last_wheels_ = {};
  } else {
    driver_.command(cmd.wheels);
    last_wheels_ = cmd.wheels;
  }
  ++counters_.commands;
  last_command_s_ = now_s;
  bool changed = false;
  if (r != reason_) {
    if (safety_stop(r) && !safety_stop(reason_)) restart_seeker();
    if (r != StopReason::none) ++counters_.stops;
    if (r == StopReason::none)
      emit({{"event", "go"}});
    else
      emit({{"event", "stop"}, {"reason", motion::to_string(r)}});
    reason_ = r;
    changed = true;
  }
  if (phase() != last_phase_) {
    last_phase_ = phase();
    emit({{"event", "phase"}, {"phase", motion::to_string(last_phase_)}});
    changed = true;
  }
  if (changed) publish_status(now_s);
}

bool MotionControl::twist(double v_m_s, double omega_rad_s, double now_s) {
  if (!o_.teleop || shut_down_) return false;
  const motion::DriveGeometry& g = o_.seeking.geometry;
  double left = (v_m_s - omega_rad_s * g.half_track_m) / g.wheel_radius_m;
  double right = (v_m_s + omega_rad_s * g.half_track_m) / g.wheel_radius_m;
  const double top = std::max(std::abs(left), std::abs(right));
  const double limit = o_.seeking.limits.max_rad_s;
  if (std::isfinite(top) && top > limit) {  // keep the curvature, lower the speed
    left *= limit / top;
    right *= limit / top;
  }
  teleop_wheels_ = {left, right};
  teleop_until_s_ = now_s + o_.twist_valid_s;
  motion::WheelCommand cmd;
  cmd.wheels = teleop_wheels_;
  apply(cmd, now_s);  // a NaN latches non_finite_command there
  if (!std::isfinite(left) || !std::isfinite(right)) {
    teleop_wheels_ = {};
    teleop_until_s_ = -1;
  }
  return true;
}

double MotionControl::body_speed_m_s() const noexcept {
  return o_.seeking.geometry.wheel_radius_m *
         (wheel_speeds_.left_rad_s + wheel_speeds_.right_rad_s) / 2;
}

double MotionControl::body_turn_rad_s() const noexcept {
  const motion::DriveGeometry& g = o_.seeking.geometry;
  return g.wheel_radius_m * (wheel_speeds_.right_rad_s - wheel_speeds_.left_rad_s) /
         (2 * g.half_track_m);
}

void MotionControl::shutdown(double now_s) {
  if (shut_down_) return;
  driver_.stop();
  driver_.poll(now_s);
  last_wheels_ = {};
  last_command_s_ = now_s;
  if (reason_ != StopReason::shutdown) {
    emit({{"event", "stop"}, {"reason", "shutdown"}});
    reason_ = StopReason::shutdown;
  }
  publish_status(now_s);
  shut_down_ = true;
}

void MotionControl::publish_status(double now_s) {
  next_status_s_ = now_s + o_.status_period_s;
  if (!publish) return;
  motion::MotionStatusMsg m;
  m.t_s = now_s;
  m.phase = phase();
  m.reason = reason_;
  m.stopped = reason_ != StopReason::none;
  m.estop_latched = reason_ == StopReason::estop;
  m.sequence = status_seq_++;
  std::array<std::byte, motion::kMotionStatusWireSize> b{};
  const std::size_t n = motion::encode(m, b);
  publish(kSubjectMotionStatus, std::span<const std::byte>(b.data(), n));
}

void MotionControl::publish_odometry(double now_s) {
  if (!publish) return;
  motion::OdometryMsg m;
  m.t_s = now_s;
  m.pose = odometry_.pose();
  m.left_rad = left_rad_;
  m.right_rad = right_rad_;
  m.speeds = wheel_speeds_;
  std::array<std::byte, motion::kOdometryWireSize> b{};
  const std::size_t n = motion::encode(m, b);
  if (n > 0 && finite3(m.pose)) publish(kSubjectOdometry, std::span<const std::byte>(b.data(), n));
}

}  // namespace argonaut::tools
