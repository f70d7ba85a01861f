#include "events.hpp"

#include <cmath>

namespace argonaut::fleet {
namespace {

using json = nlohmann::json;

std::optional<double> number(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  const double x = it->get<double>();
  if (!std::isfinite(x)) return std::nullopt;
  return x;
}
double number_or(const json& j, const char* key, double def) {
  return number(j, key).value_or(def);
}
std::optional<int> integer(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_integer()) return std::nullopt;
  const auto x = it->get<long long>();
  if (x < -2147483647LL || x > 2147483647LL) return std::nullopt;
  return static_cast<int>(x);
}
bool boolean_or(const json& j, const char* key, bool def) {
  const auto it = j.find(key);
  return it != j.end() && it->is_boolean() ? it->get<bool>() : def;
}
std::string string_or(const json& j, const char* key, const std::string& def = {}) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : def;
}

}  // namespace

std::optional<Event> event_from_json(const json& line) {
  if (!line.is_object()) return std::nullopt;
  const std::string kind = string_or(line, "event");
  const double t = number_or(line, "t_s", 0);
  if (kind == "heard") {
    HeardMessage m;
    m.t_s = t;
    const auto from = integer(line, "from"), to = integer(line, "to");
    if (!from || !to) return std::nullopt;
    m.from = *from;
    m.to = *to;
    m.text = string_or(line, "text");
    m.ok = boolean_or(line, "ok", true);  // the motion node's "heard" lines carry good frames only
    m.for_us = boolean_or(line, "for_us", false);
    m.snr_db = number_or(line, "snr_db", 0);
    m.start_s = number_or(line, "start_s", 0);
    m.end_s = number_or(line, "end_s", 0);
    return m;
  }
  if (kind == "bearing") {
    const auto az = number(line, "azimuth_deg");
    if (!az) return std::nullopt;
    Bearing b;
    b.t_s = t;
    b.azimuth_deg = *az;
    b.confidence = number_or(line, "confidence", 0);
    b.track = integer(line, "track").value_or(0);
    return b;
  }
  if (kind == "odom") {
    const auto x = number(line, "x_m"), y = number(line, "y_m"), yaw = number(line, "yaw_rad");
    if (!x || !y || !yaw) return std::nullopt;
    Odometry o;
    o.t_s = t;
    o.x_m = *x;
    o.y_m = *y;
    o.yaw_rad = *yaw;
    o.v_m_s = number_or(line, "v_m_s", 0);
    o.omega_rad_s = number_or(line, "omega_rad_s", 0);
    return o;
  }
  if (kind == "path") {
    const auto it = line.find("poses");
    if (it == line.end() || !it->is_array()) return std::nullopt;
    Path p;
    p.t_s = t;
    for (const json& q : *it) {
      if (!q.is_array() || q.size() < 2 || q.size() > 3) return std::nullopt;
      for (const json& v : q)
        if (!v.is_number() || !std::isfinite(v.get<double>())) return std::nullopt;
      p.poses.push_back(
          {q[0].get<double>(), q[1].get<double>(), q.size() == 3 ? q[2].get<double>() : 0.0});
    }
    return p;
  }
  if (kind == "status") {
    Status s;
    s.t_s = t;
    s.phase = string_or(line, "phase");
    s.reason = string_or(line, "reason");
    s.stopped = boolean_or(line, "stopped", true);
    s.estop = boolean_or(line, "estop", s.reason == "estop");
    return s;
  }
  if (kind == "level") {
    const auto rms = number(line, "rms_dbfs");
    if (!rms) return std::nullopt;
    AudioLevel a;
    a.t_s = t;
    a.rms_dbfs = *rms;
    a.peak_dbfs = number_or(line, "peak_dbfs", *rms);
    return a;
  }
  if (kind == "twist") {
    const auto v = number(line, "v_m_s"), w = number(line, "omega_rad_s");
    if (!v || !w) return std::nullopt;
    return WheelTwist{t, *v, *w};
  }
  return std::nullopt;
}

const char* event_kind(const Event& e) noexcept {
  static constexpr const char* kNames[] = {"heard",  "bearing", "odom", "path",
                                           "status", "level",   "twist"};
  return kNames[e.index()];
}

json event_to_json(const Event& e) {
  json j{{"event", event_kind(e)}};
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        j["t_s"] = v.t_s;
        if constexpr (std::is_same_v<T, HeardMessage>) {
          j["from"] = v.from;
          j["to"] = v.to;
          j["text"] = v.text;
          j["ok"] = v.ok;
          j["for_us"] = v.for_us;
          j["snr_db"] = v.snr_db;
          j["start_s"] = v.start_s;
          j["end_s"] = v.end_s;
        } else if constexpr (std::is_same_v<T, Bearing>) {
          j["azimuth_deg"] = v.azimuth_deg;
          j["confidence"] = v.confidence;
          j["track"] = v.track;
        } else if constexpr (std::is_same_v<T, Odometry>) {
          j["x_m"] = v.x_m;
          j["y_m"] = v.y_m;
          j["yaw_rad"] = v.yaw_rad;
          j["v_m_s"] = v.v_m_s;
          j["omega_rad_s"] = v.omega_rad_s;
        } else if constexpr (std::is_same_v<T, Path>) {
          json poses = json::array();
          for (const PathPose& p : v.poses) poses.push_back({p.x_m, p.y_m, p.yaw_rad});
          j["poses"] = std::move(poses);
        } else if constexpr (std::is_same_v<T, Status>) {
          j["phase"] = v.phase;
          j["reason"] = v.reason;
          j["stopped"] = v.stopped;
          j["estop"] = v.estop;
        } else if constexpr (std::is_same_v<T, AudioLevel>) {
          j["rms_dbfs"] = v.rms_dbfs;
          j["peak_dbfs"] = v.peak_dbfs;
        } else {
          j["v_m_s"] = v.v_m_s;
          j["omega_rad_s"] = v.omega_rad_s;
        }
      },
      e);
  return j;
}

json command_to_json(const Command& c, const std::string& via) {
  json j;
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Twist>) {
          j = {{"command", "twist"}, {"v_m_s", v.v_m_s}, {"omega_rad_s", v.omega_rad_s}};
        } else if constexpr (std::is_same_v<T, Goal>) {
          j = {{"command", "goal"}, {"x_m", v.x_m}, {"y_m", v.y_m}, {"yaw_rad", v.yaw_rad}};
        } else if constexpr (std::is_same_v<T, EStop>) {
          j = {{"command", "estop"}, {"engage", v.engage}};
        } else {
          j = {{"command", "say"}, {"to", v.to}, {"text", v.text}};
        }
      },
      c);
  if (!via.empty()) j["via"] = via;
  return j;
}

std::optional<Command> command_from_json(const json& j) {
  if (!j.is_object()) return std::nullopt;
  const std::string kind = string_or(j, "command");
  if (kind == "twist") {
    const auto v = number(j, "v_m_s"), w = number(j, "omega_rad_s");
    if (!v || !w) return std::nullopt;
    return Twist{*v, *w};
  }
  if (kind == "goal") {
    const auto x = number(j, "x_m"), y = number(j, "y_m");
    if (!x || !y) return std::nullopt;
    return Goal{*x, *y, number_or(j, "yaw_rad", 0)};
  }
  if (kind == "estop") {
    const auto it = j.find("engage");
    if (it == j.end() || !it->is_boolean()) return std::nullopt;
    return EStop{it->get<bool>()};
  }
  if (kind == "say") {
    const auto to = integer(j, "to");
    const auto it = j.find("text");
    if (!to || it == j.end() || !it->is_string()) return std::nullopt;
    return Say{*to, it->get<std::string>()};
  }
  return std::nullopt;
}

}  // namespace argonaut::fleet
