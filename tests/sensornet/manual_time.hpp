// Deterministic stepping for tests of the time logic: nodes on a ManualClock with no timer
// (tick 0), stepped by Node::poll(now); frames move only through posted handlers, which
// settle() runs to completion. Nothing here waits on the wall clock.
#pragma once

#include <chrono>

#include "argonaut/sensornet.hpp"

namespace sensornet_test {

/// Runs every ready handler (and those they post) until none is left.
inline void settle(boost::asio::io_context& io) {
  for (;;) {
    io.restart();
    if (io.poll() == 0) return;
  }
}

/// A node config on `clock` with no timer and no heartbeats (tests turn them on where needed).
inline argonaut::sensornet::NodeConfig manual_config(argonaut::sensornet::Address address,
                                                     const argonaut::sensornet::TimeSource& clock) {
  argonaut::sensornet::NodeConfig c;
  c.address = address;
  c.tick = std::chrono::microseconds{0};
  c.heartbeat_period = std::chrono::milliseconds{0};
  c.clock = &clock;
  return c;
}

}  // namespace sensornet_test
