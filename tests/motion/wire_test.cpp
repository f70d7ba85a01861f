// motion's wire forms: exact round trips, the documented byte layout, and every malformed input
// (size, magic, version, flags, enums, reserved bytes, non-finite values, broken invariants)
// refused. FuzzSeeds writes tests/fuzz/seeds/fuzz_motion_wire/ when ARGONAUT_FUZZ_SEEDS_DIR is set.
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "argonaut/motion/wire.hpp"

using namespace argonaut::motion;

namespace {
using Bytes = std::vector<std::byte>;
template <class M>
Bytes bytes_of(const M& m) {
  Bytes b(kMotionWireMaxSize);
  b.resize(encode(m, b));
  return b;
}
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

WheelCommandMsg sample_command() {
  WheelCommandMsg m;
  m.command.wheels = {1.25, -3.5};
  m.command.limited = true;
  m.sequence = 0x01020304u;
  m.valid_for_ms = 250;
  return m;
}
OdometryMsg sample_odometry() {
  OdometryMsg m;
  m.t_s = 12.5;
  m.pose = {1.5, -2.25, 0.75};
  m.left_rad = 100.125;
  m.right_rad = -7.5;
  m.speeds = {2.0, 2.5};
  return m;
}
EStopMsg sample_estop() {
  return {EStopAction::engage, EStopReason::operator_request, 0x02030000u, 7};
}
MotionStatusMsg sample_status() {
  MotionStatusMsg m;
  m.t_s = 3.25;
  m.phase = MotionPhase::homing;
  m.reason = StopReason::estop;
  m.stopped = true;
  m.estop_latched = true;
  m.sequence = 42;
  return m;
}
void put_f64(Bytes& b, std::size_t at, double v) {
  std::memcpy(b.data() + at, &v, 8);  // little-endian host (checked in Layout)
}
}  // namespace

TEST(MotionWire, WheelCommandRoundTripAndLayout) {
  const WheelCommandMsg m = sample_command();
  const Bytes b = bytes_of(m);
  ASSERT_EQ(b.size(), kWheelCommandWireSize);
  EXPECT_EQ(b[0], std::byte{0xC3});
  EXPECT_EQ(b[1], std::byte{1});
  EXPECT_EQ(b[2], std::byte{2});  // limited, not stop
  EXPECT_EQ(b[3], std::byte{0});  // ok
  EXPECT_EQ(b[4], std::byte{0x04});
  EXPECT_EQ(b[7], std::byte{0x01});
  EXPECT_EQ(b[8], std::byte{250});
  double left = 0;
  std::memcpy(&left, b.data() + 12, 8);
  EXPECT_EQ(left, 1.25);
  const auto d = decode_wheel_command(b);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->command.wheels.left_rad_s, 1.25);
  EXPECT_EQ(d->command.wheels.right_rad_s, -3.5);
  EXPECT_TRUE(d->command.limited);
  EXPECT_FALSE(d->command.stop);
  EXPECT_EQ(d->sequence, m.sequence);
  EXPECT_EQ(d->valid_for_ms, 250);
  EXPECT_EQ(bytes_of(*d), b);
}

TEST(MotionWire, EncodeNeverAsksAStoppedOrRefusingMotorToMove) {
  WheelCommandMsg m = sample_command();
  m.command.status = CommandStatus::invalid_pose;  // a refusal without stop set
  auto d = decode_wheel_command(bytes_of(m));
  ASSERT_TRUE(d);
  EXPECT_TRUE(d->command.stop);
  EXPECT_EQ(d->command.wheels.left_rad_s, 0.0);
  EXPECT_EQ(d->command.wheels.right_rad_s, 0.0);
  EXPECT_FALSE(std::signbit(d->command.wheels.right_rad_s));
  m.command.status = CommandStatus::ok;
  m.command.stop = true;
  d = decode_wheel_command(bytes_of(m));
  ASSERT_TRUE(d);
  EXPECT_EQ(d->command.wheels.left_rad_s, 0.0);
}

TEST(MotionWire, WheelCommandRefusesMalformed) {
  const Bytes good = bytes_of(sample_command());
  auto refuse = [&](auto edit) {
    Bytes b = good;
    edit(b);
    return !decode_wheel_command(b).has_value();
  };
  EXPECT_TRUE(refuse([](Bytes& b) { b.pop_back(); }));
  EXPECT_TRUE(refuse([](Bytes& b) { b.push_back(std::byte{0}); }));
  EXPECT_TRUE(refuse([](Bytes& b) { b[0] = std::byte{0xC4}; }));
  EXPECT_TRUE(refuse([](Bytes& b) { b[1] = std::byte{2}; }));
  EXPECT_TRUE(refuse([](Bytes& b) { b[2] = std::byte{4}; }));   // unknown flag
  EXPECT_TRUE(refuse([](Bytes& b) { b[3] = std::byte{5}; }));   // unknown status
  EXPECT_TRUE(refuse([](Bytes& b) { b[10] = std::byte{1}; }));  // reserved
  EXPECT_TRUE(refuse([](Bytes& b) { put_f64(b, 12, kNaN); }));
  EXPECT_TRUE(refuse([](Bytes& b) { put_f64(b, 20, kInf); }));
  EXPECT_TRUE(refuse([](Bytes& b) { put_f64(b, 20, -kInf); }));
  EXPECT_TRUE(refuse([](Bytes& b) { b[2] = std::byte{1}; }));   // stop with moving wheels
  EXPECT_TRUE(refuse([](Bytes& b) { b[3] = std::byte{2}; }));   // refusal without stop
  EXPECT_FALSE(refuse([](Bytes& b) { b[3] = std::byte{1}; }));  // finished may still move
  EXPECT_FALSE(decode_wheel_command({}).has_value());
}

TEST(MotionWire, OdometryRoundTripAndRefusals) {
  const OdometryMsg m = sample_odometry();
  const Bytes b = bytes_of(m);
  ASSERT_EQ(b.size(), kOdometryWireSize);
  EXPECT_EQ(b[0], std::byte{0x0D});
  const auto d = decode_odometry(b);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->t_s, 12.5);
  EXPECT_EQ(d->pose.x_m, 1.5);
  EXPECT_EQ(d->pose.y_m, -2.25);
  EXPECT_EQ(d->pose.theta_rad, 0.75);
  EXPECT_EQ(d->left_rad, 100.125);
  EXPECT_EQ(d->right_rad, -7.5);
  EXPECT_EQ(d->speeds.left_rad_s, 2.0);
  EXPECT_EQ(d->speeds.right_rad_s, 2.5);
  EXPECT_EQ(bytes_of(*d), b);
  for (std::size_t at = 4; at < kOdometryWireSize; at += 8) {
    Bytes bad = b;
    put_f64(bad, at, kNaN);
    EXPECT_FALSE(decode_odometry(bad)) << "NaN at byte " << at;
    put_f64(bad, at, kInf);
    EXPECT_FALSE(decode_odometry(bad)) << "inf at byte " << at;
  }
  Bytes bad = b;
  bad[3] = std::byte{1};
  EXPECT_FALSE(decode_odometry(bad));
  bad = b;
  bad.resize(kOdometryWireSize - 1);
  EXPECT_FALSE(decode_odometry(bad));
  EXPECT_FALSE(decode_odometry(bytes_of(sample_command())));  // another message's bytes
}

TEST(MotionWire, EStopRoundTripAndRefusals) {
  const EStopMsg m = sample_estop();
  const Bytes b = bytes_of(m);
  ASSERT_EQ(b.size(), kEStopWireSize);
  EXPECT_EQ(b[0], std::byte{0xE5});
  EXPECT_EQ(b[2], std::byte{1});
  EXPECT_EQ(b[3], std::byte{1});
  const auto d = decode_estop(b);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->action, EStopAction::engage);
  EXPECT_EQ(d->reason, EStopReason::operator_request);
  EXPECT_EQ(d->source, 0x02030000u);
  EXPECT_EQ(d->sequence, 7u);
  EXPECT_EQ(bytes_of(*d), b);
  EStopMsg r = m;
  r.action = EStopAction::reset;
  EXPECT_EQ(decode_estop(bytes_of(r))->action, EStopAction::reset);
  for (int action : {0, 3, 255}) {
    Bytes bad = b;
    bad[2] = static_cast<std::byte>(action);
    EXPECT_FALSE(decode_estop(bad)) << action;
  }
  Bytes bad = b;
  bad[3] = std::byte{4};
  EXPECT_FALSE(decode_estop(bad));
  bad = b;
  bad[1] = std::byte{0};
  EXPECT_FALSE(decode_estop(bad));
}

TEST(MotionWire, StatusRoundTripAndInvariants) {
  const MotionStatusMsg m = sample_status();
  const Bytes b = bytes_of(m);
  ASSERT_EQ(b.size(), kMotionStatusWireSize);
  EXPECT_EQ(b[0], std::byte{0x57});
  EXPECT_EQ(b[2], std::byte{3});
  EXPECT_EQ(b[3], std::byte{3});
  EXPECT_EQ(b[4], std::byte{1});
  const auto d = decode_status(b);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->phase, MotionPhase::homing);
  EXPECT_EQ(d->reason, StopReason::estop);
  EXPECT_TRUE(d->stopped);
  EXPECT_TRUE(d->estop_latched);
  EXPECT_EQ(d->t_s, 3.25);
  EXPECT_EQ(d->sequence, 42u);
  EXPECT_EQ(bytes_of(*d), b);
  MotionStatusMsg moving;
  moving.phase = MotionPhase::homing;
  EXPECT_TRUE(decode_status(bytes_of(moving)));
  auto refuse = [&](auto edit) {
    Bytes x = b;
    edit(x);
    return !decode_status(x).has_value();
  };
  EXPECT_TRUE(refuse([](Bytes& x) { x[2] = std::byte{4}; }));
  EXPECT_TRUE(refuse([](Bytes& x) { x[3] = std::byte{5}; }));
  EXPECT_TRUE(refuse([](Bytes& x) { x[4] = std::byte{kStopReasonCount}; }));
  EXPECT_TRUE(refuse([](Bytes& x) { x[5] = std::byte{1}; }));
  EXPECT_TRUE(refuse([](Bytes& x) { x[7] = std::byte{1}; }));
  EXPECT_TRUE(refuse([](Bytes& x) { put_f64(x, 8, kNaN); }));
  EXPECT_TRUE(refuse([](Bytes& x) { x[2] = std::byte{0}; }));  // a reason but not stopped
  EXPECT_TRUE(refuse([](Bytes& x) { x[4] = std::byte{0}; }));  // stopped without a reason
  EXPECT_TRUE(refuse([](Bytes& x) { x[4] = std::byte{2}; }));  // latched but not by e-stop
}

TEST(MotionWire, SmallBuffersWriteNothing) {
  std::array<std::byte, kEStopWireSize - 1> small{};
  EXPECT_EQ(encode(sample_estop(), small), 0u);
  EXPECT_EQ(encode(sample_command(), small), 0u);
  EXPECT_EQ(encode(sample_odometry(), small), 0u);
  EXPECT_EQ(encode(sample_status(), small), 0u);
}

TEST(MotionWire, NamesAreDistinct) {
  for (int i = 0; i < kStopReasonCount; ++i)
    for (int j = 0; j < i; ++j)
      EXPECT_STRNE(to_string(static_cast<StopReason>(i)), to_string(static_cast<StopReason>(j)));
  EXPECT_STREQ(to_string(MotionPhase::bearing_only), "bearing_only");
}

// The fuzz target's seeds: one valid message of each kind (first byte of the input selects
// nothing: the target tries every decoder on every input).
TEST(FuzzSeeds, MotionWire) {
  const std::vector<Bytes> seeds{bytes_of(sample_command()), bytes_of(sample_odometry()),
                                 bytes_of(sample_estop()), bytes_of(sample_status())};
  for (const Bytes& s : seeds)
    EXPECT_TRUE(decode_wheel_command(s) || decode_odometry(s) || decode_estop(s) ||
                decode_status(s));
  if (const char* dir = std::getenv("ARGONAUT_FUZZ_SEEDS_DIR")) {
    std::filesystem::create_directories(dir);
    int i = 0;
    for (const Bytes& s : seeds) {
      std::ofstream o(std::filesystem::path(dir) / ("seed_" + std::to_string(i++) + ".bin"),
                      std::ios::binary);
      o.write(reinterpret_cast<const char*>(s.data()), static_cast<std::streamsize>(s.size()));
    }
  }
}
