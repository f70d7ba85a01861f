// Planar float32 audio blocks: the one view type every source (file, device, simulator) yields.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace argonaut::audio {

/// A non-owning view of planar float32 samples. Valid only for the duration of the call it is
/// passed to (like libcanard's canard_payload_t). channel[c][0..frames) are the samples of
/// channel c, nominally in [-1, 1].
struct BlockView {
  std::span<const float* const> channel;  ///< one pointer per channel
  std::size_t frames = 0;                 ///< samples per channel in this block
  double sample_rate_hz = 0;              ///< > 0
  std::int64_t first_frame = 0;           ///< exact sample index of frame 0 in the stream
  /// ADC time of frame 0, only when a live device supplied one (never invented for files).
  std::chrono::steady_clock::time_point t0{};
  bool has_t0 = false;

  [[nodiscard]] std::size_t channels() const noexcept { return channel.size(); }
};

/// Owning planar buffer: channel[c] holds frames() samples. The common currency of files, the
/// channel simulator and tests.
struct Buffer {
  double sample_rate_hz = 0;
  std::vector<std::vector<float>> channel;

  Buffer() = default;
  Buffer(std::size_t channels, std::size_t frames, double rate_hz)
      : sample_rate_hz(rate_hz), channel(channels, std::vector<float>(frames, 0.0f)) {}

  [[nodiscard]] std::size_t channels() const noexcept { return channel.size(); }
  [[nodiscard]] std::size_t frames() const noexcept {
    return channel.empty() ? 0 : channel.front().size();
  }
  [[nodiscard]] double duration_s() const noexcept {
    return sample_rate_hz > 0 ? static_cast<double>(frames()) / sample_rate_hz : 0.0;
  }
};

/// Cuts a Buffer into BlockViews of at most `block_frames` frames, keeping the pointer array
/// alive. Usage: `BlockCutter cut(buf); while (auto v = cut.next(256)) rx.process(*v, ...);`
class BlockCutter {
 public:
  explicit BlockCutter(const Buffer& buffer, std::int64_t first_frame = 0)
      : buffer_(&buffer), first_frame_(first_frame), pointers_(buffer.channels()) {}

  /// The next block of at most block_frames (>= 1) frames, or nullptr at the end.
  const BlockView* next(std::size_t block_frames) noexcept {
    const std::size_t total = buffer_->frames();
    if (position_ >= total || block_frames == 0) return nullptr;
    const std::size_t n = std::min(block_frames, total - position_);
    for (std::size_t c = 0; c < pointers_.size(); ++c)
      pointers_[c] = buffer_->channel[c].data() + position_;
    view_.channel = std::span<const float* const>(pointers_.data(), pointers_.size());
    view_.frames = n;
    view_.sample_rate_hz = buffer_->sample_rate_hz;
    view_.first_frame = first_frame_ + static_cast<std::int64_t>(position_);
    position_ += n;
    return &view_;
  }

 private:
  const Buffer* buffer_;
  std::int64_t first_frame_ = 0;
  std::size_t position_ = 0;
  std::vector<const float*> pointers_;
  BlockView view_{};
};

}  // namespace argonaut::audio
