// Transport + typed publish/subscribe over any set of Links, on one Boost.Asio io_context.
//
// Lifecycle: construct -> add_link / subscribe / on_* (setup, may allocate) -> start() ->
// publish() / callbacks (steady state: no allocation, no blocking) -> stop() -> destroy.
// Not thread-safe: every call and every callback happens on the io_context thread.
//
// Reliability: each node numbers its frames (one 16-bit sequence space per node) and draws a
// random 31-bit boot id when it is made; receivers suppress duplicates with a 1024-frame sliding
// window per source and start a new window when the source's boot id changes (a restarted
// sender numbers from 0 again: docs/SENSORNET.md "Restarts"). The boot id is on the wire in
// every heartbeat, every reliable frame, and every frame of the first `boot_announce` after
// start(); acks and cut notices echo it, so an ack meant for a previous boot acks nothing.
// Sources are tracked in a table of `max_sources`; an entry may be reused only after its source
// was silent for `dedup_horizon`; when no entry may be reused the frame is refused and counted
// (sources_full): never delivered twice, never acked undelivered. A publish with
// `reliable = true` to a unicast destination is retransmitted every `ack_timeout` until acked or
// `max_retries` retransmissions have been made, then on_delivery_failed reports it. A hub that
// cannot forward a frame answers Kind::cut; an unreliable frame cut that way is reported failed
// at once, a reliable one keeps retrying. Heartbeats go out on every link each
// `heartbeat_period`; a peer not heard for `liveness_timeout` is reported dead.
//
// Time: the node reads NodeConfig::clock (clock.hpp) and nothing else. Its periodic work
// (retries, heartbeats, liveness) is poll(now); with `tick` > 0 an Asio timer calls
// poll(clock->now()) every `tick` of real time, with `tick` == 0 the owner calls poll() (a
// lockstep simulator, a test on a ManualClock), as libcanard's caller passes `now` in.
#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <system_error>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>

#include "argonaut/sensornet/clock.hpp"
#include "argonaut/sensornet/frame.hpp"
#include "argonaut/sensornet/link.hpp"

namespace argonaut::sensornet {

struct NodeConfig {
  Address address = Address::node(1);
  std::chrono::milliseconds heartbeat_period{100};  ///< 0 disables heartbeats
  std::chrono::milliseconds liveness_timeout{350};  ///< peer declared dead after this silence
  std::chrono::microseconds stale_after{500'000};   ///< deliveries older than this are `stale`
  std::chrono::microseconds tick{2'000};  ///< real-time poll() period; 0 = the owner calls poll()
  std::size_t max_pending = 64;           ///< reliable frames awaiting an ack
  const TimeSource* clock = nullptr;      ///< must outlive the node; nullptr = steady_time()
  std::uint32_t boot_id = 0;              ///< 1..0x7FFFFFFF fixes it (tests); 0 = drawn at random
  std::chrono::milliseconds boot_announce{1000};  ///< every frame carries the boot id this long
  std::size_t max_sources = 256;  ///< sources tracked for duplicates and liveness (>= 1)
  /// A source's entry may be given to another source only after this much silence: longer than
  /// any copy of its frames can take to arrive (retries: ack_timeout x (max_retries + 1)).
  std::chrono::milliseconds dedup_horizon{5000};
};

struct PublishOptions {
  Address dst = kBroadcast;
  bool reliable = false;  ///< needs a unicast dst
  std::uint8_t max_retries = 5;
  std::chrono::microseconds ack_timeout{20'000};
  Clock::time_point event_time{};  ///< on NodeConfig::clock; default (epoch): now
};

/// What a subscriber learns besides the payload.
struct Delivery {
  Address src;
  std::uint16_t subject = 0;
  std::uint16_t seq = 0;
  std::chrono::microseconds age{0};  ///< event age on arrival (sender's age + hops' queueing)
  bool stale = false;                ///< age > NodeConfig::stale_after
  Link* via = nullptr;
};

enum class FailReason : std::uint8_t { retries_exhausted, cut, link_down };

struct DeliveryFailure {
  Address dst;
  std::uint16_t subject = 0;
  std::uint16_t seq = 0;
  FailReason reason = FailReason::retries_exhausted;
};

struct NodeCounters {
  std::uint64_t published = 0;
  std::uint64_t delivered = 0;  ///< to local subscribers (after duplicate suppression)
  std::uint64_t duplicates = 0;
  std::uint64_t acks_tx = 0, acks_rx = 0;
  std::uint64_t retries = 0;
  std::uint64_t delivery_failed = 0;
  std::uint64_t cut_notices = 0;
  std::uint64_t not_for_us = 0;  ///< unicast frames for another address (multi-drop)
  std::uint64_t bad_frames = 0;  ///< frames failing decode_frame at the node
  std::uint64_t stale = 0;
  std::uint64_t pending_full = 0;  ///< reliable publish refused: pending table full
  std::uint64_t no_subscriber = 0;
  std::uint64_t restarts = 0;      ///< a source's boot id changed: its window started again
  std::uint64_t sources_full = 0;  ///< frames refused: every source entry heard within the horizon
  std::uint64_t source_evictions = 0;  ///< entries given to a new source after dedup_horizon
  std::uint64_t stale_acks = 0;        ///< acks / cut notices echoing another boot id: ignored
};

class Node {
 public:
  using Subscriber = std::function<void(const Delivery&, std::span<const std::byte> payload)>;
  using FailureHandler = std::function<void(const DeliveryFailure&)>;
  using PeerHandler = std::function<void(Address peer, bool alive)>;
  using LinkStateHandler = std::function<void(Link& link, LinkState state)>;
  /// Sees every valid frame received (monitor, telemetry, bridges); called before delivery.
  using FrameTap = std::function<void(Link& link, const FrameView& frame)>;

  /// @throws std::invalid_argument on a broadcast address, max_pending == 0, tick < 0,
  /// max_sources == 0, a boot_id above 0x7FFFFFFF or a negative boot_announce / dedup_horizon.
  Node(boost::asio::io_context& io, const NodeConfig& config);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  /// Setup-time. The link must outlive the node.
  void add_link(Link& link);
  void subscribe(std::uint16_t subject, Subscriber subscriber);
  void subscribe_all(Subscriber subscriber);
  void on_delivery_failed(FailureHandler h) { on_failed_ = std::move(h); }
  void on_peer(PeerHandler h) { on_peer_ = std::move(h); }
  void on_link_state(LinkStateHandler h) { on_link_state_ = std::move(h); }
  void on_frame(FrameTap h) { tap_ = std::move(h); }

  /// start() arms the heartbeat (the first goes out at the first poll) and, with tick > 0, the
  /// timer; stop() cancels it. Frames are received whether started or not.
  void start();
  void stop();

  /// The periodic work at time `now` (from NodeConfig::clock): retransmits every reliable frame
  /// whose ack is due (now >= sent + ack_timeout) or reports it failed when its retries are
  /// spent, sends the heartbeat when due (now >= last + heartbeat_period), and reports dead each
  /// peer silent for more than liveness_timeout. Does nothing unless started. RT-safe (no
  /// allocation); the failure and peer handlers are called from here.
  void poll(Clock::time_point now);

  /// Publishes one event. RT-safe: no allocation, no blocking.
  /// Errors: errc::payload_too_large, errc::bad_address (reliable to broadcast),
  /// errc::would_block (pending table full or every link's queue full: try again later),
  /// errc::link_down (no link up).
  [[nodiscard]] std::error_code publish(std::uint16_t subject, std::span<const std::byte> payload,
                                        const PublishOptions& options = {}) noexcept;

  [[nodiscard]] const NodeCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] Address address() const noexcept { return config_.address; }
  [[nodiscard]] std::size_t pending() const noexcept { return pending_count_; }
  [[nodiscard]] const std::vector<Link*>& links() const noexcept { return links_; }
  [[nodiscard]] std::uint32_t boot_id() const noexcept { return boot_id_; }
  /// Alive peers known to this node (the source table, NodeConfig::max_sources).
  [[nodiscard]] bool peer_alive(Address peer) const noexcept;

 private:
  struct Pending {
    bool used = false;
    Address dst;
    std::uint16_t subject = 0, seq = 0;
    std::uint8_t retries_left = 0;
    std::chrono::microseconds ack_timeout{0};
    Clock::time_point event_time, next_try;
    Link* link = nullptr;  // last link used, nullptr = all
    bool cut = false;
    std::size_t payload_len = 0;
    std::array<std::byte, kMaxPayloadBytes> payload{};
  };
  struct Source {
    bool used = false;
    Address addr;
    std::uint32_t boot = 0;  // 0 = not heard yet
    std::uint16_t highest = 0;
    std::array<std::uint64_t, 16> window{};  // bit i: seq (highest - i) seen
    Clock::time_point last_heard;
    Link* link = nullptr;
    bool alive = false;
  };
  void handle_frame(Link& link, std::span<const std::byte> frame);
  void handle_state(Link& link, LinkState state);
  bool is_duplicate(Source& s, std::uint16_t seq) noexcept;
  Source* source(Address a, Clock::time_point now) noexcept;
  void note_boot(Source& s, std::uint32_t boot, bool was_alive) noexcept;
  [[nodiscard]] std::uint32_t boot_field(Clock::time_point now, bool always) const noexcept;
  Link* route(Address dst) const noexcept;
  std::error_code send(const FrameHeader& h, std::span<const std::byte> payload,
                       Link* only) noexcept;
  void schedule_tick();
  void fail(Pending& p, FailReason reason);

  NodeConfig config_;
  const TimeSource* clock_;
  boost::asio::steady_timer timer_;
  std::vector<Link*> links_;
  std::vector<std::pair<std::uint16_t, Subscriber>> subscribers_;
  std::vector<Subscriber> all_subscribers_;
  std::vector<Pending> pending_;
  std::size_t pending_count_ = 0;
  std::vector<Source> sources_;
  FailureHandler on_failed_;
  PeerHandler on_peer_;
  LinkStateHandler on_link_state_;
  FrameTap tap_;
  NodeCounters counters_;
  std::uint16_t next_seq_ = 0;
  std::uint32_t boot_id_ = 0;
  Clock::time_point announce_until_{};
  Clock::time_point next_heartbeat_{};
  bool running_ = false;
  std::array<std::byte, kMaxFrameBytes> txbuf_{};
};

}  // namespace argonaut::sensornet
