// The unplug scenario shared by serial_test and bench_sensornet: two StreamLinks over a socat
// pty pair, a frame pushed from a to b every millisecond, and when the link went down and the
// last frame arrived. The caller kills and restarts `socat` and measures.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "argonaut/sensornet.hpp"
#include "socat.hpp"

namespace sensornet_test {
struct UnplugRig {
  using Clock = argonaut::sensornet::Clock;

  explicit UnplugRig(const std::string& dir) : socat(dir) {}

  // Starts socat and both links; false if socat would not start.
  bool start() {
    using namespace argonaut::sensornet;
    if (!socat.start()) return false;
    SerialConfig ca, cb;
    ca.path = socat.a();
    cb.path = socat.b();
    a.emplace(io, "a", ca);
    b.emplace(io, "b", cb);
    a->on_state([this](LinkState s) {
      if (s == LinkState::down && down_at == Clock::time_point{}) down_at = Clock::now();
    });
    b->on_frame([this](std::span<const std::byte>) {
      ++got;
      delivered_at = Clock::now();
    });
    a->start();
    b->start();
    frame_bytes = encode_frame(FrameHeader{}, {}, frame);
    return true;
  }

  // Pushes one frame a millisecond for duration d, running the io_context.
  void pump(Clock::duration d) {
    const auto end = Clock::now() + d;
    while (Clock::now() < end) {
      (void)a->push({frame.data(), frame_bytes});
      io.run_for(std::chrono::milliseconds(1));
    }
  }

  boost::asio::io_context io;
  Socat socat;
  std::optional<argonaut::sensornet::StreamLink> a, b;
  Clock::time_point down_at{}, delivered_at{};
  std::uint64_t got = 0;
  std::array<std::byte, argonaut::sensornet::kMaxFrameBytes> frame{};
  std::size_t frame_bytes = 0;
};
}  // namespace sensornet_test
