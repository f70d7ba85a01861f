// Sample-rate conversion through libsoxr (streaming, any ratio, including clock-drift ratios).
#pragma once

#include <cstddef>
#include <memory>
#include <span>

#include "argonaut/audio/block.hpp"

namespace argonaut::audio {

/// Streaming mono resampler. The output for a given input stream does not depend on how the
/// input is cut into blocks. Allocates only in the constructor.
/// libsoxr's quality recipes. `medium` (16-bit precision) keeps a receiver's state small;
/// `high` (20-bit, the default) is for audio that is listened to or analysed further.
enum class ResampleQuality { low, medium, high, very_high };

class Resampler {
 public:
  /// @throws std::invalid_argument if a rate is <= 0.
  Resampler(double input_rate_hz, double output_rate_hz,
            ResampleQuality quality = ResampleQuality::high);
  ~Resampler();
  Resampler(const Resampler&) = delete;
  Resampler& operator=(const Resampler&) = delete;

  /// Consumes all of `in` and writes up to out.size() samples; returns how many were written.
  /// out.size() >= max_output(in.size()) guarantees nothing is held back beyond the filter delay.
  /// Real-time safe (no allocation, no locks).
  std::size_t process(std::span<const float> in, std::span<float> out) noexcept;
  /// Flushes the filter tail at the end of a stream.
  std::size_t flush(std::span<float> out) noexcept;
  [[nodiscard]] std::size_t max_output(std::size_t input_frames) const noexcept;
  [[nodiscard]] double ratio() const noexcept { return output_rate_hz_ / input_rate_hz_; }

 private:
  double input_rate_hz_;
  double output_rate_hz_;
  void prime(double input_rate_hz, double output_rate_hz);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whole-buffer conversion (every channel), delay-compensated so sample n of the output
/// corresponds to time n / output_rate_hz of the input.
[[nodiscard]] Buffer resample(const Buffer& in, double output_rate_hz);

}  // namespace argonaut::audio
