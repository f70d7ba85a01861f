// Live loopback check (run by live_loopback.sh inside a private PulseAudio with a null sink):
// plays a tone through LiveOutput and records it back through LiveInput from the sink's
// monitor, then checks the tone's frequency, level, frame indices and time stamps.
//   audio_live_loopback [device-substring] [rate_hz] [tone_hz]
#include <argonaut/audio/live.hpp>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

using namespace argonaut::audio;

namespace {

double magnitude(const std::vector<float>& x, std::size_t b, std::size_t n, double fs, double f) {
  std::complex<double> acc = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * (static_cast<double>(i) + 0.5) /
                                          static_cast<double>(n));
    const double ph = -2 * std::numbers::pi * f * static_cast<double>(i) / fs;
    acc += w * x[b + i] * std::complex<double>(std::cos(ph), std::sin(ph));
  }
  return std::abs(acc);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string device = argc > 1 ? argv[1] : "pulse";
  const double fs = argc > 2 ? std::atof(argv[2]) : 48000;
  const double tone_hz = argc > 3 ? std::atof(argv[3]) : 1000;
  try {
    std::printf("devices:\n");
    for (const auto& d : list_devices())
      std::printf("  #%d %-24s %-6s in %d out %d %.0f Hz\n", d.index, d.name.c_str(),
                  d.host_api.c_str(), d.max_input_channels, d.max_output_channels,
                  d.default_rate_hz);
    LiveConfig cfg;
    cfg.device = device;
    cfg.sample_rate_hz = fs;
    cfg.channels = 1;
    LiveInput in(cfg);
    LiveOutput out(cfg);
    std::printf("input: %s, output: %s\n", in.device().name.c_str(), out.device().name.c_str());

    Buffer tone(1, static_cast<std::size_t>(1.5 * fs), fs);
    for (std::size_t i = 0; i < tone.frames(); ++i)
      tone.channel[0][i] = static_cast<float>(
          0.4 * std::sin(2 * std::numbers::pi * tone_hz * static_cast<double>(i) / fs));

    in.start();
    // The first block can take a while on a loaded machine (device start-up).
    std::vector<float> rec;
    const std::size_t hop = static_cast<std::size_t>(fs / 100);
    const BlockView* first = in.read(hop, std::chrono::milliseconds(10000));
    if (!first) {
      std::printf("FAIL: no input within 10 s\n");
      return 1;
    }
    bool frames_ok = first->first_frame == 0, times_ok = first->has_t0;
    std::int64_t expect_first = static_cast<std::int64_t>(first->frames);
    std::chrono::steady_clock::time_point last_t0 = first->t0;
    rec.insert(rec.end(), first->channel[0], first->channel[0] + first->frames);
    std::thread player([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      out.play(tone);
    });
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(2600);
    while (std::chrono::steady_clock::now() < until) {
      const BlockView* v = in.read(hop, std::chrono::milliseconds(3000));
      if (!v) break;
      if (v->first_frame != expect_first) frames_ok = false;
      expect_first = v->first_frame + static_cast<std::int64_t>(v->frames);
      if (!v->has_t0 || v->t0 <= last_t0) times_ok = false;
      last_t0 = v->t0;
      rec.insert(rec.end(), v->channel[0], v->channel[0] + v->frames);
    }
    player.join();
    in.stop();
    const LiveCounters ci = in.counters(), co = out.counters();
    std::printf(
        "recorded %zu frames; input callbacks %llu overflows %llu underflows %llu ring "
        "overruns %llu; output callbacks %llu underflows %llu\n",
        rec.size(), static_cast<unsigned long long>(ci.callbacks),
        static_cast<unsigned long long>(ci.input_overflows),
        static_cast<unsigned long long>(ci.input_underflows),
        static_cast<unsigned long long>(ci.ring_overruns),
        static_cast<unsigned long long>(co.callbacks),
        static_cast<unsigned long long>(co.output_underflows));
    // The loudest 0.5 s window, then the tone's frequency in it.
    const std::size_t n = static_cast<std::size_t>(0.5 * fs);
    if (rec.size() < 2 * n) {
      std::printf("FAIL: too little audio recorded\n");
      return 1;
    }
    std::size_t best = 0;
    double best_e = -1;
    for (std::size_t b = 0; b + n <= rec.size(); b += hop) {
      double e = 0;
      for (std::size_t i = b; i < b + n; ++i) e += static_cast<double>(rec[i]) * rec[i];
      if (e > best_e) best_e = e, best = b;
    }
    const double rms = std::sqrt(best_e / static_cast<double>(n));
    double f_best = 0, m_best = -1;
    for (double f = tone_hz - 50; f <= tone_hz + 50; f += 0.05) {
      const double m = magnitude(rec, best, n, fs, f);
      if (m > m_best) m_best = m, f_best = f;
    }
    std::printf("loudest window at %.3f s: rms %.4f, tone at %.2f Hz (played %.2f Hz)\n",
                static_cast<double>(best) / fs, rms, f_best, tone_hz);
    const bool ok = rms > 0.1 && std::abs(f_best - tone_hz) < 1.0 && frames_ok && times_ok;
    std::printf("%s (frames contiguous: %s, t0 increasing: %s)\n", ok ? "PASS" : "FAIL",
                frames_ok ? "yes" : "no", times_ok ? "yes" : "no");
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
}
