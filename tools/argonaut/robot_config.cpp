#include "robot_config.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include <argonaut/phonemes/profile.hpp>
#include <argonaut/sensornet/frame.hpp>
#include <boost/asio/ip/address.hpp>

#include "fleet_config.hpp"

namespace argonaut::tools {
namespace {

using json = nlohmann::json;
constexpr std::size_t kMaxConfigBytes = 1 << 20;  // a robot.json is a few kB

std::string fmt_num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

/// One JSON object read strictly: every key read is marked, done() refuses the rest.
class Obj {
 public:
  Obj(const json& j, std::string path, const std::string& file)
      : j_(j), path_(std::move(path)), file_(file) {
    if (!j_.is_object()) fail("must be an object");
  }
  [[noreturn]] void fail(const std::string& why) const { fail_at(path_, why); }
  [[noreturn]] void fail_at(const std::string& path, const std::string& why) const {
    throw RobotConfigError(file_ + ": " + (path.empty() ? std::string("(top level)") : path) +
                           ": " + why);
  }
  [[nodiscard]] std::string at(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  const json* get(const std::string& key) {
    used_.insert(key);
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  const json& need(const std::string& key) {
    const json* v = get(key);
    if (!v) fail_at(at(key), "is required");
    return *v;
  }
  Obj obj(const std::string& key) { return Obj(need(key), at(key), file_); }
  std::optional<Obj> opt_obj(const std::string& key) {
    const json* v = get(key);
    if (!v) return std::nullopt;
    return Obj(*v, at(key), file_);
  }
  double num(const std::string& key, double def, double lo, double hi, bool lo_open = false) {
    const json* v = get(key);
    if (!v) return def;
    return check_num(*v, at(key), lo, hi, lo_open);
  }
  double check_num(const json& v, const std::string& path, double lo, double hi,
                   bool lo_open) const {
    if (!v.is_number()) fail_at(path, "must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail_at(path, "must be finite");
    if (lo_open ? !(x > lo) : !(x >= lo))
      fail_at(path, std::string("must be ") + (lo_open ? "> " : ">= ") + fmt_num(lo));
    if (x > hi) fail_at(path, "must be <= " + fmt_num(hi));
    return x;
  }
  long long integer(const std::string& key, long long def, long long lo, long long hi) {
    const json* v = get(key);
    if (!v) return def;
    if (!v->is_number_integer()) fail_at(at(key), "must be an integer");
    const auto x = v->get<long long>();
    if (v->is_number_unsigned() &&
        v->get<unsigned long long>() > static_cast<unsigned long long>(hi))
      fail_at(at(key), "must be <= " + std::to_string(hi));
    if (x < lo) fail_at(at(key), "must be >= " + std::to_string(lo));
    if (x > hi) fail_at(at(key), "must be <= " + std::to_string(hi));
    return x;
  }
  std::string str(const std::string& key, const std::string& def, bool required = false,
                  std::size_t max_len = 4096) {
    const json* v = required ? &need(key) : get(key);
    if (!v) return def;
    if (!v->is_string()) fail_at(at(key), "must be a string");
    std::string s = v->get<std::string>();
    if (s.empty()) fail_at(at(key), "must not be empty");
    if (s.size() > max_len)
      fail_at(at(key), "is longer than " + std::to_string(max_len) + " bytes");
    if (s.find('\0') != std::string::npos) fail_at(at(key), "must not contain NUL");
    return s;
  }
  bool boolean(const std::string& key, bool def) {
    const json* v = get(key);
    if (!v) return def;
    if (!v->is_boolean()) fail_at(at(key), "must be true or false");
    return v->get<bool>();
  }
  template <class E>
  E choice(const std::string& key, E def, const std::map<std::string, E>& names,
           bool required = false) {
    const json* v = required ? &need(key) : get(key);
    if (!v) return def;
    std::string all;
    for (const auto& [n, e] : names) all += (all.empty() ? "" : ", ") + n;
    if (!v->is_string()) fail_at(at(key), "must be one of " + all);
    const auto it = names.find(v->get<std::string>());
    if (it == names.end()) fail_at(at(key), "'" + v->get<std::string>() + "' is not one of " + all);
    return it->second;
  }
  std::string address(const std::string& key, bool required) {
    const std::string s = str(key, "", required, 64);
    if (s.empty()) return s;
    const auto a = sensornet::Address::parse(s);
    if (!a || a->is_broadcast() || a->value == 0)
      fail_at(
          at(key),
          "'" + s +
              "' is not a node address (1..254 per level, dot-separated, e.g. \"2\" or \"2.1\")");
    return s;
  }
  std::vector<std::string> names(const std::string& key) {
    std::vector<std::string> out;
    const json* v = get(key);
    if (!v) return out;
    if (!v->is_array()) fail_at(at(key), "must be a list of bus names");
    for (std::size_t i = 0; i < v->size(); ++i) {
      const std::string p = at(key) + "[" + std::to_string(i) + "]";
      if (!(*v)[i].is_string() || (*v)[i].get<std::string>().empty())
        fail_at(p, "must be a bus name");
      out.push_back((*v)[i].get<std::string>());
    }
    return out;
  }
  /// Refuses every key not read.
  void done() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!used_.count(it.key())) fail_at(at(it.key()), "unknown key");
  }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const json& raw() const { return j_; }

 private:
  const json& j_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> used_;
};

void parse_array(Obj o, RobotConfig& c) {
  const json& mics = o.need("mics");
  const std::string mp = o.at("mics");
  if (!mics.is_array()) o.fail_at(mp, "must be a list of [x, y, z] in metres");
  std::vector<direction::Vec3> pos;
  for (std::size_t i = 0; i < mics.size(); ++i) {
    const std::string p = mp + "[" + std::to_string(i) + "]";
    const json& m = mics[i];
    if (!m.is_array() || m.size() < 2 || m.size() > 3) o.fail_at(p, "must be [x, y] or [x, y, z]");
    double v[3] = {0, 0, 0};
    for (std::size_t k = 0; k < m.size(); ++k)
      v[k] = o.check_num(m[k], p + "[" + std::to_string(k) + "]", -10, 10, false);
    pos.push_back({v[0], v[1], v[2]});
  }
  direction::MountPose mount;
  if (auto mo = o.opt_obj("mount")) {
    mount.x_m = mo->num("x_m", 0, -10, 10);
    mount.y_m = mo->num("y_m", 0, -10, 10);
    mount.yaw_rad = direction::deg_to_rad(mo->num("yaw_deg", 0, -360, 360));
    mo->done();
  }
  o.done();
  try {
    c.array.emplace(std::move(pos), mount);
  } catch (const std::invalid_argument& e) {
    o.fail(e.what());
  }
  c.array_json = c.array->to_json();
}

void parse_audio(Obj o, RobotConfig& c) {
  AudioConfig& a = c.audio;
  a.source = o.choice<AudioSource>("source", AudioSource::simulated,
                                   {{"live", AudioSource::live},
                                    {"file", AudioSource::file},
                                    {"simulated", AudioSource::simulated}});
  if (auto cap = o.opt_obj("capture")) {
    a.capture_device = cap->str("device", a.capture_device, false, 256);
    a.rate_hz = cap->num("rate_hz", a.rate_hz, 8000, 192000);
    a.channels = static_cast<int>(cap->integer("channels", 0, 1, 16));
    cap->done();
  }
  if (auto sp = o.opt_obj("speaker")) {
    a.speaker_device = sp->str("device", a.speaker_device, false, 256);
    sp->done();
  }
  a.file = o.str("file", "");
  if (a.source == AudioSource::file && a.file.empty())
    o.fail_at(o.at("file"), "is required when \"source\" is \"file\" (a WAV/FLAC path, or \"-\")");
  a.realtime = o.boolean("realtime", a.realtime);
  if (auto s = o.opt_obj("simulated")) {
    SimulatedAudio& m = a.simulated;
    m.text = s->str("text", m.text, false, 200);
    m.from = static_cast<int>(s->integer("from", m.from, 0, 254));
    m.room_x_m = s->num("room_x_m", m.room_x_m, 1, 50);
    m.room_y_m = s->num("room_y_m", m.room_y_m, 1, 50);
    m.room_z_m = s->num("room_z_m", m.room_z_m, 1, 20);
    m.caller_x_m = s->num("caller_x_m", m.caller_x_m, 0.2, m.room_x_m - 0.2);
    m.caller_y_m = s->num("caller_y_m", m.caller_y_m, 0.2, m.room_y_m - 0.2);
    m.robot_x_m = s->num("robot_x_m", m.robot_x_m, 0.2, m.room_x_m - 0.2);
    m.robot_y_m = s->num("robot_y_m", m.robot_y_m, 0.2, m.room_y_m - 0.2);
    m.robot_yaw_deg = s->num("robot_yaw_deg", m.robot_yaw_deg, -360, 360);
    m.rt60_s = s->num("rt60_s", m.rt60_s, 0, 2);
    m.snr_db = s->num("snr_db", m.snr_db, -30, 120);
    m.calls = static_cast<int>(s->integer("calls", m.calls, 1, 20));
    m.first_call_s = s->num("first_call_s", m.first_call_s, 0, 60);
    m.period_s = s->num("period_s", m.period_s, 0.5, 60);
    m.tail_s = s->num("tail_s", m.tail_s, 0, 60);
    m.seed = static_cast<std::uint64_t>(
        s->integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
    if (std::hypot(m.caller_x_m - m.robot_x_m, m.caller_y_m - m.robot_y_m) < 0.5)
      s->fail("the caller and the robot must be at least 0.5 m apart");
    if (m.first_call_s + m.calls * m.period_s + m.tail_s > 120)
      s->fail(
          "the simulated audio must be at most 120 s long (first_call_s + calls x period_s + "
          "tail_s)");
    s->done();
  }
  o.done();
}

void parse_bus(Obj o, BusConfig& b) {
  b.name = o.str("name", "", true, 64);
  b.kind = o.choice<BusKind>("kind", BusKind::loopback,
                             {{"serial", BusKind::serial},
                              {"can", BusKind::can},
                              {"tcp", BusKind::tcp},
                              {"loopback", BusKind::loopback}},
                             true);
  switch (b.kind) {
    case BusKind::serial:
      b.path = o.str("path", "", true);
      b.baud = static_cast<std::uint32_t>(o.integer("baud", b.baud, 1, 4'000'000));
      b.pace_baud = static_cast<std::uint32_t>(o.integer("pace_baud", 0, 0, 4'000'000));
      b.rs485 = o.boolean("rs485", false);
      break;
    case BusKind::can:
      b.interface = o.str("interface", "", true, 15);  // IFNAMSIZ - 1
      break;
    case BusKind::tcp:
      b.host = o.str("host", "", true, 255);
      b.port = static_cast<std::uint16_t>(o.integer("port", 0, 1, 65535));
      if (!o.raw().contains("port")) o.fail_at(o.at("port"), "is required");
      b.listen = o.boolean("listen", false);
      break;
    case BusKind::loopback:
      break;
  }
  o.done();
}

void parse_motor(Obj o, MotorConfig& m) {
  m.driver = o.choice<MotorKind>("driver", MotorKind::sim,
                                 {{"sim", MotorKind::sim}, {"modbus", MotorKind::modbus}}, true);
  if (m.driver == MotorKind::modbus) {
    m.port = o.str("port", "", true);
    m.baud = static_cast<std::uint32_t>(o.integer("baud", m.baud, 1, 4'000'000));
    const json& map = o.need("map");
    if (!map.is_object()) o.fail_at(o.at("map"), "must be an object (the Modbus register map)");
    m.map_json = map.dump();
  }
  o.done();
}

void parse_seek(Obj o, motion::SeekingConfig& s) {
  s.cruise_m_s = o.num("cruise_m_s", s.cruise_m_s, 0, 5, true);
  s.stop_distance_m = o.num("stop_distance_m", s.stop_distance_m, 0, 10, true);
  s.min_confidence = o.num("min_confidence", s.min_confidence, 0, 1);
  s.max_age_s = o.num("max_age_s", s.max_age_s, 0, 600, true);
  s.gate_rad =
      direction::deg_to_rad(o.num("gate_deg", direction::rad_to_deg(s.gate_rad), 0, 180, true));
  s.contradictions_to_reset =
      static_cast<int>(o.integer("contradictions_to_reset", s.contradictions_to_reset, 1, 100));
  s.min_spread_rad = direction::deg_to_rad(
      o.num("min_spread_deg", direction::rad_to_deg(s.min_spread_rad), 0, 180));
  s.min_baseline_m = o.num("min_baseline_m", s.min_baseline_m, 0, 100);
  s.replan_shift_m = o.num("replan_shift_m", s.replan_shift_m, 0, 100);
  if (const json* v = o.get("source_level_db"))
    s.source_level_db = o.check_num(*v, o.at("source_level_db"), -200, 200, false);
  o.done();
}

std::uint32_t address_value(const std::string& s) {
  const auto a = sensornet::Address::parse(s);
  return a ? a->value : 0;
}

}  // namespace

const BusConfig* RobotConfig::bus(std::string_view n) const noexcept {
  for (const BusConfig& b : buses)
    if (b.name == n) return &b;
  return nullptr;
}

RobotConfig parse_robot_config(std::string_view text, const std::string& file) {
  if (text.size() > kMaxConfigBytes)
    throw RobotConfigError(file + ": larger than " + std::to_string(kMaxConfigBytes) + " bytes");
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    throw RobotConfigError(file + ": not JSON: " + e.what());
  }
  RobotConfig c;
  c.file = file;
  Obj top(j, "", c.file);
  {
    Obj r = top.obj("robot");
    c.name = r.str("name", "", true, 64);
    c.address = r.address("address", true);
    r.done();
  }
  if (auto a = top.opt_obj("array")) parse_array(*a, c);
  if (auto a = top.opt_obj("audio")) parse_audio(*a, c);
  if (auto p = top.opt_obj("phonemes")) {
    c.profile = p->str("profile", c.profile, false, 256);
    try {
      (void)phonemes::profile_by_name(c.profile);
    } catch (const std::exception& e) {
      p->fail_at(p->at("profile"), e.what());
    }
    c.phoneme_address = static_cast<int>(p->integer("address", c.phoneme_address, 0, 254));
    if (auto l = p->opt_obj("link")) {
      LinkSettings ls;
      ls.max_attempts = static_cast<int>(l->integer("max_attempts", ls.max_attempts, 1, 16));
      ls.ack_timeout_s = l->num("ack_timeout_s", ls.ack_timeout_s, 0.1, 60);
      ls.backoff_min_s = l->num("backoff_min_s", ls.backoff_min_s, 0.01, 60);
      ls.backoff_max_s = l->num("backoff_max_s", ls.backoff_max_s, 0.01, 60);
      if (ls.backoff_max_s < ls.backoff_min_s)
        l->fail_at(l->at("backoff_max_s"), "must be >= backoff_min_s");
      l->done();
      c.link = ls;
    }
    p->done();
  }
  if (auto w = top.opt_obj("wheels")) {
    c.wheels.wheel_radius_m = w->num("radius_m", c.wheels.wheel_radius_m, 0, 1, true);
    c.wheels.half_track_m = w->num("half_track_m", c.wheels.half_track_m, 0, 2, true);
    c.limits.max_rad_s = w->num("max_rad_s", c.limits.max_rad_s, 0, 1000, true);
    c.max_wheel_accel_rad_s2 = w->num("max_accel_rad_s2", c.max_wheel_accel_rad_s2, 0, 1e4, true);
    w->done();
  }
  if (const json* f = top.get("fleet")) {
    try {
      c.fleet = fleet::parse_fleet_config(*f, c.name, c.file);
    } catch (const ConfigError& e) {  // json_strict.hpp's: the same "<file>: <key>: why" text
      throw RobotConfigError(e.what());
    }
    c.fleet_json = f->dump();
  }
  if (const json* b = top.get("buses")) {
    if (!b->is_array()) top.fail_at("buses", "must be a list of buses");
    for (std::size_t i = 0; i < b->size(); ++i) {
      BusConfig bc;
      parse_bus(Obj((*b)[i], "buses[" + std::to_string(i) + "]", c.file), bc);
      if (c.bus(bc.name))
        top.fail_at("buses[" + std::to_string(i) + "].name", "'" + bc.name + "' is used twice");
      c.buses.push_back(bc);
    }
  }
  if (auto m = top.opt_obj("motor")) parse_motor(*m, c.motor);
  {
    Obj n = top.obj("nodes");
    if (auto h = n.opt_obj("hearing")) {
      HearingNodeConfig hc;
      hc.address = h->address("address", true);
      hc.buses = h->names("buses");
      hc.publish_to = h->address("publish_to", true);
      hc.heartbeat_period_s = h->num("heartbeat_period_s", hc.heartbeat_period_s, 0.01, 10);
      h->done();
      c.hearing = hc;
    }
    if (auto m = n.opt_obj("motion")) {
      MotionNodeConfig mc;
      mc.address = m->address("address", true);
      mc.buses = m->names("buses");
      mc.hearing = m->address("hearing", true);
      m->done();
      c.motion = mc;
    }
    if (auto ce = n.opt_obj("central")) {
      CentralNodeConfig cc;
      cc.telemetry_port = static_cast<int>(ce->integer("telemetry_port", -1, -1, 65535));
      // As `argonaut bus` reads them (cmd_bus.cpp): loopback unless told, a token elsewhere.
      const std::string bind = ce->str("telemetry_bind", "", false, 64);
      bool loopback = true;
      if (!bind.empty()) {
        boost::system::error_code ec;
        const auto a = boost::asio::ip::make_address(bind, ec);
        if (ec)
          ce->fail_at(ce->at("telemetry_bind"),
                      "'" + bind + "' is not a numeric IPv4 or IPv6 address");
        cc.telemetry_bind = bind;
        loopback = a.is_loopback();
      }
      cc.telemetry_token = ce->str("telemetry_token", "", false, 256);
      if (!cc.telemetry_token.empty() && cc.telemetry_token.size() < 16)
        ce->fail_at(ce->at("telemetry_token"),
                    "must be at least 16 characters (a guessable token is no protection)");
      if (!loopback && cc.telemetry_token.empty())
        ce->fail_at(ce->at("telemetry_token"),
                    "is required when telemetry_bind is not a loopback address (" + bind + ")");
      if ((!bind.empty() || !cc.telemetry_token.empty()) && cc.telemetry_port < 0)
        ce->fail_at(ce->at("telemetry_port"), "is required with telemetry_bind or telemetry_token");
      cc.buses = ce->names("buses");
      cc.address = ce->address("address", !cc.buses.empty());
      ce->done();
      c.central = cc;
    }
    if (!c.hearing && !c.motion && !c.central)
      n.fail("must run at least one node (hearing, motion, central)");
    n.done();
  }
  if (auto b = top.opt_obj("behaviour")) {
    c.behaviour = b->choice<BehaviourKind>("kind", BehaviourKind::idle,
                                           {{"seek", BehaviourKind::seek},
                                            {"idle", BehaviourKind::idle},
                                            {"teleop", BehaviourKind::teleop}},
                                           true);
    if (auto s = b->opt_obj("seek")) {
      if (c.behaviour != BehaviourKind::seek) s->fail("is only for \"kind\": \"seek\"");
      parse_seek(*s, c.seek);
    }
    if (auto t = b->opt_obj("teleop")) {
      if (c.behaviour != BehaviourKind::teleop) t->fail("is only for \"kind\": \"teleop\"");
      c.teleop.twist_valid_s = t->num("twist_valid_s", c.teleop.twist_valid_s, 0.02, 10);
      t->done();
    }
    b->done();
  }
  if (auto s = top.opt_obj("safety")) {
    c.safety.bearing_stale_s = s->num("bearing_stale_s", c.safety.bearing_stale_s, 0.05, 3600);
    c.safety.heartbeat_stale_s =
        s->num("heartbeat_stale_s", c.safety.heartbeat_stale_s, 0.01, 3600);
    c.safety.control_period_s = s->num("control_period_s", c.safety.control_period_s, 0.001, 1);
    c.safety.command_valid_s = s->num("command_valid_s", c.safety.command_valid_s, 0.001, 10);
    if (c.safety.command_valid_s < c.safety.control_period_s)
      s->fail_at(s->at("command_valid_s"),
                 "must be >= control_period_s (" + fmt_num(c.safety.control_period_s) + " s)");
    s->done();
  }
  top.done();

  // Cross-checks: every name resolves, every bus is used as its medium allows.
  auto check_node_buses = [&](const std::vector<std::string>& names, const std::string& node,
                              std::map<std::string, int>& uses) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (!c.bus(names[i]))
        top.fail_at("nodes." + node + ".buses[" + std::to_string(i) + "]",
                    "no bus named '" + names[i] + "' in \"buses\"");
      ++uses[names[i]];
    }
  };
  std::map<std::string, int> uses;
  if (c.hearing) check_node_buses(c.hearing->buses, "hearing", uses);
  if (c.motion) check_node_buses(c.motion->buses, "motion", uses);
  if (c.central) check_node_buses(c.central->buses, "central", uses);
  for (std::size_t i = 0; i < c.buses.size(); ++i) {
    const BusConfig& b = c.buses[i];
    const int u = uses[b.name];
    const std::string p = "buses[" + std::to_string(i) + "]";
    if (b.kind == BusKind::loopback && u != 2)
      top.fail_at(p, "a loopback bus joins two nodes of this process; " + std::to_string(u) +
                         " attach '" + b.name + "'");
    if (b.kind != BusKind::loopback && u != 1)
      top.fail_at(p, "bus '" + b.name + "' must be attached by exactly one node of this process (" +
                         std::to_string(u) + " do)");
  }
  auto distinct = [&](const std::string& a, const std::string& b, const std::string& key,
                      const std::string& other) {
    if (!a.empty() && !b.empty() && address_value(a) == address_value(b))
      top.fail_at(key, "must differ from " + other);
  };
  if (c.central && c.hearing)
    distinct(c.central->address, c.hearing->address, "nodes.central.address",
             "nodes.hearing.address");
  if (c.central && c.motion)
    distinct(c.central->address, c.motion->address, "nodes.central.address",
             "nodes.motion.address");
  if (c.hearing && c.motion) {
    if (c.hearing->address == c.motion->address)
      top.fail_at("nodes.motion.address", "must differ from nodes.hearing.address");
    if (address_value(c.hearing->publish_to) != address_value(c.motion->address))
      top.fail_at("nodes.hearing.publish_to", "is '" + c.hearing->publish_to +
                                                  "' but the motion node here is '" +
                                                  c.motion->address + "'");
    if (address_value(c.motion->hearing) != address_value(c.hearing->address))
      top.fail_at("nodes.motion.hearing", "is '" + c.motion->hearing +
                                              "' but the hearing node here is '" +
                                              c.hearing->address + "'");
  }
  if (c.hearing) {
    if (!c.array) top.fail_at("array", "is required when the hearing node runs here");
    if (c.audio.channels != 0 && static_cast<std::size_t>(c.audio.channels) != c.array->size())
      top.fail_at("audio.capture.channels", "is " + std::to_string(c.audio.channels) +
                                                " but the array has " +
                                                std::to_string(c.array->size()) + " microphones");
    if (c.hearing->heartbeat_period_s * 2 > c.safety.heartbeat_stale_s && c.motion)
      top.fail_at("safety.heartbeat_stale_s",
                  "must be at least twice nodes.hearing.heartbeat_period_s");
  }
  if (c.link && !c.hearing)
    top.fail_at("phonemes.link", "needs a hearing node here (nodes.hearing): it hears the acks");
  if (c.link && c.audio.source != AudioSource::live)
    top.fail_at("phonemes.link",
                "needs \"audio\": {\"source\": \"live\"}: it speaks on audio.speaker.device");
  c.seek.geometry = c.wheels;
  c.seek.limits = c.limits;
  c.seek.max_wheel_accel_rad_s2 = c.max_wheel_accel_rad_s2;
  c.seek.control_period_s = c.safety.control_period_s;
  try {
    c.seek.validate();
  } catch (const std::invalid_argument& e) {
    top.fail_at(c.behaviour == BehaviourKind::seek ? "behaviour.seek" : "wheels", e.what());
  }
  return c;
}

RobotConfig load_robot_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw RobotConfigReadError(path + ": cannot open the config");
  std::string text;
  char buf[4096];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxConfigBytes)
      throw RobotConfigReadError(path + ": larger than " + std::to_string(kMaxConfigBytes) +
                                 " bytes");
  }
  if (in.bad()) throw RobotConfigReadError(path + ": read error");
  return parse_robot_config(text, path);
}

}  // namespace argonaut::tools
