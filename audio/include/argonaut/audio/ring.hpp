// A planar, single-producer single-consumer, lock-free ring of float frames: the hand-over from
// a real-time audio callback to a worker thread (miniaudio ma_pcm_rb, PortAudio's
// PaUtilRingBuffer).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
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

}  // namespace argonaut::audio
