// The one hearing pipeline of the composition root (issue 10): multichannel audio in, through a
// BlockSource or block by block; a history ring of the newest audio; phonemes' streaming
// receiver (optional: listen runs its own receivers and asks only for bearings); the single
// frame-to-Cue conversion (frame_cue.hpp); direction's CueLocator over exactly each frame's span
// and tones; and each result handed to a sink (the hearing node publishes it on the sensor
// network, listen prints it). `listen --array`, `locate`, `demo`, `seek`, `robot` and the
// benches run this code, so they compute the same cues and bearings.
//
// Clocks: the pipeline never reads a system clock. Stream times (spans, bearing times) come from
// the blocks' sample clock (BlockView::first_frame); anything else (HeardEvent::heard_s, and the
// register ages a node derives from it) from the SecondsClock passed in, by default the stream
// clock itself (the end of the audio processed so far).
//
// Memory: everything is allocated in the constructor (receiver, locator, history ring and the
// span buffer a bearing is estimated from, each sized to the history). process(), flush() and
// on_frame() allocate nothing (tests/tools/hearing_pipeline_test.cpp counts every malloc).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <argonaut/audio/block.hpp>
#include <argonaut/audio/ring.hpp>
#include <argonaut/direction.hpp>
#include <argonaut/phonemes.hpp>

#include "block_source.hpp"
#include "frame_cue.hpp"

namespace argonaut::tools {

/// Seconds on the robot's monotonic clock. Injected (a simulator's time, a test's counter, a
/// live device's clock), never read from the system by the pipeline.
using SecondsClock = std::function<double()>;

/// Which decoded frames get a bearing.
enum class LocateFrames {
  addressed,  ///< intact frames to our address or to broadcast (a robot's hearing node)
  every,      ///< every frame decoded, damaged ones too (listen --array)
};

struct HearingConfig {
  std::uint8_t address = phonemes::kBroadcast;  ///< our phoneme address (for_us, below)
  LocateFrames locate = LocateFrames::addressed;
  std::string estimator = "SRP-PHAT";  ///< direction::make_estimator's names
  double temperature_c = 20;           ///< air temperature: the speed of sound
  double history_s = 20;               ///< audio kept for bearings (listen --array-window)
  /// The stream's length when known in advance (a file): the history is never longer. 0: unknown.
  std::int64_t frames_hint = 0;
  std::size_t receiver_channel = 0;  ///< the channel the receiver listens to (the first mic)
};

/// The locator configuration every path uses at `rate_hz`: CueLocator's default, the given air
/// temperature, and 512-sample frames below 24 kHz (the default 1024 would span too few
/// periods of a slow stream's hop).
[[nodiscard]] direction::EstimatorConfig hearing_locator_config(double rate_hz,
                                                                double temperature_c = 20);

/// A frame's bearing, as the pipeline found it.
struct Located {
  std::optional<direction::BearingEvent> bearing;  ///< nothing: no usable sound, or not held
  /// The frame began before the oldest audio held (it outlasted the history): its end was used.
  bool partial = false;
};

/// What the pipeline publishes for each frame its receiver decoded.
struct HeardEvent {
  phonemes::Frame frame;
  direction::Cue cue;  ///< cue_from_frame(frame, rate)
  bool for_us = false;  ///< intact, and to our address or to broadcast
  bool located = false;  ///< a bearing was asked for (LocateFrames)
  Located where;         ///< when located; bearing->track is the sender's address
  double heard_s = 0;    ///< the injected clock when the frame was published
};

class HearingPipeline final : public phonemes::FrameSink {
 public:
  /// With a receiver of `profile` on config.receiver_channel: process() decodes, locates and
  /// publishes. @throws std::invalid_argument for a bad configuration (estimator name, rate,
  /// an array too wide for the frames, a history shorter than a sample).
  HearingPipeline(const phonemes::Profile& profile, double rate_hz,
                  const direction::ArrayGeometry& geometry, const HearingConfig& config = {},
                  SecondsClock clock = {});
  /// Without a receiver (listen decodes with its own receivers): process() only keeps the
  /// history, and locate() or on_frame() give frames their bearings.
  HearingPipeline(double rate_hz, const direction::ArrayGeometry& geometry,
                  const HearingConfig& config = {}, SecondsClock clock = {});
  ~HearingPipeline() override;
  HearingPipeline(const HearingPipeline&) = delete;
  HearingPipeline& operator=(const HearingPipeline&) = delete;

  /// Each decoded frame, with its bearing (set at setup time; may be empty).
  std::function<void(const HeardEvent&)> on_heard;

  /// One block of every microphone (channel c = microphone c), on the stream's sample clock.
  /// @throws std::invalid_argument when its channel count or rate differs from the pipeline's.
  void process(const audio::BlockView& block);
  /// The receiver's last partial frame at the end of the input (nothing without a receiver).
  void flush();
  /// Reads `source` to its end (or a stop request: interrupt.hpp), then flushes. Returns the
  /// frames read. @throws std::invalid_argument when the source's channels or rate differ from
  /// the pipeline's; whatever source.next() throws.
  std::int64_t run(BlockSource& source);

  /// A frame's bearing from the history: over the part of [first_frame, end_frame) still held
  /// (nothing when none is). @throws std::invalid_argument as CueLocator::locate (a frame on
  /// another sample clock).
  [[nodiscard]] Located locate(const phonemes::Frame& frame);
  /// A decoded frame (from this pipeline's receiver, or another on the same stream): locates it
  /// as the config says and hands it to on_heard.
  void on_frame(const phonemes::Frame& frame) override;

  /// The injected clock (the stream clock when none was given).
  [[nodiscard]] double now_s() const;
  /// One past the last stream frame processed.
  [[nodiscard]] std::int64_t stream_end_frame() const noexcept { return stream_end_; }
  [[nodiscard]] double sample_rate_hz() const noexcept { return rate_hz_; }
  [[nodiscard]] std::size_t channels() const noexcept { return history_.channels(); }
  [[nodiscard]] const HearingConfig& config() const noexcept { return config_; }
  [[nodiscard]] const audio::HistoryRing& history() const noexcept { return history_; }
  [[nodiscard]] const direction::CueLocator& locator() const noexcept { return *locator_; }
  /// nullptr without a receiver.
  [[nodiscard]] const phonemes::Receiver* receiver() const noexcept { return receiver_.get(); }

 private:
  HearingConfig config_;
  double rate_hz_;
  SecondsClock clock_;
  std::unique_ptr<phonemes::Receiver> receiver_;
  std::unique_ptr<direction::CueLocator> locator_;
  audio::HistoryRing history_;
  // A frame's span, unwrapped for the locator: history-sized, uninitialised (pages are touched
  // only as far as the longest span located).
  std::vector<std::unique_ptr<float[]>> span_;
  std::vector<float*> span_out_;        ///< span_'s channels, to read the history into
  std::vector<const float*> span_in_;   ///< the same, as the locator's view
  std::int64_t stream_end_ = 0;
};

}  // namespace argonaut::tools
