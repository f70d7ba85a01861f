#include "foxglove_channels.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <type_traits>

namespace argonaut::fleet::foxglove {
namespace {

using json = nlohmann::json;

// JSON Schema pieces for the fields we send. Foxglove's panels pick a message up by its schema
// name (foxglove.PoseInFrame...); the schema itself gives the Raw Messages and Plot panels the
// field names and types, so it lists exactly what the payload holds.
json number() {
  return {{"type", "number"}};
}
json integer() {
  return {{"type", "integer"}};
}
json string() {
  return {{"type", "string"}};
}
json boolean() {
  return {{"type", "boolean"}};
}
json object(json properties, const char* title = nullptr) {
  json o{{"type", "object"}, {"properties", std::move(properties)}};
  if (title) o["title"] = title;
  return o;
}
json array_of(json items) {
  return {{"type", "array"}, {"items", std::move(items)}};
}
json time_schema() {
  return object({{"sec", {{"type", "integer"}, {"minimum", 0}}},
                 {"nsec", {{"type", "integer"}, {"minimum", 0}, {"maximum", 999999999}}}},
                "time");
}
json vector3() {
  return object({{"x", number()}, {"y", number()}, {"z", number()}}, "foxglove.Vector3");
}
json quaternion() {
  return object({{"x", number()}, {"y", number()}, {"z", number()}, {"w", number()}},
                "foxglove.Quaternion");
}
json pose() {
  return object({{"position", vector3()}, {"orientation", quaternion()}}, "foxglove.Pose");
}
json color() {
  return object({{"r", number()}, {"g", number()}, {"b", number()}, {"a", number()}},
                "foxglove.Color");
}

std::string schema_text(json s, const char* title) {
  s["title"] = title;
  s["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  return s.dump();
}

std::vector<Channel> make_channels() {
  std::vector<Channel> c;
  auto add = [&](std::uint32_t id, const char* topic, const char* name, json schema) {
    c.push_back({id, topic, name, schema_text(std::move(schema), name)});
  };
  add(kTf, "/tf", "foxglove.FrameTransform",
      object({{"timestamp", time_schema()},
              {"parent_frame_id", string()},
              {"child_frame_id", string()},
              {"translation", vector3()},
              {"rotation", quaternion()}}));
  add(kPose, "/pose", "foxglove.PoseInFrame",
      object({{"timestamp", time_schema()}, {"frame_id", string()}, {"pose", pose()}}));
  add(kOdom, "/odom", "argonaut.Odometry",
      object({{"timestamp", time_schema()},
              {"t_s", number()},
              {"x_m", number()},
              {"y_m", number()},
              {"yaw_rad", number()},
              {"v_m_s", number()},
              {"omega_rad_s", number()}}));
  add(kPath, "/path", "foxglove.PosesInFrame",
      object({{"timestamp", time_schema()}, {"frame_id", string()}, {"poses", array_of(pose())}}));
  const json arrow = object({{"pose", pose()},
                             {"shaft_length", number()},
                             {"shaft_diameter", number()},
                             {"head_length", number()},
                             {"head_diameter", number()},
                             {"color", color()}},
                            "foxglove.ArrowPrimitive");
  const json kv = object({{"key", string()}, {"value", string()}}, "foxglove.KeyValuePair");
  const json duration = object({{"sec", integer()}, {"nsec", integer()}}, "duration");
  add(kBearings, "/bearings", "foxglove.SceneUpdate",
      object(
          {{"deletions",
            array_of(object({{"timestamp", time_schema()}, {"type", integer()}, {"id", string()}},
                            "foxglove.SceneEntityDeletion"))},
           {"entities", array_of(object({{"timestamp", time_schema()},
                                         {"frame_id", string()},
                                         {"id", string()},
                                         {"lifetime", duration},
                                         {"frame_locked", boolean()},
                                         {"metadata", array_of(kv)},
                                         {"arrows", array_of(arrow)}},
                                        "foxglove.SceneEntity"))}}));
  add(kBearing, "/bearing", "argonaut.Bearing",
      object({{"timestamp", time_schema()},
              {"t_s", number()},
              {"azimuth_deg", number()},
              {"confidence", number()},
              {"track", integer()}}));
  add(kLog, "/log", "foxglove.Log",
      object({{"timestamp", time_schema()},
              {"level", integer()},
              {"message", string()},
              {"name", string()},
              {"file", string()},
              {"line", integer()}}));
  add(kHeard, "/heard", "argonaut.HeardMessage",
      object({{"timestamp", time_schema()},
              {"t_s", number()},
              {"from", integer()},
              {"to", integer()},
              {"text", string()},
              {"ok", boolean()},
              {"for_us", boolean()},
              {"snr_db", number()},
              {"start_s", number()},
              {"end_s", number()}}));
  add(kStatus, "/status", "argonaut.Status",
      object({{"timestamp", time_schema()},
              {"t_s", number()},
              {"phase", string()},
              {"reason", string()},
              {"stopped", boolean()},
              {"estop", boolean()}}));
  add(kAudioLevel, "/audio_level", "argonaut.AudioLevel",
      object({{"timestamp", time_schema()},
              {"t_s", number()},
              {"rms_dbfs", number()},
              {"peak_dbfs", number()}}));
  return c;
}

json stamp(std::uint64_t ns) {
  return {{"sec", ns / 1000000000ULL}, {"nsec", ns % 1000000000ULL}};
}
json position(double x, double y) {
  return {{"x", x}, {"y", y}, {"z", 0.0}};
}
/// A rotation by yaw about +z (the robot drives in the plane).
json yaw_quaternion(double yaw_rad) {
  return {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(yaw_rad / 2)}, {"w", std::cos(yaw_rad / 2)}};
}
json pose_of(double x, double y, double yaw) {
  return {{"position", position(x, y)}, {"orientation", yaw_quaternion(yaw)}};
}

/// The event's own fields (events.hpp), stamped: the argonaut.* channels.
std::string plain(const Event& e, const json& ts) {
  json j = event_to_json(e);
  j.erase("event");
  j["timestamp"] = ts;
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}
std::string text(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::optional<double> finite(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) return 0.0;  // ROS messages leave zero fields out in some encoders
  if (!it->is_number()) return std::nullopt;
  const double v = it->get<double>();
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

}  // namespace

const std::vector<Channel>& channels() {
  static const std::vector<Channel> c = make_channels();
  return c;
}

void encode(const Event& e, std::uint64_t stamp_ns, const std::string& robot,
            std::vector<Message>& out) {
  const json ts = stamp(stamp_ns);
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, Odometry>) {
          out.push_back({kTf, text({{"timestamp", ts},
                                    {"parent_frame_id", "odom"},
                                    {"child_frame_id", "base_link"},
                                    {"translation", position(v.x_m, v.y_m)},
                                    {"rotation", yaw_quaternion(v.yaw_rad)}})});
          out.push_back({kPose, text({{"timestamp", ts},
                                      {"frame_id", "odom"},
                                      {"pose", pose_of(v.x_m, v.y_m, v.yaw_rad)}})});
          out.push_back({kOdom, plain(e, ts)});
        } else if constexpr (std::is_same_v<T, Path>) {
          json poses = json::array();
          for (const PathPose& p : v.poses) poses.push_back(pose_of(p.x_m, p.y_m, p.yaw_rad));
          out.push_back(
              {kPath,
               text({{"timestamp", ts}, {"frame_id", "odom"}, {"poses", std::move(poses)}})});
        } else if constexpr (std::is_same_v<T, Bearing>) {
          // An arrow from the robot towards the sound, 1 m long, more opaque when surer; it
          // fades after 1 s unless the track is heard again (same id: replaced).
          const double c = std::clamp(v.confidence, 0.0, 1.0);
          const double az_rad = v.azimuth_deg * std::numbers::pi / 180.0;
          json arrow{{"pose",
                      {{"position", {{"x", 0.0}, {"y", 0.0}, {"z", 0.1}}},
                       {"orientation", yaw_quaternion(az_rad)}}},
                     {"shaft_length", 0.8},
                     {"shaft_diameter", 0.03},
                     {"head_length", 0.2},
                     {"head_diameter", 0.08},
                     {"color", {{"r", 1.0}, {"g", 0.5}, {"b", 0.0}, {"a", 0.3 + 0.7 * c}}}};
          char conf[32];
          std::snprintf(conf, sizeof conf, "%.3f", v.confidence);
          json entity{{"timestamp", ts},
                      {"frame_id", "base_link"},
                      {"id", "track-" + std::to_string(v.track)},
                      {"lifetime", {{"sec", 1}, {"nsec", 0}}},
                      {"frame_locked", true},
                      {"metadata", json::array({{{"key", "confidence"}, {"value", conf}}})},
                      {"arrows", json::array({std::move(arrow)})}};
          out.push_back({kBearings, text({{"deletions", json::array()},
                                          {"entities", json::array({std::move(entity)})}})});
          out.push_back({kBearing, plain(e, ts)});
        } else if constexpr (std::is_same_v<T, HeardMessage>) {
          char snr[32];
          std::snprintf(snr, sizeof snr, "%.1f", v.snr_db);
          const std::string msg = "from " + std::to_string(v.from) + " to " + std::to_string(v.to) +
                                  ": \"" + v.text + "\" (SNR " + snr + " dB" +
                                  (v.ok ? "" : ", checks failed") + ")";
          out.push_back({kLog, text({{"timestamp", ts},
                                     {"level", v.ok ? 2 : 3},  // INFO, WARNING
                                     {"message", msg},
                                     {"name", "argonaut/" + robot},
                                     {"file", ""},
                                     {"line", 0}})});
          out.push_back({kHeard, plain(e, ts)});
        } else if constexpr (std::is_same_v<T, Status>) {
          out.push_back({kStatus, plain(e, ts)});
        } else if constexpr (std::is_same_v<T, AudioLevel>) {
          out.push_back({kAudioLevel, plain(e, ts)});
        }
      },
      e);
}

bool client_topic_known(const std::string& topic) {
  return topic == "/cmd_vel" || topic == "/goal" || topic == "/command";
}

std::optional<Command> command_from_client(const std::string& topic, const json& payload,
                                           std::string& why) {
  if (!payload.is_object()) {
    why = "the payload must be a JSON object";
    return std::nullopt;
  }
  if (topic == "/cmd_vel") {
    const json empty = json::object();
    const json& lin = payload.contains("linear") ? payload["linear"] : empty;
    const json& ang = payload.contains("angular") ? payload["angular"] : empty;
    if (!lin.is_object() || !ang.is_object()) {
      why = "a geometry_msgs/Twist needs objects \"linear\" and \"angular\"";
      return std::nullopt;
    }
    const auto v = finite(lin, "x"), w = finite(ang, "z");
    if (!v || !w) {
      why = "linear.x and angular.z must be finite numbers";
      return std::nullopt;
    }
    return Twist{*v, *w};
  }
  if (topic == "/goal") {
    const json& p = payload.contains("pose") ? payload["pose"] : payload;
    if (!p.is_object() || !p.contains("position") || !p["position"].is_object()) {
      why = "a goal needs {\"pose\":{\"position\":{\"x\",\"y\"},\"orientation\":{...}}}";
      return std::nullopt;
    }
    const json empty = json::object();
    const json& q =
        p.contains("orientation") && p["orientation"].is_object() ? p["orientation"] : empty;
    const auto x = finite(p["position"], "x"), y = finite(p["position"], "y");
    const auto qx = finite(q, "x"), qy = finite(q, "y"), qz = finite(q, "z");
    auto qw = q.contains("w") ? finite(q, "w") : std::optional<double>(1.0);
    if (!x || !y || !qx || !qy || !qz || !qw) {
      why = "the goal's position and orientation must be finite numbers";
      return std::nullopt;
    }
    // Yaw of the quaternion (the rotation about +z; roll and pitch are ignored).
    const double yaw = std::atan2(2 * (*qw * *qz + *qx * *qy), 1 - 2 * (*qy * *qy + *qz * *qz));
    return Goal{*x, *y, yaw};
  }
  if (topic == "/command") {
    auto c = command_from_json(payload);
    if (!c) why = "not a command (e.g. {\"command\":\"estop\",\"engage\":true})";
    return c;
  }
  why = "no such topic (a client may publish on " + std::string(kClientTopics) + ")";
  return std::nullopt;
}

}  // namespace argonaut::fleet::foxglove
