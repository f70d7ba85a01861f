// The rig of the Modbus motor-driver tests: a socat pty pair, motor_slave (the libmodbus slave
// that plays the drives) on one end, the driver on the other, and the slave's status file.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>

#include "../sensornet/socat.hpp"
#include "motor_modbus.hpp"

namespace motor_test {

using argonaut::tools::ModbusMotorMap;
using argonaut::tools::ModbusReadFunction;
using argonaut::tools::WordOrder;

constexpr double kTwoPi = 2 * std::numbers::pi;
inline double rpm_of(double rad_s) { return rad_s * 60 / kTwoPi; }
/// A loaded machine (a build on both cores) can keep any of the three processes of a round trip
/// (driver, socat, slave) off the CPU for tens of milliseconds: the tests give the master 0.5 s
/// where a robot would give 50 ms, and the played watchdog 1 s, unless timeouts are the subject.
constexpr double kTestResponseTimeoutS = 0.5;

/// motor_slave's "dual16" map: one unit, 16-bit 0.1 rpm set-points, control register, FC03
/// encoders high word first, 4096 counts per turn, right motor mirrored.
inline ModbusMotorMap dual16(std::uint8_t unit) {
  ModbusMotorMap m;
  m.left = {unit, 0x2010, 0x2020, 1};
  m.right = {unit, 0x2011, 0x2022, -1};
  m.setpoint_unit_rpm = 0.1;
  m.setpoint_bits = 16;
  m.control_register = 0x2000;
  m.enable_value = 1;
  m.stop_value = 2;
  m.encoder_function = ModbusReadFunction::holding;
  m.encoder_word_order = WordOrder::high_first;
  m.counts_per_rev = 4096;
  m.response_timeout_s = kTestResponseTimeoutS;
  return m;
}

/// motor_slave's "pair32" map: a unit per wheel, 32-bit 0.01 rpm set-points low word first,
/// FC04 encoders low word first; counts per turn as the slave's --cpr.
inline ModbusMotorMap pair32(std::uint8_t unit, double cpr) {
  ModbusMotorMap m;
  m.left = {unit, 0x0100, 0x0200, 1};
  m.right = {static_cast<std::uint8_t>(unit + 1), 0x0100, 0x0200, -1};
  m.setpoint_unit_rpm = 0.01;
  m.setpoint_bits = 32;
  m.setpoint_word_order = WordOrder::low_first;
  m.encoder_function = ModbusReadFunction::input;
  m.encoder_word_order = WordOrder::low_first;
  m.counts_per_rev = cpr;
  m.response_timeout_s = kTestResponseTimeoutS;
  return m;
}

/// motor_slave as a child process, and its status file.
class Slave {
 public:
  Slave(std::string tty, std::string status_file, std::vector<std::string> args)
      : tty_(std::move(tty)), status_(std::move(status_file)), args_(std::move(args)) {}
  ~Slave() { kill(); }
  bool start() {
    std::filesystem::remove(status_);
    pid_ = ::fork();
    if (pid_ == 0) {
      std::vector<std::string> a = {MOTOR_SLAVE, "--path", tty_, "--status", status_, "--quiet"};
      a.insert(a.end(), args_.begin(), args_.end());
      std::vector<char*> argv;
      for (auto& s : a) argv.push_back(s.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    for (int i = 0; i < 1000; ++i) {  // up to 10 s on a loaded machine
      if (std::filesystem::exists(status_)) return true;
      ::usleep(10000);
    }
    return false;
  }
  void signal(int sig) const {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  void kill() {
    if (pid_ > 0) {
      ::kill(pid_, SIGCONT);
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  /// The latest status line as key -> value (empty if unreadable).
  [[nodiscard]] std::map<std::string, double> status() const {
    std::map<std::string, double> out;
    std::ifstream in(status_);
    std::string kv;
    while (in >> kv) {
      const auto eq = kv.find('=');
      if (eq != std::string::npos) out[kv.substr(0, eq)] = std::stod(kv.substr(eq + 1));
    }
    return out;
  }

 private:
  std::string tty_, status_;
  std::vector<std::string> args_;
  pid_t pid_ = -1;
};

/// Steady seconds since the rig was made: the caller's clock handed to poll().
class Clock {
 public:
  [[nodiscard]] double now_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

/// The control loop a robot runs: a timer on the io_context calls tick(now) and poll(now) every
/// period, so the driver runs inside the io_context's handlers (where Asio recycles its handler
/// memory), as it does in the runtime.
template <class Driver, class Tick>
struct LoopStep {
  boost::asio::steady_timer* timer;
  Driver* driver;
  const Clock* clock;
  Tick* tick;
  double end_s, period_s;
  void operator()(const boost::system::error_code& ec) const {
    if (ec || clock->now_s() >= end_s) return;
    (*tick)(clock->now_s());
    driver->poll(clock->now_s());
    timer->expires_after(std::chrono::microseconds(static_cast<long>(period_s * 1e6)));
    timer->async_wait(*this);
  }
};

template <class Driver, class Tick>
void run_loop(boost::asio::io_context& io, Driver& driver, const Clock& clock, double seconds,
              Tick&& tick, double period_s = 0.02) {
  boost::asio::steady_timer timer(io);
  auto t = tick;
  const LoopStep<Driver, decltype(t)> step{&timer, &driver, &clock, &t, clock.now_s() + seconds,
                                           period_s};
  timer.expires_after(std::chrono::seconds(0));
  timer.async_wait(step);
  io.run_for(std::chrono::microseconds(static_cast<long>(seconds * 1e6)));
  timer.cancel();
  io.poll();  // the cancelled wait's handler, so that nothing of this loop outlives it
}

/// Runs the loop in 0.1 s pieces until pred(status) holds or `limit_s` passed; true if it held.
/// Waiting for a state, not a fixed time, keeps the tests right on a loaded machine.
template <class Driver, class Tick, class Pred>
bool run_until(boost::asio::io_context& io, Driver& driver, const Clock& clock, const Slave& slave,
               Tick&& tick, Pred&& pred, double limit_s = 10.0) {
  const double end = clock.now_s() + limit_s;
  while (clock.now_s() < end) {
    run_loop(io, driver, clock, 0.1, tick);
    const auto s = slave.status();
    if (!s.empty() && pred(s)) return true;
  }
  return false;
}

/// Polls `pred` (on the slave's status) every 10 ms for up to `limit_s`; returns the seconds
/// it took, or a negative number if it never held.
template <class Pred>
double wait_status(const Slave& slave, Pred&& pred, double limit_s) {
  const Clock c;
  while (c.now_s() < limit_s) {
    const auto s = slave.status();
    if (!s.empty() && pred(s)) return c.now_s();
    ::usleep(10000);
  }
  return -1;
}

/// A counter difference (the slave's counters wrap at 32 bits).
inline double counts_between(double from, double to) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(static_cast<std::int64_t>(to)) -
                                   static_cast<std::uint32_t>(static_cast<std::int64_t>(from)));
}

}  // namespace motor_test
