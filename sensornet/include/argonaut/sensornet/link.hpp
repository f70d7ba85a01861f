// The medium layer: a Link carries whole encoded frames (frame.hpp) between two or more nodes.
// Implementations: LoopbackLink (in process), StreamLink (serial port, pty, TCP socket),
// Rs485Link (half-duplex multi-drop, master polling), CanLink (SocketCAN or in-process CAN bus).
// Like libcyphal's IMedia, push() never blocks: a full queue answers PushResult::try_again_later,
// which is not an error; anomalies are counted in LinkCounters, never logged.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>

namespace argonaut::sensornet {

enum class PushResult : std::uint8_t {
  accepted,         ///< queued for transmission
  try_again_later,  ///< queue full (back-pressure), nothing queued
  link_down,        ///< the link is down; nothing queued
  rejected,         ///< the frame is too large for this medium
};

enum class LinkState : std::uint8_t { down, up };

/// CAN-style controller state; serial links stay `active` while up.
enum class BusState : std::uint8_t { active, warning, passive, bus_off };

/// Per-link counters, readable at run time. Never decremented.
struct LinkCounters {
  std::uint64_t frames_tx = 0;       ///< frames handed to the medium
  std::uint64_t frames_rx = 0;       ///< valid frames received
  std::uint64_t bytes_tx = 0;        ///< bytes written on the wire (after framing)
  std::uint64_t bytes_rx = 0;        ///< bytes read from the wire
  std::uint64_t crc_errors = 0;      ///< frames dropped for a bad CRC
  std::uint64_t framing_errors = 0;  ///< malformed COBS / header / segmentation
  std::uint64_t version_errors = 0;  ///< frames of another format version (v1 peers): refused
  std::uint64_t oversize = 0;        ///< frames longer than the maximum
  std::uint64_t tx_would_block = 0;  ///< push() answered try_again_later
  std::uint64_t tx_dropped = 0;      ///< queued frames discarded because the link went down
  std::uint64_t rx_overflow = 0;     ///< frames lost by the receiver (queue full, SO_RXQ_OVFL)
  std::uint64_t cut_frames = 0;  ///< partial frames discarded at a link failure, or cut by a hub
  std::uint64_t timeouts = 0;    ///< ack, poll or response timeouts
  std::uint64_t retries = 0;     ///< retransmissions
  std::uint64_t duplicates = 0;  ///< duplicate frames suppressed
  std::uint64_t delivery_failed = 0;  ///< reliable sends given up (retries exhausted / cut)
  std::uint64_t disconnects = 0;      ///< up -> down transitions
  std::uint64_t reconnects = 0;       ///< down -> up transitions after a failure
  std::uint64_t error_frames = 0;     ///< CAN error frames received
  std::uint64_t bus_off = 0;          ///< CAN bus-off events
  BusState bus_state = BusState::active;
};

class Link {
 public:
  /// `frame` views a buffer valid only during the call (libcanard canard_payload_t).
  using FrameHandler = std::function<void(std::span<const std::byte> frame)>;
  using StateHandler = std::function<void(LinkState state)>;

  explicit Link(std::string name) : name_(std::move(name)) {}
  Link(const Link&) = delete;
  Link& operator=(const Link&) = delete;
  virtual ~Link() = default;

  /// Queues one encoded frame (header + payload + CRC). Non-blocking, noexcept, RT-safe.
  [[nodiscard]] virtual PushResult push(std::span<const std::byte> frame) noexcept = 0;
  [[nodiscard]] virtual LinkState state() const noexcept = 0;

  /// Setup-time: handlers are called on the io_context thread.
  void on_frame(FrameHandler h) { on_frame_ = std::move(h); }
  void on_state(StateHandler h) { on_state_ = std::move(h); }

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] LinkCounters& counters() noexcept { return counters_; }
  [[nodiscard]] const LinkCounters& counters() const noexcept { return counters_; }

 protected:
  void deliver(std::span<const std::byte> frame) {
    ++counters_.frames_rx;
    if (on_frame_) on_frame_(frame);
  }
  void notify_state(LinkState s) {
    if (on_state_) on_state_(s);
  }
  LinkCounters counters_;

 private:
  std::string name_;
  FrameHandler on_frame_;
  StateHandler on_state_;
};

/// Checks that `frame` is a well-formed frame (length, version, CRC) and counts the failure
/// on `counters`. Returns true when valid.
bool check_frame(std::span<const std::byte> frame, LinkCounters& counters) noexcept;

}  // namespace argonaut::sensornet
