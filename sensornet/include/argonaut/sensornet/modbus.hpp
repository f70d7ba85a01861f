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
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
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
};

struct ModbusCounters {
  std::uint64_t frames_rx = 0, frames_tx = 0;
  std::uint64_t crc_errors = 0;  ///< frames (silence-delimited) that failed the CRC
  std::uint64_t resyncs = 0;     ///< valid frames found after skipping garbage
  std::uint64_t exceptions = 0;  ///< exception responses sent (slave) or received (master)
  std::uint64_t other_unit = 0;  ///< requests for other units (slave)
  std::uint64_t timeouts = 0;    ///< master: no valid response in time
  std::uint64_t disconnects = 0;
};

/// Microseconds of silence that end an RTU frame at `baud`.
[[nodiscard]] std::chrono::microseconds modbus_t35(std::uint32_t baud) noexcept;

class ModbusRtuSlave {
 public:
  /// @throws std::system_error when the port cannot be opened, std::invalid_argument on a bad
  /// unit id (0 or > 247) or neither path nor fd.
  ModbusRtuSlave(boost::asio::io_context& io, const ModbusConfig& config, RegisterBank& bank);
  ~ModbusRtuSlave();
  void start();
  void stop();
  [[nodiscard]] const ModbusCounters& counters() const noexcept { return counters_; }
  /// Hands received bytes to the framer, as the read handler does (tests and fuzzing).
  void feed(std::span<const std::byte> bytes);
  /// Acts as if t3.5 of silence had passed (tests and fuzzing).
  void silence() { on_silence(); }

 private:
  void read();
  void on_silence();
  bool try_frame(bool at_silence);
  [[nodiscard]] bool plausible_prefix() const noexcept;
  void handle(std::span<const std::byte> req);
  void reply(std::span<const std::byte> body);
  void exception(std::uint8_t fc, std::uint8_t code);

  ModbusConfig config_;
  RegisterBank& bank_;
  boost::asio::posix::stream_descriptor sd_;
  boost::asio::steady_timer silence_;
  detail::PacedWriter writer_;
  std::chrono::microseconds t35_;
  std::array<std::byte, 512> rx_{};
  std::array<std::byte, 512> buf_{};
  std::size_t len_ = 0;
  std::array<std::byte, 260> out_{};
  ModbusCounters counters_;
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
  /// One request in flight at a time; errc::busy otherwise. count in 1..125 (reads), 1..123
  /// (write multiple). Errors reach the callback: errc::timeout, errc::modbus_illegal_*,
  /// errc::modbus_bad_response.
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
  /// Hands received bytes to the response parser, as the read handler does (tests, fuzzing).
  void feed(std::span<const std::byte> bytes);

 private:
  std::error_code send(std::size_t body_len, Callback cb);
  std::error_code read_regs(std::uint8_t fc, std::uint8_t unit, std::uint16_t address,
                            std::uint16_t count, Callback cb);
  void read();
  void check_response();
  void finish(std::error_code ec, std::span<const std::uint16_t> regs);

  ModbusConfig config_;
  boost::asio::posix::stream_descriptor sd_;
  boost::asio::steady_timer timeout_;
  detail::PacedWriter writer_;
  std::array<std::byte, 260> req_{};
  std::array<std::byte, 512> rx_{};
  std::array<std::byte, 512> buf_{};
  std::size_t len_ = 0;
  std::array<std::uint16_t, 125> regs_{};
  Callback cb_;
  bool in_flight_ = false, running_ = false;
  std::uint8_t unit_ = 0, fc_ = 0;
  std::uint16_t count_ = 0;
  ModbusCounters counters_;
};

}  // namespace argonaut::sensornet
