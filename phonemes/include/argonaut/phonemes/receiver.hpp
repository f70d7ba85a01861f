// The streaming receiver: audio blocks in, frames out.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "argonaut/audio/block.hpp"
#include "argonaut/phonemes/frame.hpp"

namespace argonaut::phonemes {

/// Receives frames. The Frame reference is valid only during the call.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void on_frame(const Frame& frame) = 0;
};

struct ReceiverOptions {
  std::size_t channel = 0;       ///< which channel of a multichannel block to listen to
  std::size_t decode_slots = 2;  ///< frames that can be in reception at once (>= 1)
  /// Detection threshold on the preamble score (mean normalised tone power); higher is
  /// stricter. With the default the detector fires about 10 times an hour in white noise and
  /// 100 times an hour in speech babble; the preamble check and the header reject those.
  double detection_threshold = 2.8;
  bool report_damaged = true;  ///< also hand out frames whose checks failed (ok == false)
};

/// Anomalies and events, counted, never decremented (libcanard's err struct).
struct ReceiverCounters {
  std::uint64_t samples = 0;              ///< input samples consumed
  std::uint64_t nan_samples = 0;          ///< non-finite input samples (replaced by 0)
  std::uint64_t detections = 0;           ///< preamble candidates from the detector
  std::uint64_t rejected_detections = 0;  ///< candidates the preamble check turned down
  std::uint64_t header_failures = 0;      ///< detections whose header check failed
  std::uint64_t headers_ok = 0;           ///< detections whose header check passed
  std::uint64_t frames_ok = 0;
  std::uint64_t frames_damaged = 0;  ///< header ok, payload check failed
  std::uint64_t slots_busy = 0;      ///< detections dropped because every slot was busy
  std::uint64_t overruns = 0;        ///< a frame's samples left the history before use
};

/// Streaming receiver for one profile. All memory is allocated in the constructor (how much is
/// measured, not self-reported: tests/phonemes/nomalloc_test.cpp counts every malloc, including
/// libfec's, FFTW's and libsoxr's); process() and flush() do not allocate, lock or block.
/// The same messages come out for any block size and any input rate whose Nyquist frequency
/// clears the band.
class Receiver {
 public:
  /// @throws std::invalid_argument if the profile is invalid or the band does not fit the rate.
  Receiver(const Profile& profile, double input_rate_hz, const ReceiverOptions& options = {});
  ~Receiver();
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;

  /// Consumes one block (any size >= 0; its rate must equal input_rate_hz) and reports every
  /// frame completed in it. Real-time safe. A block of another rate is counted and ignored.
  void process(const audio::BlockView& block, FrameSink& sink) noexcept;
  /// Ends the stream: lets frames still in reception finish on silence.
  void flush(FrameSink& sink) noexcept;
  /// Forgets everything in reception (keeps counters).
  void reset() noexcept;

  [[nodiscard]] const ReceiverCounters& counters() const noexcept;
  [[nodiscard]] const Profile& profile() const noexcept;
  /// Carrier sense (the link layer's set_channel_busy): true from the moment the detector
  /// fires on a preamble in the band until that frame is decoded or given up (its preamble or
  /// header check failed, or its last symbol was measured), as of the samples consumed so far.
  /// It rises about one preamble after the frame starts (the preamble must have been heard)
  /// and falls when the frame's last symbol has been processed. Real-time safe: no allocation,
  /// a scan of decode_slots flags.
  [[nodiscard]] bool in_reception() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Convenience: decodes a whole buffer (channel `options.channel`) with block size `block`.
[[nodiscard]] std::vector<Frame> decode_buffer(const Profile& profile, const audio::Buffer& sound,
                                               const ReceiverOptions& options = {},
                                               std::size_t block = 4096);

}  // namespace argonaut::phonemes
