// Shared by the binding sources: numpy <-> planar float32 audio, and vectors handed to numpy
// without a copy.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <argonaut/audio/block.hpp>

namespace argonaut::python {

namespace py = pybind11;

/// A signal from Python, as planar float32 rows: (samples,) is one channel, (channels,
/// samples) several. A float32 array whose rows are contiguous is viewed in place (no copy);
/// float64 or a strided float32 layout is converted once. Anything else is refused:
///   TypeError  for a non-float dtype (int, complex, object...),
///   ValueError for another number of dimensions, no channels, no samples (unless
///              allow_empty), or a NaN/infinite sample (its channel and index are named).
class Signal {
 public:
  static constexpr std::size_t kMaxChannels = 64;
  Signal(const py::handle& obj, const char* what, bool allow_empty = false,
         std::size_t max_channels = kMaxChannels);

  [[nodiscard]] std::size_t channels() const noexcept { return rows_.size(); }
  [[nodiscard]] std::size_t frames() const noexcept { return frames_; }
  /// A view valid as long as this Signal.
  [[nodiscard]] audio::BlockView view(double rate_hz, std::int64_t first_frame = 0) const;
  /// An owning copy (for the APIs that take an audio::Buffer).
  [[nodiscard]] audio::Buffer buffer(double rate_hz) const;
  [[nodiscard]] const float* row(std::size_t c) const noexcept { return rows_[c]; }

 private:
  py::array keep_;  // the array the rows point into (the caller's, or the converted copy)
  struct Rows {  // inline, not a vector: no allocation per block on the streaming paths
    std::array<const float*, kMaxChannels> p{};
    std::size_t n = 0;
    [[nodiscard]] std::size_t size() const noexcept { return n; }
    const float*& operator[](std::size_t i) noexcept { return p[i]; }
    const float* operator[](std::size_t i) const noexcept { return p[i]; }
  } rows_;
  std::size_t frames_ = 0;
};

/// A 1-D float32 numpy array owning `v` (moved, not copied).
py::array_t<float> to_numpy(std::vector<float>&& v);
/// A (channels, frames) float32 array from a Buffer (one copy into a contiguous block), or
/// (frames,) when `squeeze` and there is one channel.
py::array_t<float> to_numpy(const audio::Buffer& b, bool squeeze = false);
/// A 1-D float64 array owning `v`.
py::array_t<double> to_numpy(std::vector<double>&& v);

/// Streaming pushes of at least this many frames release the GIL while C++ works (a long block
/// is milliseconds of work); shorter ones keep it, as releasing costs more than they take.
inline constexpr std::size_t kReleaseGilFrames = 16384;

/// Refuses a rate that is not finite and > 0 (ValueError naming `what`).
double check_rate(double rate_hz, const char* what = "rate");

void bind_audio(py::module_& m);
void bind_phonemes(py::module_& m);
void bind_direction(py::module_& m);
void bind_motion(py::module_& m);
void bind_hearing(py::module_& m);

}  // namespace argonaut::python
