// Modbus RTU over a serial line (RS-485 in the field; ptys in tests): argonaut as a slave over a
// RegisterBank, and as a master polling other sensors. libmodbus is the reference peer.
//
// Framing: a frame ends after 3.5 character times of silence (t3.5 = 3.5 * 11 bits / baud, and
// 1750 us above 19200 baud, as the Modbus serial-line spec says). The receiver also recognises a
// complete frame as soon as its length (from the function code) and CRC-16 check out, and scans
// past garbage for a valid frame ending at the end of the buffer, so a truncated or garbage frame
// costs at most the frame itself: the next request after t3.5 of silence is answered.
//
// Supported functions: 0x03 read holding registers, 0x04 read input registers, 0x06 write single
// register, 0x10 write multiple registers. Others answer exception 0x01; an address range outside
// the bank answers 0x02; a bad count answers 0x03. Unit 0 is broadcast (writes only, no reply).
// The master checks every echoed field of a reply (unit, function, byte count; FC06 address and
// value; FC16 address and quantity), as libmodbus does: a mismatch is modbus_bad_response.
//
// Port loss: a read or write error (EOF, EIO when the other side of a pty or a USB adapter goes
// away) takes the port down at once (counted, state(), last_error(), on_state); a port opened by
// path is reopened every reconnect_period, as StreamLink does. While down the master refuses
// requests with errc::link_down; a request in flight ends with the port's error (errc::eof for
// an end of file), never with a timeout that repeats forever.
//
// Pacing (pace_baud > 0, for ptys): a transaction takes what it would on a real line of 11-bit
// characters, (q + p) x 11 / baud + 2 x t3.5 + turnaround (detail::ModbusLineTime). The master
// counts each request from t3.5 after the previous reply and hands the reply to its callback
// when its last byte would have arrived; the slave writes its reply when it would have arrived
// after the request (t3.5 + turnaround + the reply's characters). docs/SENSORNET.md "Modbus".
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>

#include "argonaut/sensornet/serial.hpp"

namespace argonaut::sensornet {

/// Registers exposed by a slave. tools/ fills it (the hearing module's map, docs/SENSORNET.md).
class RegisterBank {
 public:
  RegisterBank(std::size_t holding_count, std::size_t input_count)
      : holding_(holding_count), input_(input_count) {}
  [[nodiscard]] std::span<std::uint16_t> holding() noexcept { return holding_; }
  [[nodiscard]] std::span<std::uint16_t> input() noexcept { return input_; }
  /// Called (io thread) after a master wrote holding registers [address, address + count).
  std::function<void(std::uint16_t address, std::uint16_t count)> on_write;

 private:
  std::vector<std::uint16_t> holding_, input_;
};

struct ModbusConfig {
  std::string path;             ///< device path, or empty and `fd` >= 0
  int fd = -1;                  ///< adopted descriptor
  std::uint32_t baud = 9600;    ///< sets termios and t3.5
  std::uint32_t pace_baud = 0;  ///< emulate the line rate on writes (ptys); 0 = unpaced
  bool rs485 = false;           ///< request TIOCSRS485
  std::uint8_t unit = 1;        ///< slave: own unit id (1..247)
  std::chrono::microseconds response_timeout{200'000};  ///< master
  const TimeSource* clock = nullptr;  ///< paces the writes; must outlive the port; nullptr = steady
  /// Paced lines: the slave's processing time. A slave waits it before its reply; a master counts
  /// it in the transaction time.
  std::chrono::microseconds turnaround{0};
  std::chrono::milliseconds reconnect_period{5};  ///< ports opened by path: retry period
};

struct ModbusCounters {
  std::uint64_t frames_rx = 0, frames_tx = 0;
  std::uint64_t crc_errors = 0;     ///< frames (silence-delimited) that failed the CRC
  std::uint64_t resyncs = 0;        ///< valid frames found after skipping garbage
  std::uint64_t exceptions = 0;     ///< exception responses sent (slave) or received (master)
  std::uint64_t other_unit = 0;     ///< requests for other units (slave)
  std::uint64_t timeouts = 0;       ///< master: no valid response in time
  std::uint64_t bad_responses = 0;  ///< master: a reply with a wrong echoed field or byte count
  std::uint64_t disconnects = 0;    ///< port lost (read or write error)
  std::uint64_t reconnects = 0;     ///< port reopened after a loss
  std::uint64_t refused_down = 0;   ///< master: requests refused while the port was down
  std::uint64_t dropped = 0;        ///< slave: replies lost because the port went down
};

/// Microseconds of silence that end an RTU frame at `baud`.
[[nodiscard]] std::chrono::microseconds modbus_t35(std::uint32_t baud) noexcept;

namespace detail {
/// The time a Modbus RTU line takes (11-bit characters), exact in integer nanoseconds. A
/// transaction of q request and p reply bytes: the request from start to start + chars(q), t3.5
/// of silence, the slave's turnaround, the reply (chars(p)), t3.5 before the next request.
class ModbusLineTime {
 public:
  /// @throws std::invalid_argument if baud == 0.
  ModbusLineTime(std::uint32_t baud, std::chrono::microseconds turnaround);
  /// n characters of 11 bits at `baud`, rounded up to the nanosecond.
  [[nodiscard]] Clock::duration chars(std::size_t n) const noexcept;
  [[nodiscard]] Clock::duration t35() const noexcept { return t35_; }
  /// (q + p) x 11 / baud + 2 x t3.5 + turnaround.
  [[nodiscard]] Clock::duration transaction(std::size_t q, std::size_t p) const noexcept;
  /// Master: when a request asked for at `now` may start (the line is silent t3.5 after a reply).
  [[nodiscard]] Clock::time_point request_start(Clock::time_point now) const noexcept;
  /// Master: when the reply (p bytes) to a request of q bytes started at `start` has arrived.
  [[nodiscard]] Clock::time_point reply_end(Clock::time_point start, std::size_t q,
                                            std::size_t p) const noexcept;
  /// Slave: when a reply of p bytes to a request complete at `request_end` has arrived.
  [[nodiscard]] Clock::time_point reply_end_after(Clock::time_point request_end,
                                                  std::size_t p) const noexcept;
  /// The transaction ended (reply handed over, or given up) at `end`.
  void finished(Clock::time_point end) noexcept { free_ = end + t35_; }

 private:
  std::uint32_t baud_;
  Clock::duration t35_, turnaround_;
  Clock::time_point free_{};
};

/// A Modbus RTU port: the descriptor, its reads and writes, and reopening by path.
class ModbusPort {
 public:
  /// Opens the path (or adopts the fd). @throws like the slave and master constructors.
  ModbusPort(boost::asio::io_context& io, const ModbusConfig& config, ModbusCounters& counters);
  ~ModbusPort();
  void start();
  void stop();
  /// Writes one frame; false when the port is down or its queue is full.
  bool write(std::span<const std::byte> frame) noexcept;
  [[nodiscard]] bool up() const noexcept { return up_; }
  /// Why the port was last lost (errc::eof, EIO, ...).
  [[nodiscard]] std::error_code last_error() const noexcept { return last_error_; }
  /// Why the last attempt to reopen it failed (ENOENT while the path is gone); clear when open.
  [[nodiscard]] std::error_code reopen_error() const noexcept { return reopen_error_; }
  std::function<void(std::span<const std::byte>)> on_bytes;
  std::function<void(bool up, std::error_code ec)> on_state;

 private:
  void read();
  void go_down(const boost::system::error_code& ec);
  void schedule_reopen();
  ModbusConfig config_;
  ModbusCounters& counters_;
  boost::asio::posix::stream_descriptor sd_;
  boost::asio::steady_timer reopen_;
  PacedWriter writer_;
  std::array<std::byte, 512> rx_{};
  bool up_ = false, running_ = false;
  std::error_code last_error_, reopen_error_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};
}  // namespace detail

class ModbusRtuSlave {
 public:
  /// @throws std::system_error when the port cannot be opened, std::invalid_argument on a bad
  /// unit id (0 or > 247) or neither path nor fd.
  ModbusRtuSlave(boost::asio::io_context& io, const ModbusConfig& config, RegisterBank& bank);
  ~ModbusRtuSlave();
  void start();
  void stop();
  [[nodiscard]] const ModbusCounters& counters() const noexcept { return counters_; }
  /// Up while the port is open; after a loss, down until it is reopened.
  [[nodiscard]] LinkState state() const noexcept {
    return port_.up() ? LinkState::up : LinkState::down;
  }
  /// Why the port was last lost; reopen_error(): why reopening it fails (while the path is gone).
  [[nodiscard]] std::error_code last_error() const noexcept { return port_.last_error(); }
  [[nodiscard]] std::error_code reopen_error() const noexcept { return port_.reopen_error(); }
  /// Called on every loss and reopening of the port (io thread).
  void on_state(std::function<void(LinkState, std::error_code)> h) { on_state_ = std::move(h); }
  /// Hands received bytes to the framer, as the read handler does (tests and fuzzing).
  void feed(std::span<const std::byte> bytes);
  /// Acts as if t3.5 of silence had passed (tests and fuzzing).
  void silence() { on_silence(); }

 private:
  void on_silence();
  bool try_frame(bool at_silence);
  [[nodiscard]] bool plausible_prefix() const noexcept;
  void handle(std::span<const std::byte> req);
  void reply(std::span<const std::byte> body);
  void exception(std::uint8_t fc, std::uint8_t code);

  void send_held();

  ModbusConfig config_;
  RegisterBank& bank_;
  ModbusCounters counters_;
  detail::ModbusPort port_;
  boost::asio::steady_timer silence_, hold_;
  std::chrono::microseconds t35_;
  std::optional<detail::ModbusLineTime> line_;  // set when paced
  const TimeSource* clock_;
  std::array<std::byte, 512> buf_{};
  std::size_t len_ = 0;
  std::array<std::byte, 260> out_{};
  std::array<std::byte, 262> held_{};  // a paced reply waiting for its time on the line
  std::size_t held_len_ = 0;
  Clock::time_point held_until_{};
  std::function<void(LinkState, std::error_code)> on_state_;
  bool running_ = false, grace_ = false;
};

class ModbusRtuMaster {
 public:
  /// `registers` views storage valid only during the call; empty for writes and on error.
  using Callback =
      std::function<void(std::error_code ec, std::span<const std::uint16_t> registers)>;
  /// @throws std::system_error when the port cannot be opened.
  ModbusRtuMaster(boost::asio::io_context& io, const ModbusConfig& config);
  ~ModbusRtuMaster();
  void start();
  void stop();
  /// One request in flight at a time; errc::busy otherwise; errc::link_down while the port is
  /// down. count in 1..125 (reads), 1..123 (write multiple). Errors reach the callback:
  /// errc::timeout, errc::modbus_illegal_*, errc::modbus_bad_response, errc::eof or the system
  /// error of a port lost with the request in flight.
  [[nodiscard]] std::error_code read_holding(std::uint8_t unit, std::uint16_t address,
                                             std::uint16_t count, Callback cb);
  [[nodiscard]] std::error_code read_input(std::uint8_t unit, std::uint16_t address,
                                           std::uint16_t count, Callback cb);
  [[nodiscard]] std::error_code write_single(std::uint8_t unit, std::uint16_t address,
                                             std::uint16_t value, Callback cb);
  [[nodiscard]] std::error_code write_multiple(std::uint8_t unit, std::uint16_t address,
                                               std::span<const std::uint16_t> values, Callback cb);
  [[nodiscard]] const ModbusCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] bool busy() const noexcept { return in_flight_; }
  [[nodiscard]] LinkState state() const noexcept {
    return port_.up() ? LinkState::up : LinkState::down;
  }
  /// Why the port was last lost; reopen_error(): why reopening it fails (while the path is gone).
  [[nodiscard]] std::error_code last_error() const noexcept { return port_.last_error(); }
  [[nodiscard]] std::error_code reopen_error() const noexcept { return port_.reopen_error(); }
  /// Called on every loss and reopening of the port (io thread).
  void on_state(std::function<void(LinkState, std::error_code)> h) { on_state_ = std::move(h); }
  /// Hands received bytes to the response parser, as the read handler does (tests, fuzzing).
  void feed(std::span<const std::byte> bytes);

 private:
  std::error_code send(std::size_t body_len, Callback cb);
  std::error_code read_regs(std::uint8_t fc, std::uint8_t unit, std::uint16_t address,
                            std::uint16_t count, Callback cb);
  void transmit();
  void arm_timeout();
  void wait_timeout();
  void check_response();
  void complete(std::error_code ec, std::size_t reply_bytes);
  void finish(std::error_code ec, std::span<const std::uint16_t> regs);

  ModbusConfig config_;
  ModbusCounters counters_;
  detail::ModbusPort port_;
  boost::asio::steady_timer timeout_, hold_;
  std::optional<detail::ModbusLineTime> line_;  // set when paced
  const TimeSource* clock_;
  std::array<std::byte, 260> req_{};
  std::size_t req_len_ = 0;
  std::array<std::byte, 512> buf_{};
  std::size_t len_ = 0;
  std::array<std::uint16_t, 125> regs_{};
  Callback cb_;
  std::function<void(LinkState, std::error_code)> on_state_;
  bool in_flight_ = false, running_ = false, answered_ = false;
  std::uint8_t unit_ = 0, fc_ = 0;
  std::uint16_t count_ = 0, address_ = 0, value_ = 0;  // echoed fields to check
  Clock::time_point start_{};
  std::chrono::steady_clock::time_point deadline_{}, timer_at_{};  // the request's, the timer's
  bool timer_armed_ = false;
  std::error_code result_;  // a paced reply waiting for its time on the line
  std::uint16_t result_count_ = 0;
};

}  // namespace argonaut::sensornet
