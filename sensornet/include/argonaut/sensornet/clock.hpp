// Where sensornet reads the time. Everything that decides by the clock (Node: event age, retries,
// heartbeats, liveness; PacedWriter: the emulated line) asks a TimeSource given in its config,
// as libcanard takes `now` from the platform. The default is the steady clock; tests pass a
// ManualClock and step the node themselves (Node::poll), so no test of that logic waits on the
// wall clock. Asio timers remain only as the real-time driver that calls the same code.
#pragma once

#include <chrono>

namespace argonaut::sensornet {

/// The time base of every sensornet time point (a ManualClock's too).
using Clock = std::chrono::steady_clock;

/// Reads the current time. now() is called on RT paths (publish, receive handlers): an
/// implementation must not allocate, lock or block.
class TimeSource {
 public:
  virtual ~TimeSource() = default;
  [[nodiscard]] virtual Clock::time_point now() const noexcept = 0;
};

/// Clock::now(). The default of every config that takes a TimeSource.
[[nodiscard]] const TimeSource& steady_time() noexcept;

/// Time that moves only when told to (tests, lockstep simulation where the simulator owns the
/// clock). Starts one second after the epoch: the epoch itself means "now" in
/// PublishOptions::event_time.
class ManualClock final : public TimeSource {
 public:
  explicit ManualClock(Clock::time_point start = Clock::time_point{std::chrono::seconds(1)})
      : now_(start) {}
  [[nodiscard]] Clock::time_point now() const noexcept override { return now_; }
  void set(Clock::time_point t) noexcept { now_ = t; }
  void advance(Clock::duration d) noexcept { now_ += d; }

 private:
  Clock::time_point now_;
};

}  // namespace argonaut::sensornet
