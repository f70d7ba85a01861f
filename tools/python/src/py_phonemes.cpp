// argonaut.phonemes: profiles, alphabets, synthesis, the streaming receiver and one-shot
// decoding (phonemes/include/argonaut/phonemes/*.hpp).
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <argonaut/phonemes/alphabet.hpp>
#include <argonaut/phonemes/frame.hpp>
#include <argonaut/phonemes/profile.hpp>
#include <argonaut/phonemes/receiver.hpp>
#include <argonaut/phonemes/synth.hpp>

#include "common.hpp"
#include "phonemes_py.hpp"

namespace argonaut::python {

phonemes::Profile profile_of(const py::handle& obj) {
  if (py::isinstance<py::str>(obj)) return phonemes::profile_by_name(obj.cast<std::string>());
  if (py::isinstance<phonemes::Profile>(obj)) return obj.cast<phonemes::Profile>();
  throw py::type_error("profile: a name (str, see profile_names()) or a Profile");
}

py::dict frame_segment(const phonemes::Frame& f) {
  py::dict d;
  d["message_id"] = f.segment.message_id;
  d["index"] = f.segment.index;
  d["count"] = f.segment.count;
  return d;
}

namespace {

/// Collects the frames of one call; a Frame's profile pointer is cleared (the receiver it points
/// into may go away before the Python object).
struct Collect final : phonemes::FrameSink {
  std::vector<phonemes::Frame> frames;
  void on_frame(const phonemes::Frame& f) override {
    frames.push_back(f);
    frames.back().profile = nullptr;
  }
};

phonemes::ReceiverOptions receiver_options(std::size_t channel, std::size_t decode_slots,
                                           double detection_threshold, bool report_damaged) {
  phonemes::ReceiverOptions o;
  o.channel = channel;
  o.decode_slots = decode_slots;
  o.detection_threshold = detection_threshold;
  o.report_damaged = report_damaged;
  if (decode_slots == 0) throw py::value_error("decode_slots: at least 1");
  if (!std::isfinite(detection_threshold) || detection_threshold <= 0)
    throw py::value_error("detection_threshold: finite and > 0");
  return o;
}

/// The streaming receiver: blocks of any size in, the frames completed in each block out.
class PyReceiver {
 public:
  PyReceiver(const py::object& profile, double rate_hz, const phonemes::ReceiverOptions& o)
      : rate_hz_(check_rate(rate_hz)), channel_(o.channel),
        rx_(std::make_unique<phonemes::Receiver>(profile_of(profile), rate_hz, o)) {
    sink_.frames.reserve(8);
  }

  py::list push(const py::object& block) {
    const Signal s(block, "block", /*allow_empty=*/true);
    if (channel_ >= s.channels())
      throw py::value_error("block: has " + std::to_string(s.channels()) +
                            " channels, the receiver listens to channel " +
                            std::to_string(channel_));
    sink_.frames.clear();
    if (s.frames() >= kReleaseGilFrames) {
      py::gil_scoped_release nogil;  // the sink is plain C++: no Python object is touched
      rx_->process(s.view(rate_hz_, next_frame_), sink_);
    } else {
      rx_->process(s.view(rate_hz_, next_frame_), sink_);
    }
    next_frame_ += static_cast<std::int64_t>(s.frames());
    return frames();
  }
  py::list flush() {
    sink_.frames.clear();
    rx_->flush(sink_);
    return frames();
  }
  void reset() { rx_->reset(); }
  [[nodiscard]] py::dict counters() const {
    const auto& c = rx_->counters();
    py::dict d;
    d["samples"] = c.samples;
    d["nan_samples"] = c.nan_samples;
    d["detections"] = c.detections;
    d["rejected_detections"] = c.rejected_detections;
    d["header_failures"] = c.header_failures;
    d["headers_ok"] = c.headers_ok;
    d["frames_ok"] = c.frames_ok;
    d["frames_damaged"] = c.frames_damaged;
    d["slots_busy"] = c.slots_busy;
    d["overruns"] = c.overruns;
    return d;
  }
  [[nodiscard]] const phonemes::Profile& profile() const { return rx_->profile(); }
  [[nodiscard]] double rate_hz() const { return rate_hz_; }
  [[nodiscard]] std::int64_t samples_pushed() const { return next_frame_; }

 private:
  py::list frames() {
    py::list out(sink_.frames.size());
    for (std::size_t i = 0; i < sink_.frames.size(); ++i) out[i] = py::cast(sink_.frames[i]);
    return out;
  }
  double rate_hz_;
  std::size_t channel_;
  std::unique_ptr<phonemes::Receiver> rx_;
  Collect sink_;
  std::int64_t next_frame_ = 0;
};

const char* mode_name(phonemes::Mode m) { return m == phonemes::Mode::coded ? "coded" : "letters"; }

}  // namespace

void bind_frame(py::module_& m) {
  py::class_<phonemes::Frame>(m, "Frame", "One frame a receiver heard (a copy: it stays valid).")
      .def_readonly("ok", &phonemes::Frame::ok, "Header and payload verified (CRC-24).")
      .def_readonly("header_ok", &phonemes::Frame::header_ok)
      .def_readonly("src", &phonemes::Frame::from, "Sender's address.")
      .def_readonly("dst", &phonemes::Frame::to, "Receiver's address (255: broadcast).")
      .def_property_readonly(
          "text",
          [](const phonemes::Frame& f) {
            const auto t = f.text();
            return py::reinterpret_steal<py::str>(
                PyUnicode_DecodeUTF8(t.data(), static_cast<py::ssize_t>(t.size()), "replace"));
          },
          "The payload as text (UTF-8; undecodable bytes become U+FFFD).")
      .def_property_readonly(
          "bytes",
          [](const phonemes::Frame& f) {
            const auto t = f.text();
            return py::bytes(t.data(), t.size());
          },
          "The payload's bytes, exactly.")
      .def_property_readonly("start_s", &phonemes::Frame::start_s, "Stream time of the preamble.")
      .def_property_readonly("end_s", &phonemes::Frame::end_s, "Stream time of the frame's end.")
      .def_readonly("first_frame", &phonemes::Frame::first_frame)
      .def_readonly("end_frame", &phonemes::Frame::end_frame)
      .def_readonly("sample_rate_hz", &phonemes::Frame::sample_rate_hz)
      .def_readonly("snr_db", &phonemes::Frame::snr_db)
      .def_readonly("drift", &phonemes::Frame::drift)
      .def_readonly("band_low_hz", &phonemes::Frame::band_low_hz)
      .def_readonly("band_high_hz", &phonemes::Frame::band_high_hz)
      .def_readonly("corrected_symbols", &phonemes::Frame::corrected_symbols)
      .def_readonly("rs_corrected_bytes", &phonemes::Frame::rs_corrected_bytes)
      .def_property_readonly("segment", &frame_segment,
                             "{'message_id', 'index', 'count'}; count 0: a one-frame message.")
      .def("__repr__", [](const phonemes::Frame& f) {
        return "<Frame " + std::string(f.ok ? "ok" : "damaged") + " " + std::to_string(f.from) +
               "->" + std::to_string(f.to) + " " +
               py::repr(py::cast(f).attr("text")).cast<std::string>() + " at " +
               std::to_string(f.start_s()) + " s>";
      });
}

void bind_phonemes(py::module_& m) {
  m.attr("BROADCAST") = phonemes::kBroadcast;

  py::class_<phonemes::Alphabet>(m, "Alphabet", "An ordered set of letters (letter mode).")
      .def_readonly("name", &phonemes::Alphabet::name)
      .def_readonly("letters", &phonemes::Alphabet::letters)
      .def("__len__", &phonemes::Alphabet::size)
      .def("index_of", &phonemes::Alphabet::index_of, py::arg("letter"))
      .def("encode", &phonemes::Alphabet::encode, py::arg("text"),
           "Letter indices of text; ValueError naming a character outside the alphabet.")
      .def("decode", &phonemes::Alphabet::decode, py::arg("indices"));
  m.def("builtin_alphabet", &phonemes::builtin_alphabet, py::arg("name"),
        "binary, hex, latin or russian.");
  m.def("builtin_alphabet_names", &phonemes::builtin_alphabet_names);

  py::class_<phonemes::Profile>(m, "Profile", "A named preset shared by sender and receiver.")
      .def_readonly("name", &phonemes::Profile::name)
      .def_property_readonly("mode", [](const phonemes::Profile& p) { return mode_name(p.mode); })
      .def_readonly("internal_rate_hz", &phonemes::Profile::internal_rate_hz)
      .def_readonly("symbol_samples", &phonemes::Profile::symbol_samples)
      .def_readonly("tone_count", &phonemes::Profile::tone_count)
      .def_readonly("tones_per_symbol", &phonemes::Profile::tones_per_symbol)
      .def_readonly("max_payload_bytes", &phonemes::Profile::max_payload_bytes)
      .def_readonly("alphabet", &phonemes::Profile::alphabet)
      .def_readonly("amplitude", &phonemes::Profile::amplitude)
      .def_property_readonly("tone_spacing_hz", &phonemes::Profile::tone_spacing_hz)
      .def_property_readonly("symbol_duration_s", &phonemes::Profile::symbol_duration_s)
      .def_property_readonly("band_low_hz", &phonemes::Profile::band_low_hz)
      .def_property_readonly("band_high_hz", &phonemes::Profile::band_high_hz)
      .def_property_readonly("min_sample_rate_hz", &phonemes::Profile::min_sample_rate_hz)
      .def("tone_hz", &phonemes::Profile::tone_hz, py::arg("k"))
      .def("__repr__", [](const phonemes::Profile& p) { return "<Profile " + p.name + ">"; });
  m.def("profile", &phonemes::profile_by_name, py::arg("name"),
        "The profile by name: default, robust, letters (each optionally '@N', N = 0..3; "
        "letters may name an alphabet: 'letters:russian'). ValueError listing the names.");
  m.def("profile_names", &phonemes::profile_names);
  m.def(
      "alphabet_of",
      [](const py::object& profile) { return phonemes::phoneme_set(profile_of(profile)).alphabet; },
      py::arg("profile"), "The alphabet a letters profile speaks.");
  m.def(
      "airtime_s",
      [](const py::object& profile, std::size_t length, bool segmented) {
        return phonemes::airtime_s(profile_of(profile), length, segmented);
      },
      py::arg("profile"), py::arg("length"), py::arg("segmented") = false,
      "Seconds of sound for a frame of `length` text bytes (letters).");
  m.def(
      "max_text_length",
      [](const py::object& profile) { return phonemes::max_text_length(profile_of(profile)); },
      py::arg("profile"), "The longest text synthesize() accepts (in up to 255 frames).");

  bind_frame(m);

  m.def(
      "synthesize",
      [](const std::string& text, const py::object& profile, double rate_hz, int src, int dst,
         double gap_s, int message_id) {
        const phonemes::Profile p = profile_of(profile);
        check_rate(rate_hz);
        if (src < 0 || src > 255 || dst < 0 || dst > 255)
          throw py::value_error("src, dst: addresses are 0..255 (255: broadcast)");
        if (!std::isfinite(gap_s) || gap_s < 0 || gap_s > 10)
          throw py::value_error("gap_s: 0 to 10 seconds");
        if (message_id < 0 || message_id > 65535)
          throw py::value_error("message_id: 0..65535");
        std::vector<float> out;
        {
          py::gil_scoped_release nogil;
          const auto frames =
              phonemes::split_text(p, static_cast<std::uint8_t>(src), static_cast<std::uint8_t>(dst),
                                   text, static_cast<std::uint16_t>(message_id));
          const auto gap = static_cast<std::size_t>(std::llround(gap_s * rate_hz));
          std::size_t total = 0;
          for (std::size_t i = 0; i < frames.size(); ++i)
            total += (i > 0 ? gap : 0) + phonemes::synthesized_frames(p, frames[i], rate_hz);
          out.reserve(total);
          for (std::size_t i = 0; i < frames.size(); ++i) {
            if (i > 0) out.insert(out.end(), gap, 0.0f);
            const audio::Buffer b = phonemes::synthesize(p, frames[i], rate_hz);
            out.insert(out.end(), b.channel[0].begin(), b.channel[0].end());
          }
        }
        return to_numpy(std::move(out));
      },
      py::arg("text"), py::arg("profile") = "default", py::arg("rate_hz") = 48000.0,
      py::arg("src") = 0, py::arg("dst") = phonemes::kBroadcast, py::arg("gap_s") = 0.2,
      py::arg("message_id") = 0,
      "The sound of `text` from address src to dst: float32 (samples,), peak at the profile's "
      "amplitude. A text longer than one frame is cut into frames (as `argonaut say`), "
      "gap_s of silence between them. ValueError for a text too long, a character outside a "
      "letters profile's alphabet, or a rate whose Nyquist frequency is below the band.");

  py::class_<PyReceiver>(m, "Receiver",
                         "The streaming receiver: push() blocks of any size (float32 or float64, "
                         "(samples,) or (channels, samples)); each returns the frames completed "
                         "in it. The same frames come out for any block sizes.")
      .def(py::init([](const py::object& profile, double rate_hz, std::size_t channel,
                       std::size_t decode_slots, double detection_threshold, bool report_damaged) {
             return std::make_unique<PyReceiver>(
                 profile, rate_hz,
                 receiver_options(channel, decode_slots, detection_threshold, report_damaged));
           }),
           py::arg("profile") = "default", py::arg("rate_hz") = 48000.0, py::arg("channel") = 0,
           py::arg("decode_slots") = 2, py::arg("detection_threshold") = 2.8,
           py::arg("report_damaged") = true)
      .def("push", &PyReceiver::push, py::arg("block"),
           "Consumes one block (any length, even 0); returns the frames completed in it.")
      .def("flush", &PyReceiver::flush, "Ends the stream: frames still in reception finish.")
      .def("reset", &PyReceiver::reset, "Forgets everything in reception (keeps counters).")
      .def_property_readonly("counters", &PyReceiver::counters)
      .def_property_readonly("profile", &PyReceiver::profile)
      .def_property_readonly("rate_hz", &PyReceiver::rate_hz)
      .def_property_readonly("samples_pushed", &PyReceiver::samples_pushed);

  m.def(
      "decode",
      [](const py::object& signal, double rate_hz, const py::object& profile, std::size_t channel,
         std::size_t block, bool report_damaged) {
        const Signal s(signal, "signal");
        if (channel >= s.channels())
          throw py::value_error("channel: the signal has " + std::to_string(s.channels()) +
                                " channels");
        if (block == 0) throw py::value_error("block: at least 1 sample");
        phonemes::Receiver rx(profile_of(profile), check_rate(rate_hz),
                              receiver_options(channel, 2, 2.8, report_damaged));
        Collect sink;
        {
          py::gil_scoped_release nogil;
          // Blocks cut from the caller's array in place (no copy of the signal).
          std::vector<const float*> rows(s.channels());
          for (std::size_t at = 0; at < s.frames(); at += block) {
            const std::size_t n = std::min(block, s.frames() - at);
            for (std::size_t c = 0; c < rows.size(); ++c) rows[c] = s.row(c) + at;
            audio::BlockView v = s.view(rate_hz, static_cast<std::int64_t>(at));
            v.channel = std::span<const float* const>(rows.data(), rows.size());
            v.frames = n;
            rx.process(v, sink);
          }
          rx.flush(sink);
        }
        return sink.frames;
      },
      py::arg("signal"), py::arg("rate_hz"), py::arg("profile") = "default",
      py::arg("channel") = 0, py::arg("block") = 4096, py::arg("report_damaged") = true,
      "Decodes a whole signal at once: the frames, in order. The signal is read in place "
      "(float32 rows) and the GIL is released.");
}

}  // namespace argonaut::python
