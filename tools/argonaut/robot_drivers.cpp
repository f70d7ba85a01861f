#include "robot_drivers.hpp"

#include <cmath>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "live_source.hpp"
#include "motor_sim.hpp"

namespace argonaut::tools {
namespace {

using nlohmann::json;

// One JSON object read strictly: each key is taken once, and whatever is left is unknown.
class Fields {
 public:
  Fields(const json& j, std::string path, const std::string& file)
      : j_(j), path_(std::move(path)), file_(file) {
    if (!j.is_object()) fail(path_, "must be an object");
  }
  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw RobotConfigError(file_ + ": " + key + ": " + why);
  }
  [[nodiscard]] std::string at(const std::string& key) const { return path_ + "." + key; }
  const json* get(const std::string& key) {
    seen_.insert(key);
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  double number(const std::string& key, double def, double lo, double hi) {
    const json* v = get(key);
    if (!v) return def;
    if (!v->is_number()) fail(at(key), "must be a number");
    const double x = v->get<double>();
    if (!std::isfinite(x) || x < lo || x > hi)
      fail(at(key), "must be in [" + num(lo) + ", " + num(hi) + "]");
    return x;
  }
  long integer(const std::string& key, long def, long lo, long hi) {
    const json* v = get(key);
    if (!v) return def;
    if (!v->is_number_integer()) fail(at(key), "must be an integer");
    const long x = v->get<long>();
    if (x < lo || x > hi)
      fail(at(key), "must be in " + std::to_string(lo) + ".." + std::to_string(hi));
    return x;
  }
  std::string choice(const std::string& key, const std::string& def,
                     std::initializer_list<const char*> allowed) {
    const json* v = get(key);
    if (!v) return def;
    std::string list;
    for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
    if (!v->is_string()) fail(at(key), "must be one of " + list);
    const std::string s = v->get<std::string>();
    for (const char* a : allowed)
      if (s == a) return s;
    fail(at(key), "'" + s + "' is not one of " + list);
  }
  void done() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!seen_.count(it.key())) fail(at(it.key()), "unknown key");
  }

 private:
  static std::string num(double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  }
  const json& j_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> seen_;
};

ModbusWheelRegisters wheel(Fields& parent, const std::string& key, ModbusWheelRegisters def,
                           const std::string& file) {
  const json* v = parent.get(key);
  if (!v) return def;
  Fields f(*v, parent.at(key), file);
  ModbusWheelRegisters w = def;
  w.unit = static_cast<std::uint8_t>(f.integer("unit", def.unit, 1, 247));
  w.setpoint_register =
      static_cast<std::uint16_t>(f.integer("setpoint_register", def.setpoint_register, 0, 65535));
  w.encoder_register =
      static_cast<std::uint16_t>(f.integer("encoder_register", def.encoder_register, 0, 65534));
  w.direction = static_cast<int>(f.integer("direction", def.direction, -1, 1));
  if (w.direction == 0) f.fail(f.at("direction"), "must be 1 or -1");
  f.done();
  return w;
}

WordOrder order(Fields& f, const std::string& key) {
  return f.choice(key, "high_first", {"high_first", "low_first"}) == "high_first"
             ? WordOrder::high_first
             : WordOrder::low_first;
}

}  // namespace

ModbusMotorMap parse_modbus_motor_map(const std::string& map_json, const std::string& file) {
  json j;
  try {
    j = json::parse(map_json);
  } catch (const json::exception& e) {
    throw RobotConfigError(file + ": motor.map: " + e.what());
  }
  Fields f(j, "motor.map", file);
  ModbusMotorMap m;
  m.left = wheel(f, "left", m.left, file);
  m.right = wheel(f, "right", m.right, file);
  m.setpoint_unit_rpm = f.number("setpoint_unit_rpm", m.setpoint_unit_rpm, 1e-6, 1e6);
  m.setpoint_bits = static_cast<unsigned>(f.integer("setpoint_bits", m.setpoint_bits, 16, 32));
  if (m.setpoint_bits != 16 && m.setpoint_bits != 32)
    f.fail(f.at("setpoint_bits"), "must be 16 or 32");
  m.setpoint_word_order = order(f, "setpoint_word_order");
  m.write_function = f.choice("write_function", "write_multiple",
                              {"write_multiple", "write_single"}) == "write_multiple"
                         ? ModbusWriteFunction::write_multiple
                         : ModbusWriteFunction::write_single;
  if (f.get("control_register") != nullptr)
    m.control_register = static_cast<std::uint16_t>(f.integer("control_register", 0, 0, 65535));
  m.enable_value = static_cast<std::uint16_t>(f.integer("enable_value", m.enable_value, 0, 65535));
  if (f.get("stop_value") != nullptr)
    m.stop_value = static_cast<std::uint16_t>(f.integer("stop_value", 0, 0, 65535));
  m.encoder_function = f.choice("encoder_function", "holding", {"holding", "input"}) == "holding"
                           ? ModbusReadFunction::holding
                           : ModbusReadFunction::input;
  m.encoder_word_order = order(f, "encoder_word_order");
  m.counts_per_rev = f.number("counts_per_rev", m.counts_per_rev, 1, 1e9);
  m.poll_period_s = f.number("poll_period_s", m.poll_period_s, 1e-3, 10);
  m.refresh_period_s = f.number("refresh_period_s", m.refresh_period_s, 1e-3, 10);
  m.command_timeout_s = f.number("command_timeout_s", m.command_timeout_s, 1e-3, 10);
  m.response_timeout_s = f.number("response_timeout_s", m.response_timeout_s, 1e-3, 10);
  m.failures_before_fault =
      static_cast<unsigned>(f.integer("failures_before_fault", m.failures_before_fault, 1, 1000));
  f.done();
  try {
    m.validate();  // what spans fields (FC06 needs 16-bit set-points, overlapping registers)
  } catch (const std::invalid_argument& e) {
    throw RobotConfigError(file + ": " + e.what());
  }
  return m;
}

void check_robot_drivers(const RobotConfig& c) {
  if (c.motor.driver == MotorKind::modbus) (void)parse_modbus_motor_map(c.motor.map_json, c.file);
}

RuntimeHooks robot_hooks() {
  RuntimeHooks h;
  h.make_motor = [](const RobotConfig& c,
                    boost::asio::io_context& io) -> std::unique_ptr<MotorDriver> {
    if (c.motor.driver == MotorKind::sim) {
      SimMotorConfig s;
      s.limits = c.limits;
      s.watchdog_s = c.safety.command_valid_s;  // as a real drive's command watchdog
      return std::make_unique<SimMotorDriver>(s);
    }
    sensornet::ModbusConfig port;
    port.path = c.motor.port;
    port.baud = c.motor.baud;
    return std::make_unique<ModbusMotorDriver>(
        io, port, parse_modbus_motor_map(c.motor.map_json, c.file), c.limits);
  };
  h.make_live_source = [](const RobotConfig& c) -> std::unique_ptr<BlockSource> {
    LiveOptions o;
    o.live = true;
    o.device = c.audio.capture_device == "default" ? std::string() : c.audio.capture_device;
    o.rate_hz = c.audio.rate_hz;
    const std::size_t channels = c.audio.channels > 0 ? static_cast<std::size_t>(c.audio.channels)
                                                      : (c.array ? c.array->size() : 1);
    o.channels = channels;
    return std::make_unique<LiveSource>(o, channels);
  };
  return h;
}

}  // namespace argonaut::tools
