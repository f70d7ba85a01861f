#include <chrono>
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/sensornet.hpp>

#include "hearing_node.hpp"

using namespace argonaut;
using namespace argonaut::tools;
namespace hm = argonaut::tools::hearing_map;

namespace {
direction::BearingEvent bearing(double az_deg, float conf, std::uint8_t track, double t_s) {
  direction::BearingEvent e;
  e.sample_rate_hz = 48000;
  e.first_frame = static_cast<std::int64_t>(t_s * 48000);
  e.azimuth_robot_rad = static_cast<float>(direction::deg_to_rad(az_deg));
  e.azimuth_array_rad = e.azimuth_robot_rad;
  e.confidence = conf;
  e.track = track;
  e.level_db = -23.5f;
  return e;
}
phonemes::HeardMessage message() {
  phonemes::HeardMessage m;
  m.ok = true;
  m.from = 1;
  m.to = 2;
  const char t[] = "come to me";
  m.length = sizeof t - 1;
  std::memcpy(m.text_bytes.data(), t, m.length);
  m.snr_db = 12.34f;
  m.sample_rate_hz = 48000;
  m.first_frame = 0;
  m.end_frame = 48000;  // ends at 1 s
  return m;
}
}  // namespace

TEST(HearingMap, FillsRegisterByRegister) {
  std::vector<std::uint16_t> regs(hm::kSize, 0xFFFF);
  const direction::BearingEvent ev[] = {bearing(-37.5, 0.93f, 1, 1.0),
                                        bearing(120.25, 0.5f, 3, 0.5)};
  const phonemes::HeardMessage m = message();
  fill_hearing_registers(regs, ev, &m, 1.25, 7, 3);
  EXPECT_EQ(regs[hm::kVersion], 1);
  EXPECT_EQ(regs[hm::kBearingCount], 7);
  EXPECT_EQ(regs[hm::kMessageCount], 3);
  EXPECT_EQ(regs[hm::kSlotsValid], 2);
  EXPECT_EQ(static_cast<std::int16_t>(regs[hm::kSlot0 + hm::kAzimuthRobot]), -3750);
  EXPECT_EQ(regs[hm::kSlot0 + hm::kConfidence], 930);
  EXPECT_EQ(regs[hm::kSlot0 + hm::kTrack], 1);
  EXPECT_EQ(regs[hm::kSlot0 + hm::kAgeMs], 250);
  EXPECT_EQ(static_cast<std::int16_t>(regs[hm::kSlot0 + hm::kLevel]), -2350);
  EXPECT_EQ(static_cast<std::int16_t>(regs[hm::kSlot0 + hm::kSlotSize + hm::kAzimuthRobot]), 12025);
  EXPECT_EQ(regs[hm::kSlot0 + hm::kSlotSize + hm::kAgeMs], 750);
  EXPECT_EQ(regs[hm::kSlot0 + 2 * hm::kSlotSize], 0);  // unused slot cleared
  EXPECT_EQ(regs[hm::kMsgFlags], 3);
  EXPECT_EQ(regs[hm::kMsgFrom], 1);
  EXPECT_EQ(regs[hm::kMsgTo], 2);
  EXPECT_EQ(regs[hm::kMsgLength], 10);
  EXPECT_EQ(static_cast<std::int16_t>(regs[hm::kMsgSnr]), 1234);
  EXPECT_EQ(regs[hm::kMsgAgeMs], 250);
  EXPECT_EQ(regs[hm::kMsgText], ('c' << 8) | 'o');
  EXPECT_EQ(regs[hm::kMsgText + 2], (' ' << 8) | 't');
  EXPECT_EQ(regs[hm::kMsgText + 5], 0);  // padding
  std::vector<std::uint16_t> small(10);
  EXPECT_THROW(fill_hearing_registers(small, ev, &m, 0, 0, 0), std::invalid_argument);
}

TEST(HearingMap, EmptyMeansNothingValid) {
  std::vector<std::uint16_t> regs(hm::kSize, 0xFFFF);
  fill_hearing_registers(regs, {}, nullptr, 5.0, 0, 0);
  EXPECT_EQ(regs[hm::kVersion], 1);
  EXPECT_EQ(regs[hm::kSlotsValid], 0);
  EXPECT_EQ(regs[hm::kMsgFlags], 0);
}

TEST(HearingMap, ReadByModbusMasterOverPty) {
  boost::asio::io_context io;
  sensornet::Pty p = sensornet::Pty::open();
  sensornet::RegisterBank bank(0, hm::kSize);
  const direction::BearingEvent ev[] = {bearing(37.5, 0.93f, 1, 1.0)};
  const phonemes::HeardMessage m = message();
  fill_hearing_registers(bank.input(), ev, &m, 1.5, 1, 1);
  sensornet::ModbusConfig cs, cm;
  cs.fd = p.slave;
  cs.baud = 115200;
  cs.unit = 5;
  cm.fd = p.master;
  cm.baud = 115200;
  sensornet::ModbusRtuSlave slave(io, cs, bank);
  sensornet::ModbusRtuMaster master(io, cm);
  slave.start();
  master.start();
  std::vector<std::uint16_t> got;
  std::error_code last;
  bool done = false;
  ASSERT_FALSE(
      master.read_input(5, 0, hm::kSize, [&](std::error_code ec, std::span<const std::uint16_t> r) {
        last = ec;
        got.assign(r.begin(), r.end());
        done = true;
      }));
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (!done && std::chrono::steady_clock::now() < until)
    io.run_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(done);
  ASSERT_FALSE(last) << last.message();
  ASSERT_EQ(got.size(), hm::kSize);
  EXPECT_EQ(got[hm::kSlot0 + hm::kAzimuthRobot], 3750);
  EXPECT_EQ(got[hm::kSlot0 + hm::kConfidence], 930);
  EXPECT_EQ(got[hm::kMsgText], ('c' << 8) | 'o');
  master.stop();
  slave.stop();
}

TEST(HearingNode, DecodesLocatesAndPublishes) {
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  const double fs = 48000;
  phonemes::Message msg{1, 2, "come to me", {}};
  const audio::Buffer call = phonemes::synthesize(profile, msg, fs);
  const direction::ArrayGeometry geo = direction::ArrayGeometry::square(0.15);
  audio::RoomConfig rc;
  rc.rt60_s = 0;  // free field
  const audio::ShoeboxRoom room(rc);
  std::vector<audio::Vec3> mics;
  for (const auto& mic : geo.mics()) mics.push_back({3.0 + mic.x, 2.5 + mic.y, 1.0});
  // source at 60 degrees, 1.5 m
  const audio::Vec3 src{3.0 + 1.5 * std::cos(1.0471976), 2.5 + 1.5 * std::sin(1.0471976), 1.0};
  audio::Buffer heard = room.render(call, src, mics);
  for (auto& c : heard.channel) c.resize(c.size() + 24000, 0.0f);

  boost::asio::io_context io;
  auto links = sensornet::LoopbackLink::make_pair(io);
  sensornet::NodeConfig a, b;
  a.address = sensornet::Address::node(1);
  a.heartbeat_period = std::chrono::milliseconds(0);
  b = a;
  b.address = sensornet::Address::node(2);
  sensornet::Node na(io, a), nb(io, b);
  na.add_link(*links.first);
  nb.add_link(*links.second);
  na.start();
  nb.start();
  std::optional<direction::BearingEvent> got_bearing;
  std::optional<phonemes::HeardMessage> got_message;
  nb.subscribe(kSubjectBearing, [&](const sensornet::Delivery&, std::span<const std::byte> p) {
    got_bearing = direction::decode(p);
  });
  nb.subscribe(kSubjectHeard, [&](const sensornet::Delivery&, std::span<const std::byte> p) {
    got_message = phonemes::decode(p);
  });
  HearingNode node(profile, fs, geo, 2);
  node.attach_bus(na, b.address);
  int reports = 0;
  node.on_heard = [&](const HeardReport& r) {
    ++reports;
    EXPECT_TRUE(r.for_us);
    EXPECT_TRUE(r.bearing);
  };
  audio::BlockCutter cut(heard);
  while (const audio::BlockView* v = cut.next(960)) node.process(*v);
  node.flush();
  io.poll();
  EXPECT_EQ(reports, 1);
  ASSERT_TRUE(got_message);
  EXPECT_EQ(got_message->text(), "come to me");
  ASSERT_TRUE(got_bearing);
  EXPECT_NEAR(direction::rad_to_deg(got_bearing->azimuth_robot_rad), 60.0, 5.0);
  EXPECT_EQ(got_bearing->track, 1);
  node.update_registers(got_message->end_s());
  EXPECT_EQ(node.registers().input()[hm::kSlotsValid], 1);
  EXPECT_NEAR(static_cast<std::int16_t>(node.registers().input()[hm::kSlot0]), 6000, 500);
}
