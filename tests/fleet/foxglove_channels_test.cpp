// The Foxglove bridge without a socket: what each event becomes on its channels, what a client
// may publish back, and the "foxglove" config keys. The protocol itself is tested against the
// real client (foxglove/run_client_test.sh).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "fleet_config.hpp"
#include "foxglove_channels.hpp"

namespace argonaut::fleet::foxglove {
namespace {

using json = nlohmann::json;

TEST(FoxgloveChannels, EachHasATopicAndAJsonSchemaTitledByItsName) {
  const auto& c = channels();
  ASSERT_EQ(c.size(), 10u);
  std::set<std::string> topics;
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(c[i].id, i + 1) << "ids are 1..n in order";
    EXPECT_TRUE(topics.insert(c[i].topic).second) << c[i].topic;
    const json s = json::parse(c[i].schema);
    EXPECT_EQ(s["title"], c[i].schema_name);
    EXPECT_EQ(s["type"], "object");
  }
  EXPECT_EQ(c[kPose - 1].schema_name, "foxglove.PoseInFrame");
  EXPECT_EQ(c[kTf - 1].schema_name, "foxglove.FrameTransform");
  EXPECT_EQ(c[kPath - 1].schema_name, "foxglove.PosesInFrame");
  EXPECT_EQ(c[kBearings - 1].schema_name, "foxglove.SceneUpdate");
  EXPECT_EQ(c[kLog - 1].schema_name, "foxglove.Log");
}

TEST(FoxgloveChannels, OdometryBecomesTransformPoseAndFields) {
  std::vector<Message> out;
  const std::uint64_t stamp = 1'700'000'000'123'456'789ULL;
  encode(Odometry{2.5, 1.0, -2.0, 3.0, 0.4, -0.1}, stamp, "r1", out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].channel, kTf);
  EXPECT_EQ(out[1].channel, kPose);
  EXPECT_EQ(out[2].channel, kOdom);
  const json tf = json::parse(out[0].payload), pose = json::parse(out[1].payload);
  EXPECT_EQ(tf["timestamp"]["sec"], 1'700'000'000u);
  EXPECT_EQ(tf["timestamp"]["nsec"], 123'456'789u);
  EXPECT_EQ(tf["parent_frame_id"], "odom");
  EXPECT_EQ(tf["child_frame_id"], "base_link");
  EXPECT_DOUBLE_EQ(tf["translation"]["x"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(tf["translation"]["y"].get<double>(), -2.0);
  // yaw 3 rad about +z: (0, 0, sin 1.5, cos 1.5)
  EXPECT_NEAR(pose["pose"]["orientation"]["z"].get<double>(), std::sin(1.5), 1e-15);
  EXPECT_NEAR(pose["pose"]["orientation"]["w"].get<double>(), std::cos(1.5), 1e-15);
  EXPECT_EQ(pose["frame_id"], "odom");
  const json o = json::parse(out[2].payload);
  EXPECT_DOUBLE_EQ(o["t_s"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(o["v_m_s"].get<double>(), 0.4);
  EXPECT_FALSE(o.contains("event"));
}

TEST(FoxgloveChannels, BearingIsAnArrowInTheRobotFrameAndHeardIsALogLine) {
  std::vector<Message> out;
  encode(Bearing{1.0, 90.0, 0.5, 7}, 5, "r1", out);
  ASSERT_EQ(out.size(), 2u);
  const json scene = json::parse(out[0].payload);
  const json& e = scene["entities"][0];
  EXPECT_EQ(e["frame_id"], "base_link");
  EXPECT_EQ(e["id"], "track-7");
  const json& q = e["arrows"][0]["pose"]["orientation"];
  EXPECT_NEAR(2 * std::atan2(q["z"].get<double>(), q["w"].get<double>()), M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(e["arrows"][0]["color"]["a"].get<double>(), 0.65);
  EXPECT_EQ(out[1].channel, kBearing);

  out.clear();
  HeardMessage h;
  h.from = 3;
  h.text = "come \"here\"";
  h.ok = false;
  h.snr_db = 4.25;
  encode(h, 5, "r1", out);
  ASSERT_EQ(out.size(), 2u);
  const json l = json::parse(out[0].payload);
  EXPECT_EQ(l["level"], 3) << "a frame whose checks failed is a warning";
  EXPECT_EQ(l["message"], "from 3 to 0: \"come \"here\"\" (SNR 4.2 dB, checks failed)");
  EXPECT_EQ(l["name"], "argonaut/r1");
  EXPECT_EQ(json::parse(out[1].payload)["text"], "come \"here\"");
}

TEST(FoxgloveChannels, ClientMessagesBecomeCommandsOrAReason) {
  std::string why;
  const auto t = command_from_client(
      "/cmd_vel", json::parse(R"({"linear":{"x":0.3,"y":0,"z":0},"angular":{"x":0,"y":0,"z":-1}})"),
      why);
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(std::get<Twist>(*t).v_m_s, 0.3);
  EXPECT_DOUBLE_EQ(std::get<Twist>(*t).omega_rad_s, -1);

  const double yaw = 2.0;
  const json goal{{"header", {{"frame_id", "odom"}}},
                  {"pose",
                   {{"position", {{"x", 1.5}, {"y", -2}, {"z", 0}}},
                    {"orientation",
                     {{"x", 0}, {"y", 0}, {"z", std::sin(yaw / 2)}, {"w", std::cos(yaw / 2)}}}}}};
  const auto g = command_from_client("/goal", goal, why);
  ASSERT_TRUE(g);
  EXPECT_DOUBLE_EQ(std::get<Goal>(*g).x_m, 1.5);
  EXPECT_NEAR(std::get<Goal>(*g).yaw_rad, yaw, 1e-12);

  const auto s =
      command_from_client("/command", json::parse(R"({"command":"estop","engage":false})"), why);
  ASSERT_TRUE(s);
  EXPECT_FALSE(std::get<EStop>(*s).engage);

  EXPECT_FALSE(command_from_client("/cmd_vel", json::parse(R"({"linear":{"x":"fast"}})"), why));
  EXPECT_EQ(why, "linear.x and angular.z must be finite numbers");
  EXPECT_FALSE(command_from_client("/cmd_vel", json::parse(R"({"linear":[1]})"), why));
  EXPECT_FALSE(command_from_client("/cmd_vel", json::parse("[]"), why));
  EXPECT_EQ(why, "the payload must be a JSON object");
  EXPECT_FALSE(command_from_client(
      "/goal", json::parse(R"({"pose":{"position":{"x":1e999}}})", nullptr, false), why));
  EXPECT_FALSE(command_from_client("/command", json::parse(R"({"command":"fly"})"), why));
  EXPECT_FALSE(command_from_client("/launch", json::object(), why));
  EXPECT_NE(why.find("/cmd_vel, /goal, /command"), std::string::npos) << why;
  EXPECT_TRUE(client_topic_known("/goal"));
  EXPECT_FALSE(client_topic_known("/goal/"));
}

TEST(FoxgloveConfig, KeysAreCheckedAndNamed) {
  const auto c =
      parse_fleet_config(json::parse(R"({"foxglove":{"bind":"::1","port":0,"max_clients":2,
                     "client_queue_messages":64,"client_publish":true}})"),
                         "r1");
  ASSERT_TRUE(c.foxglove);
  EXPECT_EQ(c.foxglove->bind, "::1");
  EXPECT_EQ(c.foxglove->port, 0);
  EXPECT_EQ(c.foxglove->max_clients, 2);
  EXPECT_EQ(c.foxglove->client_queue_messages, 64);
  EXPECT_TRUE(c.foxglove->client_publish);
  const auto d = parse_fleet_config(json::parse(R"({"foxglove":{}})"), "r1");
  EXPECT_EQ(d.foxglove->bind, "127.0.0.1");
  EXPECT_EQ(d.foxglove->port, 8765);
  EXPECT_FALSE(d.foxglove->client_publish);

  auto error = [](const char* text) {
    try {
      (void)parse_fleet_config(json::parse(text), "r1");
    } catch (const tools::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error(R"({"foxglove":{"bind":"localhost"}})"),
            "robot.json: fleet.foxglove.bind: must be an IPv4 or IPv6 address such as 127.0.0.1 "
            "(got \"localhost\")");
  EXPECT_NE(error(R"({"foxglove":{"port":70000}})").find("fleet.foxglove.port: must be"),
            std::string::npos);
  EXPECT_NE(error(R"({"foxglove":{"max_clients":0}})").find("fleet.foxglove.max_clients"),
            std::string::npos);
  EXPECT_NE(error(R"({"foxglove":{"client_queue_messages":1}})")
                .find("fleet.foxglove.client_queue_messages"),
            std::string::npos);
  EXPECT_NE(error(R"({"foxglove":{"client_publish":1}})")
                .find("fleet.foxglove.client_publish: must be true or false"),
            std::string::npos);
  EXPECT_NE(error(R"({"foxglove":{"token":"x"}})").find("fleet.foxglove.token: unknown key"),
            std::string::npos);
}

}  // namespace
}  // namespace argonaut::fleet::foxglove
