// Ctrl-C (SIGINT) and SIGTERM for the long-running commands (listen --live, locate --live,
// robot): the first signal asks every BlockSource and loop to stop, so the command flushes its
// last partial frame, closes its devices and exits 0; a second one ends the process at once.
#pragma once

#include <atomic>
#include <csignal>
#include <cstdlib>

namespace argonaut::tools {

namespace detail {
inline std::atomic<bool>& stop_flag() noexcept {
  static std::atomic<bool> flag{false};
  return flag;
}
extern "C" inline void on_stop_signal(int) noexcept {
  // Async-signal-safe: a lock-free atomic store, or _Exit on the second signal.
  if (stop_flag().exchange(true, std::memory_order_relaxed)) std::_Exit(130);
}
}  // namespace detail

/// Installs the SIGINT/SIGTERM handlers (idempotent). Call once a command starts its loop.
inline void install_stop_handler() noexcept {
  static_assert(std::atomic<bool>::is_always_lock_free);
  struct sigaction sa {};
  sa.sa_handler = detail::on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking read returns EINTR and the loop sees the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// True once a stop was asked (a signal, or request_stop()).
[[nodiscard]] inline bool stop_requested() noexcept {
  return detail::stop_flag().load(std::memory_order_relaxed);
}
/// Asks every loop to stop, as a signal would (tests, the robot's shell).
inline void request_stop() noexcept {
  detail::stop_flag().store(true, std::memory_order_relaxed);
}

}  // namespace argonaut::tools
