#include "motor_sim.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace argonaut::tools {

void SimMotorConfig::validate() const {
  limits.validate();
  if (!std::isfinite(time_constant_s) || time_constant_s < 0)
    throw std::invalid_argument("sim motors: time_constant_s must be finite and >= 0");
  if (!std::isfinite(watchdog_s) || watchdog_s <= 0)
    throw std::invalid_argument("sim motors: watchdog_s must be finite and > 0");
  if (!std::isfinite(counts_per_rev) || counts_per_rev < 0)
    throw std::invalid_argument("sim motors: counts_per_rev must be finite and >= 0");
}

SimMotorDriver::SimMotorDriver(const SimMotorConfig& config) : config_(config) {
  config_.validate();
}

void SimMotorDriver::command(const motion::WheelSpeeds& wheels) noexcept {
  motion::WheelSpeeds w = wheels;
  if (!std::isfinite(w.left_rad_s) || !std::isfinite(w.right_rad_s)) {
    ++rejected_commands_;
    w = {};
  }
  motion::limit_preserving_curvature(w, config_.limits.max_rad_s);
  target_ = w;
  last_command_s_ = t_s_;
  tripped_ = false;
  ++counters_.commands_sent;
}

void SimMotorDriver::stop() noexcept {
  ++counters_.stops;
  target_ = {};
  last_command_s_ = t_s_;
  tripped_ = false;
}

motion::WheelSpeeds SimMotorDriver::setpoint() const noexcept {
  return tripped_ ? motion::WheelSpeeds{} : target_;
}

void SimMotorDriver::advance(const motion::WheelSpeeds& target, double dt_s) noexcept {
  if (dt_s <= 0) return;
  // Exact solution of tau w' = c - w over dt: w = c + (w0 - c) e^(-dt/tau), and its integral.
  const double tau = config_.time_constant_s;
  const double decay = tau > 0 ? std::exp(-dt_s / tau) : 0.0;
  const double gain = tau > 0 ? tau * (1 - decay) : 0.0;
  auto step = [&](double& w, double& phi, double c) {
    phi += c * dt_s + (w - c) * gain;
    w = c + (w - c) * decay;
  };
  step(speed_.left_rad_s, left_rad_, target.left_rad_s);
  step(speed_.right_rad_s, right_rad_, target.right_rad_s);
}

void SimMotorDriver::poll(double now_s) noexcept {
  if (!std::isfinite(now_s) || (have_time_ && now_s < t_s_)) {
    ++rejected_times_;
    return;
  }
  if (!have_time_) {
    // Commands before the first poll count from it.
    have_time_ = true;
    t_s_ = now_s;
    last_command_s_ = now_s;
    ++counters_.readings;
    return;
  }
  const double expiry_s = last_command_s_ + config_.watchdog_s;
  if (!tripped_ && now_s >= expiry_s) {
    advance(target_, expiry_s - t_s_);
    t_s_ = std::max(t_s_, expiry_s);
    tripped_ = true;
    if (target_.left_rad_s != 0 || target_.right_rad_s != 0) ++watchdog_stops_;
  }
  advance(setpoint(), now_s - t_s_);
  t_s_ = now_s;
  ++counters_.readings;
}

std::optional<EncoderReading> SimMotorDriver::encoders() const noexcept {
  if (!have_time_) return std::nullopt;
  EncoderReading r = true_angles();
  if (config_.counts_per_rev > 0) {
    const double per_count = 2 * std::numbers::pi / config_.counts_per_rev;
    r.left_rad = std::floor(r.left_rad / per_count) * per_count;
    r.right_rad = std::floor(r.right_rad / per_count) * per_count;
  }
  return r;
}

}  // namespace argonaut::tools
