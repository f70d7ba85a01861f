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
  bool default_input = false;   ///< PortAudio's default input device
  bool default_output = false;  ///< PortAudio's default output device
};

/// Every device PortAudio sees. @throws DeviceError if PortAudio cannot initialise.
[[nodiscard]] std::vector<DeviceInfo> list_devices();

/// A device spec that is all ASCII digits ("0", "12") names a PortAudio device index: its
/// value (INT_MAX when it does not fit an int, so that it names no device). Anything else
/// (empty, a sign, a space, a letter) is a name: std::nullopt. No PortAudio call.
[[nodiscard]] std::optional<int> parse_device_index(std::string_view spec) noexcept;

/// `spec` all digits: the device with that index, if it has input (input == true) or output
/// channels. Otherwise the first device whose name contains `spec` (case-insensitive) and that
/// has them; an exact name match wins over a substring match. An empty spec gives the default
/// device. std::nullopt when none matches.
[[nodiscard]] std::optional<DeviceInfo> find_device(std::string_view spec, bool input);

/// As find_device, but a spec that selects nothing throws DeviceError saying why: no device with
/// that index (and the valid range), the device has no input/output channels, or no name
/// matches. @throws DeviceError (also if PortAudio cannot initialise).
[[nodiscard]] DeviceInfo select_device(std::string_view spec, bool input);

struct LiveConfig {
  std::string device;                 ///< index or name substring (find_device); empty: default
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
  std::uint64_t ring_overrun_events = 0;  ///< separate runs of such dropped frames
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
  /// Frames the ring dropped because the reader fell behind (counters().ring_overruns) come
  /// back as silence in their place, so blocks stay contiguous and first_frame stays on the
  /// device's sample clock. (A device overflow loses frames PortAudio does not count: after one,
  /// first_frame lags the device clock by what was lost; counters().input_overflows.)
  /// @throws std::invalid_argument if hop_frames is 0 or more than half the ring.
  const BlockView* read(std::size_t hop_frames,
                        std::chrono::milliseconds timeout = std::chrono::milliseconds(1000));

  /// Frames read() can hand out now without waiting (ring frames plus silence for drops).
  [[nodiscard]] std::size_t available() const noexcept;
  /// True while the stream runs: false before start(), after stop(), and once PortAudio ended
  /// it (a device error, a device gone); the reader then stops waiting and says so.
  [[nodiscard]] bool running() const noexcept;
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
