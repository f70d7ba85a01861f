// Test and bench infrastructure that is also useful on a bench: kernel pty pairs and a line
// simulator (fault injector / multi-drop bus) between pty masters. Setup allocates; the
// simulator is not meant for real-time paths.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>

namespace argonaut::sensornet {

/// A kernel pty pair from openpty(), both ends raw. @throws std::system_error on failure.
struct Pty {
  int master = -1;
  int slave = -1;
  std::string slave_path;
  static Pty open();
};

/// Fault probabilities. Frame-level ones apply per frame (bytes up to and including 0x00) when
/// `frame_aware`, else per 64-byte chunk; `bit_error_rate` applies per bit.
struct FaultConfig {
  double drop = 0;       ///< frame removed
  double corrupt = 0;    ///< one byte overwritten with a random value
  double truncate = 0;   ///< frame cut at a random point (delimiter kept)
  double duplicate = 0;  ///< frame sent twice
  double garbage = 0;    ///< 1..16 random bytes inserted before the frame
  double bit_error_rate = 0;
  std::uint32_t seed = 1;
  bool frame_aware = true;
};

struct FaultCounters {
  std::uint64_t frames = 0, bytes = 0, dropped = 0, corrupted = 0, truncated = 0, duplicated = 0,
                garbage = 0, bit_errors = 0;
};

/// Joins N descriptors (pty masters): whatever one port sends, every other port receives, with
/// faults applied independently per receiving port. Two ports = a point-to-point line with a
/// fault injector; three or more = a multi-drop (RS-485-like) bus. `cut(i, true)` stops carrying
/// to and from port i (an unplugged cable).
class LineSim {
 public:
  LineSim(boost::asio::io_context& io, const std::vector<int>& fds, const FaultConfig& faults);
  ~LineSim();
  void start();
  void stop();
  void cut(std::size_t port, bool cut);
  [[nodiscard]] const FaultCounters& counters() const noexcept { return counters_; }

 private:
  struct Port;
  void read(std::size_t i);
  void emit(std::size_t from, const std::byte* data, std::size_t n);
  void write(std::size_t to);
  FaultConfig faults_;
  std::mt19937_64 rng_;
  std::vector<std::unique_ptr<Port>> ports_;
  FaultCounters counters_;
  bool running_ = false;
};

}  // namespace argonaut::sensornet
