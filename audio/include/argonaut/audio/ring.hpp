// A planar, single-producer single-consumer, lock-free ring of float frames: the hand-over from
// a real-time audio callback to a worker thread (miniaudio ma_pcm_rb, PortAudio's
// PaUtilRingBuffer).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <vector>

namespace argonaut::audio {

/// Fixed-capacity planar ring. One thread writes (write_*), one thread reads (read_*). All
/// methods except the constructor are real-time safe: no allocation, no locks, no system calls.
class PlanarRing {
 public:
  /// capacity_frames is rounded up to a power of two. @throws std::invalid_argument if either
  /// argument is 0.
  PlanarRing(std::size_t channels, std::size_t capacity_frames) {
    if (channels == 0 || capacity_frames == 0)
      throw std::invalid_argument("PlanarRing: channels and capacity must be > 0");
    capacity_ = 1;
    while (capacity_ < capacity_frames) capacity_ *= 2;
    data_.assign(channels, std::vector<float>(capacity_, 0.0f));
  }

  [[nodiscard]] std::size_t channels() const noexcept { return data_.size(); }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  /// Frames ready to read (consumer side).
  [[nodiscard]] std::size_t readable() const noexcept {
    return static_cast<std::size_t>(write_.load(std::memory_order_acquire) -
                                    read_.load(std::memory_order_relaxed));
  }
  /// Frames that can be written (producer side).
  [[nodiscard]] std::size_t writable() const noexcept {
    return capacity_ - static_cast<std::size_t>(write_.load(std::memory_order_relaxed) -
                                                read_.load(std::memory_order_acquire));
  }
  /// Total frames ever written / read: the stream's frame index.
  [[nodiscard]] std::uint64_t written() const noexcept {
    return write_.load(std::memory_order_acquire);
  }
  [[nodiscard]] std::uint64_t consumed() const noexcept {
    return read_.load(std::memory_order_acquire);
  }

  /// Producer: writes up to `frames` frames from interleaved samples with `stride` floats per
  /// frame (channel c at offset c; missing channels are zero, a null pointer writes silence).
  /// Returns frames written (less than asked when the ring is full).
  std::size_t write_interleaved(const float* interleaved, std::size_t stride,
                                std::size_t frames) noexcept {
    const std::size_t n = std::min(frames, writable());
    const std::uint64_t w = write_.load(std::memory_order_relaxed);
    for (std::size_t c = 0; c < data_.size(); ++c) {
      float* dst = data_[c].data();
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t at = static_cast<std::size_t>(w + i) & (capacity_ - 1);
        dst[at] = (interleaved && c < stride) ? interleaved[i * stride + c] : 0.0f;
      }
    }
    write_.store(w + n, std::memory_order_release);
    return n;
  }

  /// Producer: writes up to `frames` frames from planar channels (src[c] for c < src_channels;
  /// channel c >= src_channels repeats the last source channel).
  std::size_t write_planar(const float* const* src, std::size_t src_channels,
                           std::size_t frames) noexcept {
    const std::size_t n = std::min(frames, writable());
    const std::uint64_t w = write_.load(std::memory_order_relaxed);
    for (std::size_t c = 0; c < data_.size(); ++c) {
      const float* s = src[std::min(c, src_channels - 1)];
      float* dst = data_[c].data();
      for (std::size_t i = 0; i < n; ++i)
        dst[static_cast<std::size_t>(w + i) & (capacity_ - 1)] = s[i];
    }
    write_.store(w + n, std::memory_order_release);
    return n;
  }

  /// Consumer: reads up to `frames` frames into planar destinations dst[c] (one per channel).
  std::size_t read_planar(float* const* dst, std::size_t frames) noexcept {
    const std::size_t n = std::min(frames, readable());
    const std::uint64_t r = read_.load(std::memory_order_relaxed);
    for (std::size_t c = 0; c < data_.size(); ++c) {
      const float* src = data_[c].data();
      for (std::size_t i = 0; i < n; ++i)
        dst[c][i] = src[static_cast<std::size_t>(r + i) & (capacity_ - 1)];
    }
    read_.store(r + n, std::memory_order_release);
    return n;
  }

  /// Consumer: reads up to `frames` frames into interleaved output with `stride` floats per
  /// frame (stride may exceed channels(); extra slots are zeroed).
  std::size_t read_interleaved(float* out, std::size_t stride, std::size_t frames) noexcept {
    const std::size_t n = std::min(frames, readable());
    const std::uint64_t r = read_.load(std::memory_order_relaxed);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t c = 0; c < stride; ++c)
        out[i * stride + c] =
            c < data_.size() ? data_[c][static_cast<std::size_t>(r + i) & (capacity_ - 1)] : 0.0f;
    read_.store(r + n, std::memory_order_release);
    return n;
  }

 private:
  std::size_t capacity_ = 0;
  std::vector<std::vector<float>> data_;
  alignas(64) std::atomic<std::uint64_t> write_{0};
  alignas(64) std::atomic<std::uint64_t> read_{0};
};

/// Fixed-capacity planar history of the newest frames of one stream, numbered by the stream's
/// sample clock, read back by span (the audio a bearing is estimated over once a message has
/// been decoded). Single-threaded. The capacity is exact (not rounded up) and allocated in the
/// constructor, uninitialised: memory pages are touched only as frames arrive, so a history
/// longer than its stream costs what the stream holds. write() and read() are real-time safe.
class HistoryRing {
 public:
  /// @throws std::invalid_argument if either argument is 0.
  HistoryRing(std::size_t channels, std::size_t capacity_frames) : capacity_(capacity_frames) {
    if (channels == 0 || capacity_frames == 0)
      throw std::invalid_argument("HistoryRing: channels and capacity must be > 0");
    data_.reserve(channels);
    for (std::size_t c = 0; c < channels; ++c)
      data_.push_back(std::make_unique_for_overwrite<float[]>(capacity_frames));
  }

  [[nodiscard]] std::size_t channels() const noexcept { return data_.size(); }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  /// Stream frames [begin_frame(), end_frame()) are held (empty when equal).
  [[nodiscard]] std::int64_t begin_frame() const noexcept {
    return end_ - static_cast<std::int64_t>(held_);
  }
  [[nodiscard]] std::int64_t end_frame() const noexcept { return end_; }
  [[nodiscard]] std::size_t held() const noexcept { return held_; }

  /// Forgets everything held; the next write may start at any stream frame.
  void clear() noexcept {
    held_ = 0;
    end_ = 0;
  }

  /// Appends `frames` frames starting at stream frame `first_frame`, channel c from src[c]
  /// (channels() pointers). A block that does not follow the held frames (a gap or a step
  /// back in the stream clock) clears the history first, so no span is ever read across a
  /// discontinuity. Only the newest capacity() frames are kept.
  void write(const float* const* src, std::size_t frames, std::int64_t first_frame) noexcept {
    if (held_ > 0 && first_frame != end_) held_ = 0;
    std::size_t skip = 0;
    if (frames > capacity_) skip = frames - capacity_;  // only the newest capacity_ matter
    const std::int64_t start = first_frame + static_cast<std::int64_t>(skip);
    for (std::size_t c = 0; c < data_.size(); ++c) {
      float* dst = data_[c].get();
      std::size_t pos = slot(start);
      for (std::size_t i = skip; i < frames;) {
        const std::size_t run = std::min(frames - i, capacity_ - pos);
        std::copy(src[c] + i, src[c] + i + run, dst + pos);
        i += run;
        pos = pos + run == capacity_ ? 0 : pos + run;
      }
    }
    end_ = first_frame + static_cast<std::int64_t>(frames);
    held_ = std::min(capacity_, held_ + frames);
  }

  /// Copies stream frames [first, end) into dst[c][0, end - first) for every channel. Returns
  /// false and copies nothing unless the whole span is held (and end > first).
  bool read(std::int64_t first, std::int64_t end, float* const* dst) const noexcept {
    if (!(end > first && first >= begin_frame() && end <= end_)) return false;
    const auto n = static_cast<std::size_t>(end - first);
    for (std::size_t c = 0; c < data_.size(); ++c) {
      const float* src = data_[c].get();
      std::size_t pos = slot(first);
      for (std::size_t i = 0; i < n;) {
        const std::size_t run = std::min(n - i, capacity_ - pos);
        std::copy(src + pos, src + pos + run, dst[c] + i);
        i += run;
        pos = pos + run == capacity_ ? 0 : pos + run;
      }
    }
    return true;
  }

 private:
  // Where stream frame f lives: frames keep their slot (f mod capacity) for their lifetime.
  [[nodiscard]] std::size_t slot(std::int64_t f) const noexcept {
    const auto cap = static_cast<std::int64_t>(capacity_);
    return static_cast<std::size_t>(((f % cap) + cap) % cap);
  }

  std::size_t capacity_;
  std::vector<std::unique_ptr<float[]>> data_;
  std::size_t held_ = 0;
  std::int64_t end_ = 0;
};

}  // namespace argonaut::audio
