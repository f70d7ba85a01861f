// argonaut.direction: microphone arrays, the estimators (one shot and streaming) and the
// tracker (direction/include/argonaut/direction/*.hpp).
#include <pybind11/stl.h>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <argonaut/direction/cue.hpp>
#include <argonaut/direction/estimator.hpp>
#include <argonaut/direction/events.hpp>
#include <argonaut/direction/geometry.hpp>
#include <argonaut/direction/tracker.hpp>

#include "common.hpp"
#include "vec.hpp"

namespace argonaut::python {

namespace dir = argonaut::direction;

namespace {

/// An Estimate that owns its directions (the C++ one's span is valid only during the call).
struct PyEstimate {
  std::int64_t first_frame = 0;
  std::size_t frame_samples = 0;
  double sample_rate_hz = 0;
  float level_db = -200;
  std::array<dir::Doa, dir::kMaxSources> doa{};
  std::size_t count = 0;

  static PyEstimate of(const dir::Estimate& e) {
    PyEstimate p;
    p.first_frame = e.first_frame;
    p.frame_samples = e.frame_samples;
    p.sample_rate_hz = e.sample_rate_hz;
    p.level_db = e.level_db;
    p.count = std::min(e.doas.size(), p.doa.size());
    for (std::size_t i = 0; i < p.count; ++i) p.doa[i] = e.doas[i];
    return p;
  }
  [[nodiscard]] dir::Estimate view() const {
    dir::Estimate e;
    e.first_frame = first_frame;
    e.frame_samples = frame_samples;
    e.sample_rate_hz = sample_rate_hz;
    e.level_db = level_db;
    e.doas = std::span<const dir::Doa>(doa.data(), count);
    return e;
  }
  [[nodiscard]] double time_s() const { return view().time_s(); }
  [[nodiscard]] std::vector<dir::Doa> doas() const { return {doa.begin(), doa.begin() + static_cast<std::ptrdiff_t>(count)}; }
};

struct CollectEstimates final : dir::DoaSink {
  std::vector<PyEstimate> got;
  void on_estimate(const dir::Estimate& e) noexcept override {
    if (got.size() < got.capacity()) got.push_back(PyEstimate::of(e));  // capacity set per block
  }
};

dir::EstimatorConfig config_or_default(const std::optional<dir::EstimatorConfig>& config,
                                       double rate_hz) {
  dir::EstimatorConfig c = config ? *config : dir::CueLocator::default_config(rate_hz);
  c.sample_rate_hz = rate_hz;
  return c;
}

class PyLocator {
 public:
  PyLocator(const dir::ArrayGeometry& array, double rate_hz, const std::string& estimator,
            const std::optional<dir::EstimatorConfig>& config)
      : rate_hz_(check_rate(rate_hz)),
        est_(dir::make_estimator(estimator, array, config_or_default(config, rate_hz))) {}

  std::vector<PyEstimate> push(const py::object& block) {
    const Signal s(block, "block", /*allow_empty=*/true, dir::kMaxMics);
    sink_.got.clear();
    if (s.frames() == 0) return {};
    sink_.got.reserve(s.frames() / est_->config().hop_samples + 2);
    std::error_code ec;
    if (s.frames() >= kReleaseGilFrames) {
      py::gil_scoped_release nogil;
      ec = est_->process(s.view(rate_hz_, next_frame_), sink_);
    } else {
      ec = est_->process(s.view(rate_hz_, next_frame_), sink_);
    }
    if (ec) throw py::value_error("block: " + ec.message());
    next_frame_ += static_cast<std::int64_t>(s.frames());
    return sink_.got;
  }
  [[nodiscard]] py::array_t<float> spectrum() const {
    const auto sp = est_->spectrum();
    return to_numpy(std::vector<float>(sp.begin(), sp.end()));
  }
  [[nodiscard]] std::string name() const { return std::string(est_->name()); }
  void reset() {
    est_->reset();
  }

 private:
  double rate_hz_;
  std::unique_ptr<dir::Estimator> est_;
  CollectEstimates sink_;
  std::int64_t next_frame_ = 0;
};

class PyTracker {
 public:
  PyTracker(const dir::ArrayGeometry& array, const dir::TrackerConfig& config)
      : tracker_(array, config) {}
  std::vector<dir::BearingEvent> update(const PyEstimate& e) {
    std::array<dir::BearingEvent, dir::kMaxTracks> out{};
    const std::size_t n = tracker_.update(e.view(), out);
    return {out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n)};
  }
  void add_yaw(double t_s, double yaw_rad) { tracker_.add_yaw(t_s, yaw_rad); }
  [[nodiscard]] double yaw_at(double t_s) const { return tracker_.yaw_at(t_s); }
  [[nodiscard]] std::uint32_t tracks_started() const { return tracker_.tracks_started(); }
  [[nodiscard]] py::list tracks() const {
    py::list out;
    for (const auto& t : tracker_.tracks()) {
      py::dict d;
      d["id"] = t.id;
      d["azimuth_w_rad"] = t.azimuth_w_rad;
      d["rate_rad_s"] = t.rate_rad_s;
      d["first_s"] = t.first_s;
      d["last_s"] = t.last_s;
      d["hits"] = t.hits;
      d["confidence"] = t.confidence;
      d["mirrored"] = t.mirrored;
      out.append(d);
    }
    return out;
  }
  void reset() { tracker_.reset(); }

 private:
  dir::Tracker tracker_;
};

}  // namespace

void bind_bearing_event(py::module_& m) {
  py::class_<dir::BearingEvent>(m, "BearingEvent", "One bearing of one source.")
      .def_readonly("first_frame", &dir::BearingEvent::first_frame)
      .def_readonly("sample_rate_hz", &dir::BearingEvent::sample_rate_hz)
      .def_property_readonly("time_s", &dir::BearingEvent::time_s)
      .def_readonly("azimuth_array_rad", &dir::BearingEvent::azimuth_array_rad)
      .def_readonly("azimuth_robot_rad", &dir::BearingEvent::azimuth_robot_rad)
      .def_readonly("confidence", &dir::BearingEvent::confidence)
      .def_readonly("track", &dir::BearingEvent::track)
      .def_readonly("mirrored", &dir::BearingEvent::mirrored)
      .def_readonly("level_db", &dir::BearingEvent::level_db)
      .def("__repr__", [](const dir::BearingEvent& e) {
        return "<BearingEvent " + std::to_string(dir::rad_to_deg(e.azimuth_robot_rad)) +
               " deg (robot), confidence " + std::to_string(e.confidence) + ", track " +
               std::to_string(e.track) + ">";
      });
}

void bind_direction(py::module_& m) {
  m.def("speed_of_sound_m_s", &dir::speed_of_sound_m_s, py::arg("temperature_c") = 20.0);
  m.def("wrap_pi", &dir::wrap_pi, py::arg("angle_rad"), "Wraps an angle to (-pi, pi].");
  m.def("angle_distance", &dir::angle_distance, py::arg("a_rad"), py::arg("b_rad"));
  m.def("max_aperture_m", &dir::max_aperture_m, py::arg("frame_samples"),
        py::arg("sample_rate_hz"), py::arg("temperature_c") = 20.0);
  m.attr("ESTIMATORS") = py::make_tuple("SRP-PHAT", "GCC-PHAT", "MUSIC", "NormMUSIC");

  py::class_<dir::MountPose>(m, "MountPose", "The array frame's pose on the robot base.")
      .def(py::init([](double x_m, double y_m, double yaw_rad) {
             return dir::MountPose{x_m, y_m, yaw_rad};
           }),
           py::arg("x_m") = 0.0, py::arg("y_m") = 0.0, py::arg("yaw_rad") = 0.0)
      .def_readwrite("x_m", &dir::MountPose::x_m)
      .def_readwrite("y_m", &dir::MountPose::y_m)
      .def_readwrite("yaw_rad", &dir::MountPose::yaw_rad);

  py::class_<dir::ArrayGeometry>(m, "ArrayGeometry",
                                 "Microphone positions (x forward, y left, z up; metres) in the "
                                 "order of the audio channels, and the mounting pose.")
      .def(py::init([](const py::object& mics_m, const dir::MountPose& mount) {
             return dir::ArrayGeometry(to_vec3_list(mics_m, "mics_m"), mount);
           }),
           py::arg("mics_m"), py::arg("mount") = dir::MountPose{},
           "From a list of (x, y, z) or (x, y) positions or an (n, 3) array. ValueError for "
           "fewer than 2 or more than 16 microphones, two closer than 1 mm, or non-finite.")
      .def_static("pair", &dir::ArrayGeometry::pair, py::arg("spacing_m"))
      .def_static("square", &dir::ArrayGeometry::square, py::arg("side_m"))
      .def_static("circle", &dir::ArrayGeometry::circle, py::arg("count"), py::arg("radius_m"))
      .def_static("from_json", &dir::ArrayGeometry::from_json, py::arg("json_text"),
                  "Parses {\"mics\": [[x, y, z], ...], \"mount\": {...}} (the C++ parser).")
      .def_static(
          "from_json_file",
          [](const std::string& path) { return dir::ArrayGeometry::from_json_file(path); },
          py::arg("path"))
      .def("to_json", &dir::ArrayGeometry::to_json)
      .def("__len__", &dir::ArrayGeometry::size)
      .def_property_readonly(
          "mics",
          [](const dir::ArrayGeometry& g) {
            py::array_t<double> out({static_cast<py::ssize_t>(g.size()), py::ssize_t{3}});
            auto w = out.mutable_unchecked<2>();
            for (std::size_t i = 0; i < g.size(); ++i) {
              const auto k = static_cast<py::ssize_t>(i);
              w(k, 0) = g.mic(i).x;
              w(k, 1) = g.mic(i).y;
              w(k, 2) = g.mic(i).z;
            }
            return out;
          },
          "float64 (mics, 3), metres, array frame.")
      .def_property("mount", &dir::ArrayGeometry::mount, &dir::ArrayGeometry::set_mount)
      .def_property_readonly("aperture_m", &dir::ArrayGeometry::aperture_m)
      .def_property_readonly("is_linear", &dir::ArrayGeometry::is_linear)
      .def("tdoa_s", &dir::ArrayGeometry::tdoa_s, py::arg("i"), py::arg("j"),
           py::arg("azimuth_rad"), py::arg("c_m_s"), py::arg("elevation_rad") = 0.0);

  py::class_<dir::EstimatorConfig>(m, "EstimatorConfig", "Front end and estimator settings.")
      .def(py::init<>())
      .def_static("for_cues", &dir::CueLocator::default_config, py::arg("sample_rate_hz"),
                  "1024-sample frames, hop 256, band 100 Hz to min(16 kHz, 0.45 rate).")
      .def_readwrite("sample_rate_hz", &dir::EstimatorConfig::sample_rate_hz)
      .def_readwrite("frame_samples", &dir::EstimatorConfig::frame_samples)
      .def_readwrite("hop_samples", &dir::EstimatorConfig::hop_samples)
      .def_readwrite("band_low_hz", &dir::EstimatorConfig::band_low_hz)
      .def_readwrite("band_high_hz", &dir::EstimatorConfig::band_high_hz)
      .def_readwrite("temperature_c", &dir::EstimatorConfig::temperature_c)
      .def_readwrite("integration_s", &dir::EstimatorConfig::integration_s)
      .def_readwrite("grid_points", &dir::EstimatorConfig::grid_points)
      .def_readwrite("max_sources", &dir::EstimatorConfig::max_sources)
      .def_readwrite("min_confidence", &dir::EstimatorConfig::min_confidence)
      .def_readwrite("min_level_dbfs", &dir::EstimatorConfig::min_level_dbfs)
      .def_readwrite("diffuse_weighting", &dir::EstimatorConfig::diffuse_weighting)
      .def_readwrite("onset_decay_s", &dir::EstimatorConfig::onset_decay_s);

  py::class_<dir::Doa>(m, "Doa", "One direction: azimuth in the array frame, (-pi, pi].")
      .def_readonly("azimuth_rad", &dir::Doa::azimuth_rad)
      .def_readonly("confidence", &dir::Doa::confidence, "Calibrated P(error < 10 deg).")
      .def_readonly("quality", &dir::Doa::quality)
      .def_readonly("mirrored", &dir::Doa::mirrored)
      .def("__repr__", [](const dir::Doa& d) {
        return "<Doa " + std::to_string(dir::rad_to_deg(d.azimuth_rad)) + " deg, confidence " +
               std::to_string(d.confidence) + ">";
      });

  py::class_<PyEstimate>(m, "Estimate", "What one hop produced.")
      .def_readonly("first_frame", &PyEstimate::first_frame)
      .def_readonly("frame_samples", &PyEstimate::frame_samples)
      .def_readonly("sample_rate_hz", &PyEstimate::sample_rate_hz)
      .def_readonly("level_db", &PyEstimate::level_db)
      .def_property_readonly("time_s", &PyEstimate::time_s)
      .def_property_readonly("doas", &PyEstimate::doas);

  bind_bearing_event(m);

  m.def(
      "locate",
      [](const py::object& signal, const dir::ArrayGeometry& array, double rate_hz,
         const std::string& estimator, std::optional<dir::EstimatorConfig> config,
         std::optional<std::pair<double, double>> band_hz, std::optional<std::size_t> max_sources) {
        const Signal s(signal, "signal", false, dir::kMaxMics);
        if (s.channels() != array.size())
          throw py::value_error("signal: " + std::to_string(s.channels()) +
                                " channels for an array of " + std::to_string(array.size()) +
                                " microphones");
        dir::EstimatorConfig c = config_or_default(config, check_rate(rate_hz));
        if (max_sources) c.max_sources = *max_sources;
        auto est = dir::make_estimator(estimator, array, c);
        dir::Band band;
        if (band_hz) {
          band.low_hz = band_hz->first;
          band.high_hz = band_hz->second;
        }
        std::vector<dir::Doa> out;
        {
          py::gil_scoped_release nogil;
          const auto doas = est->locate(s.view(rate_hz), 0, s.frames(), band);
          out.assign(doas.begin(), doas.end());
        }
        return out;
      },
      py::arg("signal"), py::arg("array"), py::arg("rate_hz"),
      py::arg("estimator") = "SRP-PHAT", py::arg("config") = py::none(),
      py::arg("band_hz") = py::none(), py::arg("max_sources") = py::none(),
      "Directions of the sources in a whole (mics, samples) signal, most confident first "
      "(empty: none found). estimator: SRP-PHAT, GCC-PHAT, MUSIC or NormMUSIC. config "
      "defaults to EstimatorConfig.for_cues(rate_hz); band_hz=(low, high) narrows it.");

  py::class_<PyLocator>(m, "Locator",
                        "A streaming estimator: push() (mics, samples) blocks of any length; "
                        "each completed hop gives one Estimate.")
      .def(py::init<const dir::ArrayGeometry&, double, const std::string&,
                    const std::optional<dir::EstimatorConfig>&>(),
           py::arg("array"), py::arg("rate_hz"), py::arg("estimator") = "SRP-PHAT",
           py::arg("config") = py::none())
      .def("push", &PyLocator::push, py::arg("block"))
      .def("reset", &PyLocator::reset)
      .def_property_readonly("name", &PyLocator::name)
      .def_property_readonly("spectrum", &PyLocator::spectrum,
                             "The last estimate's spatial spectrum on the azimuth grid.");

  py::class_<PyTracker>(m, "Tracker",
                        "One identity per source across estimates; the robot's yaw over time "
                        "(add_yaw) is taken out.")
      .def(py::init([](const dir::ArrayGeometry& array, double gate_rad, double max_silence_s,
                       std::size_t max_tracks, std::size_t hits_to_confirm) {
             dir::TrackerConfig c;
             c.gate_rad = gate_rad;
             c.max_silence_s = max_silence_s;
             c.max_tracks = max_tracks;
             c.hits_to_confirm = hits_to_confirm;
             return std::make_unique<PyTracker>(array, c);
           }),
           py::arg("array"), py::arg("gate_rad") = dir::TrackerConfig{}.gate_rad,
           py::arg("max_silence_s") = 0.5, py::arg("max_tracks") = 8,
           py::arg("hits_to_confirm") = 2)
      .def("update", &PyTracker::update, py::arg("estimate"),
           "One BearingEvent per confirmed track detected in this estimate.")
      .def("add_yaw", &PyTracker::add_yaw, py::arg("t_s"), py::arg("yaw_rad"))
      .def("yaw_at", &PyTracker::yaw_at, py::arg("t_s"))
      .def_property_readonly("tracks", &PyTracker::tracks)
      .def_property_readonly("tracks_started", &PyTracker::tracks_started)
      .def("reset", &PyTracker::reset);
}

}  // namespace argonaut::python
