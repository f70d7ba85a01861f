// Live loopback check (run by live_loopback.sh inside a private PulseAudio with a null sink):
// plays a tone through LiveOutput and records it back through LiveInput from the sink's
// monitor, then checks the tone's frequency, level, frame indices and time stamps.
//   audio_live_loopback [device-substring] [rate_hz] [tone_hz]
//
// On a loaded machine the device threads can miss their deadlines: PortAudio then reports
// input overflows or output underflows, and the recording has gaps (silence, or a jump in the
// tone's phase). A frequency measured over a window with a gap is wrong (997.10 Hz from 28
// underflows, issue 9). So the tone is measured in short segments and the median of the
// segments that carry the tone at full level is taken: a gap spoils only the segments it falls
// in. What is tolerated, and why:
//   - device xruns (input overflows, output underflows): counted and printed; they are the
//     scheduler's, not ours (the callbacks only copy and count). Tolerated while at least
//     kMinCleanShare of the tone's segments are intact, because then the measurement still
//     holds. A failed attempt with xruns is repeated (up to kAttempts), as the load explains it;
//     the output buffer is 200 ms deep (kDeviceLatencyS), so that fewer deadlines are missed;
//   - a failed attempt without any xrun is a failure at once: nothing but our code explains it;
//   - ring overruns (our reader fell more than ring_s = 2 s behind): never tolerated, as the
//     reader polls every 10 ms and 2 s of lag means the read path is broken, not loaded.
#include <argonaut/audio/live.hpp>

#include <algorithm>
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

constexpr int kAttempts = 5;
constexpr double kToneS = 1.5;           // played tone
constexpr double kSegmentS = 0.02;       // analysis segment: a gap spoils one or two of them
constexpr double kMinCleanShare = 0.5;   // of the tone's segments, within kFrequencyTolHz
constexpr double kFrequencyTolHz = 1.0;  // one device clock: the tone comes back unchanged
constexpr double kMinRms = 0.1;          // played at amplitude 0.4 (rms 0.28)
// An output buffer of 200 ms rather than PortAudio's low-latency default: this test checks what
// comes back, not how soon, and a deeper buffer rides out a loaded scheduler (with the default,
// 15 output underflows under load left 10 of 75 tone segments). The input keeps the default:
// its time stamps are part of what is checked.
constexpr double kDeviceLatencyS = 0.2;

// Magnitude of the Hann-windowed DTFT of x[b, b + n) at f.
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

// The frequency of the strongest peak within tone_hz +- 50 Hz: a 1 Hz grid, then golden-section
// refinement to 0.001 Hz.
double peak_hz(const std::vector<float>& x, std::size_t b, std::size_t n, double fs,
               double tone_hz) {
  double best = tone_hz, best_m = -1;
  for (double f = tone_hz - 50; f <= tone_hz + 50; f += 1.0) {
    const double m = magnitude(x, b, n, fs, f);
    if (m > best_m) best_m = m, best = f;
  }
  const double g = (std::sqrt(5.0) - 1) / 2;
  double lo = best - 1, hi = best + 1;
  while (hi - lo > 1e-3) {
    const double f1 = hi - g * (hi - lo), f2 = lo + g * (hi - lo);
    if (magnitude(x, b, n, fs, f1) > magnitude(x, b, n, fs, f2))
      hi = f2;
    else
      lo = f1;
  }
  return (lo + hi) / 2;
}

enum class Outcome { pass, fail, fail_under_xruns };

Outcome attempt(const std::string& device, double fs, double tone_hz) {
  LiveConfig cfg;
  cfg.device = device;
  cfg.sample_rate_hz = fs;
  cfg.channels = 1;
  LiveInput in(cfg);
  LiveConfig out_cfg = cfg;
  out_cfg.latency_s = kDeviceLatencyS;
  LiveOutput out(out_cfg);
  std::printf("input: %s, output: %s\n", in.device().name.c_str(), out.device().name.c_str());

  Buffer tone(1, static_cast<std::size_t>(kToneS * fs), fs);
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
    return Outcome::fail;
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
  const std::uint64_t xruns =
      ci.input_overflows + ci.input_underflows + co.output_underflows + co.output_overflows;
  std::printf(
      "recorded %zu frames; input callbacks %llu overflows %llu underflows %llu ring "
      "overruns %llu; output callbacks %llu underflows %llu overflows %llu\n",
      rec.size(), static_cast<unsigned long long>(ci.callbacks),
      static_cast<unsigned long long>(ci.input_overflows),
      static_cast<unsigned long long>(ci.input_underflows),
      static_cast<unsigned long long>(ci.ring_overruns),
      static_cast<unsigned long long>(co.callbacks),
      static_cast<unsigned long long>(co.output_underflows),
      static_cast<unsigned long long>(co.output_overflows));
  if (ci.ring_overruns != 0) {
    std::printf("FAIL: the reader fell behind the ring (%llu frames dropped)\n",
                static_cast<unsigned long long>(ci.ring_overruns));
    return Outcome::fail;
  }

  // The tone's segments, and the frequency in each.
  const std::size_t n = static_cast<std::size_t>(kSegmentS * fs);
  const std::size_t expected = static_cast<std::size_t>(kToneS / kSegmentS);
  std::vector<double> tone_freqs;
  double max_rms = 0;
  for (std::size_t b = 0; b + n <= rec.size(); b += n) {
    double e = 0;
    for (std::size_t i = b; i < b + n; ++i) e += static_cast<double>(rec[i]) * rec[i];
    const double rms = std::sqrt(e / static_cast<double>(n));
    max_rms = std::max(max_rms, rms);
    if (rms > kMinRms) tone_freqs.push_back(peak_hz(rec, b, n, fs, tone_hz));
  }
  std::size_t clean = 0;
  for (const double f : tone_freqs) clean += std::abs(f - tone_hz) < kFrequencyTolHz;
  double median = 0;
  if (!tone_freqs.empty()) {
    std::nth_element(tone_freqs.begin(), tone_freqs.begin() + tone_freqs.size() / 2,
                     tone_freqs.end());
    median = tone_freqs[tone_freqs.size() / 2];
  }
  const bool level_ok = max_rms > kMinRms;
  const bool freq_ok = !tone_freqs.empty() && std::abs(median - tone_hz) < kFrequencyTolHz;
  const bool clean_ok = static_cast<double>(clean) >= kMinCleanShare * static_cast<double>(expected);
  std::printf(
      "tone: peak segment rms %.4f; %zu segments of %.0f ms above rms %.2f, median %.3f Hz "
      "(played %.2f Hz); %zu of the %zu expected within %.1f Hz (need %.0f %%)\n",
      max_rms, tone_freqs.size(), 1000 * kSegmentS, kMinRms, median, tone_hz, clean, expected,
      kFrequencyTolHz, 100 * kMinCleanShare);
  const bool ok = level_ok && freq_ok && clean_ok && frames_ok && times_ok;
  std::printf("%s (level: %s, frequency: %s, intact segments: %s, frames contiguous: %s, t0 "
              "increasing: %s, device xruns: %llu)\n",
              ok ? "PASS" : "FAIL", level_ok ? "ok" : "no", freq_ok ? "ok" : "no",
              clean_ok ? "ok" : "no", frames_ok ? "yes" : "no", times_ok ? "yes" : "no",
              static_cast<unsigned long long>(xruns));
  if (ok) return Outcome::pass;
  return xruns > 0 ? Outcome::fail_under_xruns : Outcome::fail;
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
    for (int i = 1; i <= kAttempts; ++i) {
      std::printf("attempt %d of %d\n", i, kAttempts);
      switch (attempt(device, fs, tone_hz)) {
        case Outcome::pass:
          return 0;
        case Outcome::fail:
          return 1;
        case Outcome::fail_under_xruns:
          std::printf("the device reported xruns (a loaded machine): trying again\n");
          break;
      }
    }
    std::printf("FAIL: every attempt was spoiled by device xruns\n");
    return 1;
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
}
