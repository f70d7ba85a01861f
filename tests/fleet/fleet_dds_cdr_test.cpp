// The DDS bridge's samples on the wire, byte for byte, against CDR written by hand from ROS 2's
// message definitions (geometry_msgs/Twist, nav_msgs/Odometry, argonaut_msgs/Bearing): classic
// little-endian CDR (XCDR1) of the fields in .msg order, each aligned to its own size (8-byte
// doubles on 8, which XCDR2 would put on 4), strings as a uint32 length that counts the NUL, then
// the bytes and the NUL.
//
// The bytes come from Cyclone's own serializer (dds_stream_writeLE over the type's idlc-made
// ops, what its writers use), with no domain and no socket; the 4-byte encapsulation header
// (00 01 00 00: CDR_LE) that precedes them on the wire is checked between processes
// (fleet_dds_test.sh). Only the bridge's own conversions (dds_convert.hpp) fill the samples.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include "dds_config.hpp"
#include "dds_convert.hpp"
#include "fleet_config.hpp"
#include "json_strict.hpp"

namespace {

namespace dds = argonaut::fleet::dds;
using Bytes = std::vector<std::uint8_t>;

/// Little-endian pieces, written out so the expected bytes below read as the definitions do.
struct Cdr {
  Bytes b;
  std::size_t body() const { return b.size(); }
  void align(std::size_t n) {
    while (body() % n) b.push_back(0);
  }
  void raw(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u32(std::uint32_t v) { align(4), raw(v, 4); }
  void f64(std::uint64_t bits) { align(8), raw(bits, 8); }  // an IEEE 754 double's bits
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    for (const char c : s) b.push_back(static_cast<std::uint8_t>(c));
    b.push_back(0);
  }
};

// IEEE 754 bits of the doubles used below.
constexpr std::uint64_t k0 = 0, k1 = 0x3FF0000000000000, k0_25 = 0x3FD0000000000000,
                        km0_5 = 0xBFE0000000000000, k1_5 = 0x3FF8000000000000,
                        km2 = 0xC000000000000000, k0_75 = 0x3FE8000000000000,
                        k1e_3 = 0x3F50624DD2F1A9FC, k1e6 = 0x412E848000000000,
                        k1e_2 = 0x3F847AE147AE147B, kHalfPi = 0x3FF921FB54442D18;

// 1700000000.5 s after the epoch.
constexpr std::int64_t kStampNs = 1'700'000'000'500'000'000;
void stamp(Cdr& c) {
  c.u32(1'700'000'000);  // builtin_interfaces/Time sec (int32)
  c.u32(500'000'000);    // nanosec
}

/// The XCDR1 serialization of `sample` by Cyclone's serializer for its type.
Bytes wire(const dds_topic_descriptor_t* desc, const void* sample) {
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, 0, 1);  // XCDR version 1
  (void)dds_stream_writeLE(&os, static_cast<const char*>(sample), desc->m_ops);
  Bytes out(os.x.m_buffer, os.x.m_buffer + os.x.m_index);
  dds_ostreamLE_fini(&os);
  return out;
}

TEST(Cdr, TwistIsSixDoublesLinearThenAngular) {
  Cdr c;
  for (std::uint64_t v : {k0_25, k0, k0})  // linear x, y, z
    c.f64(v);
  for (std::uint64_t v : {k0, k0, km0_5})  // angular x, y, z
    c.f64(v);
  const auto s = dds::to_twist(0.25, -0.5);
  EXPECT_EQ(wire(&geometry_msgs_msg_dds__Twist__desc, &s), c.b);
  EXPECT_EQ(c.b.size(), 48u);
}

TEST(Cdr, OdometryHasHeaderFramesPoseCovarianceAndTwist) {
  Cdr c;
  stamp(c);
  c.str("odom");                           // header.frame_id
  c.str("base_link");                      // child_frame_id
  for (std::uint64_t v : {k1_5, km2, k0})  // pose.pose.position (padded to 8 first)
    c.f64(v);
  for (std::uint64_t v : {k0, k0, k0, k1})  // orientation x, y, z, w (yaw 0)
    c.f64(v);
  const std::uint64_t pose_diag[6] = {k1e_3, k1e_3, k1e6, k1e6, k1e6, k1e_2};
  for (int i = 0; i < 36; ++i) c.f64(i % 7 == 0 ? pose_diag[i / 7] : k0);
  for (std::uint64_t v : {k0_25, k0, k0, k0, k0, km0_5})  // twist.twist linear, angular
    c.f64(v);
  const std::uint64_t twist_diag[6] = {k1e_3, k1e6, k1e6, k1e6, k1e6, k1e_2};
  for (int i = 0; i < 36; ++i) c.f64(i % 7 == 0 ? twist_diag[i / 7] : k0);
  EXPECT_EQ(c.body(), 720u);

  argonaut::fleet::Odometry e;
  e.x_m = 1.5;
  e.y_m = -2.0;
  e.yaw_rad = 0;
  e.v_m_s = 0.25;
  e.omega_rad_s = -0.5;
  const dds::Frames f;
  const auto s = dds::to_odometry(e, f, kStampNs);
  EXPECT_EQ(wire(&nav_msgs_msg_dds__Odometry__desc, &s), c.b);
}

TEST(Cdr, BearingIsArgonautMsgsInMsgOrder) {
  Cdr c;
  stamp(c);
  c.str("base_link");  // header.frame_id
  c.str("r1");         // robot
  c.f64(kHalfPi);      // azimuth_rad: 90 degrees
  c.f64(k0_75);        // confidence
  c.u32(7);            // track (int32)
  EXPECT_EQ(c.body(), 52u);

  argonaut::fleet::Bearing e;
  e.azimuth_deg = 90;
  e.confidence = 0.75;
  e.track = 7;
  dds::Frames f;
  f.robot = "r1";
  const auto s = dds::to_bearing(e, f, kStampNs);
  EXPECT_EQ(wire(&argonaut_msgs_msg_dds__Bearing__desc, &s), c.b);
}

TEST(DdsConvert, CommandsFromSamplesAreCheckedAndGoalsStayInTheOdomFrame) {
  const dds::Frames f;
  std::string why;
  geometry_msgs_msg_dds__PoseStamped_ g{};
  std::string odom = "odom", map = "map";
  g.header.frame_id = odom.data();
  g.pose = dds::pose(1.5, -2.0, 2.5);
  const auto goal = dds::from_goal(g, f, why);
  ASSERT_TRUE(goal);
  const auto& gv = std::get<argonaut::fleet::Goal>(*goal);
  EXPECT_DOUBLE_EQ(gv.x_m, 1.5);
  EXPECT_DOUBLE_EQ(gv.y_m, -2.0);
  EXPECT_NEAR(gv.yaw_rad, 2.5, 1e-12);
  g.header.frame_id = map.data();
  EXPECT_FALSE(dds::from_goal(g, f, why));
  EXPECT_NE(why.find("map"), std::string::npos);

  auto t = dds::to_twist(0.1, 0.2);
  t.angular.z = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(dds::from_twist(t, why));

  std::string text(dds::kMaxSayBytes + 1, 'a');
  argonaut_msgs_msg_dds__Say_ s{1, text.data()};
  EXPECT_FALSE(dds::from_say(s, why));
  text.resize(5);
  s.text = text.data();
  s.to_address = 256;
  EXPECT_FALSE(dds::from_say(s, why));
  s.to_address = 255;
  EXPECT_TRUE(dds::from_say(s, why));
}

TEST(DdsConvert, TopicNamesAndAnglesFollowRos2) {
  EXPECT_EQ(dds::topic_name("", "cmd_vel"), "rt/cmd_vel");
  EXPECT_EQ(dds::topic_name("/r1/base", "odom"), "rt/r1/base/odom");
  EXPECT_NEAR(dds::wrap_rad(270), -1.5707963267948966, 1e-15);
  EXPECT_NEAR(dds::wrap_rad(-180), 3.141592653589793, 1e-15);  // (-pi, pi]
  std::string why;
  EXPECT_EQ(argonaut::fleet::normalise_ros_namespace("r1/arm/", why), "/r1/arm");
  EXPECT_TRUE(why.empty());
  (void)argonaut::fleet::normalise_ros_namespace("/1r", why);
  EXPECT_FALSE(why.empty());
  (void)argonaut::fleet::normalise_ros_namespace("/a//b", why);
  EXPECT_FALSE(why.empty());
}

}  // namespace

namespace {

std::string dds_config_error(const std::string& dds_json) {
  try {
    (void)argonaut::fleet::parse_fleet_config(nlohmann::json::parse(R"({"dds": )" + dds_json + "}"),
                                              "r1", "robot.json");
  } catch (const argonaut::tools::ConfigError& e) {
    return e.what();
  }
  return {};
}

TEST(DdsConfig, EveryKeyIsCheckedAndNamed) {
  EXPECT_EQ(dds_config_error(R"({"namespace": "r1/", "peers": ["/r2", "r3"], "cmd_vel":
      "publish", "history_depth": 100, "odom_frame": "odom", "base_frame": "base"})"),
            "");
  const auto c = argonaut::fleet::parse_fleet_config(
      nlohmann::json::parse(R"({"dds": {"namespace": "r1/", "peers": ["r3"]}})"), "r1");
  ASSERT_TRUE(c.dds);
  EXPECT_EQ(c.dds->topic_namespace, "/r1");
  EXPECT_EQ(c.dds->peers, std::vector<std::string>{"/r3"});
  EXPECT_NE(dds_config_error(R"({"namespace": "/r 1"})").find("fleet.dds.namespace"),
            std::string::npos);
  EXPECT_NE(dds_config_error(R"({"peers": ["/r2", 3]})").find("fleet.dds.peers[1]"),
            std::string::npos);
  EXPECT_NE(dds_config_error(R"({"peers": "/r2"})").find("fleet.dds.peers"), std::string::npos);
  EXPECT_NE(dds_config_error(R"({"history_depth": 0})").find("fleet.dds.history_depth"),
            std::string::npos);
  EXPECT_NE(dds_config_error(R"({"cmd_vel": "both"})").find("fleet.dds.cmd_vel"),
            std::string::npos);
  EXPECT_NE(dds_config_error(R"({"odom_frame": "1odom"})").find("fleet.dds.odom_frame"),
            std::string::npos);
  EXPECT_NE(dds_config_error(R"({"domain_id": 233})").find("fleet.dds.domain_id"),
            std::string::npos);
  EXPECT_NE(dds_config_error(R"({"qos": "best_effort"})").find("fleet.dds.qos: unknown key"),
            std::string::npos);
}

TEST(DdsEvents, TheTwistEventRoundTrips) {
  const auto e = argonaut::fleet::event_from_json(
      nlohmann::json::parse(R"({"event":"twist","t_s":1.5,"v_m_s":0.3,"omega_rad_s":-0.1})"));
  ASSERT_TRUE(e);
  const auto& t = std::get<argonaut::fleet::WheelTwist>(*e);
  EXPECT_DOUBLE_EQ(t.v_m_s, 0.3);
  EXPECT_DOUBLE_EQ(t.omega_rad_s, -0.1);
  EXPECT_STREQ(argonaut::fleet::event_kind(*e), "twist");
  const auto j = argonaut::fleet::event_to_json(*e);
  EXPECT_EQ(j["event"], "twist");
  EXPECT_DOUBLE_EQ(j["t_s"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(j["omega_rad_s"].get<double>(), -0.1);
  EXPECT_FALSE(argonaut::fleet::event_from_json(
      nlohmann::json::parse(R"({"event":"twist","t_s":1,"v_m_s":0.3})")));
}

}  // namespace
