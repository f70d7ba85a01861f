// Byte-stream media: a serial port, a pty or a TCP socket, framed with COBS + CRC-32C
// (frame.hpp). StreamLink reopens its device path after a failure (port unplugged, socat
// restarted) and can pace its writes to emulate a real line's baud rate on a pty.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>

#include "argonaut/sensornet/clock.hpp"
#include "argonaut/sensornet/cobs.hpp"
#include "argonaut/sensornet/frame.hpp"
#include "argonaut/sensornet/link.hpp"

namespace argonaut::sensornet {

/// What the port said about the kernel's RS-485 mode (TIOCSRS485: RTS drives the transceiver).
enum class Rs485Mode : std::uint8_t { not_requested, kernel, unsupported };

/// A TCP endpoint for a StreamLink: connect to host:port, or listen there and accept one peer at
/// a time (the next one after the current peer goes away).
struct TcpEndpoint {
  std::string host = "127.0.0.1";  ///< numeric address or name (resolved at each attempt)
  std::uint16_t port = 0;          ///< 1..65535
  bool listen = false;
};

struct SerialConfig {
  std::string path;                ///< device or pty path; empty when adopting an fd or for tcp
  std::optional<TcpEndpoint> tcp;  ///< set: a TCP link (path ignored) that connects or listens
  std::uint32_t baud = 115200;     ///< termios speed (ignored by ptys); 0 leaves the speed alone
  std::uint32_t pace_baud =
      0;               ///< emulate this line rate on writes (8N1: baud/10 bytes/s); 0 = unpaced
  bool rs485 = false;  ///< request the kernel's RS-485 mode (TIOCSRS485)
  std::size_t tx_queue_bytes = 64 * 1024;
  std::chrono::milliseconds reconnect_period{5};  ///< retry period while the path is gone
  /// TCP connect: the retry period doubles after each failed attempt up to this (back-off).
  std::chrono::milliseconds reconnect_max{1000};
  const TimeSource* clock = nullptr;  ///< paces the writes; must outlive the link; nullptr = steady
};

/// True for the termios speeds a port can be set to (1200 .. 1000000, the standard steps); 0 (leave
/// the speed alone) is not one of them.
[[nodiscard]] bool is_supported_baud(std::uint32_t baud) noexcept;

namespace detail {
/// Opens and configures a tty (raw 8N1, no flow control, `baud`); plain fds (sockets) are left
/// alone. Returns the fd or -1 with `ec` set.
int open_serial(const std::string& path, std::uint32_t baud, bool rs485, Rs485Mode& mode,
                std::error_code& ec) noexcept;
bool configure_tty(int fd, std::uint32_t baud, std::error_code& ec) noexcept;

/// The arithmetic of an emulated 8N1 line (10 bits a byte at `baud`), exact in integer time:
/// line_free() is when the last byte granted so far would have left a real UART. A writer may
/// run at most kAhead in front of it, so no byte leaves more than kAhead early and the long-term
/// rate is exact; a line found more than kCatchUp behind (the writer was not scheduled) is
/// moved up to now - kCatchUp, so it makes up at most kCatchUp of lost time, and an idle line
/// saves no credit at all (restart_if_idle). docs/SENSORNET.md "Pacing".
class LinePacer {
 public:
  static constexpr std::chrono::microseconds kAhead{3000};
  static constexpr std::chrono::microseconds kCatchUp{10000};
  struct Grant {
    std::size_t bytes = 0;    ///< write this many now; 0: wait first
    Clock::duration wait{0};  ///< when bytes == 0: ask again after this long
  };
  /// @throws std::invalid_argument if baud == 0.
  explicit LinePacer(std::uint32_t baud);
  /// Called when bytes arrive at an empty, idle writer: a line free before `now` restarts at now.
  void restart_if_idle(Clock::time_point now) noexcept;
  /// How many of `want` (>= 1) bytes may be written at `now`; those are charged to the line.
  /// While the line is less than kAhead ahead of now, at least one byte is granted; otherwise
  /// none, with wait = line_free - now - kAhead + line_time(1).
  [[nodiscard]] Grant grant(Clock::time_point now, std::size_t want) noexcept;
  /// Gives back `bytes` of the last grant that were not written (a short write).
  void refund(std::size_t bytes) noexcept;
  [[nodiscard]] Clock::time_point line_free() const noexcept;
  /// Exactly 10 * bytes / baud seconds, rounded up to the clock's nanosecond.
  [[nodiscard]] Clock::duration line_time(std::uint64_t bytes) const noexcept;

 private:
  void reset(Clock::time_point t) noexcept {
    anchor_ = t;
    bits_ = 0;
  }
  std::uint32_t baud_;
  Clock::time_point anchor_{};  // line_free = anchor_ + bits_ / baud_ seconds
  std::uint64_t bits_ = 0;      // kept below baud_ (whole seconds move into anchor_)
};

/// Writes bytes from a preallocated ring to a descriptor, optionally paced at `pace_baud` against
/// `clock` (nullptr = steady_time()). An Asio timer waits out the pacing in real time and then
/// asks the clock again, so on a ManualClock the bytes go out as the clock is advanced.
class PacedWriter {
 public:
  PacedWriter(boost::asio::io_context& io, std::size_t capacity_bytes, std::uint32_t pace_baud,
              const TimeSource* clock = nullptr);
  void attach(boost::asio::posix::stream_descriptor* sd) noexcept { sd_ = sd; }
  /// Queues `n` bytes; false if they do not fit (nothing queued).
  bool write(std::span<const std::byte> a, std::span<const std::byte> b = {}) noexcept;
  void clear() noexcept;
  [[nodiscard]] std::size_t queued() const noexcept { return count_; }
  [[nodiscard]] std::size_t free_bytes() const noexcept { return ring_.size() - count_; }
  /// Called with each error of the underlying write.
  std::function<void(const boost::system::error_code&)> on_error;
  std::function<void()> on_idle;  ///< queue drained
  std::uint64_t bytes_written = 0;
  [[nodiscard]] std::uint32_t pace_baud() const noexcept { return pace_baud_; }

 private:
  void kick() noexcept;
  void do_write() noexcept;
  boost::asio::steady_timer timer_;
  boost::asio::posix::stream_descriptor* sd_ = nullptr;
  std::vector<std::byte> ring_;
  std::size_t head_ = 0, count_ = 0;
  bool busy_ = false;
  std::uint32_t pace_baud_;
  const TimeSource* clock_;
  std::optional<LinePacer> pacer_;  // set when pace_baud > 0
};
}  // namespace detail

/// A framed link over a byte stream (RS-232 point to point, a pty, a TCP socket). Frames are
/// COBS-encoded and terminated by 0x00; the receiver resynchronises at the next 0x00, checks the
/// CRC and counts every bad frame. On a read or write error the link goes down at once
/// (on_state(down)), discards the partial frame (counted in cut_frames) and the TX queue
/// (tx_dropped), then retries opening `path` every reconnect_period. With `config.tcp` it
/// connects (non-blocking; retries back off from reconnect_period to reconnect_max) or listens
/// and accepts one peer at a time; a peer that closes takes the link down and the next
/// connection (or accepted peer) brings it up again. last_error() says why the link is down.
class StreamLink final : public Link {
 public:
  /// Opens `config.path` (or the TCP endpoint) at start(). @throws std::invalid_argument if the
  /// path is empty and no TCP endpoint is given, or the TCP port is 0.
  StreamLink(boost::asio::io_context& io, std::string name, const SerialConfig& config);
  /// Adopts an open descriptor (pty master/slave, connected socket); no reconnect.
  StreamLink(boost::asio::io_context& io, std::string name, int fd,
             const SerialConfig& config = {});
  ~StreamLink() override;

  void start();
  void stop();
  [[nodiscard]] PushResult push(std::span<const std::byte> frame) noexcept override;
  [[nodiscard]] LinkState state() const noexcept override {
    return up_ ? LinkState::up : LinkState::down;
  }
  [[nodiscard]] std::error_code last_error() const noexcept { return last_error_; }
  [[nodiscard]] Rs485Mode rs485_mode() const noexcept { return rs485_mode_; }
  [[nodiscard]] std::size_t tx_queued_bytes() const noexcept { return writer_.queued(); }
  /// Number of payload-carrying bytes the writer has put on the wire (for efficiency figures).
  [[nodiscard]] std::uint64_t wire_bytes_written() const noexcept { return writer_.bytes_written; }

 private:
  bool try_open();
  bool try_tcp();
  void close_tcp() noexcept;
  void go_up();
  void go_down(const boost::system::error_code& ec);
  void read();
  void on_bytes(std::size_t n);
  void schedule_reconnect();

  SerialConfig config_;
  boost::asio::posix::stream_descriptor sd_;
  boost::asio::steady_timer reconnect_timer_;
  detail::PacedWriter writer_;
  int adopted_fd_ = -1;
  int listen_fd_ = -1;      // tcp listen: the listening socket
  int connecting_fd_ = -1;  // tcp connect: a non-blocking connect in flight
  std::chrono::milliseconds backoff_{0};
  bool up_ = false, running_ = false, ever_up_ = false;
  std::error_code last_error_;
  Rs485Mode rs485_mode_ = Rs485Mode::not_requested;
  std::array<std::byte, 4096> rxbuf_{};
  std::array<std::byte, cobs_max_encoded_size(kMaxFrameBytes) + 2> acc_{};
  std::size_t acc_len_ = 0;
  bool acc_overflow_ = false;
  std::array<std::byte, kMaxFrameBytes> decoded_{};
  std::array<std::byte, cobs_max_encoded_size(kMaxFrameBytes) + 1> enc_{};
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

/// Half-duplex RS-485 multi-drop, bus master polling (docs/SENSORNET.md "RS-485").
/// The master owns the bus: it sends its own queued frames, then a Kind::poll frame to each
/// polled node in turn; the polled node sends up to `max_frames_per_poll` queued frames and
/// hands the bus back with Kind::poll_end. A node that does not answer within `poll_timeout` is
/// counted (timeouts) and skipped. Every station hears every frame; frames addressed to others
/// are passed up and filtered by the Node. Wraps a StreamLink (the byte medium).
class Rs485Link final : public Link {
 public:
  struct Config {
    bool master = false;
    Address self;                    ///< this station's address
    std::vector<Address> poll_list;  ///< master only: stations to poll, in order
    std::chrono::microseconds poll_timeout{20'000};
    std::chrono::microseconds idle_gap{1'000};  ///< master pause between poll cycles
    std::size_t max_frames_per_poll = 8;
    std::size_t queue_frames = 64;
  };
  /// @throws std::invalid_argument on an empty poll list for a master.
  Rs485Link(boost::asio::io_context& io, std::string name, Link& medium, const Config& config);
  ~Rs485Link() override;
  void start();
  void stop();
  [[nodiscard]] PushResult push(std::span<const std::byte> frame) noexcept override;
  [[nodiscard]] LinkState state() const noexcept override { return medium_.state(); }
  [[nodiscard]] std::uint64_t polls() const noexcept { return polls_; }
  [[nodiscard]] std::uint64_t poll_misses() const noexcept { return poll_misses_; }

 private:
  void on_medium_frame(std::span<const std::byte> f);
  void flush(std::size_t max_frames);
  void poll_next();
  void send_control(Kind k, Address dst);
  struct Slot {
    std::size_t len = 0;
    std::array<std::byte, kMaxFrameBytes> bytes{};
  };
  Link& medium_;
  Config config_;
  boost::asio::steady_timer timer_;
  std::vector<Slot> queue_;
  std::size_t head_ = 0, count_ = 0;
  std::size_t poll_index_ = 0;
  bool awaiting_ = false, running_ = false;
  std::uint16_t poll_seq_ = 0;
  std::uint64_t polls_ = 0, poll_misses_ = 0;
  std::array<std::byte, kMaxHeaderBytes + kCrcBytes> ctl_{};
};

}  // namespace argonaut::sensornet
