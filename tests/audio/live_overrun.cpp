// Ring overruns keep the sample clock (run by live_loopback.sh inside a private PulseAudio with a
// null sink): a tone plays into the sink while LiveInput records its monitor into a small ring
// that nobody reads for a second, so the ring fills and drops frames. Then checks what read()
// hands out: blocks contiguous from frame 0; exactly the counted dropped frames come back as
// silence (exact zeros), in one run starting where the ring was full (its capacity); and the
// blocks after the gap are stamped at the time they were captured: a block read as soon as it
// is ready ends (t0 + frames / rate) just before it is read, which holds only if first_frame
// counts the dropped frames (without them every later block would be stamped 0.75 s early).
// An attempt that fails with a second run of drops or a device overflow (a loaded machine
// starving the reader or the device thread) is repeated, up to 3; any other failure fails.
//   audio_live_overrun [device-substring] [rate_hz]
//
// Exact zeros: the tone never has two exact zeros in a row (amplitude 0.4, a non-integer number
// of samples per period), and the null sink's silence before the tone arrives is excluded by
// starting the capture only once the tone plays (the first run of the tone is skipped).
#include <argonaut/audio/live.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

using namespace argonaut::audio;

namespace {

constexpr double kToneHz = 997.0;
constexpr double kRingS = 0.25;  // rounded up to a power of two of frames by the ring
constexpr int kStallMs = 1000;   // the reader sleeps this long: about 0.75 s must be dropped

int run(const std::string& device, double fs) {
  LiveConfig out_cfg;
  out_cfg.device = device;
  out_cfg.sample_rate_hz = fs;
  out_cfg.latency_s = 0.2;
  LiveOutput out(out_cfg);
  Buffer tone(1, static_cast<std::size_t>(4.0 * fs), fs);
  for (std::size_t i = 0; i < tone.frames(); ++i)
    tone.channel[0][i] = static_cast<float>(
        0.4 * std::sin(2 * std::numbers::pi * kToneHz * static_cast<double>(i) / fs + 0.1));
  std::thread player([&] { out.play(tone); });
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // the tone is in the sink

  LiveConfig cfg;
  cfg.device = device;
  cfg.sample_rate_hz = fs;
  cfg.ring_s = kRingS;
  LiveInput in(cfg);
  in.start();
  // The capture takes a second or so to deliver through the pulse plugin: stall once it does.
  for (int i = 0; i < 1000 && in.available() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(kStallMs));  // nobody reads: overrun
  const LiveCounters stalled = in.counters();
  std::vector<float> rec;
  // After the gap: how long after its last frame was captured each block was read, in s.
  std::vector<double> read_lag_s;
  const std::size_t hop = 480;
  std::int64_t expect = 0;
  bool contiguous = true;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1200);
  while (std::chrono::steady_clock::now() < until) {
    const BlockView* v = in.read(hop, std::chrono::milliseconds(2000));
    if (!v) break;
    if (v->first_frame != expect) contiguous = false;
    expect = v->first_frame + static_cast<std::int64_t>(v->frames);
    rec.insert(rec.end(), v->channel[0], v->channel[0] + v->frames);
    const auto now = std::chrono::steady_clock::now();
    if (v->has_t0 && v->first_frame > static_cast<std::int64_t>(2 * kRingS * fs))
      read_lag_s.push_back(std::chrono::duration<double>(now - v->t0).count() -
                           static_cast<double>(v->frames) / fs);
  }
  in.stop();
  player.join();
  const LiveCounters c = in.counters();
  std::printf("recorded %zu frames; ring overruns %llu frames in %llu run(s) (after the stall: "
              "%llu); input overflows %llu\n",
              rec.size(), static_cast<unsigned long long>(c.ring_overruns),
              static_cast<unsigned long long>(c.ring_overrun_events),
              static_cast<unsigned long long>(stalled.ring_overruns),
              static_cast<unsigned long long>(c.input_overflows));
  int failures = 0;
  auto check = [&](bool ok, const std::string& what) {
    std::printf("%s: %s\n", ok ? "ok" : "FAIL", what.c_str());
    failures += ok ? 0 : 1;
  };
  check(contiguous, "blocks contiguous from frame 0");
  check(c.ring_overruns > static_cast<std::uint64_t>(0.3 * fs), "the stall dropped frames");
  check(c.ring_overrun_events == 1, "in one run (the reader kept up afterwards)");
  // The ring's capacity: kRingS of frames rounded up to a power of two.
  std::size_t capacity = 1;
  while (capacity < static_cast<std::size_t>(std::ceil(kRingS * fs))) capacity *= 2;
  // Runs of exact zeros (two or more in a row).
  std::vector<std::pair<std::size_t, std::size_t>> zero_runs;
  for (std::size_t i = 0; i < rec.size();) {
    if (rec[i] != 0.0f) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < rec.size() && rec[j] == 0.0f) ++j;
    if (j - i >= 2) zero_runs.emplace_back(i, j - i);
    i = j;
  }
  for (const auto& [at, n] : zero_runs) std::printf("zeros: %zu frames at %zu\n", n, at);
  check(zero_runs.size() == 1 && zero_runs[0].first == capacity &&
            zero_runs[0].second == c.ring_overruns,
        "exactly the dropped frames are silence, at the ring's capacity (" +
            std::to_string(capacity) + ")");
  // The reader caught up: its smallest lag is the device's buffering (tens of ms through the
  // pulse plugin), never negative beyond the clock mapping's jitter, and far below the 0.75 s
  // a numbering without the dropped frames would add.
  double min_lag_s = 1e9;
  for (const double l : read_lag_s) min_lag_s = std::min(min_lag_s, l);
  std::printf("after the gap: %zu blocks, smallest read lag %.4f s\n", read_lag_s.size(),
              min_lag_s);
  check(!read_lag_s.empty() && min_lag_s > -0.02 && min_lag_s < 0.3,
        "blocks after the gap are stamped at their capture time (lag in (-0.02, 0.3) s)");
  if (failures == 0) return 0;
  // A reader starved for a third of a second more (a second run of drops) or a device overflow
  // is the machine's load, not the ring's: the caller repeats such an attempt.
  return c.ring_overrun_events > 1 || c.input_overflows > 0 ? 2 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string device = argc > 1 ? argv[1] : "pulse";
  const double fs = argc > 2 ? std::stod(argv[2]) : 48000;
  constexpr int kAttempts = 3;
  for (int attempt = 1; attempt <= kAttempts; ++attempt) {
    std::printf("attempt %d of %d\n", attempt, kAttempts);
    int outcome = 1;
    try {
      outcome = run(device, fs);
    } catch (const std::exception& e) {
      std::printf("FAIL: %s\n", e.what());
      return 1;
    }
    if (outcome != 2) return outcome;
    std::printf("failed under load (more drops or a device overflow): again\n");
  }
  return 1;
}
