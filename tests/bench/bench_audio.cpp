// bench: audio
// Figures of the audio module: room response build, rendering, moving sources, resampling, WAV.
//   cmake --build --preset release --target bench_audio && build/release/tests/bench/bench_audio
#include <benchmark/benchmark.h>
#include <argonaut/audio.hpp>

#include <cmath>
#include <numbers>

using namespace argonaut::audio;

namespace {

const std::vector<Vec3> kArray4{{3.0, 2.5, 1.0}, {3.1, 2.5, 1.0}, {3.0, 2.6, 1.0}, {3.1, 2.6, 1.0}};

Buffer tone(double seconds, double fs) {
  Buffer b(1, static_cast<std::size_t>(seconds * fs), fs);
  for (std::size_t i = 0; i < b.frames(); ++i)
    b.channel[0][i] = static_cast<float>(
        0.5 * std::sin(2 * std::numbers::pi * 1500.0 * static_cast<double>(i) / fs));
  return b;
}

void BM_RoomResponse(benchmark::State& state) {
  RoomConfig cfg;
  cfg.rt60_s = static_cast<double>(state.range(0)) / 10.0;
  const ShoeboxRoom room(cfg);
  for (auto _ : state) {
    auto irs = room.impulse_responses({1.2, 1.0, 1.4}, kArray4, 48000);
    benchmark::DoNotOptimize(irs);
  }
  state.SetLabel("4 mics, 48 kHz, RT60 " + std::to_string(cfg.rt60_s).substr(0, 3) + " s");
}
BENCHMARK(BM_RoomResponse)->Arg(3)->Arg(6)->Arg(10)->Unit(benchmark::kMillisecond);

void BM_RenderStatic(benchmark::State& state) {
  RoomConfig cfg;
  cfg.rt60_s = 0.6;
  const ShoeboxRoom room(cfg);
  const Buffer sig = tone(10.0, 48000);
  for (auto _ : state) {
    Buffer out = room.render(sig, {1.2, 1.0, 1.4}, kArray4);
    benchmark::DoNotOptimize(out);
  }
  state.counters["x_realtime"] = benchmark::Counter(10.0 * static_cast<double>(state.iterations()),
                                                    benchmark::Counter::kIsRate);
  state.SetLabel("10 s at 48 kHz, 4 mics, RT60 0.6 s");
}
BENCHMARK(BM_RenderStatic)->Unit(benchmark::kMillisecond);

void BM_RenderMoving(benchmark::State& state) {
  RoomConfig cfg;
  cfg.rt60_s = 0.6;
  const ShoeboxRoom room(cfg);
  const Buffer sig = tone(5.0, 48000);
  const std::vector<Waypoint> path{{0, {1.0, 1.0, 1.2}}, {5, {5.0, 4.0, 1.2}}};
  for (auto _ : state) {
    Buffer out = room.render_moving(sig, path, kArray4);
    benchmark::DoNotOptimize(out);
  }
  state.counters["x_realtime"] = benchmark::Counter(5.0 * static_cast<double>(state.iterations()),
                                                    benchmark::Counter::kIsRate);
  state.SetLabel("5 s at 48 kHz, 4 mics, RT60 0.6 s, ~1 m/s");
}
BENCHMARK(BM_RenderMoving)->Unit(benchmark::kMillisecond);

void BM_ResamplerStream(benchmark::State& state) {
  Resampler r(48000, 16000);
  const Buffer sig = tone(1.0, 48000);
  std::vector<float> out(r.max_output(480));
  for (auto _ : state) {
    for (std::size_t pos = 0; pos + 480 <= sig.frames(); pos += 480)
      benchmark::DoNotOptimize(r.process(std::span(sig.channel[0]).subspan(pos, 480), out));
  }
  state.counters["x_realtime"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel("48 kHz -> 16 kHz, 10 ms hops, 1 s per iteration");
}
BENCHMARK(BM_ResamplerStream)->Unit(benchmark::kMillisecond);

void BM_ClockDrift(benchmark::State& state) {
  const Buffer sig = tone(10.0, 48000);
  for (auto _ : state) benchmark::DoNotOptimize(apply_clock_drift(sig, 0.005));
  state.SetLabel("10 s at 48 kHz, drift +0.5 %");
}
BENCHMARK(BM_ClockDrift)->Unit(benchmark::kMillisecond);

void BM_ReadWav(benchmark::State& state) {
  Buffer b(4, 480000, 48000);
  const auto bytes = write_memory(b, Container::wav, SampleFormat::pcm_16);
  for (auto _ : state) benchmark::DoNotOptimize(read_memory(bytes, "bench"));
  state.SetLabel("10 s, 4 channels, 16-bit, 48 kHz, from memory");
}
BENCHMARK(BM_ReadWav)->Unit(benchmark::kMillisecond);

}  // namespace
