// The `argonaut` Python module: one submodule per C++ module (audio, phonemes, direction,
// motion) and `hearing` for tools' hearing pipeline. C++ exceptions become Python ones with the
// C++ message: std::invalid_argument -> ValueError, audio::FileError -> argonaut.audio.FileError
// (a RuntimeError), anything else -> RuntimeError (pybind11's standard translation).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "common.hpp"

namespace argonaut::python {

Signal::Signal(const py::handle& obj, const char* what, bool allow_empty,
               std::size_t max_channels) {
  py::array arr = py::isinstance<py::array>(obj) ? py::reinterpret_borrow<py::array>(obj)
                                                 : py::array(py::module_::import("numpy").attr(
                                                       "asarray")(obj));
  const py::dtype dt = arr.dtype();
  if (dt.kind() != 'f' || (dt.itemsize() != 4 && dt.itemsize() != 8))
    throw py::type_error(std::string(what) + ": needs a float32 or float64 array, got dtype " +
                         dt.attr("name").cast<std::string>());
  if (arr.ndim() != 1 && arr.ndim() != 2)
    throw py::value_error(std::string(what) + ": needs shape (samples,) or (channels, samples), "
                          "got " + std::to_string(arr.ndim()) + " dimensions");
  const std::size_t channels = arr.ndim() == 1 ? 1 : static_cast<std::size_t>(arr.shape(0));
  frames_ = static_cast<std::size_t>(arr.shape(arr.ndim() - 1));
  max_channels = std::min(max_channels, kMaxChannels);
  if (channels == 0 || channels > max_channels)
    throw py::value_error(std::string(what) + ": " + std::to_string(channels) +
                          " channels (1 to " + std::to_string(max_channels) + " allowed)");
  if (frames_ == 0 && !allow_empty)
    throw py::value_error(std::string(what) + ": no samples");
  // Rows in place when float32 with unit sample stride; else one converted C-order copy.
  const bool in_place = dt.itemsize() == 4 &&
                        (frames_ <= 1 || arr.strides(arr.ndim() - 1) == sizeof(float));
  keep_ = in_place ? arr
                   : py::array(py::array_t<float, py::array::c_style | py::array::forcecast>::
                                   ensure(arr));
  if (!keep_) throw py::error_already_set();
  const auto* base = static_cast<const char*>(keep_.data());
  const py::ssize_t row_stride = keep_.ndim() == 2 ? keep_.strides(0) : 0;
  rows_.n = channels;
  for (std::size_t c = 0; c < channels; ++c)
    rows_[c] = reinterpret_cast<const float*>(base + static_cast<py::ssize_t>(c) * row_stride);
  // NaN and infinity have every exponent bit set: an integer test the compiler vectorises (a
  // 256-sample block costs tens of nanoseconds); the second pass only names the culprit.
  for (std::size_t c = 0; c < channels; ++c) {
    const float* x = rows_[c];
    std::uint32_t non_finite = 0;
    for (std::size_t i = 0; i < frames_; ++i)
      non_finite |= static_cast<std::uint32_t>(
          (std::bit_cast<std::uint32_t>(x[i]) & 0x7f800000u) == 0x7f800000u);
    if (non_finite == 0) continue;
    for (std::size_t i = 0; i < frames_; ++i)
      if (!std::isfinite(x[i]))
        throw py::value_error(std::string(what) + ": sample " + std::to_string(i) +
                              " of channel " + std::to_string(c) + " is NaN or infinite");
  }
}

audio::BlockView Signal::view(double rate_hz, std::int64_t first_frame) const {
  audio::BlockView v;
  v.channel = std::span<const float* const>(rows_.p.data(), rows_.n);
  v.frames = frames_;
  v.sample_rate_hz = rate_hz;
  v.first_frame = first_frame;
  return v;
}

audio::Buffer Signal::buffer(double rate_hz) const {
  audio::Buffer b;
  b.sample_rate_hz = rate_hz;
  b.channel.resize(rows_.size());
  for (std::size_t c = 0; c < rows_.size(); ++c) b.channel[c].assign(rows_[c], rows_[c] + frames_);
  return b;
}

py::array_t<float> to_numpy(std::vector<float>&& v) {
  auto* owned = new std::vector<float>(std::move(v));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<float>*>(p); });
  return py::array_t<float>({static_cast<py::ssize_t>(owned->size())}, owned->data(),
                            free_when_done);
}

py::array_t<double> to_numpy(std::vector<double>&& v) {
  auto* owned = new std::vector<double>(std::move(v));
  py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>({static_cast<py::ssize_t>(owned->size())}, owned->data(),
                             free_when_done);
}

py::array_t<float> to_numpy(const audio::Buffer& b, bool squeeze) {
  const auto frames = static_cast<py::ssize_t>(b.frames());
  if (squeeze && b.channels() == 1) {
    py::array_t<float> out(frames);
    if (frames > 0) std::memcpy(out.mutable_data(), b.channel[0].data(), b.frames() * sizeof(float));
    return out;
  }
  py::array_t<float> out({static_cast<py::ssize_t>(b.channels()), frames});
  for (std::size_t c = 0; c < b.channels(); ++c)
    if (frames > 0)
      std::memcpy(out.mutable_data(static_cast<py::ssize_t>(c), 0), b.channel[c].data(),
                  b.frames() * sizeof(float));
  return out;
}

double check_rate(double rate_hz, const char* what) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0)
    throw py::value_error(std::string(what) + ": a sample rate must be finite and > 0 Hz, got " +
                          std::to_string(rate_hz));
  return rate_hz;
}

}  // namespace argonaut::python

PYBIND11_MODULE(argonaut, m) {
  namespace py = pybind11;
  namespace ap = argonaut::python;
  m.doc() =
      "argonaut: tonal messaging, direction finding and motion for robots, from numpy.\n\n"
      "Submodules: audio (files, resampling, channel and room simulation), phonemes "
      "(synthesize, Receiver, decode), direction (arrays, locate, Locator, Tracker), motion "
      "(poses, spirals, solvers, plan_through, controller, train) and hearing (the "
      "HearingPipeline: frames with their senders' bearings).";
  m.attr("__version__") = "0.1.0";
  auto sys_modules = py::module_::import("sys").attr("modules");
  auto add = [&](const char* name, const char* doc, void (*bind)(py::module_&)) {
    py::module_ sub = m.def_submodule(name, doc);
    bind(sub);
    sys_modules[(std::string("argonaut.") + name).c_str()] = sub;  // `import argonaut.<name>`
  };
  add("audio", "Audio files (libsndfile), resampling (libsoxr), the channel simulator and the "
      "shoebox room.", &ap::bind_audio);
  add("phonemes", "Profiles, alphabets, synthesis and the streaming receiver.",
      &ap::bind_phonemes);
  add("direction", "Microphone arrays, direction-of-arrival estimators and the tracker.",
      &ap::bind_direction);
  add("motion", "Differential-drive poses, Cornu-spiral segments, solvers, planning, the "
      "tracking controller and the robot train.", &ap::bind_motion);
  add("hearing", "The hearing pipeline: decoded frames with their senders' bearings.",
      &ap::bind_hearing);
}
