// argonaut.audio: files through libsndfile, resampling through libsoxr, the channel simulator
// and the shoebox room (audio/include/argonaut/audio/*.hpp).
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

#include <argonaut/audio/channel_sim.hpp>
#include <argonaut/audio/file.hpp>
#include <argonaut/audio/resample.hpp>

#include "common.hpp"
#include "vec.hpp"

namespace argonaut::python {

namespace {

audio::SampleFormat format_by_name(const std::string& name) {
  if (name == "pcm_8") return audio::SampleFormat::pcm_8;
  if (name == "pcm_16") return audio::SampleFormat::pcm_16;
  if (name == "pcm_24") return audio::SampleFormat::pcm_24;
  if (name == "pcm_32") return audio::SampleFormat::pcm_32;
  if (name == "float_32") return audio::SampleFormat::float_32;
  throw py::value_error("format: '" + name +
                        "' is not one of pcm_8, pcm_16, pcm_24, pcm_32, float_32");
}

}  // namespace

void bind_audio(py::module_& m) {
  py::register_exception<audio::FileError>(m, "FileError", PyExc_RuntimeError);

  m.def(
      "read",
      [](const std::string& path) {
        audio::Buffer b;
        {
          py::gil_scoped_release nogil;
          b = audio::read_file(path);
        }
        return py::make_tuple(to_numpy(b), b.sample_rate_hz);
      },
      py::arg("path"),
      "Reads a WAV/FLAC/... file (libsndfile). Returns (signal, rate_hz): float32 of shape "
      "(channels, samples). Raises FileError naming the file and the reason.");
  m.def(
      "write",
      [](const std::string& path, const py::object& signal, double rate_hz,
         const std::string& format) {
        const Signal s(signal, "signal");
        const audio::Buffer b = s.buffer(check_rate(rate_hz));
        const auto f = format_by_name(format);
        py::gil_scoped_release nogil;
        audio::write_file(path, b, f);
      },
      py::arg("path"), py::arg("signal"), py::arg("rate_hz"), py::arg("format") = "pcm_16",
      "Writes (samples,) or (channels, samples) to a .wav or .flac file; PCM formats clip to "
      "[-1, 1]. format: pcm_8, pcm_16, pcm_24, pcm_32 or float_32. Raises FileError.");
  m.def(
      "resample",
      [](const py::object& signal, double rate_in_hz, double rate_out_hz) {
        const Signal s(signal, "signal");
        const audio::Buffer in = s.buffer(check_rate(rate_in_hz, "rate_in_hz"));
        check_rate(rate_out_hz, "rate_out_hz");
        audio::Buffer out;
        {
          py::gil_scoped_release nogil;
          out = audio::resample(in, rate_out_hz);
        }
        return to_numpy(out, py::array(signal).ndim() == 1);
      },
      py::arg("signal"), py::arg("rate_in_hz"), py::arg("rate_out_hz"),
      "Converts the sample rate of every channel (libsoxr, delay-compensated: sample n of the "
      "output is time n / rate_out_hz of the input). The shape's channel axis is kept.");
  m.def(
      "active_power",
      [](const py::object& signal, double rate_hz) {
        const Signal s(signal, "signal", false, 1);
        return audio::active_power({s.row(0), s.frames()}, check_rate(rate_hz));
      },
      py::arg("signal"), py::arg("rate_hz"),
      "Mean power of a mono signal over its active span (windows within 40 dB of the loudest).");
  m.def("noise_variance_for_snr", &audio::noise_variance_for_snr, py::arg("signal_power"),
        py::arg("snr_db"), "The noise variance giving snr_db against a signal of that power.");

  py::class_<audio::RoomConfig>(m, "RoomConfig",
                                "A shoebox room: size (m), RT60 (s; 0 = free field), the "
                                "speed of sound, the image-source order (-1: from RT60), seed.")
      .def(py::init([](const py::object& size_m, double rt60_s, bool direct_path,
                       double speed_of_sound_m_s, int max_order, std::uint64_t seed) {
             audio::RoomConfig c;
             c.size_m = to_vec3(size_m, "size_m");
             c.rt60_s = rt60_s;
             c.direct_path = direct_path;
             c.speed_of_sound_m_s = speed_of_sound_m_s;
             c.max_order = max_order;
             c.seed = seed;
             return c;
           }),
           py::arg("size_m") = py::make_tuple(6.0, 5.0, 3.0), py::arg("rt60_s") = 0.3,
           py::arg("direct_path") = true, py::arg("speed_of_sound_m_s") = 343.0,
           py::arg("max_order") = -1, py::arg("seed") = 1)
      .def_property_readonly("size_m", [](const audio::RoomConfig& c) { return from_vec3(c.size_m); })
      .def_readwrite("rt60_s", &audio::RoomConfig::rt60_s)
      .def_readwrite("direct_path", &audio::RoomConfig::direct_path)
      .def_readwrite("speed_of_sound_m_s", &audio::RoomConfig::speed_of_sound_m_s)
      .def_readwrite("max_order", &audio::RoomConfig::max_order)
      .def_readwrite("seed", &audio::RoomConfig::seed);

  py::class_<audio::ShoeboxRoom>(m, "ShoeboxRoom",
                                 "Image-source shoebox room with a seeded diffuse tail "
                                 "(docs/AUDIO.md). Positions are (x, y, z) metres.")
      .def(py::init<const audio::RoomConfig&>(), py::arg("config"))
      .def_property_readonly("config", &audio::ShoeboxRoom::config)
      .def_property_readonly("reflection_coefficient", &audio::ShoeboxRoom::reflection_coefficient)
      .def(
          "impulse_responses",
          [](const audio::ShoeboxRoom& room, const py::object& source, const py::object& mics,
             double rate_hz) {
            const audio::Vec3 src = to_vec3(source, "source");
            const std::vector<audio::Vec3> mv = to_vec3_list(mics, "mics");
            check_rate(rate_hz);
            std::vector<std::vector<float>> irs;
            {
              py::gil_scoped_release nogil;
              irs = room.impulse_responses(src, mv, rate_hz);
            }
            audio::Buffer b;
            b.sample_rate_hz = rate_hz;
            std::size_t n = 0;
            for (const auto& ir : irs) n = std::max(n, ir.size());
            for (auto& ir : irs) ir.resize(n, 0.0f);
            b.channel = std::move(irs);
            return to_numpy(b);
          },
          py::arg("source"), py::arg("mics"), py::arg("rate_hz"),
          "Impulse responses from source to each microphone: float32 (mics, samples).")
      .def(
          "render",
          [](const audio::ShoeboxRoom& room, const py::object& signal, double rate_hz,
             const py::object& source, const py::object& mics) {
            const Signal s(signal, "signal", false, 1);
            const audio::Buffer in = s.buffer(check_rate(rate_hz));
            const audio::Vec3 src = to_vec3(source, "source");
            const std::vector<audio::Vec3> mv = to_vec3_list(mics, "mics");
            audio::Buffer out;
            {
              py::gil_scoped_release nogil;
              out = room.render(in, src, mv);
            }
            return to_numpy(out);
          },
          py::arg("signal"), py::arg("rate_hz"), py::arg("source"), py::arg("mics"),
          "Renders a mono signal emitted at source to every microphone: (mics, samples).");

  py::class_<audio::Emitter>(m, "Emitter", "A sender in simulate(): a mono signal, where it is, "
                                           "when it starts, its gain and clock drift.")
      .def(py::init([](const py::object& signal, double rate_hz, const py::object& position_m,
                       double start_s, double gain, double clock_drift) {
             const Signal s(signal, "signal", false, 1);
             audio::Emitter e;
             e.signal = s.buffer(check_rate(rate_hz));
             e.position_m = to_vec3(position_m, "position_m");
             e.start_s = start_s;
             e.gain = gain;
             e.clock_drift = clock_drift;
             return e;
           }),
           py::arg("signal"), py::arg("rate_hz"), py::arg("position_m") = py::make_tuple(1, 1, 1),
           py::arg("start_s") = 0.0, py::arg("gain") = 1.0, py::arg("clock_drift") = 0.0)
      .def_property_readonly("position_m",
                             [](const audio::Emitter& e) { return from_vec3(e.position_m); })
      .def_readwrite("start_s", &audio::Emitter::start_s)
      .def_readwrite("gain", &audio::Emitter::gain)
      .def_readwrite("clock_drift", &audio::Emitter::clock_drift);

  m.def(
      "simulate",
      [](const std::vector<audio::Emitter>& emitters, const py::object& mics,
         std::optional<audio::RoomConfig> room, double rate_hz, double lead_in_s,
         double lead_out_s, std::optional<double> snr_db, std::uint64_t seed) {
        if (emitters.empty()) throw py::value_error("emitters: at least one Emitter");
        audio::ChannelConfig c;
        c.room = room;
        c.mics = to_vec3_list(mics, "mics");
        c.output_rate_hz = check_rate(rate_hz);
        c.lead_in_s = lead_in_s;
        c.lead_out_s = lead_out_s;
        c.snr_db = snr_db;
        c.seed = seed;
        audio::Buffer out;
        {
          py::gil_scoped_release nogil;
          out = audio::simulate(c, emitters);
        }
        return to_numpy(out);
      },
      py::arg("emitters"), py::arg("mics"), py::arg("room") = py::none(),
      py::arg("rate_hz") = 48000.0, py::arg("lead_in_s") = 0.5, py::arg("lead_out_s") = 0.5,
      py::arg("snr_db") = py::none(), py::arg("seed") = 1,
      "Renders every emitter through the room (None: free field, 1/r and delay) to the "
      "microphones ((x, y, z) metres, room coordinates), adds white noise at snr_db against "
      "emitter 0. Returns float32 (mics, samples) at rate_hz.");
}

}  // namespace argonaut::python
