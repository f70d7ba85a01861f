// In-process medium: two LoopbackLink ends joined by bounded, preallocated queues. Frames are
// delivered from the io_context (never re-entrantly from push()). set_up(false) emulates a cut
// cable: both ends report down, frames in flight are dropped and counted.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "argonaut/sensornet/frame.hpp"
#include "argonaut/sensornet/link.hpp"

namespace argonaut::sensornet {

class LoopbackLink final : public Link {
 public:
  /// Creates a connected pair. `queue_frames` is the depth of each direction's queue (>= 1).
  /// @throws std::invalid_argument if queue_frames == 0.
  static std::pair<std::unique_ptr<LoopbackLink>, std::unique_ptr<LoopbackLink>> make_pair(
      boost::asio::io_context& io, std::size_t queue_frames = 256,
      const std::string& name = "loop");

  ~LoopbackLink() override;
  [[nodiscard]] PushResult push(std::span<const std::byte> frame) noexcept override;
  [[nodiscard]] LinkState state() const noexcept override;
  /// Sets both ends up or down (notifies both).
  void set_up(bool up);

  LoopbackLink(boost::asio::io_context& io, std::size_t queue_frames, std::string name);

 private:
  struct Slot {
    std::size_t len = 0;
    std::array<std::byte, kMaxFrameBytes> bytes{};
  };
  void drain();
  boost::asio::io_context& io_;
  std::vector<Slot> rx_;  // ring, written by the peer
  std::size_t head_ = 0, count_ = 0;
  bool drain_posted_ = false;
  bool up_ = true;
  LoopbackLink* peer_ = nullptr;
};

}  // namespace argonaut::sensornet
