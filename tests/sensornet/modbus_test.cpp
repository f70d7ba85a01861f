// Modbus RTU with libmodbus as the real peer in both roles, over socat pty pairs; exception
// codes, timeouts, and resynchronisation after garbage on a paced line.
#include <gtest/gtest.h>
#include <modbus.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <sys/socket.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <thread>

#include "argonaut/sensornet.hpp"
#include "socat.hpp"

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

namespace {
std::vector<std::byte> with_crc(std::initializer_list<int> body) {
  std::vector<std::byte> f;
  for (const int b : body) f.push_back(static_cast<std::byte>(b));
  const std::uint16_t c = crc16_modbus(f);
  f.push_back(static_cast<std::byte>(c & 0xFF));
  f.push_back(static_cast<std::byte>(c >> 8));
  return f;
}
}  // namespace

// Before: an FC16 reply echoing the wrong quantity was accepted (FC06 too); libmodbus rejects
// it. Every echoed field is checked now; the replies are fed to the master's parser, as the read
// handler does.
TEST(Modbus, MasterChecksEveryEchoedField) {
  boost::asio::io_context io;
  Pty p = Pty::open();
  ModbusConfig c;
  c.fd = p.master;
  c.baud = 0;
  ModbusRtuMaster master(io, c);
  master.start();
  std::error_code last;
  std::vector<std::uint16_t> got;
  int calls = 0;
  auto cb = [&](std::error_code ec, std::span<const std::uint16_t> r) {
    last = ec;
    got.assign(r.begin(), r.end());
    ++calls;
  };
  const std::uint16_t vals[3] = {1, 2, 3};
  struct Case {
    const char* what;
    std::function<std::error_code()> request;
    std::vector<std::byte> reply;
    bool ok;
  };
  const std::vector<Case> cases = {
      {"FC16 right", [&] { return master.write_multiple(4, 0x0102, vals, cb); },
       with_crc({4, 0x10, 0x01, 0x02, 0x00, 0x03}), true},
      {"FC16 wrong quantity", [&] { return master.write_multiple(4, 0x0102, vals, cb); },
       with_crc({4, 0x10, 0x01, 0x02, 0x00, 0x02}), false},
      {"FC16 wrong address", [&] { return master.write_multiple(4, 0x0102, vals, cb); },
       with_crc({4, 0x10, 0x01, 0x03, 0x00, 0x03}), false},
      {"FC06 right", [&] { return master.write_single(4, 0x0010, 0xBEEF, cb); },
       with_crc({4, 0x06, 0x00, 0x10, 0xBE, 0xEF}), true},
      {"FC06 wrong value", [&] { return master.write_single(4, 0x0010, 0xBEEF, cb); },
       with_crc({4, 0x06, 0x00, 0x10, 0xBE, 0xEE}), false},
      {"FC06 wrong address", [&] { return master.write_single(4, 0x0010, 0xBEEF, cb); },
       with_crc({4, 0x06, 0x00, 0x11, 0xBE, 0xEF}), false},
      {"FC03 right", [&] { return master.read_holding(4, 0, 2, cb); },
       with_crc({4, 0x03, 4, 0, 7, 0, 8}), true},
      {"FC03 wrong byte count", [&] { return master.read_holding(4, 0, 2, cb); },
       with_crc({4, 0x03, 2, 0, 7}), false},
      {"FC04 wrong byte count", [&] { return master.read_input(4, 0, 1, cb); },
       with_crc({4, 0x04, 4, 0, 7, 0, 8}), false},
  };
  std::uint64_t bad = 0;
  for (const auto& k : cases) {
    calls = 0;
    ASSERT_FALSE(k.request()) << k.what;
    master.feed(k.reply);
    ASSERT_EQ(calls, 1) << k.what;
    if (k.ok) {
      EXPECT_FALSE(last) << k.what << ": " << last.message();
    } else {
      EXPECT_EQ(last, errc::modbus_bad_response) << k.what;
      ++bad;
    }
  }
  EXPECT_EQ(master.counters().bad_responses, bad);
}

// ModbusLineTime's arithmetic on exact times: (q + p) x 11 / baud + 2 x t3.5 + turnaround.
TEST(Modbus, LineTimeArithmeticOnExactTimes) {
  using detail::ModbusLineTime;
  ModbusLineTime fast(115200, 300us);
  EXPECT_EQ(fast.t35(), 1750us);
  // 8 + 25 bytes (FC03, 10 registers): 33 x 11 bits = 363 bits / 115200 = 3 151 041.67 ns -> up.
  EXPECT_EQ(fast.chars(33), std::chrono::nanoseconds(3'151'042));
  EXPECT_EQ(fast.transaction(8, 25), std::chrono::nanoseconds(3'151'042) + 3500us + 300us);
  const Clock::time_point t0{std::chrono::seconds(5)};
  EXPECT_EQ(fast.request_start(t0), t0);  // an idle line: now
  const Clock::time_point end = fast.reply_end(t0, 8, 25);
  EXPECT_EQ(end, t0 + std::chrono::nanoseconds(3'151'042) + 1750us + 300us);
  fast.finished(end);
  EXPECT_EQ(fast.request_start(t0), end + 1750us);  // silent t3.5 after the reply
  EXPECT_EQ(fast.request_start(end + 1s), end + 1s);
  EXPECT_EQ(fast.reply_end_after(t0, 8), t0 + 1750us + 300us + fast.chars(8));
  // Below 19200 baud t3.5 is 3.5 characters: at 9600, 38.5 bits = 4010 us (modbus_t35).
  ModbusLineTime slow(9600, 0us);
  EXPECT_EQ(slow.t35(), 4010us);
  EXPECT_EQ(slow.chars(1), std::chrono::nanoseconds(1'145'834));  // 11 bits / 9600, rounded up
  EXPECT_THROW(ModbusLineTime(0, 0us), std::invalid_argument);
}

// The paced master hands a reply over when its last byte would have arrived on the line, on the
// injected clock: not a nanosecond before.
TEST(Modbus, PacedMasterHoldsTheReplyUntilItsLineTime) {
  boost::asio::io_context io;
  Pty p = Pty::open();
  ManualClock clock;
  ModbusConfig c;
  c.fd = p.master;
  c.baud = 0;
  c.pace_baud = 115200;
  c.turnaround = 500us;
  c.clock = &clock;
  c.response_timeout = 10s;
  ModbusRtuMaster master(io, c);
  master.start();
  int calls = 0;
  std::error_code last;
  auto cb = [&](std::error_code ec, std::span<const std::uint16_t>) {
    last = ec;
    ++calls;
  };
  const detail::ModbusLineTime line(115200, 500us);
  const Clock::time_point t0 = clock.now();
  ASSERT_FALSE(master.read_holding(4, 0, 2, cb));
  master.feed(with_crc({4, 0x03, 4, 0, 7, 0, 8}));  // 9 bytes, arrived at once on the pty
  const Clock::time_point due = line.reply_end(t0, 8, 9);
  clock.set(due - 1ns);
  io.run_for(10ms);
  EXPECT_EQ(calls, 0);
  clock.set(due);
  for (int i = 0; i < 100 && calls == 0; ++i) io.run_for(1ms);
  EXPECT_EQ(calls, 1);
  EXPECT_FALSE(last);
  // The next request is counted on the line from t3.5 of silence after that reply.
  calls = 0;
  ASSERT_FALSE(master.write_single(4, 1, 2, cb));
  master.feed(with_crc({4, 0x06, 0, 1, 0, 2}));
  const Clock::time_point due2 = line.reply_end(due + 1750us, 8, 8);
  clock.set(due2 - 1ns);
  io.run_for(10ms);
  EXPECT_EQ(calls, 0);
  clock.set(due2);
  for (int i = 0; i < 100 && calls == 0; ++i) io.run_for(1ms);
  EXPECT_EQ(calls, 1);
  EXPECT_FALSE(last);
}

// An adopted descriptor whose other side closes: an end of file, reported as such (not
// "No such file or directory"), the request in flight ends with it, later requests are refused
// at once (no timeout after timeout), and an adopted fd is not reopened.
TEST(Modbus, EndOfFileIsReportedAsEofNotAsENOENT) {
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv), 0);
  boost::asio::io_context io;
  ModbusConfig c;
  c.fd = sv[0];
  c.baud = 0;
  ModbusRtuMaster master(io, c);
  std::vector<std::pair<LinkState, std::error_code>> states;
  master.on_state([&](LinkState s, std::error_code ec) { states.emplace_back(s, ec); });
  master.start();
  std::error_code last;
  bool done = false;
  ASSERT_FALSE(
      master.read_holding(1, 0, 1, [&](std::error_code ec, std::span<const std::uint16_t>) {
        last = ec;
        done = true;
      }));
  io.run_for(10ms);
  std::array<char, 64> req{};
  EXPECT_EQ(::read(sv[1], req.data(), req.size()), 8);  // read first: unread data would be a reset
  ::close(sv[1]);
  ASSERT_TRUE(run_until(
      io, [&] { return done; }, 2000ms));
  EXPECT_EQ(last, errc::eof) << last.message();
  EXPECT_NE(last.message().find("end of file"), std::string::npos) << last.message();
  EXPECT_EQ(master.state(), LinkState::down);
  EXPECT_EQ(master.last_error(), errc::eof);
  ASSERT_EQ(states.size(), 1u);
  EXPECT_EQ(states[0].first, LinkState::down);
  EXPECT_EQ(master.read_holding(1, 0, 1, [](std::error_code, std::span<const std::uint16_t>) {}),
            errc::link_down);
  EXPECT_EQ(master.counters().refused_down, 1u);
  EXPECT_EQ(master.counters().timeouts, 0u);
  EXPECT_EQ(master.counters().disconnects, 1u);
}

// Before: after a replug the slave kept running but never answered again (0 of 60), and the
// master timed out forever. Both reopen their path, report it, and 60 of 60 are answered after.
TEST(Modbus, SlaveAndMasterReopenTheirPortAfterAReplug) {
  if (!sensornet_test::have_socat()) {
    const char* ci = std::getenv("CI");
    if (ci && std::string(ci) == "true") FAIL() << "socat not installed (CI=true: no skips)";
    GTEST_SKIP() << "socat not installed";
  }
  sensornet_test::Socat socat("/tmp/sensornet_modbus_replug_" + std::to_string(::getpid()));
  ASSERT_TRUE(socat.start());
  boost::asio::io_context io;
  RegisterBank bank(4, 0);
  bank.holding()[2] = 0x4242;
  ModbusConfig cs, cm;
  cs.path = socat.a();
  cs.baud = 115200;
  cs.unit = 3;
  cm.path = socat.b();
  cm.baud = 115200;
  cm.response_timeout = 100ms;
  ModbusRtuSlave slave(io, cs, bank);
  ModbusRtuMaster master(io, cm);
  int slave_down = 0, slave_up = 0, master_down = 0, master_up = 0;
  slave.on_state(
      [&](LinkState s, std::error_code) { ++(s == LinkState::up ? slave_up : slave_down); });
  master.on_state(
      [&](LinkState s, std::error_code) { ++(s == LinkState::up ? master_up : master_down); });
  slave.start();
  master.start();
  auto transactions = [&](int n) {
    int ok = 0;
    for (int i = 0; i < n; ++i) {
      bool done = false;
      std::error_code last;
      std::uint16_t value = 0;
      if (master.read_holding(3, 2, 1, [&](std::error_code ec, std::span<const std::uint16_t> r) {
            last = ec;
            if (!r.empty()) value = r[0];
            done = true;
          }))
        continue;
      if (run_until(
              io, [&] { return done; }, 2000ms) &&
          !last && value == 0x4242)
        ++ok;
    }
    return ok;
  };
  EXPECT_EQ(transactions(10), 10);
  socat.kill();
  ASSERT_TRUE(run_until(
      io, [&] { return slave_down == 1 && master_down == 1; }, 2000ms));
  EXPECT_EQ(slave.state(), LinkState::down);
  EXPECT_EQ(master.state(), LinkState::down);
  // The loss is reported as what it was (EIO or an end of file), not as the missing path that
  // reopening then meets (reopen_error()).
  EXPECT_TRUE(master.last_error()) << master.last_error().message();
  EXPECT_NE(master.last_error(), std::errc::no_such_file_or_directory);
  EXPECT_NE(slave.last_error(), std::errc::no_such_file_or_directory);
  EXPECT_EQ(master.read_holding(3, 2, 1, [](std::error_code, std::span<const std::uint16_t>) {}),
            errc::link_down);
  ASSERT_TRUE(socat.start());
  ASSERT_TRUE(run_until(
      io, [&] { return slave_up == 1 && master_up == 1; }, 3000ms));
  EXPECT_EQ(transactions(60), 60);
  EXPECT_FALSE(master.reopen_error());
  EXPECT_EQ(slave.counters().reconnects, 1u);
  EXPECT_EQ(master.counters().reconnects, 1u);
  EXPECT_GE(slave.counters().disconnects, 1u);
  EXPECT_GE(master.counters().disconnects, 1u);
}
