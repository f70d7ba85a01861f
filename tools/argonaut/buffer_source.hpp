// BlockSource over an audio::Buffer held in memory: the channel simulator's output, a test's or a
// bench's signal, fed to the hearing pipeline exactly as a file or a device would be.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

#include <argonaut/audio/block.hpp>

#include "block_source.hpp"
#include "interrupt.hpp"

namespace argonaut::tools {

class BufferSource final : public BlockSource {
 public:
  static constexpr std::size_t kBlockFrames = 4096;
  /// Reads `buffer` (which must outlive the source) in blocks of `block_frames` (>= 1) frames;
  /// its frame 0 is stream frame `first_frame`. @throws std::invalid_argument for a buffer
  /// without channels or rate, or block_frames 0.
  explicit BufferSource(const audio::Buffer& buffer, std::size_t block_frames = kBlockFrames,
                        std::int64_t first_frame = 0, std::string name = "buffer")
      : buffer_(buffer), cut_(buffer, first_frame), block_frames_(block_frames),
        name_(std::move(name)) {
    if (buffer.channels() == 0 || !(buffer.sample_rate_hz > 0) || block_frames == 0)
      throw std::invalid_argument("BufferSource: a buffer with channels, a rate > 0 and blocks "
                                  "of at least one frame");
  }

  [[nodiscard]] std::size_t channels() const noexcept override { return buffer_.channels(); }
  [[nodiscard]] double sample_rate_hz() const noexcept override {
    return buffer_.sample_rate_hz;
  }
  [[nodiscard]] std::int64_t frames_hint() const noexcept override {
    return static_cast<std::int64_t>(buffer_.frames());
  }
  [[nodiscard]] std::string name() const override { return name_; }
  /// nullptr at the end of the buffer, or once stop_requested().
  [[nodiscard]] const audio::BlockView* next() override {
    if (stop_requested()) return nullptr;
    return cut_.next(block_frames_);
  }

 private:
  const audio::Buffer& buffer_;
  audio::BlockCutter cut_;
  std::size_t block_frames_;
  std::string name_;
};

}  // namespace argonaut::tools
