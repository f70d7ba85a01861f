// The wheel-motor drivers' deterministic parts: SimMotorDriver on an injected clock (lag, limits,
// watchdog, odometry), the Modbus map's validation, set-point and counter encoding, the encoder
// unwrapper, and the Modbus driver's request order against sensornet's own RTU slave on a kernel
// pty in the same io_context (no timing is asserted).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include <argonaut/motion/types.hpp>
#include <argonaut/sensornet.hpp>

#include "motor_modbus.hpp"
#include "motor_sim.hpp"

using namespace argonaut::tools;
using argonaut::motion::WheelLimits;
using argonaut::motion::WheelSpeeds;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <class F>
void expect_invalid(F&& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no exception for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}
}  // namespace

// --- SimMotorDriver ----------------------------------------------------------------------------

TEST(SimMotor, FirstOrderLagIsIntegratedExactly) {
  SimMotorConfig c;
  c.time_constant_s = 0.05;
  SimMotorDriver one(c), many(c);
  for (auto* d : {&one, &many}) {
    d->poll(10.0);
    d->command({10, -5});
  }
  one.poll(10.05);
  for (int i = 1; i <= 100; ++i) many.poll(10.0 + 0.05 * i / 100);
  const double e = std::exp(-1.0);  // dt = tau
  EXPECT_NEAR(one.speeds().left_rad_s, 10 * (1 - e), 1e-12);
  EXPECT_NEAR(one.speeds().right_rad_s, -5 * (1 - e), 1e-12);
  // angle = c dt - c tau (1 - e^-dt/tau), from rest
  EXPECT_NEAR(one.encoders()->left_rad, 10 * 0.05 - 10 * 0.05 * (1 - e), 1e-12);
  EXPECT_NEAR(one.encoders()->right_rad, -5 * 0.05 + 5 * 0.05 * (1 - e), 1e-12);
  EXPECT_DOUBLE_EQ(one.encoders()->t_s, 10.05);
  // the exact solution does not depend on the step
  EXPECT_NEAR(many.encoders()->left_rad, one.encoders()->left_rad, 1e-12);
  EXPECT_NEAR(many.speeds().left_rad_s, one.speeds().left_rad_s, 1e-12);
}

TEST(SimMotor, LimitsKeepTheCurvature) {
  SimMotorConfig c;
  c.limits.max_rad_s = 20;
  c.time_constant_s = 0;
  SimMotorDriver d(c);
  d.poll(0);
  d.command({40, 20});
  EXPECT_DOUBLE_EQ(d.setpoint().left_rad_s, 20);
  EXPECT_DOUBLE_EQ(d.setpoint().right_rad_s, 10);
  d.poll(0.1);  // no lag: the wheels are at the set-point at once
  EXPECT_DOUBLE_EQ(d.speeds().left_rad_s, 20);
  EXPECT_NEAR(d.encoders()->left_rad, 2.0, 1e-12);
  EXPECT_NEAR(d.encoders()->right_rad, 1.0, 1e-12);
}

TEST(SimMotor, WatchdogStopsTheWheelsWhenCommandsStop) {
  SimMotorConfig c;
  c.time_constant_s = 0.05;
  c.watchdog_s = 0.3;
  SimMotorDriver d(c);
  d.poll(0);
  d.command({8, 8});
  d.poll(0.2);
  d.command({8, 8});  // refreshed at 0.2: good until 0.5
  d.poll(0.49);
  EXPECT_EQ(d.setpoint().left_rad_s, 8);
  EXPECT_EQ(d.watchdog_stops(), 0u);
  const double w_049 = d.speeds().left_rad_s;
  d.poll(0.6);
  EXPECT_EQ(d.setpoint().left_rad_s, 0);
  EXPECT_EQ(d.watchdog_stops(), 1u);
  // Exactly: towards 8 until 0.5, then decaying to zero for 0.1 s.
  const double w_05 = 8 + (w_049 - 8) * std::exp(-0.01 / 0.05);
  EXPECT_NEAR(d.speeds().left_rad_s, w_05 * std::exp(-0.1 / 0.05), 1e-12);
  d.poll(2.0);
  EXPECT_LT(std::abs(d.speeds().left_rad_s), 1e-10);
  // A command brings it back.
  d.command({1, 1});
  EXPECT_EQ(d.setpoint().left_rad_s, 1);
  EXPECT_EQ(d.watchdog_stops(), 1u);
}

TEST(SimMotor, StopBadInputsQuantisationAndFault) {
  SimMotorConfig c;
  c.time_constant_s = 0;
  c.counts_per_rev = 100;
  c.watchdog_s = 5;
  SimMotorDriver d(c);
  EXPECT_FALSE(d.encoders());
  d.poll(0);
  d.command({1, -1});
  d.poll(1.0);  // 1 rad = 15.9 counts of 100 per turn: floor to 15 counts
  EXPECT_NEAR(d.encoders()->left_rad, 15 * 2 * kPi / 100, 1e-12);
  EXPECT_NEAR(d.encoders()->right_rad, -16 * 2 * kPi / 100, 1e-12);
  EXPECT_NEAR(d.true_angles().left_rad, 1.0, 1e-12);
  d.stop();
  EXPECT_EQ(d.setpoint().left_rad_s, 0);
  d.poll(kNaN);
  d.poll(0.5);  // backwards
  EXPECT_EQ(d.rejected_times(), 2u);
  d.command({kNaN, 1});
  EXPECT_EQ(d.setpoint().right_rad_s, 0);
  EXPECT_EQ(d.rejected_commands(), 1u);
  EXPECT_EQ(d.counters().stops, 1u);
  EXPECT_EQ(d.counters().commands_sent, 2u);
  EXPECT_EQ(d.fault(), "");
  d.set_fault("drive overheated");
  EXPECT_EQ(d.fault(), "drive overheated");
  expect_invalid([] { SimMotorConfig b; b.watchdog_s = 0; b.validate(); }, "watchdog_s");
  expect_invalid([] { SimMotorConfig b; b.time_constant_s = -1; b.validate(); }, "time_constant_s");
  expect_invalid([] { SimMotorConfig b; b.counts_per_rev = kNaN; b.validate(); }, "counts_per_rev");
}

TEST(SimMotor, OdometryFromItsEncodersFollowsTheCommands) {
  SimMotorConfig c;
  c.time_constant_s = 0;
  SimMotorDriver d(c);
  argonaut::motion::DriveGeometry g;
  argonaut::motion::Odometry odo(g);
  const WheelSpeeds w = argonaut::motion::inverse_kinematics(g, {0.3, 0.5});
  d.poll(0);
  for (int i = 1; i <= 200; ++i) {
    d.command(w);
    d.poll(0.01 * i);
    odo.update(d.encoders()->left_rad, d.encoders()->right_rad);
  }
  const auto expected = argonaut::motion::integrate_constant(g, {}, w, 2.0);
  EXPECT_NEAR(odo.pose().x_m, expected.x_m, 1e-9);
  EXPECT_NEAR(odo.pose().y_m, expected.y_m, 1e-9);
  EXPECT_NEAR(odo.pose().theta_rad, expected.theta_rad, 1e-9);
}

// --- Modbus map and encodings ----------------------------------------------------------------

TEST(ModbusMotorMap, ValidateNamesTheField) {
  EXPECT_NO_THROW(ModbusMotorMap{}.validate());
  auto with = [](auto change) {
    return [change] {
      ModbusMotorMap m;
      change(m);
      m.validate();
    };
  };
  expect_invalid(with([](ModbusMotorMap& m) { m.left.unit = 0; }), "left.unit");
  expect_invalid(with([](ModbusMotorMap& m) { m.right.unit = 248; }), "right.unit");
  expect_invalid(with([](ModbusMotorMap& m) { m.right.direction = 0; }), "right.direction");
  expect_invalid(with([](ModbusMotorMap& m) { m.setpoint_bits = 24; }), "setpoint_bits");
  expect_invalid(with([](ModbusMotorMap& m) { m.setpoint_unit_rpm = 0; }), "setpoint_unit_rpm");
  expect_invalid(with([](ModbusMotorMap& m) { m.setpoint_unit_rpm = kNaN; }), "setpoint_unit_rpm");
  expect_invalid(with([](ModbusMotorMap& m) {
                   m.setpoint_bits = 32;
                   m.right.setpoint_register = 2;
                   m.write_function = ModbusWriteFunction::write_single;
                 }),
                 "write_function");
  expect_invalid(with([](ModbusMotorMap& m) { m.counts_per_rev = -1; }), "counts_per_rev");
  expect_invalid(with([](ModbusMotorMap& m) { m.poll_period_s = 0; }), "poll_period_s");
  expect_invalid(with([](ModbusMotorMap& m) { m.refresh_period_s = kNaN; }), "refresh_period_s");
  expect_invalid(with([](ModbusMotorMap& m) { m.command_timeout_s = -1; }), "command_timeout_s");
  expect_invalid(with([](ModbusMotorMap& m) { m.response_timeout_s = 0; }), "response_timeout_s");
  expect_invalid(with([](ModbusMotorMap& m) { m.failures_before_fault = 0; }),
                 "failures_before_fault");
  expect_invalid(with([](ModbusMotorMap& m) { m.right.setpoint_register = 0; }),
                 "setpoint_register");
  expect_invalid(with([](ModbusMotorMap& m) { m.right.encoder_register = 17; }),
                 "encoder_register");
  expect_invalid(with([](ModbusMotorMap& m) { m.left.encoder_register = 1; }),
                 "setpoint_register overlaps");
  expect_invalid(with([](ModbusMotorMap& m) { m.stop_value = 0; }), "stop_value");
  expect_invalid(with([](ModbusMotorMap& m) { m.control_register = 1; }), "control_register");
  // Registers may coincide on different units, and set-points and input registers never clash.
  EXPECT_NO_THROW(with([](ModbusMotorMap& m) {
    m.right.unit = 2;
    m.right.setpoint_register = 0;
    m.right.encoder_register = 16;
  })());
  EXPECT_NO_THROW(with([](ModbusMotorMap& m) {
    m.encoder_function = ModbusReadFunction::input;
    m.left.encoder_register = 0;
    m.right.encoder_register = 2;
  })());
}

TEST(ModbusMotorMap, SetpointScaleSignWidthAndWordOrder) {
  ModbusMotorMap m;
  m.setpoint_unit_rpm = 0.1;
  // 5 rad/s = 47.746 rpm = 477 units of 0.1 rpm
  EXPECT_EQ(encode_setpoint(5, 1, m).words[0], 477);
  EXPECT_EQ(encode_setpoint(5, 1, m).count, 1u);
  EXPECT_EQ(encode_setpoint(5, -1, m).words[0], static_cast<std::uint16_t>(-477));
  EXPECT_EQ(encode_setpoint(1e9, 1, m).words[0], 32767);
  EXPECT_EQ(encode_setpoint(-1e9, 1, m).words[0], 0x8000);
  EXPECT_EQ(encode_setpoint(kNaN, 1, m).words[0], 0);
  m.setpoint_bits = 32;
  m.setpoint_unit_rpm = 0.01;
  m.setpoint_word_order = WordOrder::high_first;
  // -3 rad/s = -28.648 rpm = -2865 units = 0xFFFFF4CF
  auto s = encode_setpoint(-3, 1, m);
  ASSERT_EQ(s.count, 2u);
  EXPECT_EQ(s.words[0], 0xFFFF);
  EXPECT_EQ(s.words[1], 0xF4CF);
  m.setpoint_word_order = WordOrder::low_first;
  s = encode_setpoint(-3, 1, m);
  EXPECT_EQ(s.words[0], 0xF4CF);
  EXPECT_EQ(s.words[1], 0xFFFF);
  s = encode_setpoint(3e6, -1, m);  // 2.86e9 units: saturates at -2^31
  EXPECT_EQ(s.words[0], 0x0000);
  EXPECT_EQ(s.words[1], 0x8000);
  EXPECT_EQ(decode_counter(0x1234, 0x5678, WordOrder::high_first), 0x12345678);
  EXPECT_EQ(decode_counter(0x5678, 0x1234, WordOrder::low_first), 0x12345678);
  EXPECT_EQ(decode_counter(0xFFFF, 0xFFFE, WordOrder::high_first), -2);
}

TEST(EncoderUnwrapper, WrapsAndResets) {
  EncoderUnwrapper u;
  constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
  constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
  EXPECT_EQ(u.update(kMax - 10, 100), EncoderUnwrapper::Step::first);
  EXPECT_EQ(u.count(), 0);
  EXPECT_EQ(u.update(kMax - 5, 100), EncoderUnwrapper::Step::ok);
  EXPECT_EQ(u.count(), 5);
  EXPECT_EQ(u.update(kMin + 4, 100), EncoderUnwrapper::Step::wrapped);  // +10 across the top
  EXPECT_EQ(u.count(), 15);
  EXPECT_EQ(u.update(kMax - 1, 100), EncoderUnwrapper::Step::wrapped);  // -6 back across it
  EXPECT_EQ(u.count(), 9);
  EXPECT_EQ(u.update(kMax - 101, 100), EncoderUnwrapper::Step::ok);  // backwards, within reach
  EXPECT_EQ(u.count(), -91);
  // The drive restarted: a jump of ~2^31 is no speed's doing; the count carries on from there.
  EXPECT_EQ(u.update(0, 100), EncoderUnwrapper::Step::reset);
  EXPECT_EQ(u.count(), -91);
  EXPECT_EQ(u.update(50, 100), EncoderUnwrapper::Step::ok);
  EXPECT_EQ(u.count(), -41);
  EXPECT_EQ(u.update(-1000, 100), EncoderUnwrapper::Step::reset);
  EXPECT_EQ(u.count(), -41);
}

// --- ModbusMotorDriver against sensornet's RTU slave, in process ---------------------------------

namespace {
namespace sn = argonaut::sensornet;

struct Write {
  std::uint16_t address;
  std::vector<std::uint16_t> values;
};

struct InProcess {
  InProcess() : pty(sn::Pty::open()), bank(0x2030, 0) {
    sn::ModbusConfig cs;
    cs.fd = pty.slave;
    cs.unit = 3;
    slave.emplace(io, cs, bank);
    bank.on_write = [this](std::uint16_t address, std::uint16_t count) {
      Write w{address, {}};
      for (std::uint16_t i = 0; i < count; ++i) w.values.push_back(bank.holding()[address + i]);
      writes.push_back(std::move(w));
    };
    slave->start();
    map.left = {3, 0x2010, 0x2020, 1};
    map.right = {3, 0x2011, 0x2022, -1};
    map.setpoint_unit_rpm = 0.1;
    map.control_register = 0x2000;
    map.stop_value = 2;
    port.fd = pty.master;
  }
  void settle() {  // lets the requests in flight and their answers pass (a local pty)
    for (int i = 0; i < 20; ++i) io.run_for(std::chrono::milliseconds(2));
  }
  boost::asio::io_context io;
  sn::Pty pty;
  sn::RegisterBank bank;
  std::optional<sn::ModbusRtuSlave> slave;
  ModbusMotorMap map;
  sn::ModbusConfig port;
  std::vector<Write> writes;
};

WheelLimits limit20() {
  WheelLimits l;
  l.max_rad_s = 20;
  return l;
}
}  // namespace

TEST(ModbusMotorDriver, LatestSetpointWinsAndStopJumpsTheQueue) {
  InProcess rig;
  // Encoders: left at one turn (4096 counts), right at -2048.
  rig.bank.holding()[0x2021] = 4096;
  rig.bank.holding()[0x2022] = 0xFFFF;
  rig.bank.holding()[0x2023] = static_cast<std::uint16_t>(-2048);
  ModbusMotorDriver d(rig.io, rig.port, rig.map, limit20());
  d.poll(0);  // enable goes out first
  d.command({1, 1});
  d.command({2, 2});
  d.command({40, 20});  // latest, and beyond the limit: (20, 10) keeps the curvature
  rig.settle();
  ASSERT_GE(rig.writes.size(), 2u);
  EXPECT_EQ(rig.writes[0].address, 0x2000);
  EXPECT_EQ(rig.writes[0].values, std::vector<std::uint16_t>{1});
  // One FC16 for both wheels: 20 rad/s = 190.99 rpm -> 1910; 10 rad/s mirrored -> -955.
  EXPECT_EQ(rig.writes[1].address, 0x2010);
  EXPECT_EQ(rig.writes[1].values,
            (std::vector<std::uint16_t>{1910, static_cast<std::uint16_t>(-955)}));
  EXPECT_EQ(rig.writes.size(), 2u);  // 1 and 2 rad/s were superseded before they were sent
  ASSERT_TRUE(d.encoders());  // the first round, due at once, is the baseline
  EXPECT_EQ(d.encoders()->left_rad, 0);
  EXPECT_EQ(d.encoders()->t_s, 0);
  // Half a turn forward each in 0.5 s (6.3 rad/s, within reach); the right motor is mirrored.
  rig.bank.holding()[0x2021] = 4096 + 2048;
  rig.bank.holding()[0x2023] = static_cast<std::uint16_t>(-2048 - 2048);
  d.poll(0.5);
  rig.settle();
  EXPECT_NEAR(d.encoders()->left_rad, kPi, 1e-12);
  EXPECT_NEAR(d.encoders()->right_rad, kPi, 1e-12);
  EXPECT_DOUBLE_EQ(d.encoders()->t_s, 0.5);
  // A read and a refresh are due together; stop() comes while one is in flight: its control
  // write and the zero set-points go before anything else still queued.
  rig.writes.clear();
  d.command({5, 5});
  d.poll(0.7);
  d.stop();
  rig.settle();
  std::size_t stop_at = rig.writes.size();
  for (std::size_t i = 0; i < rig.writes.size(); ++i)
    if (rig.writes[i].address == 0x2000 && rig.writes[i].values[0] == 2) stop_at = i;
  ASSERT_LT(stop_at, rig.writes.size());
  EXPECT_LE(stop_at, 1u);  // at most the write already in flight went before it
  ASSERT_LT(stop_at + 1, rig.writes.size());
  EXPECT_EQ(rig.writes[stop_at + 1].address, 0x2010);
  EXPECT_EQ(rig.writes[stop_at + 1].values, (std::vector<std::uint16_t>{0, 0}));
  EXPECT_EQ(rig.writes.back().values, (std::vector<std::uint16_t>{0, 0}));
  // Moving again re-enables first.
  rig.writes.clear();
  d.command({kNaN, 1});  // not finite: taken as zero, so no enable is needed yet
  rig.settle();
  EXPECT_EQ(d.modbus_counters().rejected_commands, 1u);
  ASSERT_EQ(rig.writes.size(), 1u);
  EXPECT_EQ(rig.writes[0].values, (std::vector<std::uint16_t>{0, 0}));
  d.command({1, 1});
  rig.settle();
  ASSERT_EQ(rig.writes.size(), 3u);
  EXPECT_EQ(rig.writes[1].address, 0x2000);
  EXPECT_EQ(rig.writes[1].values, std::vector<std::uint16_t>{1});
  EXPECT_EQ(rig.writes[2].values, (std::vector<std::uint16_t>{95, static_cast<std::uint16_t>(-95)}));
  EXPECT_EQ(d.fault(), "");
  EXPECT_EQ(d.counters().stops, 1u);
}

TEST(ModbusMotorDriver, ExceptionsRaiseAFaultNamingTheRegister) {
  InProcess rig;
  rig.map.left.encoder_register = 0x2100;  // beyond the bank: exception 2 on every read
  rig.map.right.encoder_register = 0x2102;
  rig.map.failures_before_fault = 2;
  ModbusMotorDriver d(rig.io, rig.port, rig.map, limit20());
  for (int i = 0; i < 4; ++i) {
    d.poll(0.05 * i);
    rig.settle();
  }
  EXPECT_NE(d.fault().find("encoder read to unit 3 register 8448"), std::string::npos) << d.fault();
  EXPECT_GE(d.counters().reads_failed, 2u);
  EXPECT_FALSE(d.encoders());
  EXPECT_EQ(d.modbus_counters().faults, 1u);
  EXPECT_GE(d.bus_counters().exceptions, 2u);
}

TEST(ModbusMotorDriver, ConstructionChecksTheMapAgainstTheLimits) {
  boost::asio::io_context io;
  sn::ModbusConfig port;
  port.path = "/nonexistent/ttyMOTOR";
  ModbusMotorMap m;
  m.setpoint_unit_rpm = 0.001;  // 20 rad/s = 191 rpm = 191000 units: no 16-bit register holds it
  expect_invalid([&] { ModbusMotorDriver d(io, port, m, limit20()); }, "setpoint_unit_rpm");
  m.left.unit = 0;
  expect_invalid([&] { ModbusMotorDriver d(io, port, m, limit20()); }, "left.unit");
  WheelLimits bad;
  bad.max_rad_s = -1;
  expect_invalid([&] { ModbusMotorDriver d(io, port, ModbusMotorMap{}, bad); }, "limit");
  EXPECT_THROW(ModbusMotorDriver(io, port, ModbusMotorMap{}, limit20()), std::system_error);
}
