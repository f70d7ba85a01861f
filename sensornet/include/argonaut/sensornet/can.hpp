// CAN medium (classic CAN 2.0B, 29-bit identifiers). docs/SENSORNET.md "CAN" has the layout.
//
// Identifier (version 1):  bits 28..26 priority (0 = highest), 25..24 layout version (= 1),
// 23..8 message type (the subject for data frames; 0xFF00 | kind for ack, heartbeat, poll, cut),
// 7..0 source node (the leaf byte of the sender's address). Distinct nodes never send the same
// identifier, as CAN arbitration requires.
// Segmentation: every CAN frame carries a tail byte first, then up to 7 bytes of the frame v2
// (frame.hpp, with its own CRC-32C): tail = SOT (bit 7) | EOT (bit 6) | toggle (bit 5, 1 on
// the first segment, alternating) | transfer id (bits 4..0, per sender, mod 32). Receivers
// reassemble per source node and drop (and count) any out-of-order, missing or stray segment.
//
// CanLink runs over a CanMedia: SocketCanMedia (Linux SocketCAN raw socket) or CanBusSim (an
// in-process bus used by the tests). ENOBUFS/EAGAIN from the kernel is back-pressure: segments
// wait in CanLink's queue and are retried every millisecond. Error frames update the bus state;
// bus-off takes the link down at once (on_state(down)), drops the TX queue (counted), and after
// `restart_after` CanLink asks the medium to restart; the link is back up when the medium
// reports success or an error frame says "restarted", or a frame is received.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>

#include "argonaut/sensornet/frame.hpp"
#include "argonaut/sensornet/link.hpp"

namespace argonaut::sensornet {

struct CanFrame {
  std::uint32_t id = 0;  ///< 29-bit identifier (or error class bits when `error`)
  bool error = false;    ///< an error frame (Linux CAN_ERR_FLAG)
  std::uint8_t len = 0;
  std::array<std::uint8_t, 8> data{};
};

struct CanId {
  std::uint8_t priority = 4;  ///< 0..7
  std::uint16_t type = 0;
  std::uint8_t node = 0;
  friend bool operator==(const CanId&, const CanId&) = default;
};
inline constexpr std::uint8_t kCanIdVersion = 1;

[[nodiscard]] std::uint32_t encode_can_id(const CanId& id) noexcept;
/// Empty when the layout version bits are not kCanIdVersion.
[[nodiscard]] std::optional<CanId> decode_can_id(std::uint32_t id) noexcept;

inline constexpr std::uint8_t kTailSot = 0x80, kTailEot = 0x40, kTailToggle = 0x20;
/// Splits `frame` into CAN frames through `out` (called once per segment). Returns the count.
std::size_t can_segment(std::span<const std::byte> frame, std::uint32_t can_id,
                        std::uint8_t transfer_id, const std::function<void(const CanFrame&)>& out);

/// Per-source reassembly of segmented transfers, preallocated for all 256 node ids.
class CanReassembler {
 public:
  CanReassembler();
  /// Feeds one data frame. Returns the completed transfer (view valid until the next call) or an
  /// empty span; malformed sequences are counted in `framing_errors`.
  std::span<const std::byte> feed(const CanFrame& f) noexcept;
  std::uint64_t framing_errors = 0;

 private:
  struct Session {
    bool active = false;
    std::uint8_t transfer_id = 0;
    bool toggle = false;
    std::size_t len = 0;
    std::array<std::byte, kMaxFrameBytes> buf{};
  };
  std::vector<Session> sessions_;
};

class CanMedia {
 public:
  virtual ~CanMedia() = default;
  /// Non-blocking. try_again_later = the kernel's ENOBUFS/EAGAIN (or a full simulated queue).
  [[nodiscard]] virtual PushResult push(const CanFrame& f) noexcept = 0;
  /// Asks the controller to leave bus-off. True when it is active again at once.
  virtual bool restart() noexcept { return false; }
  std::function<void(const CanFrame&)> on_receive;
  std::function<void(std::uint32_t dropped)> on_drops;  ///< frames the socket dropped (SO_RXQ_OVFL)
  std::function<void()> on_writable;  ///< room again after try_again_later (if the medium knows)
};

/// Linux SocketCAN raw socket on `interface` (vcan0, can0). Error frames are enabled
/// (CAN_RAW_ERR_FILTER) and SO_RXQ_OVFL drop counts are reported through on_drops.
/// restart() returns false: recovery comes from the kernel (`ip link set can0 type can
/// restart-ms N`), announced by a "restarted" error frame.
class SocketCanMedia final : public CanMedia {
 public:
  /// @throws std::system_error when the kernel has no SocketCAN (EAFNOSUPPORT) or the interface
  /// does not exist (ENODEV), with a message naming it.
  SocketCanMedia(boost::asio::io_context& io, const std::string& interface);
  ~SocketCanMedia() override;
  [[nodiscard]] PushResult push(const CanFrame& f) noexcept override;

 private:
  void wait();
  boost::asio::posix::stream_descriptor sd_;
  std::uint32_t last_drops_ = 0;
  bool open_ = true;
};

/// In-process CAN bus. Each endpoint has a bounded RX queue (overflow counted as drops, like
/// SO_RXQ_OVFL) and the bus a bounded TX queue (full = try_again_later, like ENOBUFS).
class CanBusSim {
 public:
  class Endpoint;
  CanBusSim(boost::asio::io_context& io, std::size_t tx_queue_frames = 64,
            std::size_t rx_queue_frames = 256);
  ~CanBusSim();
  Endpoint& add_endpoint();
  /// Delivers an error frame to every endpoint (bus errors cannot be produced otherwise).
  void inject_error(const CanFrame& f);
  std::uint64_t frames_carried = 0;

 private:
  void drain();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class CanBusSim::Endpoint final : public CanMedia {
 public:
  [[nodiscard]] PushResult push(const CanFrame& f) noexcept override;
  bool restart() noexcept override { return true; }
  Endpoint(CanBusSim& bus, std::size_t rx_capacity) : bus_(bus), rx_(rx_capacity) {}

 private:
  friend class CanBusSim;
  CanBusSim& bus_;
  std::vector<CanFrame> rx_;
  std::size_t head_ = 0, count_ = 0;
  std::uint32_t drops_ = 0;
};

class CanLink final : public Link {
 public:
  struct Config {
    std::uint8_t node = 1;  ///< 1..254
    std::uint8_t priority = 4;
    std::size_t tx_queue_frames = 1024;
    std::chrono::milliseconds restart_after{100};
  };
  /// @throws std::invalid_argument on node 0 or 255, priority > 7.
  CanLink(boost::asio::io_context& io, std::string name, CanMedia& media, const Config& config);
  ~CanLink() override;
  [[nodiscard]] PushResult push(std::span<const std::byte> frame) noexcept override;
  [[nodiscard]] LinkState state() const noexcept override {
    return up_ ? LinkState::up : LinkState::down;
  }
  [[nodiscard]] std::size_t tx_queued() const noexcept { return count_; }

 private:
  void pump();
  void on_can(const CanFrame& f);
  void on_error_frame(const CanFrame& f);
  void set_active();
  boost::asio::steady_timer retry_, restart_;
  CanMedia& media_;
  Config config_;
  CanReassembler rx_;
  std::vector<CanFrame> q_;
  std::size_t head_ = 0, count_ = 0;
  std::uint8_t transfer_id_ = 0;
  bool up_ = true, retry_armed_ = false;
};

}  // namespace argonaut::sensornet
