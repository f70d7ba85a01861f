// Star topologies and the robot as a telemetry server.
//
// Hub: routes by hierarchical path address (frame.hpp Address). A hub at address A (depth d)
// has one optional uplink (towards the root), children keyed by level byte d (child c serves the
// subtree A.c) and an optional local port (the central core of a single-level star, or the
// hub's own node). Destination A -> local; inside A's subtree -> the child for level byte d;
// elsewhere -> uplink; broadcast -> every port but the one it came in on. When the chosen port
// is missing, down or full, the frame is cut: it is not delivered, the hub counts it and sends
// Kind::cut (payload: the original destination, u32 LE) back to the source, whose Node reports
// it (delivery failed, reason `cut`) unless retries repair it.
//
// TelemetryServer: a TCP endpoint bound to a loopback address only; remote clients connect,
// send Kind::subscribe (payload: u16 LE subjects, empty = all) and receive matching events as
// frame v2 over COBS, exactly as on a serial line.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "argonaut/sensornet/node.hpp"
#include "argonaut/sensornet/serial.hpp"

namespace argonaut::sensornet {

struct HubCounters {
  std::uint64_t forwarded = 0, broadcast = 0, local = 0;
  std::uint64_t cut = 0;                ///< frames not delivered: port missing, down or full
  std::uint64_t broadcast_dropped = 0;  ///< copies of a broadcast a port refused (down, full)
  std::uint64_t notices_lost = 0;       ///< cut notices the return port refused
  std::uint64_t hop_limit = 0;          ///< dropped after max_hops (a loop in the wiring)
  std::uint64_t bad_frames = 0;
};

class Hub {
 public:
  struct Config {
    Address address{};
    std::uint8_t max_hops = 16;
  };
  /// @throws std::invalid_argument if the address is broadcast or already 4 levels deep.
  explicit Hub(const Config& config);
  /// Setup-time; links must outlive the hub.
  void add_uplink(Link& link);
  /// @throws std::invalid_argument on level byte 0 or 255, or a child registered twice.
  void add_child(std::uint8_t level_byte, Link& link);
  void add_local(Link& link);
  [[nodiscard]] const HubCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] Address address() const noexcept { return config_.address; }

 private:
  void on_frame(Link* from, std::span<const std::byte> frame);
  Link* route(Address dst) const noexcept;
  void attach(Link& link);
  void cut(Link* from, const FrameHeader& h);
  Config config_;
  Link* uplink_ = nullptr;
  Link* local_ = nullptr;
  std::array<Link*, 256> children_{};
  std::vector<Link*> ports_;
  HubCounters counters_;
  std::array<std::byte, kMaxFrameBytes> buf_{};
};

struct TelemetryCounters {
  std::uint64_t accepted = 0, rejected = 0, disconnects = 0;
  std::uint64_t forwarded = 0;
  std::uint64_t dropped = 0;  ///< a slow client's queue was full: counted, never blocks the robot
  std::uint64_t bad_requests = 0;   ///< valid frames that are not a well-formed subscribe
  std::uint64_t subscriptions = 0;  ///< subscribe requests taken (a client may resubscribe)
  /// Bytes from clients that were no frame at all: CRC, COBS, version and oversize errors of the
  /// clients' streams (kept when the client goes away).
  std::uint64_t garbage_frames = 0;
  std::uint64_t too_large = 0;    ///< publish() payloads larger than a frame: not sent, counted
  std::uint64_t auth_failed = 0;  ///< token required: a client whose first frame was not the token
};

/// The telemetry client's first frame when the server requires a token: a data frame on this
/// subject whose payload is the token (docs/SENSORNET.md "Telemetry").
inline constexpr std::uint16_t kSubjectTelemetryAuth = 0xFFFF;

struct TelemetryOptions {
  std::size_t max_clients = 8;
  /// Non-empty: every client must send it first (kSubjectTelemetryAuth); a client that sends
  /// anything else is counted (auth_failed) and closed. Required when the bind address is not a
  /// loopback address.
  std::string token;
};

class TelemetryServer {
 public:
  /// Binds `bind_address`:`port` (port 0 = ephemeral). @throws std::invalid_argument when the
  /// address is not a loopback address (telemetry never leaves the robot here) or malformed;
  /// std::system_error when the port is taken.
  TelemetryServer(boost::asio::io_context& io, const std::string& bind_address, std::uint16_t port,
                  std::size_t max_clients = 8);
  /// Binds any address; a non-loopback one needs `options.token` (else std::invalid_argument).
  TelemetryServer(boost::asio::io_context& io, const std::string& bind_address, std::uint16_t port,
                  const TelemetryOptions& options);
  ~TelemetryServer();
  /// Forwards everything `node` receives to subscribed clients.
  void attach(Node& node);
  /// Sends one event of this robot to the clients subscribed to `subject`. RT-safe.
  void publish(Address src, std::uint16_t subject, std::span<const std::byte> payload,
               std::chrono::microseconds age = std::chrono::microseconds{0}) noexcept;
  [[nodiscard]] std::uint16_t port() const noexcept { return port_; }
  [[nodiscard]] std::size_t clients() const noexcept;
  /// The counters, with the live clients' stream errors added in.
  [[nodiscard]] TelemetryCounters counters() const noexcept;

 private:
  struct Client;
  void accept();
  void reap();
  boost::asio::io_context& io_;
  boost::asio::ip::tcp::acceptor acceptor_;
  std::size_t max_clients_;
  std::string token_;
  std::uint16_t port_ = 0;
  std::vector<std::unique_ptr<Client>> clients_;
  TelemetryCounters counters_;
  std::uint16_t seq_ = 0;
  std::array<std::byte, kMaxFrameBytes> buf_{};
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

class TelemetryClient {
 public:
  using Handler = std::function<void(const Delivery&, std::span<const std::byte> payload)>;
  /// Connects to 127.0.0.1:`port`, sends `token` first when it is not empty, and subscribes to
  /// `subjects` (empty = all).
  /// @throws std::system_error when the connection fails.
  TelemetryClient(boost::asio::io_context& io, std::uint16_t port,
                  std::vector<std::uint16_t> subjects, Handler h, const std::string& token = "");
  ~TelemetryClient();
  [[nodiscard]] LinkState state() const noexcept { return link_->state(); }
  [[nodiscard]] const LinkCounters& counters() const noexcept { return link_->counters(); }

 private:
  std::unique_ptr<StreamLink> link_;
  Handler handler_;
};

}  // namespace argonaut::sensornet
