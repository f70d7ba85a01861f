// ModbusMotorDriver against motor_slave (libmodbus playing a pair of wheel-hub drives) over socat
// pty pairs, in real time. Margins are for a loaded machine; what must be exact (register values,
// the driver's angle against the slave's counter at rest) is compared exactly.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>

#include "motor_test_rig.hpp"

using namespace motor_test;
using argonaut::motion::WheelLimits;
using argonaut::motion::WheelSpeeds;
using argonaut::sensornet::ModbusConfig;
using argonaut::tools::ModbusMotorDriver;
using argonaut::tools::ModbusWriteFunction;

namespace {

struct Rig {
  explicit Rig(const std::string& name, std::vector<std::string> slave_args)
      : dir("/tmp/motor_modbus_" + std::to_string(::getpid()) + "_" + name),
        socat(dir),
        slave(dir + "/a", dir + "/status", std::move(slave_args)) {
    ok = socat.start() && slave.start();
  }
  ~Rig() {
    slave.kill();
    socat.kill();
    std::filesystem::remove_all(dir);
  }
  [[nodiscard]] ModbusConfig port() const {
    ModbusConfig c;
    c.path = dir + "/b";
    c.baud = 115200;
    return c;
  }
  std::string dir;
  sensornet_test::Socat socat;
  Slave slave;
  bool ok = false;
};

WheelLimits limits() {
  WheelLimits l;
  l.max_rad_s = 20;
  return l;
}

constexpr double kDual16RadPerCount = kTwoPi / 4096;

// The driver's angle at rest equals the slave's counter, direction applied, to the count.
void expect_angles_match(const argonaut::tools::EncoderReading& r,
                         const std::map<std::string, double>& s, double start_counts,
                         double rad_per_count, int left_dir, int right_dir) {
  EXPECT_NEAR(r.left_rad, left_dir * counts_between(start_counts, s.at("counts_l")) * rad_per_count,
              1.01 * rad_per_count);
  EXPECT_NEAR(r.right_rad,
              right_dir * counts_between(start_counts, s.at("counts_r")) * rad_per_count,
              1.01 * rad_per_count);
}

}  // namespace

TEST(MotorModbus, Dual16SetpointsEnableStopAndEncoders) {
  Rig rig("dual16", {"--map", "dual16", "--unit", "3", "--watchdog-ms", "1000"});
  ASSERT_TRUE(rig.ok);
  boost::asio::io_context io;
  ModbusMotorDriver driver(io, rig.port(), dual16(3), limits());
  const Clock clock;
  auto idle = [](double) {};
  // Idle: the driver enables the drive and reads the encoders.
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, idle, [&](const auto& s) {
    return s.at("enabled") == 1 && driver.encoders();
  }));
  EXPECT_EQ(driver.encoders()->left_rad, 0);
  // 5 rad/s forward on both wheels: 47.746 rpm, 477 units of 0.1 rpm; the right one mirrored.
  auto forward = [&](double) { driver.command({5, 5}); };
  run_loop(io, driver, clock, 1.0, forward);
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, forward, [](const auto& s) {
    return s.at("rpm_l") == 47.7;  // the 80 ms ramp is over
  }));
  auto s = rig.slave.status();
  EXPECT_DOUBLE_EQ(s["sp_rpm_l"], 47.7);
  EXPECT_DOUBLE_EQ(s["sp_rpm_r"], -47.7);
  EXPECT_EQ(s["rpm_r"], -47.7);
  EXPECT_EQ(s["trips"], 0);
  driver.stop();
  // At rest, and the driver's last reading taken after it came to rest.
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, idle, [&](const auto& st) {
    return st.at("rpm_l") == 0 && st.at("rpm_r") == 0 &&
           std::abs(driver.encoders()->left_rad - st.at("counts_l") * kDual16RadPerCount) < 1e-9;
  }));
  s = rig.slave.status();
  EXPECT_EQ(s["enabled"], 0);  // stop_value 2 (quick stop) in the control register
  EXPECT_EQ(s["sp_rpm_l"], 0);
  const auto r = driver.encoders();
  ASSERT_TRUE(r);
  expect_angles_match(*r, s, 0, kDual16RadPerCount, 1, -1);
  // With equal ramps up and down, the angle is what the drive was told to turn (its integral of
  // the set-point over its own clock), to a count or two of rounding.
  EXPECT_NEAR(r->left_rad, kTwoPi * s["cmd_rev_l"], 3 * kDual16RadPerCount);
  EXPECT_NEAR(r->right_rad, -kTwoPi * s["cmd_rev_r"], 3 * kDual16RadPerCount);
  EXPECT_GT(r->left_rad, 4.0);  // at least 1 s at 5 rad/s
  // Moving again after the stop re-enables the drive first.
  auto other = [&](double) { driver.command({-3, 2}); };
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, other, [](const auto& st) {
    return st.at("enabled") == 1 && st.at("sp_rpm_l") != 0;
  }));
  s = rig.slave.status();
  EXPECT_DOUBLE_EQ(s["sp_rpm_l"], -28.6);  // -3 rad/s = -28.648 rpm
  EXPECT_DOUBLE_EQ(s["sp_rpm_r"], -19.1);  // +2 rad/s, mirrored
  driver.stop();
  run_loop(io, driver, clock, 0.2, idle);
  const auto c = driver.counters();
  EXPECT_GT(c.commands_sent, 25u);  // 1 s at 20 ms is 50 periods; a loaded machine runs fewer
  EXPECT_EQ(c.commands_failed, 0u);
  EXPECT_EQ(c.reads_failed, 0u);
  EXPECT_GT(c.readings, 25u);
  EXPECT_EQ(c.stops, 2u);
  EXPECT_GE(driver.modbus_counters().control_writes, 4u);  // enable, stop, enable, stop
  EXPECT_EQ(driver.fault(), "");
  EXPECT_EQ(driver.bus_counters().timeouts, 0u);
}

TEST(MotorModbus, Pair32TwoUnitsLowWordFirstAcrossTheCounterWrap) {
  // Counters start 3600 counts below 2^31: both wrap within the run.
  const double start = 2147480047;
  const double rad_per_count = kTwoPi / 16384;
  Rig rig("pair32", {"--map", "pair32", "--unit", "5", "--cpr", "16384", "--encoder-start",
                     "2147480047", "--watchdog-ms", "1000"});
  ASSERT_TRUE(rig.ok);
  boost::asio::io_context io;
  ModbusMotorDriver driver(io, rig.port(), pair32(5, 16384), limits());
  const Clock clock;
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, [](double) {},
                        [&](const auto&) { return driver.encoders().has_value(); }));
  auto go = [&](double) { driver.command({3, -2}); };
  // 3 rad/s = 7823 counts/s and 2 rad/s = 5215: both counters pass 2^31 within 0.7 s of motion.
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, go, [&](const auto& st) {
    return counts_between(start, st.at("counts_l")) > 8000 &&
           counts_between(start, st.at("counts_r")) > 6000;
  }));
  auto s = rig.slave.status();
  EXPECT_DOUBLE_EQ(s["sp_rpm_l"], 28.65);  // 3 rad/s in 0.01 rpm
  EXPECT_DOUBLE_EQ(s["sp_rpm_r"], 19.10);  // -2 rad/s on the mirrored motor
  driver.stop();
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, [](double) {}, [&](const auto& st) {
    return st.at("rpm_l") == 0 && st.at("rpm_r") == 0 &&
           std::abs(driver.encoders()->left_rad -
                    counts_between(start, st.at("counts_l")) * rad_per_count) < 1e-9;
  }));
  s = rig.slave.status();
  const auto r = driver.encoders();
  ASSERT_TRUE(r);
  expect_angles_match(*r, s, start, rad_per_count, 1, -1);
  EXPECT_NEAR(r->left_rad, kTwoPi * s["cmd_rev_l"], 3 * rad_per_count);
  EXPECT_NEAR(r->right_rad, -kTwoPi * s["cmd_rev_r"], 3 * rad_per_count);
  EXPECT_EQ(driver.modbus_counters().encoder_wraps, 2u);
  EXPECT_EQ(driver.modbus_counters().encoder_resets, 0u);
  EXPECT_EQ(driver.fault(), "");
  EXPECT_EQ(driver.counters().commands_failed, 0u);
}

TEST(MotorModbus, Fc06WritesEachWheelOnItsOwn) {
  Rig rig("fc06", {"--map", "dual16", "--unit", "7", "--watchdog-ms", "1000"});
  ASSERT_TRUE(rig.ok);
  boost::asio::io_context io;
  auto map = dual16(7);
  map.write_function = ModbusWriteFunction::write_single;
  ModbusMotorDriver driver(io, rig.port(), map, limits());
  const Clock clock;
  auto go = [&](double) { driver.command({1.5, -4}); };
  run_loop(io, driver, clock, 0.4, go);
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, go, [](const auto& st) {
    return st.at("fed_l") == 1 && st.at("fed_r") == 1;
  }));
  ::usleep(200000);  // the request in flight lands and the status file (every 20 ms) catches up
  const auto s = rig.slave.status();
  EXPECT_EQ(s.at("enabled"), 1);
  EXPECT_DOUBLE_EQ(s.at("sp_rpm_l"), 14.3);  // 1.5 rad/s = 14.324 rpm
  EXPECT_DOUBLE_EQ(s.at("sp_rpm_r"), 38.2);  // -4 rad/s mirrored = 38.197 rpm
  // one FC06 write per wheel and set-point, each counted
  EXPECT_EQ(s.at("writes"), static_cast<double>(driver.counters().commands_sent +
                                                driver.modbus_counters().control_writes));
  EXPECT_GT(driver.counters().commands_sent, 10u);
  EXPECT_EQ(driver.counters().commands_failed, 0u);
  EXPECT_EQ(driver.fault(), "");
}

TEST(MotorModbus, KilledDriverProcessLetsTheDriveWatchdogStopTheWheels) {
  constexpr double kWatchdogS = 1.0;
  Rig rig("kill", {"--map", "dual16", "--unit", "2", "--watchdog-ms", "1000"});
  ASSERT_TRUE(rig.ok);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // the robot runtime: drives forward until killed
    boost::asio::io_context io;
    ModbusMotorDriver driver(io, rig.port(), dual16(2), limits());
    const Clock clock;
    run_loop(io, driver, clock, 60, [&](double) { driver.command({6, 6}); });
    ::_exit(0);
  }
  const double rpm6 = 57.3;  // 6 rad/s = 57.296 rpm, in 0.1 rpm
  const double up = wait_status(
      rig.slave, [&](const auto& s) { return s.at("rpm_l") == rpm6 && s.at("rpm_r") == -rpm6; },
      10.0);
  EXPECT_GE(up, 0) << "the wheels never reached speed";
  ::usleep(500000);  // half a second at speed: the set-point writes keep the watchdog fed
  EXPECT_EQ(rig.slave.status().at("trips"), 0);
  const Clock since_kill;
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  const double stopped = wait_status(
      rig.slave, [](const auto& s) { return s.at("rpm_l") == 0 && s.at("rpm_r") == 0; }, 10.0);
  ASSERT_GE(stopped, 0) << "the wheels never stopped";
  const auto s = rig.slave.status();
  EXPECT_EQ(s.at("trips"), 2);  // one watchdog per motor
  // On the slave's clock: W after the last write, then the ramp down (57.3 rpm at 600 rpm/s).
  const double ramp_s = rpm6 / 600;
  EXPECT_NEAR(s.at("stop_gap_ms"), 1000 * (kWatchdogS + ramp_s), 1.0);
  // On the wall clock: the last write was at most one control period before the kill; 1 s of
  // margin for a loaded machine (the status file is rewritten every 20 ms).
  EXPECT_LT(stopped, kWatchdogS + ramp_s + 0.02 + 1.0);
  EXPECT_GT(since_kill.now_s(), kWatchdogS);
}

TEST(MotorModbus, CommandTimeoutZeroesTheWheelsFromTheDriver) {
  Rig rig("timeout", {"--map", "dual16", "--unit", "4", "--watchdog-ms", "1000"});
  ASSERT_TRUE(rig.ok);
  boost::asio::io_context io;
  auto map = dual16(4);
  map.command_timeout_s = 0.25;
  ModbusMotorDriver driver(io, rig.port(), map, limits());
  const Clock clock;
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, [&](double) { driver.command({4, 4}); },
                        [](const auto& st) { return st.at("rpm_l") != 0; }));
  // The motion node stops commanding but the runtime keeps polling: the driver itself writes
  // zeros after its command timeout, and keeps refreshing them (the drive's watchdog stays fed).
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, [](double) {}, [](const auto& st) {
    return st.at("sp_rpm_l") == 0 && st.at("rpm_l") == 0 && st.at("rpm_r") == 0;
  }));
  run_loop(io, driver, clock, 1.2, [](double) {});  // longer than W: zeros keep it fed
  const auto s = rig.slave.status();
  EXPECT_EQ(s.at("sp_rpm_l"), 0);
  EXPECT_EQ(s.at("rpm_l"), 0);
  EXPECT_EQ(s.at("rpm_r"), 0);
  EXPECT_EQ(s.at("trips"), 0);
  EXPECT_EQ(s.at("fed_l"), 1);
  EXPECT_EQ(driver.modbus_counters().command_timeouts, 1u);
  EXPECT_EQ(driver.fault(), "");
}

TEST(MotorModbus, SilentDriveFaultsAndClearsAndAPowerCycleIsRebased) {
  Rig rig("silent", {"--map", "dual16", "--unit", "9", "--encoder-start", "1000000",
                     "--watchdog-ms", "1000"});
  ASSERT_TRUE(rig.ok);
  boost::asio::io_context io;
  auto map = dual16(9);
  map.failures_before_fault = 3;
  map.response_timeout_s = 0.1;
  ModbusMotorDriver driver(io, rig.port(), map, limits());
  const Clock clock;
  auto forward = [&](double) { driver.command({5, 5}); };
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, forward,
                        [](const auto& st) { return st.at("rpm_l") == 47.7; }));
  ASSERT_EQ(driver.fault(), "");
  const auto readings_before = driver.counters().readings;
  // The drive goes deaf: after 3 failed requests (100 ms timeout each) fault() says why.
  rig.slave.signal(SIGSTOP);
  double fault_at = -1;
  const double t_deaf = clock.now_s();
  run_loop(io, driver, clock, 3.0, [&](double t) {
    forward(t);
    if (fault_at < 0 && !driver.fault().empty()) fault_at = t - t_deaf;
  });
  ASSERT_GE(fault_at, 0) << "no fault while the drive was silent";
  // Writes and reads alternate and are counted apart: the third failure of one kind is the
  // fifth 100 ms timeout, 0.50 s on a quiet machine; the rest is margin for a loaded one.
  EXPECT_LT(fault_at, 2.5);
  std::printf("motor fault: raised %.3f s after the drive went deaf\n", fault_at);
  EXPECT_NE(driver.fault().find("unit 9"), std::string::npos) << driver.fault();
  EXPECT_NE(driver.fault().find("timeout"), std::string::npos) << driver.fault();
  EXPECT_GT(driver.counters().reads_failed, 0u);
  EXPECT_EQ(driver.modbus_counters().faults, 1u);
  // It answers again: the first success clears the fault, the drive is re-enabled and driven.
  rig.slave.signal(SIGCONT);
  double clear_at = -1;
  const double t_back = clock.now_s();
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, [&](double t) {
    forward(t);
    if (clear_at < 0 && driver.fault().empty()) clear_at = t - t_back;
  }, [&](const auto& st) { return clear_at >= 0 && st.at("rpm_l") == 47.7; }));
  EXPECT_EQ(driver.modbus_counters().recoveries, 1u);
  EXPECT_GT(driver.counters().readings, readings_before);
  auto s = rig.slave.status();
  EXPECT_EQ(s.at("fed_l"), 1);
  // A power cycle: counters restart at 0 (a jump of -1e6 counts) and the drive comes up
  // disabled. The driver re-bases (the angle carries on) and sends enable and set-points again.
  const double before = driver.encoders()->left_rad;
  rig.slave.signal(SIGHUP);
  double max_jump = 0, last = before;
  auto watch = [&](double t) {
    forward(t);
    const double a = driver.encoders()->left_rad;
    max_jump = std::max(max_jump, std::abs(a - last));
    last = a;
  };
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, watch, [](const auto& st) {
    return st.at("resets") == 1 && st.at("enabled") == 1 && st.at("rpm_l") == 47.7;
  }));
  run_loop(io, driver, clock, 0.5, watch);
  EXPECT_EQ(driver.modbus_counters().encoder_resets, 2u);  // both wheels' counters
  // 0.1 rad per 20 ms period at 5 rad/s, a few times that when the machine is loaded; the
  // counter's reset would be a leap of 1e6 counts, 1534 rad.
  EXPECT_LT(max_jump, 5.0);
  EXPECT_GT(last, before + 1.0);  // and it kept moving: over 0.5 s at 5 rad/s after re-enabling
  EXPECT_EQ(driver.fault(), "");
}

TEST(MotorModbus, GarbageOnTheLineIsCountedAndNeverFatal) {
  // The slave glues 3 junk bytes before every 3rd answer and mangles every 7th read answer;
  // the test writes junk towards the slave through a second descriptor on the driver's end.
  Rig rig("garbage", {"--map", "dual16", "--unit", "6", "--noise-every", "3", "--drop-every",
                      "7", "--watchdog-ms", "1000"});
  ASSERT_TRUE(rig.ok);
  boost::asio::io_context io;
  auto map = dual16(6);
  map.response_timeout_s = 0.1;  // every 7th read answer is mangled: a timeout each
  ModbusMotorDriver driver(io, rig.port(), map, limits());
  const int junk_fd = ::open((rig.dir + "/b").c_str(), O_WRONLY | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(junk_fd, 0);
  const Clock clock;
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, [](double) {},
                        [&](const auto&) { return driver.encoders().has_value(); }));
  std::uint32_t lcg = 12345;
  int tick = 0;
  run_loop(io, driver, clock, 2.0, [&](double) {
    driver.command({2, 2});
    if (++tick % 5 == 0) {
      std::uint8_t junk[7];
      for (auto& b : junk) {
        lcg = lcg * 1664525u + 1013904223u;
        b = static_cast<std::uint8_t>(lcg >> 24);
      }
      ASSERT_EQ(::write(junk_fd, junk, sizeof junk), static_cast<ssize_t>(sizeof junk));
    }
  });
  ::close(junk_fd);
  driver.stop();
  ASSERT_TRUE(run_until(io, driver, clock, rig.slave, [](double) {}, [&](const auto& st) {
    return st.at("rpm_l") == 0 && st.at("rpm_r") == 0 &&
           std::abs(driver.encoders()->left_rad - st.at("counts_l") * kDual16RadPerCount) < 1e-9;
  }));
  run_loop(io, driver, clock, 0.3, [](double) {});  // clean reads: the fault (if any) clears
  const auto s = rig.slave.status();
  EXPECT_GT(s.at("garbage"), 0);   // the slave skipped the junk it received
  EXPECT_GT(s.at("noise"), 0);
  EXPECT_GT(s.at("dropped"), 0);
  EXPECT_GT(driver.bus_counters().resyncs, 0u);  // the master scanned past the glued junk
  EXPECT_GT(driver.counters().reads_failed, 0u);  // the mangled answers timed out
  EXPECT_EQ(driver.fault(), "");
  EXPECT_EQ(s.at("rpm_l"), 0);
  const auto r = driver.encoders();
  ASSERT_TRUE(r);
  expect_angles_match(*r, s, 0, kDual16RadPerCount, 1, -1);
  EXPECT_GT(r->left_rad, 3.0);  // about 2 s at 2 rad/s
}
