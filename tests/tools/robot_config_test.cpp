// robot.json parsed strictly: the shipped examples parse; every unknown key and every bad value
// is refused with its key path in the message. FuzzSeeds writes the fuzz target's seeds (the
// shipped examples and a few edits of them) when ARGONAUT_FUZZ_SEEDS_DIR is set.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "robot_config.hpp"

using namespace argonaut::tools;
using json = nlohmann::json;

namespace {
const char* kExamples[] = {"robot-sim.json", "robot-hearing.json", "robot-motion.json",
                           "robot-modbus.json"};

std::string read(const std::string& name) {
  std::ifstream in(std::string(ARGONAUT_EXAMPLES_DIR) + "/" + name);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
json sim() {
  return json::parse(read("robot-sim.json"));
}
/// The message parse_robot_config gives for `j`, or "" if it is accepted.
std::string error_of(const json& j) {
  try {
    (void)parse_robot_config(j.dump(), "robot.json");
    return "";
  } catch (const RobotConfigError& e) {
    return e.what();
  }
}
}  // namespace

TEST(RobotConfig, ShippedExamplesParse) {
  for (const char* name : kExamples) {
    SCOPED_TRACE(name);
    const RobotConfig c = parse_robot_config(read(name), name);
    EXPECT_EQ(c.name, "B");
  }
  const RobotConfig c = parse_robot_config(read("robot-sim.json"));
  ASSERT_TRUE(c.hearing && c.motion && c.central);
  ASSERT_TRUE(c.array);
  EXPECT_EQ(c.array->size(), 4u);
  EXPECT_EQ(c.audio.source, AudioSource::simulated);
  EXPECT_EQ(c.behaviour, BehaviourKind::seek);
  EXPECT_EQ(c.buses.size(), 1u);
  EXPECT_EQ(c.buses[0].kind, BusKind::loopback);
  EXPECT_EQ(c.seek.max_age_s, 4.0);
  EXPECT_EQ(c.seek.control_period_s, 0.02);
  const RobotConfig m = parse_robot_config(read("robot-modbus.json"));
  EXPECT_EQ(m.motor.driver, MotorKind::modbus);
  EXPECT_EQ(json::parse(m.motor.map_json)["counts_per_rev"], 4096);
  const RobotConfig h = parse_robot_config(read("robot-hearing.json"));
  EXPECT_FALSE(h.motion);
  EXPECT_EQ(h.buses[0].kind, BusKind::serial);
  EXPECT_EQ(h.buses[0].baud, 115200u);
}

TEST(RobotConfig, UnknownKeysNameTheirPath) {
  json j = sim();
  j["robto"] = 1;
  EXPECT_EQ(error_of(j), "robot.json: robto: unknown key");
  j = sim();
  j["buses"][0]["baud"] = 9600;  // a serial key on a loopback bus
  EXPECT_EQ(error_of(j), "robot.json: buses[0].baud: unknown key");
  j = sim();
  j["nodes"]["motion"]["hearign"] = "2.1";
  EXPECT_EQ(error_of(j), "robot.json: nodes.motion.hearign: unknown key");
  j = sim();
  j["array"]["mount"]["yaw"] = 3;
  EXPECT_EQ(error_of(j), "robot.json: array.mount.yaw: unknown key");
  j = sim();
  j["behaviour"]["seek"]["cruise"] = 0.2;
  EXPECT_EQ(error_of(j), "robot.json: behaviour.seek.cruise: unknown key");
  j = sim();
  j["audio"]["simulated"]["colour"] = "red";
  EXPECT_EQ(error_of(j), "robot.json: audio.simulated.colour: unknown key");
}

TEST(RobotConfig, BadValuesNameTheirPath) {
  auto expect = [](json j, const std::string& message) { EXPECT_EQ(error_of(j), message); };
  json j = json::parse(read("robot-hearing.json"));
  j["buses"][0]["baud"] = 0;
  expect(j, "robot.json: buses[0].baud: must be >= 1");
  j["buses"][0]["baud"] = "fast";
  expect(j, "robot.json: buses[0].baud: must be an integer");
  j = sim();
  j["robot"]["address"] = "300";
  EXPECT_NE(error_of(j).find("robot.json: robot.address: '300' is not a node address"),
            std::string::npos);
  j = sim();
  j["robot"].erase("name");
  expect(j, "robot.json: robot.name: is required");
  j = sim();
  j["wheels"]["radius_m"] = -0.05;
  expect(j, "robot.json: wheels.radius_m: must be > 0");
  j = sim();
  j["safety"]["control_period_s"] = 2;
  expect(j, "robot.json: safety.control_period_s: must be <= 1");
  j = sim();
  j["buses"][0]["kind"] = "usb";
  expect(j, "robot.json: buses[0].kind: 'usb' is not one of can, loopback, serial, tcp");
  j = sim();
  j["motor"] = {{"driver", "modbus"}, {"port", "/dev/ttyUSB0"}};
  expect(j, "robot.json: motor.map: is required");
  j = sim();
  j["array"]["mics"][1] = {0.075, 0.075, 0};  // two microphones at the same place
  EXPECT_NE(error_of(j).find("robot.json: array: "), std::string::npos) << error_of(j);
  j = sim();
  j["array"]["mics"][0][0] = "x";
  expect(j, "robot.json: array.mics[0][0]: must be a number");
  j = sim();
  j["phonemes"]["profile"] = "nonesuch";
  EXPECT_NE(error_of(j).find("robot.json: phonemes.profile: "), std::string::npos);
  j = sim();
  j["audio"]["capture"]["channels"] = 2;
  expect(j, "robot.json: audio.capture.channels: is 2 but the array has 4 microphones");
  j = sim();
  j["audio"]["source"] = "file";
  expect(j,
         "robot.json: audio.file: is required when \"source\" is \"file\" (a WAV/FLAC path, or "
         "\"-\")");
  j = sim();
  j["behaviour"]["seek"]["min_confidence"] = 1.5;
  expect(j, "robot.json: behaviour.seek.min_confidence: must be <= 1");
  j = sim();
  j["safety"]["command_valid_s"] = 0.01;
  expect(j, "robot.json: safety.command_valid_s: must be >= control_period_s (0.02 s)");
}

// phonemes.link (issue 14) and the teleop behaviour (issue 11): parsed strictly, cross-checked.
TEST(RobotConfig, LinkAndTeleop) {
  auto expect = [](json j, const std::string& message) { EXPECT_EQ(error_of(j), message); };
  json j = sim();
  j["audio"]["source"] = "live";
  j["phonemes"]["link"] = {
      {"max_attempts", 3}, {"ack_timeout_s", 1.5}, {"backoff_min_s", 0.5}, {"backoff_max_s", 2}};
  RobotConfig c = parse_robot_config(j.dump());
  ASSERT_TRUE(c.link);
  EXPECT_EQ(c.link->max_attempts, 3);
  EXPECT_EQ(c.link->ack_timeout_s, 1.5);
  EXPECT_EQ(c.link->backoff_min_s, 0.5);
  EXPECT_EQ(c.link->backoff_max_s, 2);
  j["phonemes"]["link"] = json::object();
  c = parse_robot_config(j.dump());
  ASSERT_TRUE(c.link);
  EXPECT_EQ(c.link->max_attempts, LinkSettings{}.max_attempts);
  EXPECT_FALSE(parse_robot_config(sim().dump()).link);
  j["phonemes"]["link"] = {{"backoff_min_s", 2}, {"backoff_max_s", 1}};
  expect(j, "robot.json: phonemes.link.backoff_max_s: must be >= backoff_min_s");
  j["phonemes"]["link"] = {{"retries", 2}};
  expect(j, "robot.json: phonemes.link.retries: unknown key");
  j = sim();
  j["phonemes"]["link"] = json::object();
  expect(j,
         "robot.json: phonemes.link: needs \"audio\": {\"source\": \"live\"}: it speaks on "
         "audio.speaker.device");
  j = sim();
  j["behaviour"] = {{"kind", "teleop"}, {"teleop", {{"twist_valid_s", 0.25}}}};
  c = parse_robot_config(j.dump());
  EXPECT_EQ(c.behaviour, BehaviourKind::teleop);
  EXPECT_EQ(c.teleop.twist_valid_s, 0.25);
  j["behaviour"]["teleop"]["twist_valid_s"] = 0;
  expect(j, "robot.json: behaviour.teleop.twist_valid_s: must be >= 0.02");
  j = sim();
  j["behaviour"]["teleop"] = json::object();  // kind seek
  expect(j, "robot.json: behaviour.teleop: is only for \"kind\": \"teleop\"");
}

// The central node's telemetry server binds as `argonaut bus` does (issue 11).
TEST(RobotConfig, TelemetryBindAndToken) {
  auto expect = [](json j, const std::string& message) { EXPECT_EQ(error_of(j), message); };
  json j = sim();
  j["nodes"]["central"] = {{"telemetry_port", 0}};
  RobotConfig c = parse_robot_config(j.dump());
  EXPECT_EQ(c.central->telemetry_bind, "127.0.0.1");
  EXPECT_EQ(c.central->telemetry_token, "");
  j["nodes"]["central"]["telemetry_bind"] = "0.0.0.0";
  expect(j,
         "robot.json: nodes.central.telemetry_token: is required when telemetry_bind is not a "
         "loopback address (0.0.0.0)");
  j["nodes"]["central"]["telemetry_token"] = "short";
  expect(j,
         "robot.json: nodes.central.telemetry_token: must be at least 16 characters (a "
         "guessable token is no protection)");
  j["nodes"]["central"]["telemetry_token"] = "0123456789abcdef";
  c = parse_robot_config(j.dump());
  EXPECT_EQ(c.central->telemetry_bind, "0.0.0.0");
  EXPECT_EQ(c.central->telemetry_token, "0123456789abcdef");
  j["nodes"]["central"]["telemetry_bind"] = "localhost";
  expect(j,
         "robot.json: nodes.central.telemetry_bind: 'localhost' is not a numeric IPv4 or IPv6 "
         "address");
  j["nodes"]["central"] = {{"telemetry_token", "0123456789abcdef"}};
  expect(j,
         "robot.json: nodes.central.telemetry_port: is required with telemetry_bind or "
         "telemetry_token");
}

TEST(RobotConfig, BusesMustBeWiredAsTheirMediumAllows) {
  json j = sim();
  j["nodes"]["motion"]["buses"] = json::array();
  EXPECT_EQ(error_of(j),
            "robot.json: buses[0]: a loopback bus joins two nodes of this process; 1 attach "
            "'onboard'");
  j = sim();
  j["nodes"]["motion"]["buses"] = {"nowhere"};
  EXPECT_EQ(error_of(j), "robot.json: nodes.motion.buses[0]: no bus named 'nowhere' in \"buses\"");
  j = sim();
  j["buses"].push_back({{"name", "onboard"}, {"kind", "loopback"}});
  EXPECT_EQ(error_of(j), "robot.json: buses[1].name: 'onboard' is used twice");
  j = json::parse(read("robot-hearing.json"));
  j["buses"].push_back({{"name", "spare"}, {"kind", "tcp"}, {"host", "127.0.0.1"}, {"port", 5000}});
  EXPECT_EQ(error_of(j),
            "robot.json: buses[1]: bus 'spare' must be attached by exactly one node of this "
            "process (0 do)");
  j = sim();
  j["nodes"]["motion"]["address"] = "2.1";
  EXPECT_EQ(error_of(j),
            "robot.json: nodes.motion.address: must differ from nodes.hearing.address");
  j = sim();
  j["nodes"]["hearing"]["publish_to"] = "2.3";
  EXPECT_EQ(error_of(j),
            "robot.json: nodes.hearing.publish_to: is '2.3' but the motion node here is '2.2'");
  j = sim();
  j["nodes"]["motion"]["hearing"] = "2.3";
  EXPECT_EQ(error_of(j),
            "robot.json: nodes.motion.hearing: is '2.3' but the hearing node here is '2.1'");
  j = sim();
  j["nodes"]["central"]["buses"] = {"onboard"};
  EXPECT_EQ(error_of(j), "robot.json: nodes.central.address: is required");
  j["nodes"]["central"]["address"] = "2.2";
  EXPECT_EQ(error_of(j),
            "robot.json: buses[0]: a loopback bus joins two nodes of this process; 3 "
            "attach 'onboard'");
  j["buses"].push_back({{"name", "c"}, {"kind", "loopback"}});
  j["nodes"]["central"]["buses"] = {"c"};
  j["nodes"]["hearing"]["buses"] = {"onboard", "c"};
  EXPECT_EQ(error_of(j),
            "robot.json: nodes.central.address: must differ from nodes.motion.address");
  j["nodes"]["central"]["address"] = "2.3";
  EXPECT_EQ(error_of(j), "");
  j = sim();
  j.erase("array");
  EXPECT_EQ(error_of(j), "robot.json: array: is required when the hearing node runs here");
  j = sim();
  j["nodes"] = json::object();
  EXPECT_EQ(error_of(j),
            "robot.json: nodes: must run at least one node (hearing, motion, central)");
}

TEST(RobotConfig, NotJsonOrNotAnObject) {
  EXPECT_THROW((void)parse_robot_config("{", "r.json"), RobotConfigError);
  EXPECT_THROW((void)parse_robot_config("[]", "r.json"), RobotConfigError);
  EXPECT_THROW((void)parse_robot_config(std::string(2 << 20, ' '), "r.json"), RobotConfigError);
  EXPECT_THROW((void)load_robot_config("/nonexistent/robot.json"), RobotConfigReadError);
  try {
    (void)parse_robot_config("[]", "r.json");
  } catch (const RobotConfigError& e) {
    EXPECT_STREQ(e.what(), "r.json: (top level): must be an object");
  }
}

TEST(FuzzSeeds, RobotConfig) {
  const char* dir = std::getenv("ARGONAUT_FUZZ_SEEDS_DIR");
  int i = 0;
  for (const char* name : kExamples) {
    const std::string text = read(name);
    EXPECT_NO_THROW((void)parse_robot_config(text, name));
    if (dir) {
      std::filesystem::create_directories(dir);
      std::ofstream(std::filesystem::path(dir) / ("seed_" + std::to_string(i++) + ".json")) << text;
    }
  }
}
