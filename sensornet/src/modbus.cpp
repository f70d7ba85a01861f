#include "argonaut/sensornet/modbus.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <stdexcept>

#include "argonaut/sensornet/crc.hpp"
#include "argonaut/sensornet/errc.hpp"

namespace argonaut::sensornet {

namespace {
std::uint8_t u8(std::byte b) {
  return std::to_integer<std::uint8_t>(b);
}
std::uint16_t be16(const std::byte* p) {
  return static_cast<std::uint16_t>((u8(p[0]) << 8) | u8(p[1]));
}
void put_be16(std::byte* p, std::uint16_t v) {
  p[0] = static_cast<std::byte>(v >> 8);
  p[1] = static_cast<std::byte>(v & 0xFF);
}
bool crc_ok(const std::byte* p, std::size_t n) {
  if (n < 4) return false;
  const std::uint16_t c = crc16_modbus({p, n - 2});
  return u8(p[n - 2]) == (c & 0xFF) && u8(p[n - 1]) == (c >> 8);
}
std::size_t append_crc(std::byte* p, std::size_t n) {
  const std::uint16_t c = crc16_modbus({p, n});
  p[n] = static_cast<std::byte>(c & 0xFF);
  p[n + 1] = static_cast<std::byte>(c >> 8);
  return n + 2;
}
/// Length of the request starting at p (n bytes available), 0 if unknown yet/invalid.
std::size_t request_length(const std::byte* p, std::size_t n) {
  if (n < 2) return 0;
  switch (u8(p[1])) {
    case 0x01:
    case 0x02:
    case 0x03:
    case 0x04:
    case 0x05:
    case 0x06:
      return 8;
    case 0x0F:
    case 0x10:
      return n >= 7 ? 9 + std::size_t{u8(p[6])} : 0;
    default:
      return 0;  // unknown layout: only a whole silence-delimited frame with a good CRC counts
  }
}
int open_port(const ModbusConfig& c) {
  if (c.fd >= 0) {
    ::fcntl(c.fd, F_SETFL, ::fcntl(c.fd, F_GETFL) | O_NONBLOCK);
    std::error_code ec;
    detail::configure_tty(c.fd, c.baud, ec);
    return c.fd;
  }
  if (c.path.empty()) throw std::invalid_argument("modbus: neither a device path nor an fd given");
  std::error_code ec;
  Rs485Mode mode{};
  const int fd = detail::open_serial(c.path, c.baud, c.rs485, mode, ec);
  if (fd < 0) throw std::system_error(ec, "modbus: cannot open " + c.path);
  return fd;
}
}  // namespace

std::chrono::microseconds modbus_t35(std::uint32_t baud) noexcept {
  if (baud == 0 || baud > 19200) return std::chrono::microseconds(1750);
  return std::chrono::microseconds(3'500'000ull * 11 / baud);
}

// ---------------------------------------------------------------------------------------------
ModbusRtuSlave::ModbusRtuSlave(boost::asio::io_context& io, const ModbusConfig& config,
                               RegisterBank& bank)
    : config_(config),
      bank_(bank),
      sd_(io),
      silence_(io),
      writer_(io, 4096, config.pace_baud, config.clock),
      t35_(modbus_t35(config.pace_baud ? config.pace_baud : config.baud)) {
  if (config.unit == 0 || config.unit > 247)
    throw std::invalid_argument("modbus slave: unit id must be 1..247, got " +
                                std::to_string(config.unit));
  sd_.assign(open_port(config));
  writer_.attach(&sd_);
}

ModbusRtuSlave::~ModbusRtuSlave() {
  stop();
}

void ModbusRtuSlave::start() {
  running_ = true;
  read();
}

void ModbusRtuSlave::stop() {
  running_ = false;
  silence_.cancel();
  boost::system::error_code ignored;
  sd_.close(ignored);
}

void ModbusRtuSlave::read() {
  sd_.async_read_some(
      boost::asio::buffer(rx_), [this](const boost::system::error_code& ec, std::size_t n) {
        if (!running_) return;
        if (ec) {
          ++counters_.disconnects;
          return;
        }
        feed({rx_.data(), n});
        read();
      });
}

void ModbusRtuSlave::feed(std::span<const std::byte> bytes) {
  for (const std::byte b : bytes) {
    if (len_ == buf_.size()) {  // never a valid frame: drop the oldest half
      std::memmove(buf_.data(), buf_.data() + 256, 256);
      len_ = 256;
    }
    buf_[len_++] = b;
  }
  grace_ = false;  // fresh bytes: a later silence may grant another grace period
  if (!try_frame(false)) {
    silence_.expires_after(t35_);
    silence_.async_wait([this](const boost::system::error_code& e) {
      if (!e) on_silence();
    });
  }
}

bool ModbusRtuSlave::plausible_prefix() const noexcept {
  for (std::size_t off = 0; off < len_; ++off) {
    const std::uint8_t unit = u8(buf_[off]);
    if (unit != config_.unit && unit != 0) continue;
    if (len_ - off < 2) return true;
    const std::size_t need = request_length(buf_.data() + off, len_ - off);
    const std::uint8_t fc = u8(buf_[off + 1]);
    const bool known = (fc >= 1 && fc <= 6) || fc == 0x0F || fc == 0x10;
    if (known && (need == 0 || len_ - off < need)) return true;
  }
  return false;
}

void ModbusRtuSlave::on_silence() {
  if (len_ == 0) return;
  if (try_frame(true)) return;
  if (!grace_ && plausible_prefix()) {
    // An incomplete request may be a stalled writer rather than a truncated frame: keep it a
    // little longer. If the next request arrives instead, the scan in try_frame() skips it.
    grace_ = true;
    silence_.expires_after(t35_ * 8);
    silence_.async_wait([this](const boost::system::error_code& e) {
      if (!e) on_silence();
    });
    return;
  }
  ++counters_.crc_errors;  // truncated frame or garbage: discarded at the silence
  len_ = 0;
  grace_ = false;
}

bool ModbusRtuSlave::try_frame(bool at_silence) {
  // A valid request ending exactly at the end of the buffer, preferring the earliest start.
  for (std::size_t off = 0; off + 4 <= len_; ++off) {
    std::size_t need = request_length(buf_.data() + off, len_ - off);
    if (need == 0 && at_silence && off == 0) need = len_;  // unknown function: answered with 0x01
    if (need == 0 || off + need != len_) continue;
    if (!crc_ok(buf_.data() + off, need)) continue;
    if (off > 0) ++counters_.resyncs;
    ++counters_.frames_rx;
    grace_ = false;
    silence_.cancel();
    std::array<std::byte, 512> req{};
    std::memcpy(req.data(), buf_.data() + off, need);
    len_ = 0;
    handle({req.data(), need});
    return true;
  }
  return false;
}

void ModbusRtuSlave::exception(std::uint8_t fc, std::uint8_t code) {
  ++counters_.exceptions;
  out_[0] = static_cast<std::byte>(config_.unit);
  out_[1] = static_cast<std::byte>(fc | 0x80);
  out_[2] = static_cast<std::byte>(code);
  reply({out_.data(), 3});
}

void ModbusRtuSlave::reply(std::span<const std::byte> body) {
  std::array<std::byte, 262> f{};
  std::memcpy(f.data(), body.data(), body.size());
  const std::size_t n = append_crc(f.data(), body.size());
  if (writer_.write({f.data(), n})) ++counters_.frames_tx;
}

void ModbusRtuSlave::handle(std::span<const std::byte> q) {
  const std::uint8_t unit = u8(q[0]), fc = u8(q[1]);
  const bool broadcast = unit == 0;
  if (!broadcast && unit != config_.unit) {
    ++counters_.other_unit;
    return;
  }
  auto respond_exception = [&](std::uint8_t code) {
    if (!broadcast) exception(fc, code);
  };
  out_[0] = static_cast<std::byte>(config_.unit);
  out_[1] = static_cast<std::byte>(fc);
  switch (fc) {
    case 0x03:
    case 0x04: {
      if (broadcast) return;
      const std::uint16_t addr = be16(q.data() + 2), n = be16(q.data() + 4);
      const auto regs = fc == 0x03 ? bank_.holding() : bank_.input();
      if (n < 1 || n > 125) return respond_exception(0x03);
      if (std::size_t{addr} + n > regs.size()) return respond_exception(0x02);
      out_[2] = static_cast<std::byte>(2 * n);
      for (std::uint16_t i = 0; i < n; ++i) put_be16(out_.data() + 3 + 2 * i, regs[addr + i]);
      return reply({out_.data(), 3u + 2u * n});
    }
    case 0x06: {
      const std::uint16_t addr = be16(q.data() + 2), v = be16(q.data() + 4);
      if (addr >= bank_.holding().size()) return respond_exception(0x02);
      bank_.holding()[addr] = v;
      if (bank_.on_write) bank_.on_write(addr, 1);
      if (broadcast) return;
      std::memcpy(out_.data(), q.data(), 6);
      out_[0] = static_cast<std::byte>(config_.unit);
      return reply({out_.data(), 6});
    }
    case 0x10: {
      const std::uint16_t addr = be16(q.data() + 2), n = be16(q.data() + 4);
      const std::uint8_t bytes = u8(q[6]);
      if (n < 1 || n > 123 || bytes != 2 * n) return respond_exception(0x03);
      if (std::size_t{addr} + n > bank_.holding().size()) return respond_exception(0x02);
      for (std::uint16_t i = 0; i < n; ++i) bank_.holding()[addr + i] = be16(q.data() + 7 + 2 * i);
      if (bank_.on_write) bank_.on_write(addr, n);
      if (broadcast) return;
      std::memcpy(out_.data() + 2, q.data() + 2, 4);
      return reply({out_.data(), 6});
    }
    default:
      return respond_exception(0x01);
  }
}

// ---------------------------------------------------------------------------------------------
ModbusRtuMaster::ModbusRtuMaster(boost::asio::io_context& io, const ModbusConfig& config)
    : config_(config), sd_(io), timeout_(io), writer_(io, 4096, config.pace_baud, config.clock) {
  sd_.assign(open_port(config));
  writer_.attach(&sd_);
}

ModbusRtuMaster::~ModbusRtuMaster() {
  stop();
}

void ModbusRtuMaster::start() {
  running_ = true;
  read();
}

void ModbusRtuMaster::stop() {
  running_ = false;
  timeout_.cancel();
  boost::system::error_code ignored;
  sd_.close(ignored);
}

std::error_code ModbusRtuMaster::send(std::size_t body_len, Callback cb) {
  const std::size_t n = append_crc(req_.data(), body_len);
  len_ = 0;
  if (!writer_.write({req_.data(), n})) return errc::would_block;
  ++counters_.frames_tx;
  cb_ = std::move(cb);
  in_flight_ = true;
  // The timeout counts from the end of our request on the (paced) line.
  const auto tx_time = config_.pace_baud
                           ? std::chrono::microseconds(n * 10'000'000ull / config_.pace_baud)
                           : std::chrono::microseconds(0);
  timeout_.expires_after(config_.response_timeout + tx_time);
  timeout_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !in_flight_) return;
    ++counters_.timeouts;
    finish(errc::timeout, {});
  });
  return {};
}

std::error_code ModbusRtuMaster::read_regs(std::uint8_t fc, std::uint8_t unit,
                                           std::uint16_t address, std::uint16_t count,
                                           Callback cb) {
  if (in_flight_) return errc::busy;
  if (count < 1 || count > 125 || unit == 0 || unit > 247) return errc::bad_config;
  unit_ = unit;
  fc_ = fc;
  count_ = count;
  req_[0] = static_cast<std::byte>(unit);
  req_[1] = static_cast<std::byte>(fc);
  put_be16(req_.data() + 2, address);
  put_be16(req_.data() + 4, count);
  return send(6, std::move(cb));
}

std::error_code ModbusRtuMaster::read_holding(std::uint8_t unit, std::uint16_t address,
                                              std::uint16_t count, Callback cb) {
  return read_regs(0x03, unit, address, count, std::move(cb));
}

std::error_code ModbusRtuMaster::read_input(std::uint8_t unit, std::uint16_t address,
                                            std::uint16_t count, Callback cb) {
  return read_regs(0x04, unit, address, count, std::move(cb));
}

std::error_code ModbusRtuMaster::write_single(std::uint8_t unit, std::uint16_t address,
                                              std::uint16_t value, Callback cb) {
  if (in_flight_) return errc::busy;
  if (unit > 247) return errc::bad_config;
  unit_ = unit;
  fc_ = 0x06;
  count_ = 0;
  req_[0] = static_cast<std::byte>(unit);
  req_[1] = static_cast<std::byte>(0x06);
  put_be16(req_.data() + 2, address);
  put_be16(req_.data() + 4, value);
  return send(6, std::move(cb));
}

std::error_code ModbusRtuMaster::write_multiple(std::uint8_t unit, std::uint16_t address,
                                                std::span<const std::uint16_t> values,
                                                Callback cb) {
  if (in_flight_) return errc::busy;
  if (values.empty() || values.size() > 123 || unit > 247) return errc::bad_config;
  unit_ = unit;
  fc_ = 0x10;
  count_ = 0;
  req_[0] = static_cast<std::byte>(unit);
  req_[1] = static_cast<std::byte>(0x10);
  put_be16(req_.data() + 2, address);
  put_be16(req_.data() + 4, static_cast<std::uint16_t>(values.size()));
  req_[6] = static_cast<std::byte>(2 * values.size());
  for (std::size_t i = 0; i < values.size(); ++i) put_be16(req_.data() + 7 + 2 * i, values[i]);
  return send(7 + 2 * values.size(), std::move(cb));
}

void ModbusRtuMaster::read() {
  sd_.async_read_some(boost::asio::buffer(rx_),
                      [this](const boost::system::error_code& ec, std::size_t n) {
                        if (!running_) return;
                        if (ec) {
                          ++counters_.disconnects;
                          if (in_flight_)
                            finish(std::error_code(ec.value(), std::generic_category()), {});
                          return;
                        }
                        feed({rx_.data(), n});
                        read();
                      });
}

void ModbusRtuMaster::feed(std::span<const std::byte> bytes) {
  for (const std::byte b : bytes) {
    if (len_ == buf_.size()) {
      std::memmove(buf_.data(), buf_.data() + 256, 256);
      len_ = 256;
    }
    buf_[len_++] = b;
  }
  if (in_flight_)
    check_response();
  else
    len_ = 0;  // unsolicited bytes
}

void ModbusRtuMaster::check_response() {
  for (std::size_t off = 0; off + 5 <= len_; ++off) {
    const std::byte* p = buf_.data() + off;
    if (u8(p[0]) != unit_) continue;
    const std::uint8_t fc = u8(p[1]);
    std::size_t need = 0;
    if (fc == (fc_ | 0x80))
      need = 5;
    else if (fc == fc_)
      need = (fc_ == 0x03 || fc_ == 0x04) ? 5 + std::size_t{u8(p[2])} : 8;
    else
      continue;
    if (off + need > len_ || !crc_ok(p, need)) continue;
    if (off > 0) ++counters_.resyncs;
    ++counters_.frames_rx;
    if (fc & 0x80) {
      ++counters_.exceptions;
      const std::uint8_t code = u8(p[2]);
      const errc e = code == 1   ? errc::modbus_illegal_function
                     : code == 2 ? errc::modbus_illegal_address
                     : code == 3 ? errc::modbus_illegal_value
                                 : errc::modbus_device_failure;
      return finish(e, {});
    }
    if (fc_ == 0x03 || fc_ == 0x04) {
      if (u8(p[2]) != 2 * count_) return finish(errc::modbus_bad_response, {});
      for (std::uint16_t i = 0; i < count_; ++i) regs_[i] = be16(p + 3 + 2 * i);
      return finish({}, {regs_.data(), count_});
    }
    return finish({}, {});
  }
}

void ModbusRtuMaster::finish(std::error_code ec, std::span<const std::uint16_t> regs) {
  in_flight_ = false;
  len_ = 0;
  timeout_.cancel();
  Callback cb = std::move(cb_);
  cb_ = nullptr;
  if (cb) cb(ec, regs);
}

}  // namespace argonaut::sensornet
