// No allocation per block: the process-wide malloc replacement (tests/support/alloc_hooks.hpp,
// which also sees operator new and FFTW's own allocations) counts calls around process(),
// locate() and the tracker (libcanard's instrumented allocator, Eigen's nomalloc test).
#include <gtest/gtest.h>

#include "argonaut/direction.hpp"
#include "alloc_hooks.hpp"
#include "synth.hpp"

namespace argonaut::direction {
namespace {

struct Sink final : DoaSink {
  Tracker* tracker = nullptr;
  BearingEvent events[8];
  std::size_t estimates = 0, doas = 0, emitted = 0;
  void on_estimate(const Estimate& e) noexcept override {
    ++estimates;
    doas += e.doas.size();
    emitted += tracker->update(e, events);
  }
};

TEST(NoAllocation, ProcessLocateAndTrack) {
  for (const auto& geo :
       {ArrayGeometry::pair(0.2), ArrayGeometry::square(0.15), ArrayGeometry::circle(8, 0.1)}) {
    const auto buf = test::plane_wave(geo, test::white(24000, 1), 0.7, 48000);
    std::vector<const float*> ptrs;
    for (const auto& ch : buf.channel) ptrs.push_back(ch.data());
    audio::BlockView whole{std::span<const float* const>(ptrs), buf.frames(), 48000};
    EstimatorConfig cfg;
    cfg.max_sources = 2;
    for (const char* name : {"SRP-PHAT", "GCC-PHAT", "MUSIC", "NormMUSIC"}) {
      auto est = make_estimator(name, geo, cfg);
      Tracker tracker(geo);
      Sink sink;
      sink.tracker = &tracker;
      std::vector<const float*> block_ptrs(geo.size());
      const float tones[3] = {1000, 2000, 3000};
      const std::size_t calls_before = ::argonaut::test::allocation_calls();
      for (std::size_t pos = 0; pos + 300 <= buf.frames(); pos += 300) {
        for (std::size_t c = 0; c < geo.size(); ++c) block_ptrs[c] = ptrs[c] + pos;
        audio::BlockView v{std::span<const float* const>(block_ptrs), 300, 48000,
                           static_cast<std::int64_t>(pos)};
        tracker.add_yaw(static_cast<double>(pos) / 48000, 0.01 * static_cast<double>(pos) / 48000);
        (void)est->process(v, sink);
      }
      (void)est->locate(whole, 1000, 20000);
      (void)est->locate(whole, 1000, 20000,
                        Band{.low_hz = 500, .high_hz = 4000, .tones_hz = tones});
      EXPECT_EQ(::argonaut::test::allocation_calls() - calls_before, 0u) << name << " " << geo.size();
      EXPECT_GT(sink.doas, 10u) << name << " " << geo.size();
      EXPECT_GT(sink.emitted, 5u) << name << " " << geo.size();
    }
  }
}

}  // namespace
}  // namespace argonaut::direction
