// Live audio through PortAudio: device listing and selection, capture into fixed hops, playback.
//
// Real-time rule: the PortAudio callbacks only copy between the device buffer and a
// preallocated lock-free PlanarRing and count anomalies; they never allocate, lock or block.
// Everything else (waiting, cutting hops, time stamps) happens on the caller's worker thread.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "argonaut/audio/block.hpp"

namespace argonaut::audio {

/// Thrown when PortAudio cannot list, open or start a device; what() names the device.
class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DeviceInfo {
  int index = -1;        ///< PortAudio device index
  std::string name;      ///< e.g. "pulse", "default", "hw:0,0"
  std::string host_api;  ///< e.g. "ALSA"
  int max_input_channels = 0;
  int max_output_channels = 0;
  double default_rate_hz = 0;
};

/// Every device PortAudio sees. @throws DeviceError if PortAudio cannot initialise.
[[nodiscard]] std::vector<DeviceInfo> list_devices();

/// The first device whose name contains `name_substring` (case-insensitive) and that has input
/// (input == true) or output channels; an exact name match wins over a substring match. An
/// empty substring gives the default device. std::nullopt when none matches.
[[nodiscard]] std::optional<DeviceInfo> find_device(std::string_view name_substring, bool input);

struct LiveConfig {
  std::string device;                 ///< name substring; empty: the default device
  std::size_t channels = 1;           ///< >= 1
  double sample_rate_hz = 48000;      ///< > 0
  std::size_t frames_per_buffer = 0;  ///< device buffer; 0 lets PortAudio choose
  double ring_s = 2.0;                ///< ring capacity in seconds (> one hop)
  double latency_s = 0;               ///< suggested latency; 0: the device's default low latency
};

/// Anomaly counts; every one of them is a lost or invented sample somewhere.
struct LiveCounters {
  std::uint64_t callbacks = 0;
  std::uint64_t input_overflows = 0;    ///< paInputOverflow: the device dropped input
  std::uint64_t input_underflows = 0;   ///< paInputUnderflow
  std::uint64_t output_underflows = 0;  ///< paOutputUnderflow, or the ring ran dry mid-play
  std::uint64_t output_overflows = 0;   ///< paOutputOverflow
  std::uint64_t ring_overruns = 0;      ///< frames dropped because the reader fell behind
};

/// Captures from an input device. The callback deinterleaves into the ring; read() cuts hops.
class LiveInput {
 public:
  /// Opens (does not start) the stream. @throws DeviceError naming the device on failure.
  explicit LiveInput(const LiveConfig& config);
  ~LiveInput();
  LiveInput(const LiveInput&) = delete;
  LiveInput& operator=(const LiveInput&) = delete;

  void start();  ///< @throws DeviceError
  void stop() noexcept;

  /// Waits (polling, up to `timeout`) until hop_frames frames are ready and returns them as
  /// one block: first_frame counts frames since start(), t0 is the ADC time of the first frame
  /// (from PortAudio's inputBufferAdcTime, mapped to steady_clock), has_t0 true. nullptr on
  /// timeout. The view is valid until the next read(). Worker-side, not for the callback.
  /// @throws std::invalid_argument if hop_frames is 0 or more than half the ring.
  const BlockView* read(std::size_t hop_frames,
                        std::chrono::milliseconds timeout = std::chrono::milliseconds(1000));

  [[nodiscard]] std::size_t available() const noexcept;
  [[nodiscard]] LiveCounters counters() const noexcept;
  [[nodiscard]] double sample_rate_hz() const noexcept;
  [[nodiscard]] std::size_t channels() const noexcept;
  [[nodiscard]] const DeviceInfo& device() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Plays buffers on an output device; the callback pulls from the ring, silence when it is dry.
class LiveOutput {
 public:
  /// @throws DeviceError naming the device on failure.
  explicit LiveOutput(const LiveConfig& config);
  ~LiveOutput();
  LiveOutput(const LiveOutput&) = delete;
  LiveOutput& operator=(const LiveOutput&) = delete;

  /// Plays `buffer` (its rate must equal the stream's; a mono buffer goes to every channel) and
  /// returns when the device has played it. Blocks the calling thread; not real-time.
  /// @throws std::invalid_argument on a rate or channel mismatch, DeviceError on device errors.
  void play(const Buffer& buffer);

  [[nodiscard]] LiveCounters counters() const noexcept;
  [[nodiscard]] double sample_rate_hz() const noexcept;
  [[nodiscard]] const DeviceInfo& device() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace argonaut::audio
