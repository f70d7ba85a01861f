// bench-main: phonemes audio
// The C++ side of the Python binding-overhead bench (tools/bench-python.sh): the median cost of
// phonemes::Receiver::process for one 256-sample float32 block at 48 kHz, measured as
// tools/bench-python.sh measures the Python call: the median, over 1000 batches of 100
// consecutive calls, of the batch's mean (1e5 calls), on the same stream (a message, then
// silence with noise, repeated).
// Then the one-shot figure the Python decode() is compared with: phonemes::decode_buffer over
// 10 s at 48 kHz holding one message in noise (as bench_phonemes --section speed), best of 5.
//   bench_python_push   ->  "cpp_push_ns <median ns per call>", "cpp_decode_x <x real time>"
#include <algorithm>
#include <cstddef>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <argonaut/phonemes/profile.hpp>
#include <argonaut/phonemes/receiver.hpp>
#include <argonaut/phonemes/synth.hpp>

namespace ph = argonaut::phonemes;

namespace {
struct Drop final : ph::FrameSink {
  std::size_t frames = 0;
  void on_frame(const ph::Frame&) override { ++frames; }
};
}  // namespace

int main() {
  constexpr double kRate = 48000;
  constexpr std::size_t kBlock = 256, kBatch = 100, kBatches = 1000;
  const auto profile = ph::profile_by_name("default");
  ph::Message m;
  m.text = "benchmark";
  std::vector<float> stream = ph::synthesize(profile, m, kRate).channel[0];
  stream.resize(stream.size() + static_cast<std::size_t>(kRate), 0.0f);
  std::mt19937_64 rng(1);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  for (float& s : stream) s += noise(rng);
  ph::Receiver rx(profile, kRate);
  Drop sink;
  const float* channel[1];
  argonaut::audio::BlockView v;
  v.channel = std::span<const float* const>(channel, 1);
  v.frames = kBlock;
  v.sample_rate_hz = kRate;
  std::size_t at = 0;
  std::int64_t first = 0;
  auto push = [&] {
    if (at + kBlock > stream.size()) at = 0;
    channel[0] = stream.data() + at;
    v.first_frame = first;
    rx.process(v, sink);
    at += kBlock;
    first += static_cast<std::int64_t>(kBlock);
  };
  for (std::size_t i = 0; i < 10000; ++i) push();  // warm-up
  std::vector<double> batch_ns(kBatches);
  for (auto& b : batch_ns) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < kBatch; ++i) push();
    b = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() /
        static_cast<double>(kBatch);
  }
  std::nth_element(batch_ns.begin(), batch_ns.begin() + kBatches / 2, batch_ns.end());
  std::printf("cpp_push_ns %.1f\nframes %zu\n", batch_ns[kBatches / 2], sink.frames);

  argonaut::audio::Buffer ten(1, static_cast<std::size_t>(10 * kRate), kRate);
  const auto msg = ph::synthesize(profile, m, kRate).channel[0];
  std::copy(msg.begin(), msg.end(), ten.channel[0].begin() + static_cast<std::ptrdiff_t>(kRate));
  for (float& s : ten.channel[0]) s += noise(rng);
  double best_s = 1e9;
  std::size_t ok = 0;
  for (int run = 0; run < 5; ++run) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto frames = ph::decode_buffer(profile, ten);
    best_s = std::min(best_s,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ok = frames.size();
  }
  std::printf("cpp_decode_x %.0f\ncpp_decode_frames %zu\n", 10.0 / best_s, ok);
  return 0;
}
