#include <fcntl.h>
#include <linux/serial.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include <boost/asio/post.hpp>

#include "argonaut/sensornet/errc.hpp"
#include "argonaut/sensornet/serial.hpp"

namespace argonaut::sensornet {
namespace detail {

namespace {
speed_t to_speed(std::uint32_t baud) {
  switch (baud) {
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    default:
      return B0;
  }
}
}  // namespace
}  // namespace detail

bool is_supported_baud(std::uint32_t baud) noexcept {
  return baud != 0 && detail::to_speed(baud) != B0;
}

namespace detail {

bool configure_tty(int fd, std::uint32_t baud, std::error_code& ec) noexcept {
  termios t{};
  if (::tcgetattr(fd, &t) != 0) return true;  // not a tty (socket, pipe): nothing to set
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  if (baud != 0) {
    const speed_t s = to_speed(baud);
    if (s == B0) {
      ec = errc::bad_config;
      return false;
    }
    ::cfsetispeed(&t, s);
    ::cfsetospeed(&t, s);
  }
  if (::tcsetattr(fd, TCSANOW, &t) != 0) {
    ec = std::error_code(errno, std::generic_category());
    return false;
  }
  return true;
}

int open_serial(const std::string& path, std::uint32_t baud, bool rs485, Rs485Mode& mode,
                std::error_code& ec) noexcept {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    ec = std::error_code(errno, std::generic_category());
    return -1;
  }
  if (!configure_tty(fd, baud, ec)) {
    ::close(fd);
    return -1;
  }
  mode = Rs485Mode::not_requested;
  if (rs485) {
    serial_rs485 conf{};
    conf.flags = SER_RS485_ENABLED | SER_RS485_RTS_ON_SEND;
    mode = ::ioctl(fd, TIOCSRS485, &conf) == 0 ? Rs485Mode::kernel : Rs485Mode::unsupported;
  }
  return fd;
}

static_assert(std::is_same_v<Clock::duration, std::chrono::nanoseconds>,
              "LinePacer counts nanoseconds");

LinePacer::LinePacer(std::uint32_t baud) : baud_(baud) {
  if (baud == 0) throw std::invalid_argument("LinePacer: baud must be > 0");
}

Clock::duration LinePacer::line_time(std::uint64_t bytes) const noexcept {
  // 10 bits a byte; exact to the nanosecond below ~1.8e9 bytes (the sum fits in 64 bits).
  return std::chrono::nanoseconds((bytes * 10 * 1'000'000'000ull + baud_ - 1) / baud_);
}

Clock::time_point LinePacer::line_free() const noexcept {
  return anchor_ + std::chrono::nanoseconds((bits_ * 1'000'000'000ull + baud_ - 1) / baud_);
}

void LinePacer::restart_if_idle(Clock::time_point now) noexcept {
  if (line_free() < now) reset(now);
}

LinePacer::Grant LinePacer::grant(Clock::time_point now, std::size_t want) noexcept {
  if (line_free() < now - kCatchUp) reset(now - kCatchUp);
  const auto ahead = line_free() - now;
  if (ahead >= kAhead) return {0, ahead - kAhead + line_time(1)};
  // Whole bytes that fit before the line is kAhead in front of now (at most 13 ms of them, so
  // the product stays far inside 64 bits).
  const auto room_ns = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(kAhead - ahead).count());
  const std::uint64_t room = room_ns * baud_ / (10 * 1'000'000'000ull);
  const std::size_t n = std::min<std::size_t>(want, std::max<std::uint64_t>(1, room));
  bits_ += 10 * static_cast<std::uint64_t>(n);
  while (bits_ >= baud_) {  // a whole second of line time: exact, and bits_ stays small
    bits_ -= baud_;
    anchor_ += std::chrono::seconds(1);
  }
  return {n, Clock::duration{0}};
}

void LinePacer::refund(std::size_t bytes) noexcept {
  const std::uint64_t bits = 10 * static_cast<std::uint64_t>(bytes);
  while (bits_ < bits) {
    bits_ += baud_;
    anchor_ -= std::chrono::seconds(1);
  }
  bits_ -= bits;
}

PacedWriter::PacedWriter(boost::asio::io_context& io, std::size_t capacity, std::uint32_t pace_baud,
                         const TimeSource* clock)
    : timer_(io), ring_(capacity), pace_baud_(pace_baud), clock_(clock ? clock : &steady_time()) {
  if (pace_baud > 0) pacer_.emplace(pace_baud);
}

bool PacedWriter::write(std::span<const std::byte> a, std::span<const std::byte> b) noexcept {
  const std::size_t n = a.size() + b.size();
  if (n > ring_.size() - count_) return false;
  if (pacer_ && count_ == 0 && !busy_) pacer_->restart_if_idle(clock_->now());
  for (auto part : {a, b}) {
    for (std::size_t i = 0; i < part.size();) {
      const std::size_t tail = (head_ + count_) % ring_.size();
      const std::size_t run = std::min(part.size() - i, ring_.size() - tail);
      std::memcpy(ring_.data() + tail, part.data() + i, run);
      count_ += run;
      i += run;
    }
  }
  kick();
  return true;
}

void PacedWriter::clear() noexcept {
  head_ = 0;
  count_ = 0;
  timer_.cancel();
}

void PacedWriter::kick() noexcept {
  if (busy_ || count_ == 0 || !sd_ || !sd_->is_open()) return;
  do_write();
}

void PacedWriter::do_write() noexcept {
  std::size_t n = std::min(count_, ring_.size() - head_);
  if (pacer_) {
    const LinePacer::Grant g = pacer_->grant(clock_->now(), n);
    if (g.bytes == 0) {
      busy_ = true;
      timer_.expires_after(g.wait);
      timer_.async_wait([this](const boost::system::error_code& ec) {
        busy_ = false;
        if (!ec) kick();
      });
      return;
    }
    n = g.bytes;
  }
  busy_ = true;
  sd_->async_write_some(boost::asio::buffer(ring_.data() + head_, n),
                        [this, n](const boost::system::error_code& ec, std::size_t written) {
                          busy_ = false;
                          if (ec) {
                            if (on_error) on_error(ec);
                            return;
                          }
                          // A short write: the bytes left over were not on the line.
                          if (pacer_ && written < n) pacer_->refund(n - written);
                          bytes_written += written;
                          head_ = (head_ + written) % ring_.size();
                          count_ -= written;
                          if (count_ == 0) {
                            head_ = 0;
                            if (on_idle) on_idle();
                          }
                          kick();
                        });
}

}  // namespace detail

StreamLink::StreamLink(boost::asio::io_context& io, std::string name, const SerialConfig& config)
    : Link(std::move(name)),
      config_(config),
      sd_(io),
      reconnect_timer_(io),
      writer_(io, config.tx_queue_bytes, config.pace_baud, config.clock) {
  if (config_.path.empty() && !config_.tcp)
    throw std::invalid_argument("StreamLink: empty device path");
  if (config_.tcp && config_.tcp->port == 0) throw std::invalid_argument("StreamLink: TCP port 0");
  backoff_ = config_.reconnect_period;
  if (config_.tx_queue_bytes < 2 * kMaxFrameBytes)
    throw std::invalid_argument("StreamLink: tx_queue_bytes must be >= 2 * kMaxFrameBytes");
  writer_.attach(&sd_);
  writer_.on_error = [this](const boost::system::error_code& ec) { go_down(ec); };
}

StreamLink::StreamLink(boost::asio::io_context& io, std::string name, int fd,
                       const SerialConfig& config)
    : Link(std::move(name)),
      config_(config),
      sd_(io),
      reconnect_timer_(io),
      writer_(io, std::max(config.tx_queue_bytes, 2 * kMaxFrameBytes), config.pace_baud,
              config.clock),
      adopted_fd_(fd) {
  config_.path.clear();
  writer_.attach(&sd_);
  writer_.on_error = [this](const boost::system::error_code& ec) { go_down(ec); };
}

StreamLink::~StreamLink() {
  *alive_ = false;
  stop();
}

void StreamLink::start() {
  if (running_) return;
  running_ = true;
  if (adopted_fd_ >= 0) {
    std::error_code ec;
    ::fcntl(adopted_fd_, F_SETFL, ::fcntl(adopted_fd_, F_GETFL) | O_NONBLOCK);
    detail::configure_tty(adopted_fd_, config_.baud, ec);
    sd_.assign(adopted_fd_);
    adopted_fd_ = -1;
    go_up();
    return;
  }
  if (try_open())
    go_up();
  else
    schedule_reconnect();
}

void StreamLink::stop() {
  running_ = false;
  reconnect_timer_.cancel();
  writer_.clear();
  boost::system::error_code ignored;
  if (sd_.is_open()) sd_.close(ignored);
  close_tcp();
  up_ = false;
}

void StreamLink::close_tcp() noexcept {
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (connecting_fd_ >= 0) ::close(connecting_fd_);
  listen_fd_ = connecting_fd_ = -1;
}

bool StreamLink::try_tcp() {
  const TcpEndpoint& t = *config_.tcp;
  auto fail = [this](int e) {
    last_error_ = std::error_code(e, std::generic_category());
    return false;
  };
  // While an attempt is in flight the reason of the last finished one stays (refused, ...).
  auto in_progress = [this, &fail] { return last_error_ ? false : fail(EINPROGRESS); };
  auto adopt = [this](int fd) {
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    sd_.assign(fd);
    return true;
  };
  if (t.listen) {
    if (listen_fd_ < 0) {
      addrinfo hints{};
      hints.ai_family = AF_UNSPEC;
      hints.ai_socktype = SOCK_STREAM;
      hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
      addrinfo* res = nullptr;
      const std::string port = std::to_string(t.port);
      if (::getaddrinfo(t.host.c_str(), port.c_str(), &hints, &res) != 0 || !res)
        return fail(EADDRNOTAVAIL);
      const int s = ::socket(res->ai_family, res->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
      const int one = 1;
      if (s >= 0) ::setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
      const bool ok =
          s >= 0 && ::bind(s, res->ai_addr, res->ai_addrlen) == 0 && ::listen(s, 4) == 0;
      const int e = errno;
      ::freeaddrinfo(res);
      if (!ok) {
        if (s >= 0) ::close(s);
        return fail(e);
      }
      listen_fd_ = s;
    }
    const int c = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (c < 0) return fail(errno == EAGAIN || errno == EWOULDBLOCK ? ENOTCONN : errno);
    return adopt(c);
  }
  if (connecting_fd_ >= 0) {
    pollfd p{connecting_fd_, POLLOUT, 0};
    if (::poll(&p, 1, 0) == 0) return in_progress();
    int err = 0;
    socklen_t len = sizeof err;
    ::getsockopt(connecting_fd_, SOL_SOCKET, SO_ERROR, &err, &len);
    const int fd = connecting_fd_;
    connecting_fd_ = -1;
    if (err == 0) return adopt(fd);
    ::close(fd);
    return fail(err);
  }
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* res = nullptr;
  const std::string port = std::to_string(t.port);
  if (::getaddrinfo(t.host.c_str(), port.c_str(), &hints, &res) != 0 || !res)
    return fail(EADDRNOTAVAIL);
  const int s = ::socket(res->ai_family, res->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (s < 0) {
    const int e = errno;
    ::freeaddrinfo(res);
    return fail(e);
  }
  const int rc = ::connect(s, res->ai_addr, res->ai_addrlen);
  const int e = errno;
  ::freeaddrinfo(res);
  if (rc == 0) return adopt(s);
  if (e == EINPROGRESS) {
    connecting_fd_ = s;
    return in_progress();
  }
  ::close(s);
  return fail(e);
}

bool StreamLink::try_open() {
  if (config_.tcp) return try_tcp();
  std::error_code ec;
  const int fd = detail::open_serial(config_.path, config_.baud, config_.rs485, rs485_mode_, ec);
  if (fd < 0) {
    last_error_ = ec;
    return false;
  }
  sd_.assign(fd);
  return true;
}

void StreamLink::go_up() {
  up_ = true;
  backoff_ = config_.reconnect_period;
  if (ever_up_) ++counters_.reconnects;
  ever_up_ = true;
  acc_len_ = 0;
  acc_overflow_ = false;
  // A leading delimiter flushes whatever partial frame the peer holds.
  const std::byte z{0};
  writer_.write({&z, 1});
  notify_state(LinkState::up);
  read();
}

void StreamLink::go_down(const boost::system::error_code& ec) {
  if (!up_) return;
  up_ = false;
  last_error_ = std::error_code(ec.value(), std::generic_category());
  if (ec == boost::asio::error::eof)
    last_error_ = make_error_code(errc::eof);  // the peer closed (generic 2 would read ENOENT)
  ++counters_.disconnects;
  if (acc_len_ > 0) ++counters_.cut_frames;
  acc_len_ = 0;
  if (writer_.queued() > 0) ++counters_.tx_dropped;
  writer_.clear();
  boost::system::error_code ignored;
  sd_.close(ignored);
  notify_state(LinkState::down);
  if (running_ && (!config_.path.empty() || config_.tcp)) schedule_reconnect();
}

void StreamLink::schedule_reconnect() {
  // A TCP connect backs off (a peer that is down is not hammered); a listener and a device path
  // poll at the base period (an accept or an open is cheap and local).
  reconnect_timer_.expires_after(backoff_);
  if (config_.tcp && !config_.tcp->listen)
    backoff_ = std::min(backoff_ * 2, std::max(config_.reconnect_max, config_.reconnect_period));
  reconnect_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !running_) return;
    if (try_open())
      go_up();
    else
      schedule_reconnect();
  });
}

void StreamLink::read() {
  sd_.async_read_some(boost::asio::buffer(rxbuf_),
                      [this, alive = alive_](const boost::system::error_code& ec, std::size_t n) {
                        if (!*alive || !running_) return;
                        if (ec) {
                          if (ec != boost::asio::error::operation_aborted) go_down(ec);
                          return;
                        }
                        on_bytes(n);
                        if (up_) read();
                      });
}

void StreamLink::on_bytes(std::size_t n) {
  counters_.bytes_rx += n;
  for (std::size_t i = 0; i < n; ++i) {
    const std::byte b = rxbuf_[i];
    if (b != std::byte{0}) {
      if (acc_len_ < acc_.size())
        acc_[acc_len_++] = b;
      else
        acc_overflow_ = true;
      continue;
    }
    if (acc_overflow_) {
      ++counters_.oversize;
    } else if (acc_len_ > 0) {
      const std::size_t m = cobs_decode({acc_.data(), acc_len_}, decoded_);
      if (m == 0)
        ++counters_.framing_errors;
      else if (check_frame({decoded_.data(), m}, counters_))
        deliver({decoded_.data(), m});
    }
    acc_len_ = 0;
    acc_overflow_ = false;
  }
}

PushResult StreamLink::push(std::span<const std::byte> frame) noexcept {
  if (frame.size() > kMaxFrameBytes) {
    ++counters_.oversize;
    return PushResult::rejected;
  }
  if (!up_) return PushResult::link_down;
  const std::size_t m = cobs_encode(frame, {enc_.data(), enc_.size() - 1});
  enc_[m] = std::byte{0};
  if (!writer_.write({enc_.data(), m + 1})) {
    ++counters_.tx_would_block;
    return PushResult::try_again_later;
  }
  ++counters_.frames_tx;
  counters_.bytes_tx += m + 1;
  return PushResult::accepted;
}

// ---------------------------------------------------------------------------------------------
Rs485Link::Rs485Link(boost::asio::io_context& io, std::string name, Link& medium,
                     const Config& config)
    : Link(std::move(name)),
      medium_(medium),
      config_(config),
      timer_(io),
      queue_(config.queue_frames) {
  if (config_.master && config_.poll_list.empty())
    throw std::invalid_argument("Rs485Link: a master needs a non-empty poll_list");
  if (config_.queue_frames == 0)
    throw std::invalid_argument("Rs485Link: queue_frames must be >= 1");
  medium_.on_frame([this](std::span<const std::byte> f) { on_medium_frame(f); });
  medium_.on_state([this](LinkState s) {
    if (s == LinkState::down) {
      counters_.tx_dropped += count_;
      count_ = 0;
      ++counters_.disconnects;
    } else {
      ++counters_.reconnects;
    }
    notify_state(s);
  });
}

Rs485Link::~Rs485Link() {
  stop();
}

void Rs485Link::start() {
  running_ = true;
  if (config_.master) poll_next();
}

void Rs485Link::stop() {
  running_ = false;
  timer_.cancel();
}

PushResult Rs485Link::push(std::span<const std::byte> frame) noexcept {
  if (frame.size() > kMaxFrameBytes) {
    ++counters_.oversize;
    return PushResult::rejected;
  }
  if (medium_.state() != LinkState::up) return PushResult::link_down;
  if (count_ == queue_.size()) {
    ++counters_.tx_would_block;
    return PushResult::try_again_later;
  }
  Slot& s = queue_[(head_ + count_) % queue_.size()];
  std::memcpy(s.bytes.data(), frame.data(), frame.size());
  s.len = frame.size();
  ++count_;
  return PushResult::accepted;
}

void Rs485Link::flush(std::size_t max_frames) {
  while (count_ > 0 && max_frames-- > 0) {
    Slot& s = queue_[head_];
    if (medium_.push({s.bytes.data(), s.len}) != PushResult::accepted) break;
    ++counters_.frames_tx;
    counters_.bytes_tx += s.len;
    head_ = (head_ + 1) % queue_.size();
    --count_;
  }
}

void Rs485Link::send_control(Kind k, Address dst) {
  FrameHeader h;
  h.kind = k;
  h.src = config_.self;
  h.dst = dst;
  h.seq = poll_seq_;
  const std::size_t n = encode_frame(h, {}, ctl_);
  (void)medium_.push({ctl_.data(), n});
}

void Rs485Link::poll_next() {
  if (!running_) return;
  if (medium_.state() != LinkState::up) {
    timer_.expires_after(config_.poll_timeout);
    timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) poll_next();
    });
    return;
  }
  flush(config_.max_frames_per_poll);  // the master's own turn
  if (poll_index_ == 0 && config_.idle_gap.count() > 0 && !awaiting_) {
    // idle gap handled by the timer below when the cycle wraps
  }
  const Address target = config_.poll_list[poll_index_];
  poll_index_ = (poll_index_ + 1) % config_.poll_list.size();
  ++poll_seq_;
  send_control(Kind::poll, target);
  ++polls_;
  awaiting_ = true;
  timer_.expires_after(config_.poll_timeout);
  timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || !awaiting_) return;
    awaiting_ = false;
    ++poll_misses_;
    ++counters_.timeouts;
    poll_next();
  });
}

void Rs485Link::on_medium_frame(std::span<const std::byte> f) {
  FrameView v;
  if (decode_frame(f, v)) return;  // the medium already checked it
  const FrameHeader& h = v.header;
  if (h.kind == Kind::poll) {
    if (!config_.master && h.dst == config_.self) {
      poll_seq_ = h.seq;
      flush(config_.max_frames_per_poll);
      send_control(Kind::poll_end, h.src);
    }
    return;
  }
  if (h.kind == Kind::poll_end) {
    if (config_.master && awaiting_ && h.dst == config_.self) {
      awaiting_ = false;
      timer_.cancel();
      if (poll_index_ == 0 && config_.idle_gap.count() > 0) {
        timer_.expires_after(config_.idle_gap);
        timer_.async_wait([this](const boost::system::error_code& ec) {
          if (!ec) poll_next();
        });
      } else {
        poll_next();
      }
    }
    return;
  }
  deliver(f);
}

}  // namespace argonaut::sensornet
