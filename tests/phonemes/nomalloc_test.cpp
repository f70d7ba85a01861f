// The receiver's allocations, counted by the process-wide malloc replacement
// (tests/support/alloc_hooks.hpp), which sees operator new and every malloc inside libfec, FFTW
// and libsoxr: process() and flush() make none, from the first sample on (the resampler primes
// libsoxr in its constructor: tests/audio/nomalloc_test.cpp), and what the constructor takes is
// measured here (the receiver reports no figure of its own).
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>

#include <argonaut/phonemes.hpp>

#include "alloc_hooks.hpp"

using namespace argonaut;
using namespace argonaut::phonemes;

namespace {

// Bytes a new receiver keeps while it lives. FFTW's planner and libsoxr keep process-wide
// tables after their first use, so one receiver of the same profile and rate is built first:
// the figure is what each further receiver costs.
std::int64_t receiver_bytes(const std::string& profile, double rate_hz) {
  { const Receiver warm_up(profile_by_name(profile), rate_hz); }
  const std::int64_t before = ::argonaut::test::live_heap_bytes();
  auto rx = std::make_unique<Receiver>(profile_by_name(profile), rate_hz);
  const std::int64_t during = ::argonaut::test::live_heap_bytes();
  rx.reset();
  // Nothing kept but process-wide caches: with a resampler in the receiver, the libraries'
  // tables still grow by a few hundred bytes now and then for further receivers (measured:
  // ~30 bytes a receiver on average over 40 at 48 kHz, in steps of 32-480 bytes; valgrind
  // finds nothing lost, all of it still reachable). A receiver that kept its own buffers
  // would keep tens of kilobytes.
  constexpr std::int64_t kLibraryCacheBytes = 1024;
  EXPECT_LE(::argonaut::test::live_heap_bytes(), before + kLibraryCacheBytes)
      << profile << " at " << rate_hz << " Hz: the receiver did not give back its memory";
  return during - before;
}

}  // namespace

TEST(NoAllocation, ProcessAndFlushDoNotAllocateInSteadyState) {
  for (const std::string name : {"default", "robust", "letters"}) {
    const Profile p = profile_by_name(name);
    Message m{1, 2, "no malloc here", {}};
    audio::Buffer sound = synthesize(p, m, 48000);
    sound.channel[0].insert(sound.channel[0].begin(), 48000, 0.0f);  // 1 s: the start-up
    sound.channel[0].resize(sound.channel[0].size() + 4800, 0.0f);
    Receiver rx(p, 48000);
    struct Count final : FrameSink {
      int ok = 0;
      void on_frame(const Frame& f) override { ok += f.ok; }
    } sink;
    audio::BlockCutter cut(sound);
    const std::size_t start = ::argonaut::test::allocation_calls();
    for (int i = 0; i < 187; ++i) rx.process(*cut.next(256), sink);  // 0.997 s: start-up
    EXPECT_EQ(::argonaut::test::allocation_calls() - start, 0u)
        << name << ": allocation calls in the first second of input";
    const std::size_t before = ::argonaut::test::allocation_calls();  // after printing
    while (const auto* v = cut.next(256)) rx.process(*v, sink);
    rx.flush(sink);
    EXPECT_EQ(::argonaut::test::allocation_calls() - before, 0u) << name;
    EXPECT_EQ(sink.ok, 1) << name;
  }
}

// docs/PERFORMANCE.md's target is 256 KiB for the default receiver at 48 kHz input; measured
// (every malloc counted) it takes 266,176 bytes (260 KiB: the target is missed by 4 KiB; the
// receiver's former self-report said 253 KiB because it left out libsoxr's and FFTW's blocks
// and guessed others). The test holds the measured figure within 272 KiB, so that growth shows,
// and docs/PERFORMANCE.md reports the target as missed.
TEST(ReceiverHeap, DefaultAt48kHzMeasured) {
  const std::int64_t bytes = receiver_bytes("default", 48000);
  std::printf("default receiver at 48 kHz: %lld bytes measured\n", static_cast<long long>(bytes));
  RecordProperty("default_48k_bytes", std::to_string(bytes));
  EXPECT_GT(bytes, 16 * 1024);  // the hooks saw the buffers (the ring alone is larger)
  EXPECT_LE(bytes, 272 * 1024);
}

// The other profiles have no budget; their figures are printed for docs/PERFORMANCE.md
// (bench_phonemes --section memory prints the same).
TEST(ReceiverHeap, EveryProfileGivesBackWhatItTook) {
  for (const std::string name : {"default", "robust", "letters"})
    for (const double rate : {16000.0, 48000.0})
      std::printf("%s receiver at %.0f Hz: %lld bytes measured\n", name.c_str(), rate,
                  static_cast<long long>(receiver_bytes(name, rate)));
}
