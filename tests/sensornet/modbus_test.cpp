// Modbus RTU with libmodbus as the real peer in both roles, over socat pty pairs; exception
// codes, timeouts, and resynchronisation after garbage on a paced line.
#include <gtest/gtest.h>
#include <modbus.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include "argonaut/sensornet.hpp"

using namespace argonaut::sensornet;
using namespace std::chrono_literals;

namespace {
class SocatPair {
 public:
  SocatPair()
      : dir_("/tmp/sensornet_modbus_" + std::to_string(::getpid()) + "_" +
             std::to_string(counter_++)) {
    std::filesystem::create_directories(dir_);
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string la = "pty,raw,echo=0,link=" + a(), lb = "pty,raw,echo=0,link=" + b();
      ::execlp("socat", "socat", la.c_str(), lb.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    for (int i = 0; i < 400 && !(std::filesystem::exists(a()) && std::filesystem::exists(b())); ++i)
      ::usleep(5000);
  }
  ~SocatPair() {
    ::kill(pid_, SIGTERM);
    ::waitpid(pid_, nullptr, 0);
    std::filesystem::remove_all(dir_);
  }
  bool ok() const { return std::filesystem::exists(a()) && std::filesystem::exists(b()); }
  std::string a() const { return dir_ + "/a"; }
  std::string b() const { return dir_ + "/b"; }

 private:
  static inline int counter_ = 0;
  std::string dir_;
  pid_t pid_ = -1;
};

template <class Pred>
bool run_until(boost::asio::io_context& io, Pred pred, std::chrono::milliseconds limit = 3000ms) {
  const auto end = Clock::now() + limit;
  while (!pred() && Clock::now() < end) io.run_for(1ms);
  return pred();
}
}  // namespace

TEST(Modbus, T35) {
  EXPECT_EQ(modbus_t35(9600).count(), 4010);
  EXPECT_EQ(modbus_t35(19200).count(), 2005);
  EXPECT_EQ(modbus_t35(115200).count(), 1750);
}

TEST(Modbus, OurSlaveServesLibmodbusMaster) {
  SocatPair pair;
  ASSERT_TRUE(pair.ok());
  boost::asio::io_context io;
  RegisterBank bank(32, 8);
  for (std::uint16_t i = 0; i < 32; ++i) bank.holding()[i] = static_cast<std::uint16_t>(100 + i);
  for (std::uint16_t i = 0; i < 8; ++i) bank.input()[i] = static_cast<std::uint16_t>(7000 + i);
  int writes = 0;
  bank.on_write = [&](std::uint16_t, std::uint16_t n) { writes += n; };
  ModbusConfig c;
  c.path = pair.a();
  c.baud = 115200;
  c.unit = 17;
  ModbusRtuSlave slave(io, c, bank);
  slave.start();
  std::atomic<bool> done{false};
  std::atomic<int> failures{0};
  std::string log;
  std::thread master([&] {
    modbus_t* ctx = modbus_new_rtu(pair.b().c_str(), 115200, 'N', 8, 1);
    auto expect = [&](bool ok, const char* what) {
      if (!ok) {
        ++failures;
        log += std::string(what) + ": " + modbus_strerror(errno) + "\n";
      }
    };
    expect(ctx && modbus_connect(ctx) == 0, "connect");
    modbus_set_slave(ctx, 17);
    modbus_set_response_timeout(ctx, 0, 500000);
    std::uint16_t r[32] = {};
    expect(modbus_read_registers(ctx, 0, 32, r) == 32 && r[0] == 100 && r[31] == 131,
           "read holding");
    expect(modbus_read_input_registers(ctx, 2, 3, r) == 3 && r[0] == 7002 && r[2] == 7004,
           "read input");
    expect(modbus_write_register(ctx, 5, 0xBEEF) == 1, "write single");
    const std::uint16_t vals[3] = {1, 2, 3};
    expect(modbus_write_registers(ctx, 10, 3, vals) == 3, "write multiple");
    expect(modbus_read_registers(ctx, 5, 1, r) == 1 && r[0] == 0xBEEF, "read back");
    expect(modbus_read_registers(ctx, 30, 5, r) == -1 && errno == EMBXILADD, "exception 2");
    expect(modbus_read_registers(ctx, 0, 126, r) == -1, "too many registers refused");
    std::uint8_t bits[8];
    expect(modbus_read_bits(ctx, 0, 8, bits) == -1 && errno == EMBXILFUN, "exception 1");
    modbus_set_slave(ctx, 18);  // another unit: our slave stays silent -> libmodbus times out
    modbus_set_response_timeout(ctx, 0, 50000);
    expect(modbus_read_registers(ctx, 0, 1, r) == -1 && errno == ETIMEDOUT, "other unit silent");
    modbus_close(ctx);
    modbus_free(ctx);
    done = true;
  });
  ASSERT_TRUE(run_until(
      io, [&] { return done.load(); }, 10000ms));
  master.join();
  EXPECT_EQ(failures.load(), 0) << log;
  EXPECT_EQ(bank.holding()[10], 1);
  EXPECT_EQ(bank.holding()[12], 3);
  EXPECT_EQ(writes, 4);
  EXPECT_GE(slave.counters().exceptions, 2u);
  EXPECT_GE(slave.counters().other_unit, 1u);
}

TEST(Modbus, OurMasterPollsLibmodbusSlave) {
  SocatPair pair;
  ASSERT_TRUE(pair.ok());
  std::atomic<bool> stop{false}, ready{false};
  std::thread slave([&] {
    modbus_t* ctx = modbus_new_rtu(pair.a().c_str(), 115200, 'N', 8, 1);
    modbus_mapping_t* map = modbus_mapping_new(0, 0, 16, 4);
    for (int i = 0; i < 16; ++i) map->tab_registers[i] = static_cast<std::uint16_t>(500 + i);
    for (int i = 0; i < 4; ++i) map->tab_input_registers[i] = static_cast<std::uint16_t>(900 + i);
    modbus_set_slave(ctx, 5);
    modbus_connect(ctx);
    modbus_set_indication_timeout(ctx, 0, 50000);
    ready = true;
    std::uint8_t q[MODBUS_RTU_MAX_ADU_LENGTH];
    while (!stop) {
      const int rc = modbus_receive(ctx, q);
      if (rc > 0) modbus_reply(ctx, q, rc, map);
    }
    modbus_mapping_free(map);
    modbus_close(ctx);
    modbus_free(ctx);
  });
  while (!ready) std::this_thread::sleep_for(1ms);
  boost::asio::io_context io;
  ModbusConfig c;
  c.path = pair.b();
  c.baud = 115200;
  c.response_timeout = 100ms;
  ModbusRtuMaster master(io, c);
  master.start();
  std::vector<std::uint16_t> got;
  std::error_code last;
  bool done = false;
  auto cb = [&](std::error_code ec, std::span<const std::uint16_t> r) {
    last = ec;
    got.assign(r.begin(), r.end());
    done = true;
  };
  auto wait = [&] {
    const bool ok = run_until(io, [&] { return done; });
    done = false;
    return ok;
  };
  ASSERT_FALSE(master.read_holding(5, 0, 16, cb));
  EXPECT_EQ(master.read_holding(5, 0, 1, cb), errc::busy);
  ASSERT_TRUE(wait());
  EXPECT_FALSE(last) << last.message();
  ASSERT_EQ(got.size(), 16u);
  EXPECT_EQ(got[15], 515);
  ASSERT_FALSE(master.read_input(5, 1, 2, cb));
  ASSERT_TRUE(wait());
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], 901);
  ASSERT_FALSE(master.write_single(5, 3, 4242, cb));
  ASSERT_TRUE(wait());
  EXPECT_FALSE(last);
  const std::uint16_t vals[2] = {11, 12};
  ASSERT_FALSE(master.write_multiple(5, 6, vals, cb));
  ASSERT_TRUE(wait());
  EXPECT_FALSE(last);
  ASSERT_FALSE(master.read_holding(5, 3, 5, cb));
  ASSERT_TRUE(wait());
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(got[0], 4242);
  EXPECT_EQ(got[3], 11);
  EXPECT_EQ(got[4], 12);
  ASSERT_FALSE(master.read_holding(5, 14, 4, cb));  // beyond libmodbus' mapping
  ASSERT_TRUE(wait());
  EXPECT_EQ(last, errc::modbus_illegal_address);
  ASSERT_FALSE(master.read_holding(9, 0, 1, cb));  // nobody answers unit 9
  ASSERT_TRUE(wait());
  EXPECT_EQ(last, errc::timeout);
  EXPECT_EQ(master.counters().timeouts, 1u);
  EXPECT_EQ(master.read_holding(5, 0, 0, cb), errc::bad_config);
  stop = true;
  slave.join();
}

TEST(Modbus, PacedLineResyncAfterGarbageWithinT35) {
  // 9600 baud paced line on a kernel pty: t3.5 = 4.01 ms.
  boost::asio::io_context io;
  Pty p = Pty::open();
  RegisterBank bank(4, 0);
  bank.holding()[0] = 0x1234;
  ModbusConfig cs, cm;
  cs.fd = p.slave;
  cs.baud = 9600;
  cs.pace_baud = 9600;
  cs.unit = 1;
  cm.fd = p.master;
  cm.baud = 9600;
  cm.pace_baud = 9600;
  cm.response_timeout = 50ms;
  ModbusRtuSlave slave(io, cs, bank);
  ModbusRtuMaster master(io, cm);
  slave.start();
  master.start();
  std::error_code last;
  std::vector<std::uint16_t> got;
  bool done = false;
  auto cb = [&](std::error_code ec, std::span<const std::uint16_t> r) {
    last = ec;
    got.assign(r.begin(), r.end());
    done = true;
  };
  for (int trial = 0; trial < 3; ++trial) {
    // A truncated request (5 of 8 bytes) followed by garbage, written straight onto the line.
    const std::uint8_t junk[] = {0x01, 0x03, 0x00, 0x00, 0x00, 0xA5, 0x5A, 0xFF};
    ASSERT_EQ(::write(p.master, junk, trial == 2 ? 5 : sizeof junk), trial == 2 ? 5 : 8);
    // 8 bytes at 9600 baud take 8.3 ms on a real line; then wait t3.5 (plus 10 % margin).
    const auto settle = std::chrono::microseconds(8 * 1042) + modbus_t35(9600) * 11 / 10;
    io.run_for(std::chrono::duration_cast<std::chrono::milliseconds>(settle) + 1ms);
    done = false;
    ASSERT_FALSE(master.read_holding(1, 0, 1, cb));
    ASSERT_TRUE(run_until(io, [&] { return done; }));
    EXPECT_FALSE(last) << "trial " << trial << ": " << last.message();
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0], 0x1234);
  }
  // Each bad frame is either discarded at the silence or skipped by the scan: always counted.
  EXPECT_EQ(slave.counters().crc_errors + slave.counters().resyncs, 3u);
  EXPECT_EQ(slave.counters().frames_rx, 3u);
  const auto resyncs_before = slave.counters().resyncs;
  // Garbage glued to the front of a request (no silence in between) is skipped by the scan.
  const std::uint8_t glue[] = {0x55, 0x66};
  ASSERT_EQ(::write(p.master, glue, 2), 2);
  done = false;
  ASSERT_FALSE(master.read_holding(1, 0, 1, cb));
  ASSERT_TRUE(run_until(io, [&] { return done; }));
  EXPECT_FALSE(last);
  EXPECT_EQ(slave.counters().resyncs, resyncs_before + 1);
}

TEST(Modbus, BadConfigIsAClearError) {
  boost::asio::io_context io;
  RegisterBank bank(1, 1);
  ModbusConfig c;
  c.path = "/nonexistent/ttyS9";
  EXPECT_THROW(ModbusRtuSlave(io, c, bank), std::system_error);
  EXPECT_THROW(ModbusRtuMaster(io, c), std::system_error);
  c.unit = 0;
  EXPECT_THROW(ModbusRtuSlave(io, c, bank), std::invalid_argument);
  ModbusConfig none;
  EXPECT_THROW(ModbusRtuMaster(io, none), std::invalid_argument);
}
