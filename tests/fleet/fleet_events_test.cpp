// The fleet's events and commands as JSON (the runtime's log lines, the plugin's interface) and
// the strict "fleet" config reader.
#include <gtest/gtest.h>

#include "events.hpp"
#include "fleet_config.hpp"

namespace argonaut::fleet {
namespace {

using json = nlohmann::json;

TEST(FleetEvents, LogLinesBecomeEventsAndBack) {
  const json heard = json::parse(
      R"({"event":"heard","from":1,"to":2,"ok":true,"for_us":true,"text":"B, come","start_s":0.5,
          "end_s":2.25,"snr_db":21.5,"t_s":2.4,"node":"hearing"})");
  const auto e = event_from_json(heard);
  ASSERT_TRUE(e);
  const auto& m = std::get<HeardMessage>(*e);
  EXPECT_EQ(m.from, 1);
  EXPECT_EQ(m.to, 2);
  EXPECT_EQ(m.text, "B, come");
  EXPECT_DOUBLE_EQ(m.end_s, 2.25);
  EXPECT_DOUBLE_EQ(m.t_s, 2.4);
  const json back = event_to_json(*e);
  EXPECT_EQ(back["event"], "heard");
  EXPECT_EQ(event_from_json(back)->index(), e->index());

  const auto b = event_from_json(
      json::parse(R"({"event":"bearing","azimuth_deg":-41.5,"confidence":0.9,"track":3,"t_s":1})"));
  ASSERT_TRUE(b);
  EXPECT_DOUBLE_EQ(std::get<Bearing>(*b).azimuth_deg, -41.5);
  EXPECT_EQ(std::get<Bearing>(*b).track, 3);

  const auto p = event_from_json(json::parse(R"({"event":"path","poses":[[0,0],[1,2,0.5]]})"));
  ASSERT_TRUE(p);
  ASSERT_EQ(std::get<Path>(*p).poses.size(), 2u);
  EXPECT_DOUBLE_EQ(std::get<Path>(*p).poses[1].yaw_rad, 0.5);
  EXPECT_STREQ(event_kind(*p), "path");
}

TEST(FleetEvents, LinesThatAreNoEventOrLackAFieldAreIgnored) {
  EXPECT_FALSE(event_from_json(json::parse(R"({"event":"link","bus":"x","up":true})")));
  EXPECT_FALSE(event_from_json(json::parse(R"({"event":"bearing","confidence":1})")));
  EXPECT_FALSE(event_from_json(json::parse(R"({"event":"odom","x_m":1,"y_m":"2","yaw_rad":0})")));
  EXPECT_FALSE(event_from_json(json::parse(R"({"event":"path","poses":[[0]]})")));
  EXPECT_FALSE(event_from_json(json::parse(R"({"event":"heard","from":1e12,"to":2})")));
  EXPECT_FALSE(event_from_json(json::parse("[1,2]")));
}

TEST(FleetEvents, CommandsRoundTripAndBadOnesAreRefused) {
  const Command c[] = {Twist{0.2, -0.5}, Goal{1, 2, 0.3}, EStop{false}, Say{3, "hello"}};
  for (const Command& x : c) {
    const json j = command_to_json(x, "dds");
    EXPECT_EQ(j["via"], "dds");
    const auto y = command_from_json(j);
    ASSERT_TRUE(y) << j.dump();
    EXPECT_EQ(y->index(), x.index());
  }
  EXPECT_DOUBLE_EQ(std::get<Twist>(*command_from_json(command_to_json(c[0], ""))).omega_rad_s,
                   -0.5);
  EXPECT_FALSE(command_from_json(json::parse(R"({"command":"twist","v_m_s":1})")));
  EXPECT_FALSE(command_from_json(json::parse(R"({"command":"estop","engage":1})")));
  EXPECT_FALSE(command_from_json(json::parse(R"({"command":"fly"})")));
}

std::string config_error(const char* text, const std::string& robot = "r1") {
  try {
    (void)parse_fleet_config(json::parse(text), robot, "robot.json");
  } catch (const tools::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(FleetConfig, EveryErrorNamesItsKey) {
  EXPECT_EQ(config_error(R"({"mqtt":{"port":70000}})"),
            "robot.json: fleet.mqtt.port: must be an integer in 1..65535 (got 70000)");
  EXPECT_EQ(config_error(R"({"mqtt":{},"dds":{"domain_id":-1}})"),
            "robot.json: fleet.dds.domain_id: must be an integer in 0..232 (got -1)");
  EXPECT_EQ(config_error(R"({"foxglove":{"prot":1}})"),
            "robot.json: fleet.foxglove.prot: unknown key");
  EXPECT_EQ(config_error(R"({"mqtt":{}, "zenoh":{}})"), "robot.json: fleet.zenoh: unknown key");
  EXPECT_EQ(config_error(R"({})"),
            "robot.json: fleet: names no bridge (\"dds\", \"mqtt\" or \"foxglove\")");
  EXPECT_NE(config_error(R"({"mqtt":{}})", "robot/1").find("robot.name: must hold only"),
            std::string::npos);
  EXPECT_NE(config_error(R"({"dds":{"cmd_vel":"both"}})").find("fleet.dds.cmd_vel"),
            std::string::npos);
  EXPECT_EQ(config_error(R"({"mqtt":{}})"), "");
}

TEST(FleetConfig, RobotNamesAreTopicSafe) {
  EXPECT_EQ(robot_name_problem("argonaut-B_2"), "");
  for (const char* bad : {"", "a/b", "a+b", "a#", "a b", "a\tb"})
    EXPECT_NE(robot_name_problem(bad), "") << bad;
  EXPECT_NE(robot_name_problem(std::string(65, 'a')), "");
}

}  // namespace
}  // namespace argonaut::fleet
