// BlockSource over audio::LiveInput: a microphone (or an array's channels) through PortAudio,
// cut into fixed hops; and the options and anomaly reports `listen --live` and `locate --live`
// share.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <argonaut/audio/live.hpp>

#include "block_source.hpp"

namespace argonaut::tools {

/// --live and its companions.
struct LiveOptions {
  bool live = false;
  std::string device;      ///< --device: PortAudio index or name substring; empty: the default
  double rate_hz = 48000;  ///< --rate
  std::size_t channels = 0;  ///< --channels; 0: the command's default (1, or the array's mics)
  double seconds = 0;        ///< --seconds of audio, then stop; 0: until Ctrl-C
};

/// Adds --live, --device, --rate, --channels and --seconds to `cmd`.
void add_live_options(CLI::App& cmd, LiveOptions& options);

/// A DeviceError message with the hint where the device names and indices are listed.
[[nodiscard]] std::string device_hint(const std::string& what);

class LiveSource final : public BlockSource {
 public:
  /// 1024 frames: 21 ms at 48 kHz. The receivers and the direction path take any block size;
  /// a hop this short keeps the printing latency at the decoder's own.
  static constexpr std::size_t kHopFrames = 1024;
  /// The device's input buffer (PortAudio's suggested latency): deep enough to ride out a
  /// loaded scheduler without input overflows, far below a frame's airtime. (Capturing a
  /// PulseAudio sink's monitor needs the sink loaded with norewinds=1: its rewinds re-deliver
  /// audio already captured when a stream starts playing, which a deep buffer makes long enough
  /// to damage frames. A microphone has no rewinds. docs/AUDIO.md.)
  static constexpr double kDeviceLatencyS = 0.1;
  /// The ring between the callback and this reader: the reader may fall this far behind (a
  /// slow receiver, a busy machine) before frames are dropped (then counted, and replaced by
  /// silence so that the numbering stays on the device clock).
  static constexpr double kRingS = 4.0;

  /// Opens and starts the device, and returns once its first block is in (audio flows), or a
  /// stop was requested. @throws audio::DeviceError naming the device on failure.
  LiveSource(const LiveOptions& options, std::size_t channels);
  ~LiveSource() override;

  [[nodiscard]] std::size_t channels() const noexcept override { return input_->channels(); }
  [[nodiscard]] double sample_rate_hz() const noexcept override {
    return input_->sample_rate_hz();
  }
  [[nodiscard]] std::string name() const override { return "live:" + input_->device().name; }

  /// The next hop. A slow device is waited for (a read timeout is not an end) until
  /// stop_requested(): then the stream stops and what the ring still holds comes out (the last
  /// block may be short), then nullptr. nullptr also after --seconds of audio.
  /// @throws audio::DeviceError when PortAudio ends the stream (a device error or unplugged).
  [[nodiscard]] const audio::BlockView* next() override;

  /// overflows: device input overflows + runs of ring drops; underflows: device input
  /// underflows; frames_lost: frames the ring dropped (replaced by silence).
  [[nodiscard]] SourceCounters counters() const noexcept override;
  /// A hop is in the ring (or the first block, the end, a stop or a dead stream is pending).
  [[nodiscard]] bool ready() const noexcept override;
  [[nodiscard]] const audio::LiveInput& input() const noexcept { return *input_; }

 private:
  std::unique_ptr<audio::LiveInput> input_;
  std::int64_t limit_frames_ = 0;  ///< 0: no limit
  std::int64_t delivered_ = 0;
  bool stopping_ = false;
  const audio::BlockView* first_ = nullptr;  ///< read by the constructor, handed out first
};

/// Reports a source's anomalies, never silently: a line on standard error when they grow (at
/// most one per kEvery_s of audio), a summary line at the end when there were any, and the
/// final JSON object {"source", "overflows", "underflows", "frames_lost"}.
class CounterReport {
 public:
  static constexpr double kEvery_s = 10;
  CounterReport(std::string command, const BlockSource& source)
      : command_(std::move(command)), source_(source) {}
  /// After each block: `stream_frame` is where the stream has been read to.
  void poll(std::int64_t stream_frame);
  /// The summary line on standard error, when any counter is not zero.
  void finish() const;
  [[nodiscard]] nlohmann::json json() const;

 private:
  std::string command_;
  const BlockSource& source_;
  SourceCounters reported_{};
  std::int64_t next_report_frame_ = 0;
};

}  // namespace argonaut::tools
