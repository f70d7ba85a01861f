// ModbusMotorDriver's own code allocates nothing once constructed, counted by the process-wide
// malloc hooks (tests/support/alloc_hooks.hpp), which see operator new and Asio's handler memory,
// during a control loop against motor_slave.
//
// The real bound, and why: each request the driver hands to sensornet's ModbusRtuMaster starts
// Asio operations (the response timeout's wait, the write, the re-armed read). Asio takes their
// handler memory from a per-thread recycling cache of two blocks (Boost 1.81's default), and with
// three or four operations outstanding, of two sizes, it misses and mallocs: measured about two
// allocations per request. That is the master's (sensornet's) and is bounded here by three per
// request sent; the driver's calls that start no request must allocate nothing at all, and the
// driver's callbacks (a lambda capturing `this`, stored inside std::function) add nothing.
#include <gtest/gtest.h>

#include <cstdio>

#include "alloc_hooks.hpp"
#include "motor_sim.hpp"
#include "motor_test_rig.hpp"

using namespace motor_test;
using argonaut::tools::MotorDriverCounters;

TEST(MotorAlloc, ModbusDriverControlLoopAllocatesNothing) {
  const std::string dir = "/tmp/motor_alloc_" + std::to_string(::getpid());
  sensornet_test::Socat socat(dir);
  ASSERT_TRUE(socat.start());
  Slave slave(dir + "/a", dir + "/status", {"--map", "dual16", "--unit", "1"});
  ASSERT_TRUE(slave.start());
  boost::asio::io_context io;
  argonaut::sensornet::ModbusConfig port;
  port.path = dir + "/b";
  port.baud = 115200;
  argonaut::motion::WheelLimits limits;
  argonaut::tools::ModbusMotorDriver driver(io, port, dual16(1), limits);
  const Clock clock;
  int tick = 0;
  std::size_t before = 0, last = 0;
  MotorDriverCounters at_start{};
  std::uint64_t frames_at_start = 0;
  // Measured between ticks of the loop, inside the io_context (as the runtime calls the driver),
  // after half a second of warm-up: Asio recycles its handler memory from then on.
  run_loop(io, driver, clock, 1.5, [&](double t) {
    driver.command({3, 3 + 0.01 * (tick % 7)});  // a new set-point every period
    if (++tick % 25 == 0) driver.stop();
    if (t < 0.5) return;
    last = argonaut::test::allocation_calls();
    if (before == 0) {
      before = last;
      at_start = driver.counters();
      frames_at_start = driver.bus_counters().frames_tx;
    }
  });
  ASSERT_GT(before, 0u);
  const auto frames = driver.bus_counters().frames_tx;
  EXPECT_LE(last - before, 3 * (frames - frames_at_start));
  std::printf("motor alloc: %zu allocations (all Asio handler memory) for %llu requests\n",
              last - before, static_cast<unsigned long long>(frames - frames_at_start));
  // and the loop did run: encoders read, set-points written, faults none
  EXPECT_GT(driver.counters().readings, at_start.readings + 10);
  EXPECT_GT(driver.counters().commands_sent, at_start.commands_sent + 10);
  EXPECT_EQ(driver.fault(), "");
  // Calls that start no request: command() and stop() while one is in flight (they only queue),
  // poll() with nothing due, and the read-outs. None allocates.
  std::size_t queued_calls = 0, no_request_allocs = 0;
  run_loop(io, driver, clock, 0.3, [&](double t) {
    driver.command({2, 2});  // goes on the line at once: what follows queues behind it
    const std::size_t a0 = argonaut::test::allocation_calls();
    const auto f0 = driver.bus_counters().frames_tx;
    for (int i = 0; i < 20; ++i) {
      driver.command({1, 1});
      driver.stop();
      driver.poll(t);
      if (driver.encoders()->t_s > t || driver.counters().stops == 0) ADD_FAILURE();
    }
    // only when everything above was queued behind a request already on the line
    if (driver.bus_counters().frames_tx == f0 && f0 > 0) {
      ++queued_calls;
      no_request_allocs += argonaut::test::allocation_calls() - a0;
    }
  });
  EXPECT_GT(queued_calls, 3u);
  EXPECT_EQ(no_request_allocs, 0u);
  slave.kill();
  socat.kill();
  std::filesystem::remove_all(dir);
}

TEST(MotorAlloc, SimDriverAllocatesNothing) {
  argonaut::tools::SimMotorDriver sim;
  sim.poll(0);
  const std::size_t before = argonaut::test::allocation_calls();
  for (int i = 1; i <= 1000; ++i) {
    sim.command({1, 2});
    sim.poll(0.01 * i);
    if (sim.encoders()->left_rad < 0) sim.stop();
  }
  EXPECT_EQ(argonaut::test::allocation_calls() - before, 0u);
}
