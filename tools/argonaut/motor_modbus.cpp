#include "motor_modbus.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace argonaut::tools {
namespace {

constexpr double kRadPerSToRpm = 60.0 / (2 * std::numbers::pi);

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument("motor map: " + what);
}

void check_wheel(const ModbusWheelRegisters& w, const char* name) {
  const std::string n = name;
  if (w.unit < 1 || w.unit > 247) bad(n + ".unit must be 1..247 (got " + std::to_string(w.unit) + ")");
  if (w.direction != 1 && w.direction != -1)
    bad(n + ".direction must be 1 or -1 (got " + std::to_string(w.direction) + ")");
  if (w.encoder_register > 0xFFFE) bad(n + ".encoder_register must leave room for 2 registers");
}

bool overlap(unsigned a, unsigned na, unsigned b, unsigned nb) {
  return a < b + nb && b < a + na;
}

bool positive_finite(double x) { return std::isfinite(x) && x > 0; }

}  // namespace

void ModbusMotorMap::validate() const {
  check_wheel(left, "left");
  check_wheel(right, "right");
  if (setpoint_bits != 16 && setpoint_bits != 32)
    bad("setpoint_bits must be 16 or 32 (got " + std::to_string(setpoint_bits) + ")");
  const unsigned words = setpoint_bits / 16;
  if (left.setpoint_register > 0x10000u - words || right.setpoint_register > 0x10000u - words)
    bad("setpoint_register must leave room for the set-point's registers");
  if (!positive_finite(setpoint_unit_rpm)) bad("setpoint_unit_rpm must be finite and > 0");
  if (write_function == ModbusWriteFunction::write_single && setpoint_bits != 16)
    bad("write_function fc06 writes one register: it needs setpoint_bits 16");
  if (!positive_finite(counts_per_rev)) bad("counts_per_rev must be finite and > 0");
  if (!positive_finite(poll_period_s)) bad("poll_period_s must be finite and > 0");
  if (!positive_finite(refresh_period_s)) bad("refresh_period_s must be finite and > 0");
  if (!positive_finite(command_timeout_s)) bad("command_timeout_s must be finite and > 0");
  if (!positive_finite(response_timeout_s) || response_timeout_s > 10)
    bad("response_timeout_s must be in (0, 10]");
  if (failures_before_fault < 1 || failures_before_fault > 1000)
    bad("failures_before_fault must be 1..1000");
  if (left.unit == right.unit) {
    if (overlap(left.setpoint_register, words, right.setpoint_register, words))
      bad("left.setpoint_register and right.setpoint_register overlap on unit " +
          std::to_string(left.unit));
    if (overlap(left.encoder_register, 2, right.encoder_register, 2))
      bad("left.encoder_register and right.encoder_register overlap on unit " +
          std::to_string(left.unit));
  }
  for (const auto* w : {&left, &right}) {
    const char* n = w == &left ? "left" : "right";
    for (const auto* o : {&left, &right}) {
      if (o->unit != w->unit) continue;
      if (encoder_function == ModbusReadFunction::holding &&
          overlap(w->setpoint_register, words, o->encoder_register, 2))
        bad(std::string(n) + ".setpoint_register overlaps an encoder register");
      if (control_register && overlap(*control_register, 1, o->setpoint_register, words))
        bad("control_register overlaps a set-point register");
      if (control_register && encoder_function == ModbusReadFunction::holding &&
          overlap(*control_register, 1, o->encoder_register, 2))
        bad("control_register overlaps an encoder register");
    }
  }
  if (stop_value && !control_register) bad("stop_value needs a control_register");
}

SetpointWords encode_setpoint(double wheel_rad_s, int direction,
                              const ModbusMotorMap& map) noexcept {
  double units = std::isfinite(wheel_rad_s)
                     ? direction * wheel_rad_s * kRadPerSToRpm / map.setpoint_unit_rpm
                     : 0.0;
  units = std::round(units);
  SetpointWords out;
  if (map.setpoint_bits == 16) {
    units = std::clamp(units, -32768.0, 32767.0);
    out.words[0] = static_cast<std::uint16_t>(static_cast<std::int16_t>(units));
    out.count = 1;
    return out;
  }
  units = std::clamp(units, -2147483648.0, 2147483647.0);
  const auto v = static_cast<std::uint32_t>(static_cast<std::int32_t>(units));
  const auto hi = static_cast<std::uint16_t>(v >> 16), lo = static_cast<std::uint16_t>(v & 0xFFFF);
  out.words = map.setpoint_word_order == WordOrder::high_first ? std::array{hi, lo}
                                                               : std::array{lo, hi};
  out.count = 2;
  return out;
}

std::int32_t decode_counter(std::uint16_t first, std::uint16_t second, WordOrder order) noexcept {
  const std::uint16_t hi = order == WordOrder::high_first ? first : second;
  const std::uint16_t lo = order == WordOrder::high_first ? second : first;
  return static_cast<std::int32_t>((std::uint32_t{hi} << 16) | lo);
}

EncoderUnwrapper::Step EncoderUnwrapper::update(std::int32_t raw, double max_step_counts) noexcept {
  if (!have_) {
    have_ = true;
    last_ = raw;
    return Step::first;
  }
  // The difference modulo 2^32, as a signed step: correct across a wrap as long as the wheel
  // moved less than half the counter's range between readings.
  const auto step = static_cast<std::int32_t>(static_cast<std::uint32_t>(raw) -
                                              static_cast<std::uint32_t>(last_));
  const bool crossed = std::int64_t{last_} + step != std::int64_t{raw};
  last_ = raw;
  if (!(std::abs(static_cast<double>(step)) <= max_step_counts)) return Step::reset;
  count_ += step;
  return crossed ? Step::wrapped : Step::ok;
}

// ---------------------------------------------------------------------------------------------
namespace {
sensornet::ModbusConfig port_config(sensornet::ModbusConfig port, const ModbusMotorMap& map,
                                    const motion::WheelLimits& limits) {
  map.validate();
  limits.validate();
  const double max_units = limits.max_rad_s * kRadPerSToRpm / map.setpoint_unit_rpm;
  if (max_units > (map.setpoint_bits == 16 ? 32767.0 : 2147483647.0))
    bad("setpoint_unit_rpm " + std::to_string(map.setpoint_unit_rpm) +
        " is too fine for the wheel limit " + std::to_string(limits.max_rad_s) +
        " rad/s in a " + std::to_string(map.setpoint_bits) + "-bit register");
  port.response_timeout = std::chrono::microseconds(
      static_cast<std::int64_t>(std::llround(map.response_timeout_s * 1e6)));
  return port;
}
}  // namespace

ModbusMotorDriver::ModbusMotorDriver(boost::asio::io_context& io,
                                     const sensornet::ModbusConfig& port,
                                     const ModbusMotorMap& map, const motion::WheelLimits& limits)
    : map_(map), limits_(limits), master_(io, port_config(port, map, limits)) {
  const std::uint16_t words = static_cast<std::uint16_t>(map_.setpoint_bits / 16);
  const auto& l = map_.left;
  const auto& r = map_.right;
  // One FC16 write carries both set-points when they sit side by side on one unit.
  if (l.unit == r.unit && map_.write_function == ModbusWriteFunction::write_multiple &&
      (r.setpoint_register == l.setpoint_register + words ||
       l.setpoint_register == r.setpoint_register + words)) {
    const bool left_first = r.setpoint_register == l.setpoint_register + words;
    writes_[0] = {l.unit, left_first ? l.setpoint_register : r.setpoint_register, 3,
                  static_cast<std::uint8_t>(left_first ? 0 : 1)};
    n_writes_ = 1;
  } else {
    writes_[0] = {l.unit, l.setpoint_register, 1, 0};
    writes_[1] = {r.unit, r.setpoint_register, 2, 1};
    n_writes_ = 2;
  }
  if (l.unit == r.unit && (r.encoder_register == l.encoder_register + 2 ||
                           l.encoder_register == r.encoder_register + 2)) {
    const bool left_first = r.encoder_register == l.encoder_register + 2;
    reads_[0] = {l.unit, left_first ? l.encoder_register : r.encoder_register, 3,
                 static_cast<std::uint8_t>(left_first ? 0 : 1)};
    n_reads_ = 1;
  } else {
    reads_[0] = {l.unit, l.encoder_register, 1, 0};
    reads_[1] = {r.unit, r.encoder_register, 2, 1};
    n_reads_ = 2;
  }
  control_units_[0] = l.unit;
  control_units_[1] = r.unit;
  n_control_ = l.unit == r.unit ? 1 : 2;
  desired_control_ = map_.enable_value;
  master_.start();
}

ModbusMotorDriver::~ModbusMotorDriver() = default;

void ModbusMotorDriver::command(const motion::WheelSpeeds& wheels) noexcept {
  motion::WheelSpeeds w = wheels;
  if (!std::isfinite(w.left_rad_s) || !std::isfinite(w.right_rad_s)) {
    ++extra_.rejected_commands;
    w = {};
  }
  motion::limit_preserving_curvature(w, limits_.max_rad_s);
  target_ = w;
  last_command_s_ = now_s_;
  timed_out_ = false;
  if (map_.control_register && !enabled_ && (w.left_rad_s != 0 || w.right_rad_s != 0)) {
    control_value_ = desired_control_ = map_.enable_value;
    control_pending_ = static_cast<std::uint8_t>((1u << n_control_) - 1);
    enabled_ = true;
  }
  write_pending_ = static_cast<std::uint8_t>((1u << n_writes_) - 1);
  pump();
}

void ModbusMotorDriver::stop() noexcept {
  ++counters_.stops;
  target_ = {};
  last_command_s_ = now_s_;
  timed_out_ = true;  // already at zero: nothing for the command timeout to do
  if (map_.control_register && map_.stop_value) {
    control_value_ = desired_control_ = *map_.stop_value;
    control_pending_ = static_cast<std::uint8_t>((1u << n_control_) - 1);
    enabled_ = false;
  }
  write_pending_ = static_cast<std::uint8_t>((1u << n_writes_) - 1);
  pump();
}

void ModbusMotorDriver::poll(double now_s) noexcept {
  if (!std::isfinite(now_s)) return;
  if (!have_now_) {
    have_now_ = true;
    now_s_ = now_s;
    last_command_s_ = now_s;
    last_read_s_ = now_s - map_.poll_period_s;
    last_write_s_ = now_s - map_.refresh_period_s;
    if (map_.control_register) {  // the drives start enabled, at zero speed
      control_value_ = desired_control_;
      control_pending_ = static_cast<std::uint8_t>((1u << n_control_) - 1);
      enabled_ = desired_control_ == map_.enable_value;
    }
  }
  now_s_ = std::max(now_s_, now_s);  // a clock that steps back is held, not followed
  const std::uint8_t all_writes = static_cast<std::uint8_t>((1u << n_writes_) - 1);
  if (!timed_out_ && now_s_ - last_command_s_ >= map_.command_timeout_s) {
    timed_out_ = true;
    if (target_.left_rad_s != 0 || target_.right_rad_s != 0) {
      ++extra_.command_timeouts;
      target_ = {};
      write_pending_ = all_writes;
    }
  }
  if (now_s_ - last_write_s_ >= map_.refresh_period_s) write_pending_ = all_writes;
  if (!round_started_ && read_pending_ == 0 && now_s_ - last_read_s_ >= map_.poll_period_s) {
    read_pending_ = static_cast<std::uint8_t>((1u << n_reads_) - 1);
    last_read_s_ = now_s_;
  }
  pump();
}

void ModbusMotorDriver::pump() noexcept {
  if (!have_now_ || master_.busy()) return;
  auto lowest = [](std::uint8_t mask) { return mask & 1u ? std::size_t{0} : std::size_t{1}; };
  if (control_pending_) return send_control(lowest(control_pending_));
  const bool w = write_pending_ != 0, r = read_pending_ != 0;
  // Alternate when both are due so that a fast command stream cannot starve the encoders.
  if (w && (!r || !last_was_write_)) return send_setpoint(lowest(write_pending_));
  if (r) send_encoder(lowest(read_pending_));
}

void ModbusMotorDriver::send_control(std::size_t i) noexcept {
  const std::uint8_t unit = control_units_[i];
  const std::uint16_t address = *map_.control_register;
  const auto cb = [this](std::error_code ec, std::span<const std::uint16_t> regs) {
    done(ec, regs);
  };
  const std::uint16_t value = control_value_;
  const std::error_code ec =
      map_.write_function == ModbusWriteFunction::write_single
          ? master_.write_single(unit, address, value, cb)
          : master_.write_multiple(unit, address, std::span<const std::uint16_t>(&value, 1), cb);
  control_pending_ = static_cast<std::uint8_t>(control_pending_ & ~(1u << i));
  op_ = Op::control;
  op_index_ = i;
  op_unit_ = unit;
  op_address_ = address;
  ++extra_.control_writes;
  if (ec) done(ec, {});
}

void ModbusMotorDriver::send_setpoint(std::size_t i) noexcept {
  const Transfer& t = writes_[i];
  std::array<std::uint16_t, 4> values{};
  std::size_t n = 0;
  for (std::uint8_t k = 0; k < 2; ++k) {
    const std::uint8_t wheel = static_cast<std::uint8_t>(k == 0 ? t.first : 1 - t.first);
    if (!(t.wheels & (1u << wheel))) continue;
    const auto s = encode_setpoint(wheel == 0 ? target_.left_rad_s : target_.right_rad_s,
                                   wheel == 0 ? map_.left.direction : map_.right.direction, map_);
    for (std::size_t j = 0; j < s.count; ++j) values[n++] = s.words[j];
  }
  const auto cb = [this](std::error_code ec, std::span<const std::uint16_t> regs) {
    done(ec, regs);
  };
  const std::error_code ec =
      map_.write_function == ModbusWriteFunction::write_single
          ? master_.write_single(t.unit, t.address, values[0], cb)
          : master_.write_multiple(t.unit, t.address,
                                   std::span<const std::uint16_t>(values.data(), n), cb);
  write_pending_ = static_cast<std::uint8_t>(write_pending_ & ~(1u << i));
  last_was_write_ = true;
  last_write_s_ = now_s_;
  op_ = Op::setpoint;
  op_index_ = i;
  op_unit_ = t.unit;
  op_address_ = t.address;
  ++counters_.commands_sent;
  if (ec) done(ec, {});
}

void ModbusMotorDriver::send_encoder(std::size_t i) noexcept {
  const Transfer& t = reads_[i];
  const auto count = static_cast<std::uint16_t>(t.wheels == 3 ? 4 : 2);
  const auto cb = [this](std::error_code ec, std::span<const std::uint16_t> regs) {
    done(ec, regs);
  };
  if (!round_started_) {
    round_started_ = true;
    round_t_s_ = now_s_;
  }
  const std::error_code ec = map_.encoder_function == ModbusReadFunction::holding
                                 ? master_.read_holding(t.unit, t.address, count, cb)
                                 : master_.read_input(t.unit, t.address, count, cb);
  read_pending_ = static_cast<std::uint8_t>(read_pending_ & ~(1u << i));
  last_was_write_ = false;
  op_ = Op::encoder;
  op_index_ = i;
  op_unit_ = t.unit;
  op_address_ = t.address;
  if (ec) done(ec, {});
}

void ModbusMotorDriver::done(std::error_code ec, std::span<const std::uint16_t> regs) noexcept {
  const Op op = op_;
  op_ = Op::none;
  if (ec) {
    failed(op, ec);
    if (op == Op::control) {
      ++extra_.control_failed;
      control_pending_ = static_cast<std::uint8_t>(control_pending_ | (1u << op_index_));
    } else if (op == Op::setpoint) {
      ++counters_.commands_failed;
      write_pending_ = static_cast<std::uint8_t>(write_pending_ | (1u << op_index_));
    } else if (op == Op::encoder) {
      ++counters_.reads_failed;
      read_pending_ = 0;  // the round is abandoned; the next poll period starts a new one
      round_started_ = false;
      round_done_ = 0;
    }
    return;  // the next poll() retries: a dead bus is not hammered from its own callback
  }
  if (op == Op::encoder) {
    const Transfer& t = reads_[op_index_];
    std::size_t k = 0;
    for (std::uint8_t j = 0; j < 2; ++j) {
      const std::uint8_t wheel = static_cast<std::uint8_t>(j == 0 ? t.first : 1 - t.first);
      if (!(t.wheels & (1u << wheel))) continue;
      if (regs.size() < k + 2) break;
      const std::int32_t raw = decode_counter(regs[k], regs[k + 1], map_.encoder_word_order);
      k += 2;
      // The farthest the wheel can turn since its last good reading, with margins for the
      // latency of both readings (the drive samples when it answers, not when we asked).
      const double dt_s = (round_t_s_ - last_good_s_[wheel]) + map_.poll_period_s +
                          2 * map_.response_timeout_s;
      const double reach = 1.5 * limits_.max_rad_s * dt_s / (2 * std::numbers::pi) *
                               map_.counts_per_rev +
                           0.05 * map_.counts_per_rev + 16;
      switch (unwrap_[wheel].update(raw, reach)) {
        case EncoderUnwrapper::Step::wrapped: ++extra_.encoder_wraps; break;
        case EncoderUnwrapper::Step::reset:
          ++extra_.encoder_resets;
          resend_state();  // a counter that restarts means a drive that restarted
          break;
        default: break;
      }
      last_good_s_[wheel] = round_t_s_;
      round_done_ = static_cast<std::uint8_t>(round_done_ | (1u << wheel));
    }
    if (round_done_ == 3) {
      const double rad_per_count = 2 * std::numbers::pi / map_.counts_per_rev;
      reading_ = EncoderReading{
          map_.left.direction * static_cast<double>(unwrap_[0].count()) * rad_per_count,
          map_.right.direction * static_cast<double>(unwrap_[1].count()) * rad_per_count,
          round_t_s_};
      ++counters_.readings;
      round_done_ = 0;
      round_started_ = false;
    }
  }
  succeeded(op);
  pump();  // chain the next due request without waiting for the next poll()
}

bool ModbusMotorDriver::faulty() const noexcept {
  return failures_[0].count >= map_.failures_before_fault ||
         failures_[1].count >= map_.failures_before_fault;
}

// Writes and reads are counted apart: drives that take set-points but whose encoders cannot be
// read (or the other way round) are just as untrustworthy, and one kind's successes must not
// hide the other's failures.
void ModbusMotorDriver::failed(Op op, std::error_code ec) noexcept {
  const bool was = faulty();
  Failures& f = failures_[op == Op::encoder ? 1 : 0];
  ++f.count;
  f.ec = ec;
  f.op = op;
  f.unit = op_unit_;
  f.address = op_address_;
  if (!was && faulty()) ++extra_.faults;
}

void ModbusMotorDriver::succeeded(Op op) noexcept {
  const bool was = faulty();
  failures_[op == Op::encoder ? 1 : 0].count = 0;
  if (was && !faulty()) {
    ++extra_.recoveries;
    resend_state();  // the drives may have restarted while unreachable
  }
}

void ModbusMotorDriver::resend_state() noexcept {
  if (map_.control_register) {
    control_value_ = desired_control_;
    control_pending_ = static_cast<std::uint8_t>((1u << n_control_) - 1);
  }
  write_pending_ = static_cast<std::uint8_t>((1u << n_writes_) - 1);
}

std::optional<EncoderReading> ModbusMotorDriver::encoders() const noexcept {
  return reading_;
}

std::string ModbusMotorDriver::fault() const {
  if (!faulty()) return {};
  const Failures& f = failures_[0].count >= map_.failures_before_fault ? failures_[0] : failures_[1];
  const char* what = f.op == Op::control    ? "control write"
                     : f.op == Op::setpoint ? "set-point write"
                                            : "encoder read";
  return "motor drive: " + std::to_string(f.count) + " consecutive failed " +
         (f.op == Op::encoder ? "reads" : "writes") + "; last: " + what + " to unit " +
         std::to_string(f.unit) + " register " + std::to_string(f.address) + ": " +
         f.ec.message();
}

}  // namespace argonaut::tools
