// argonaut.hearing: tools' HearingPipeline (tools/argonaut/hearing_pipeline.hpp), the one path
// from multichannel audio to decoded frames with their senders' bearings. Bound, not copied:
// the frame-to-Cue conversion and the locator are the ones `listen`, `demo` and `robot` run.
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <hearing_pipeline.hpp>

#include "common.hpp"
#include "phonemes_py.hpp"

namespace argonaut::python {

namespace {

struct PyHeard {
  phonemes::Frame frame;
  std::optional<direction::BearingEvent> bearing;
  bool for_us = false;
  bool located = false;
  bool partial = false;
  double heard_s = 0;
};

class PyHearing {
 public:
  PyHearing(const py::object& profile, double rate_hz, const direction::ArrayGeometry& array,
            const tools::HearingConfig& config)
      : rate_hz_(check_rate(rate_hz)),
        pipeline_(std::make_unique<tools::HearingPipeline>(profile_of(profile), rate_hz, array,
                                                           config)) {
    pipeline_->on_heard = [this](const tools::HeardEvent& e) {
      PyHeard h;
      h.frame = e.frame;
      h.frame.profile = nullptr;
      h.bearing = e.where.bearing;
      h.for_us = e.for_us;
      h.located = e.located;
      h.partial = e.where.partial;
      h.heard_s = e.heard_s;
      got_.push_back(h);
    };
  }

  std::vector<PyHeard> push(const py::object& block) {
    const Signal s(block, "block", /*allow_empty=*/true, direction::kMaxMics);
    got_.clear();
    if (s.frames() == 0) return {};
    if (s.frames() >= kReleaseGilFrames) {
      py::gil_scoped_release nogil;  // on_heard fills a C++ vector only
      pipeline_->process(s.view(rate_hz_, pipeline_->stream_end_frame()));
    } else {
      pipeline_->process(s.view(rate_hz_, pipeline_->stream_end_frame()));
    }
    return std::move(got_);
  }
  std::vector<PyHeard> flush() {
    got_.clear();
    pipeline_->flush();
    return std::move(got_);
  }
  [[nodiscard]] std::int64_t stream_end_frame() const { return pipeline_->stream_end_frame(); }
  [[nodiscard]] std::size_t channels() const { return pipeline_->channels(); }

 private:
  double rate_hz_;
  std::unique_ptr<tools::HearingPipeline> pipeline_;
  std::vector<PyHeard> got_;
};

}  // namespace

void bind_hearing(py::module_& m) {
  py::class_<PyHeard>(m, "Heard", "A decoded frame and, when it was located, its bearing.")
      .def_readonly("frame", &PyHeard::frame)
      .def_readonly("bearing", &PyHeard::bearing, "BearingEvent (track = sender) or None.")
      .def_readonly("for_us", &PyHeard::for_us, "Intact, and to our address or broadcast.")
      .def_readonly("located", &PyHeard::located, "A bearing was asked for.")
      .def_readonly("partial", &PyHeard::partial, "The frame outlasted the history.")
      .def_readonly("heard_s", &PyHeard::heard_s);

  py::class_<PyHearing>(m, "HearingPipeline",
                        "Receiver on one channel, history ring, frame-to-Cue and CueLocator over "
                        "every microphone: push() (mics, samples) blocks, get Heard events.")
      .def(py::init([](const py::object& profile, double rate_hz,
                       const direction::ArrayGeometry& array, int address,
                       const std::string& locate, const std::string& estimator,
                       double temperature_c, double history_s, std::size_t receiver_channel) {
             if (address < 0 || address > 255)
               throw py::value_error("address: 0..255 (255: broadcast)");
             tools::HearingConfig c;
             c.address = static_cast<std::uint8_t>(address);
             if (locate == "addressed")
               c.locate = tools::LocateFrames::addressed;
             else if (locate == "every")
               c.locate = tools::LocateFrames::every;
             else
               throw py::value_error("locate: 'addressed' or 'every', got '" + locate + "'");
             c.estimator = estimator;
             c.temperature_c = temperature_c;
             c.history_s = history_s;
             c.receiver_channel = receiver_channel;
             if (receiver_channel >= array.size())
               throw py::value_error("receiver_channel: the array has " +
                                     std::to_string(array.size()) + " microphones");
             return std::make_unique<PyHearing>(profile, rate_hz, array, c);
           }),
           py::arg("profile"), py::arg("rate_hz"), py::arg("array"),
           py::arg("address") = phonemes::kBroadcast, py::arg("locate") = "addressed",
           py::arg("estimator") = "SRP-PHAT", py::arg("temperature_c") = 20.0,
           py::arg("history_s") = 20.0, py::arg("receiver_channel") = 0)
      .def("push", &PyHearing::push, py::arg("block"),
           "One block of every microphone; the frames decoded in it, with bearings.")
      .def("flush", &PyHearing::flush, "Ends the stream: the last frames in reception.")
      .def_property_readonly("stream_end_frame", &PyHearing::stream_end_frame)
      .def_property_readonly("channels", &PyHearing::channels);
}

}  // namespace argonaut::python
