// bench: direction
// Speed of each direction estimator in streaming mode: one core, 48 kHz, 1024-sample frames,
// hop 768 (16 ms), band 300-6000 Hz, 1 source. Counter "x_realtime" = seconds of audio per
// second of compute. Run: build/release/tests/bench/bench_direction_speed
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "argonaut/direction.hpp"

namespace {
using namespace argonaut;

struct NullSink final : direction::DoaSink {
  std::size_t n = 0;
  void on_estimate(const direction::Estimate& e) noexcept override { n += e.doas.size(); }
};

direction::ArrayGeometry geometry(int mics) {
  if (mics == 2) return direction::ArrayGeometry::pair(0.2);
  if (mics == 4) return direction::ArrayGeometry::square(0.15);
  return direction::ArrayGeometry::circle(static_cast<std::size_t>(mics), 0.1);
}

void run(benchmark::State& state, const char* name, bool weighted = true) {
  const int mics = static_cast<int>(state.range(0));
  const auto geo = geometry(mics);
  const double rate = 48000;
  const std::size_t frames = 48000;  // 1 s
  std::mt19937 rng(1);
  std::normal_distribution<float> g(0, 0.1f);
  std::vector<std::vector<float>> ch(geo.size(), std::vector<float>(frames));
  for (auto& c : ch)
    for (float& v : c) v = g(rng);
  direction::EstimatorConfig cfg;
  if (!weighted) cfg.onset_decay_s = 0, cfg.diffuse_weighting = false;
  auto est = direction::make_estimator(name, geo, cfg);
  direction::Tracker tracker(geo);
  NullSink sink;
  std::vector<const float*> ptrs(geo.size());
  std::int64_t pos = 0;
  for (auto _ : state) {
    for (std::size_t off = 0; off < frames; off += 480) {  // 10 ms blocks
      for (std::size_t c = 0; c < geo.size(); ++c) ptrs[c] = ch[c].data() + off;
      audio::BlockView v{std::span<const float* const>(ptrs), 480, rate, pos};
      pos += 480;
      (void)est->process(v, sink);
    }
  }
  state.counters["x_realtime"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  benchmark::DoNotOptimize(sink.n);
}

void BM_SrpPhat(benchmark::State& s) {
  run(s, "SRP-PHAT");
}
// Without the onset and diffuse weightings: what they cost.
void BM_SrpPhatUnweighted(benchmark::State& s) {
  run(s, "SRP-PHAT", false);
}
void BM_GccPhat(benchmark::State& s) {
  run(s, "GCC-PHAT");
}
void BM_NormMusic(benchmark::State& s) {
  run(s, "NormMUSIC");
}
void BM_Music(benchmark::State& s) {
  run(s, "MUSIC");
}
BENCHMARK(BM_SrpPhat)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SrpPhatUnweighted)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GccPhat)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NormMusic)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Music)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace
