// The Foxglove bridge's channels: what each robot event becomes on the Foxglove WebSocket
// protocol (JSON encoding, JSON schemas), and what a client may publish back. No networking
// here (foxglove_backend.cpp serves these), so the encoding is tested without a socket.
// docs/FLEET.md "## Foxglove" has the table.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "events.hpp"

namespace argonaut::fleet::foxglove {

/// Channel ids as advertised (stable across runs, so a Foxglove layout keeps working).
enum ChannelId : std::uint32_t {
  kTf = 1,          ///< foxglove.FrameTransform odom -> base_link (from odom)
  kPose = 2,        ///< foxglove.PoseInFrame in "odom" (from odom)
  kOdom = 3,        ///< argonaut.Odometry: the odom event's fields (plots)
  kPath = 4,        ///< foxglove.PosesInFrame in "odom" (from path)
  kBearings = 5,    ///< foxglove.SceneUpdate: one arrow per track in "base_link" (from bearing)
  kBearing = 6,     ///< argonaut.Bearing: the bearing event's fields
  kLog = 7,         ///< foxglove.Log: one line per heard message
  kHeard = 8,       ///< argonaut.HeardMessage: the heard event's fields
  kStatus = 9,      ///< argonaut.Status
  kAudioLevel = 10  ///< argonaut.AudioLevel
};

struct Channel {
  std::uint32_t id;
  std::string topic;
  std::string schema_name;
  std::string schema;  ///< a JSON Schema, as text
};

/// Every channel, in id order ("encoding" is "json" for all).
[[nodiscard]] const std::vector<Channel>& channels();

struct Message {
  std::uint32_t channel;
  std::string payload;  ///< JSON text
};

/// The messages one event becomes, stamped `stamp_ns` (nanoseconds since the Unix epoch: the
/// robot's t_s mapped onto the wall clock, foxglove_backend.cpp). Appends to `out`.
void encode(const Event& e, std::uint64_t stamp_ns, const std::string& robot,
            std::vector<Message>& out);

/// Topics a client may publish on (clientPublish), with the schema each expects.
inline constexpr const char* kClientTopics = "/cmd_vel, /goal, /command";

/// The command a client's message on `topic` asks for, or nullopt with the reason in `why`:
/// /cmd_vel takes geometry_msgs/Twist ({"linear":{"x"},"angular":{"z"}}, as Foxglove's Teleop
/// panel sends it); /goal takes a geometry_msgs/PoseStamped or Pose ({"pose":{"position",
/// "orientation"}}) in the odometry frame; /command takes a command as argonaut prints it
/// ({"command":"estop","engage":true}, {"command":"say","to":0,"text":"hi"}, ...).
[[nodiscard]] std::optional<Command> command_from_client(const std::string& topic,
                                                         const nlohmann::json& payload,
                                                         std::string& why);

/// Whether `topic` is one of kClientTopics.
[[nodiscard]] bool client_topic_known(const std::string& topic);

}  // namespace argonaut::fleet::foxglove
