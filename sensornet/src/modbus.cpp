#include "argonaut/sensornet/modbus.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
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

/// A port error as the caller should read it: an end of file is errc::eof (Asio's misc category
/// value 2 read as an errno would say "No such file or directory").
std::error_code port_error(const boost::system::error_code& ec) {
  if (ec == boost::asio::error::eof) return errc::eof;
  if (ec.category() == boost::system::system_category())
    return {ec.value(), std::system_category()};
  return errc::link_down;
}
}  // namespace

namespace detail {
ModbusLineTime::ModbusLineTime(std::uint32_t baud, std::chrono::microseconds turnaround)
    : baud_(baud), t35_(modbus_t35(baud)), turnaround_(turnaround) {
  if (baud == 0) throw std::invalid_argument("ModbusLineTime: baud must be > 0");
}

Clock::duration ModbusLineTime::chars(std::size_t n) const noexcept {
  return std::chrono::nanoseconds((n * 11ull * 1'000'000'000ull + baud_ - 1) / baud_);
}

Clock::duration ModbusLineTime::transaction(std::size_t q, std::size_t p) const noexcept {
  return chars(q + p) + 2 * t35_ + turnaround_;
}

Clock::time_point ModbusLineTime::request_start(Clock::time_point now) const noexcept {
  return std::max(now, free_);
}

Clock::time_point ModbusLineTime::reply_end(Clock::time_point start, std::size_t q,
                                            std::size_t p) const noexcept {
  return start + chars(q + p) + t35_ + turnaround_;
}

Clock::time_point ModbusLineTime::reply_end_after(Clock::time_point request_end,
                                                  std::size_t p) const noexcept {
  return request_end + t35_ + turnaround_ + chars(p);
}

ModbusPort::ModbusPort(boost::asio::io_context& io, const ModbusConfig& config,
                       ModbusCounters& counters)
    : config_(config), counters_(counters), sd_(io), reopen_(io), writer_(io, 4096, 0) {
  sd_.assign(open_port(config));
  up_ = true;
  if (config_.fd >= 0) config_.path.clear();  // an adopted fd is never reopened
  writer_.attach(&sd_);
  writer_.on_error = [this](const boost::system::error_code& ec) { go_down(ec); };
}

ModbusPort::~ModbusPort() {
  *alive_ = false;
  stop();
}

void ModbusPort::start() {
  running_ = true;
  if (up_) read();
}

void ModbusPort::stop() {
  running_ = false;
  reopen_.cancel();
  writer_.clear();
  boost::system::error_code ignored;
  if (sd_.is_open()) sd_.close(ignored);
  up_ = false;
}

bool ModbusPort::write(std::span<const std::byte> frame) noexcept {
  if (!up_) return false;
  // With nothing queued the frame goes out at once (one write(2), no completion handler to
  // run: the Asio path costs a posted handler and an extra epoll_wait per frame). A partial
  // write, EAGAIN or an error hands the rest to the writer, whose asynchronous write reports
  // an error later through go_down (never from inside this call, so no caller is re-entered).
  std::size_t done = 0;
  if (writer_.queued() == 0) {
    const ssize_t n = ::write(sd_.native_handle(), frame.data(), frame.size());
    if (n > 0) done = static_cast<std::size_t>(n);
    if (done == frame.size()) return true;
  }
  return writer_.write(frame.subspan(done));
}

void ModbusPort::read() {
  // Wait for readability, then read until a short read: Asio's async_read_some would first try
  // a speculative read that fails with EAGAIN after every frame (a wasted system call per
  // frame). Epoll is edge-triggered in Asio; a read shorter than the buffer drained it, and
  // bytes arriving later raise a new edge, seen once this wait is queued again below.
  sd_.async_wait(
      boost::asio::posix::stream_descriptor::wait_read,
      [this, alive = alive_](const boost::system::error_code& ec) {
        if (!*alive || !running_) return;
        if (ec) {
          if (ec != boost::asio::error::operation_aborted) go_down(ec);
          return;
        }
        for (;;) {
          const ssize_t n = ::read(sd_.native_handle(), rx_.data(), rx_.size());
          if (n == 0) return go_down(boost::asio::error::eof);
          if (n < 0) {
            if (errno == EINTR) continue;
            if (errno == EAGAIN || errno == EWOULDBLOCK) break;
            return go_down(boost::system::error_code(errno, boost::system::system_category()));
          }
          if (on_bytes) on_bytes({rx_.data(), static_cast<std::size_t>(n)});
          if (!*alive || !running_ || !up_) return;  // the handler stopped or lost the port
          if (static_cast<std::size_t>(n) < rx_.size()) break;
        }
        read();
      });
}

void ModbusPort::go_down(const boost::system::error_code& ec) {
  if (!up_) return;
  up_ = false;
  last_error_ = port_error(ec);
  ++counters_.disconnects;
  writer_.clear();
  boost::system::error_code ignored;
  sd_.close(ignored);
  if (on_state) on_state(false, last_error_);
  if (running_ && !config_.path.empty()) schedule_reopen();
}

void ModbusPort::schedule_reopen() {
  reopen_.expires_after(config_.reconnect_period);
  reopen_.async_wait([this, alive = alive_](const boost::system::error_code& e) {
    if (!*alive || e || !running_) return;
    std::error_code ec;
    Rs485Mode mode{};
    const int fd = open_serial(config_.path, config_.baud, config_.rs485, mode, ec);
    if (fd < 0) {
      reopen_error_ = ec;  // last_error_ keeps why the port was lost
      return schedule_reopen();
    }
    reopen_error_.clear();
    sd_.assign(fd);
    up_ = true;
    ++counters_.reconnects;
    if (on_state) on_state(true, {});
    read();
  });
}
}  // namespace detail

std::chrono::microseconds modbus_t35(std::uint32_t baud) noexcept {
  if (baud == 0 || baud > 19200) return std::chrono::microseconds(1750);
  return std::chrono::microseconds(3'500'000ull * 11 / baud);
}

// ---------------------------------------------------------------------------------------------
ModbusRtuSlave::ModbusRtuSlave(boost::asio::io_context& io, const ModbusConfig& config,
                               RegisterBank& bank)
    : config_(config),
      bank_(bank),
      port_(io,
            (config.unit == 0 || config.unit > 247)
                ? throw std::invalid_argument("modbus slave: unit id must be 1..247, got " +
                                              std::to_string(config.unit))
                : config,
            counters_),
      silence_(io),
      hold_(io),
      t35_(modbus_t35(config.pace_baud ? config.pace_baud : config.baud)),
      clock_(config.clock ? config.clock : &steady_time()) {
  if (config.pace_baud) line_.emplace(config.pace_baud, config.turnaround);
  port_.on_bytes = [this](std::span<const std::byte> b) { feed(b); };
  port_.on_state = [this](bool up, std::error_code ec) {
    len_ = 0;  // a partial request does not survive the port
    if (!up && held_len_) {
      held_len_ = 0;
      hold_.cancel();
      ++counters_.dropped;
    }
    if (on_state_) on_state_(up ? LinkState::up : LinkState::down, ec);
  };
}

ModbusRtuSlave::~ModbusRtuSlave() {
  stop();
}

void ModbusRtuSlave::start() {
  running_ = true;
  port_.start();
}

void ModbusRtuSlave::stop() {
  running_ = false;
  silence_.cancel();
  hold_.cancel();
  port_.stop();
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
  std::memcpy(held_.data(), body.data(), body.size());
  held_len_ = append_crc(held_.data(), body.size());
  if (!line_) return send_held();
  // Paced: the reply is handed over when its last byte would have arrived on a real line.
  held_until_ = line_->reply_end_after(clock_->now(), held_len_);
  send_held();
}

void ModbusRtuSlave::send_held() {
  if (held_len_ == 0) return;
  if (line_) {
    const Clock::time_point now = clock_->now();
    if (now < held_until_) {
      hold_.expires_after(held_until_ - now);
      hold_.async_wait([this](const boost::system::error_code& e) {
        if (!e) send_held();
      });
      return;
    }
  }
  if (port_.write({held_.data(), held_len_}))
    ++counters_.frames_tx;
  else
    ++counters_.dropped;
  held_len_ = 0;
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
    : config_(config),
      port_(io, config, counters_),
      timeout_(io),
      hold_(io),
      clock_(config.clock ? config.clock : &steady_time()) {
  if (config.pace_baud) line_.emplace(config.pace_baud, config.turnaround);
  port_.on_bytes = [this](std::span<const std::byte> b) { feed(b); };
  port_.on_state = [this](bool up, std::error_code ec) {
    len_ = 0;
    if (!up && in_flight_) finish(ec, {});  // the request in flight ends with the port's error
    if (on_state_) on_state_(up ? LinkState::up : LinkState::down, ec);
  };
}

ModbusRtuMaster::~ModbusRtuMaster() {
  stop();
}

void ModbusRtuMaster::start() {
  running_ = true;
  port_.start();
}

void ModbusRtuMaster::stop() {
  running_ = false;
  timeout_.cancel();
  timer_armed_ = false;
  hold_.cancel();
  port_.stop();
}

std::error_code ModbusRtuMaster::send(std::size_t body_len, Callback cb) {
  if (!port_.up()) {
    ++counters_.refused_down;
    return errc::link_down;
  }
  req_len_ = append_crc(req_.data(), body_len);
  len_ = 0;
  cb_ = std::move(cb);
  in_flight_ = true;
  answered_ = false;
  start_ = line_ ? line_->request_start(clock_->now()) : clock_->now();
  transmit();
  return {};
}

void ModbusRtuMaster::transmit() {
  // Paced, the request is written at once but counted on the line from start_ (after t3.5 of
  // silence following the previous reply): its reply is held until its line time (complete()),
  // so the slave's own timing never slows the exchange below the line's rate.
  if (!port_.write({req_.data(), req_len_})) {
    finish(port_.up() ? make_error_code(errc::would_block) : make_error_code(errc::link_down), {});
    return;
  }
  ++counters_.frames_tx;
  arm_timeout();
}

void ModbusRtuMaster::arm_timeout() {
  // The timeout counts from the end of our request on the (paced) line.
  const auto tx_time =
      line_ ? (start_ - clock_->now()) + line_->chars(req_len_) : Clock::duration{0};
  deadline_ = std::chrono::steady_clock::now() +
              std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                  config_.response_timeout + tx_time);
  // The timer is re-armed only when it would fire too late: back to back transactions leave it
  // running and it re-arms itself when it fires before the current deadline (re-arming it per
  // request cost a timerfd_settime(2) and a cancelled handler per transaction).
  if (!timer_armed_ || timer_at_ > deadline_) wait_timeout();
}

void ModbusRtuMaster::wait_timeout() {
  timer_armed_ = true;
  timer_at_ = deadline_;
  timeout_.expires_at(deadline_);
  timeout_.async_wait([this](const boost::system::error_code& ec) {
    if (ec) return;  // cancelled (re-armed, or stop()): whoever cancelled owns the timer
    timer_armed_ = false;
    if (!in_flight_ || answered_) return;
    if (std::chrono::steady_clock::now() < deadline_) return wait_timeout();
    ++counters_.timeouts;
    if (line_) line_->finished(clock_->now());
    finish(errc::timeout, {});
  });
}

std::error_code ModbusRtuMaster::read_regs(std::uint8_t fc, std::uint8_t unit,
                                           std::uint16_t address, std::uint16_t count,
                                           Callback cb) {
  if (in_flight_) return errc::busy;
  if (count < 1 || count > 125 || unit == 0 || unit > 247) return errc::bad_config;
  unit_ = unit;
  fc_ = fc;
  count_ = count;
  address_ = address;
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
  count_ = 1;
  address_ = address;
  value_ = value;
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
  count_ = static_cast<std::uint16_t>(values.size());
  address_ = address;
  req_[0] = static_cast<std::byte>(unit);
  req_[1] = static_cast<std::byte>(0x10);
  put_be16(req_.data() + 2, address);
  put_be16(req_.data() + 4, count_);
  req_[6] = static_cast<std::byte>(2 * values.size());
  for (std::size_t i = 0; i < values.size(); ++i) put_be16(req_.data() + 7 + 2 * i, values[i]);
  return send(7 + 2 * values.size(), std::move(cb));
}

void ModbusRtuMaster::feed(std::span<const std::byte> bytes) {
  for (const std::byte b : bytes) {
    if (len_ == buf_.size()) {
      std::memmove(buf_.data(), buf_.data() + 256, 256);
      len_ = 256;
    }
    buf_[len_++] = b;
  }
  if (in_flight_ && !answered_)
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
      return complete(e, need);
    }
    // Every echoed field, as libmodbus checks them: the byte count of a read; the address and
    // value of FC06; the address and quantity of FC16.
    bool echo_ok = true;
    if (fc_ == 0x03 || fc_ == 0x04) {
      echo_ok = u8(p[2]) == 2 * count_;
      if (echo_ok)
        for (std::uint16_t i = 0; i < count_; ++i) regs_[i] = be16(p + 3 + 2 * i);
    } else if (fc_ == 0x06) {
      echo_ok = be16(p + 2) == address_ && be16(p + 4) == value_;
    } else if (fc_ == 0x10) {
      echo_ok = be16(p + 2) == address_ && be16(p + 4) == count_;
    }
    if (!echo_ok) {
      ++counters_.bad_responses;
      return complete(errc::modbus_bad_response, need);
    }
    return complete({}, need);
  }
}

void ModbusRtuMaster::complete(std::error_code ec, std::size_t reply_bytes) {
  answered_ = true;  // the timeout timer finds the request answered (it is not cancelled)
  len_ = 0;
  result_ = ec;
  result_count_ = (!ec && (fc_ == 0x03 || fc_ == 0x04)) ? count_ : 0;
  const Clock::time_point now = clock_->now();
  if (!line_) return finish(result_, {regs_.data(), result_count_});
  // Paced: the reply is handed over when its last byte would have arrived on a real line.
  const Clock::time_point end = std::max(now, line_->reply_end(start_, req_len_, reply_bytes));
  line_->finished(end);
  auto deliver = [this, end](auto& self) -> void {
    const Clock::time_point t = clock_->now();
    if (t < end) {
      hold_.expires_after(end - t);
      hold_.async_wait([this, self](const boost::system::error_code& e) mutable {
        if (!e && in_flight_) self(self);
      });
      return;
    }
    finish(result_, {regs_.data(), result_count_});
  };
  deliver(deliver);
}

void ModbusRtuMaster::finish(std::error_code ec, std::span<const std::uint16_t> regs) {
  in_flight_ = false;
  answered_ = false;
  len_ = 0;
  hold_.cancel();
  Callback cb = std::move(cb_);
  cb_ = nullptr;
  if (cb) cb(ec, regs);
}

}  // namespace argonaut::sensornet
