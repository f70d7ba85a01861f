// The hearing pipeline's steady state allocates nothing: process() (history ring, receiver,
// and for each decoded frame the cue, the span read out of the ring, CueLocator and the sink)
// and a locate() from outside make no malloc call at all, counted by the process-wide
// replacement (tests/support/alloc_hooks.hpp) that also sees FFTW's and libsoxr's. Everything
// is allocated in the constructor; its size is measured and printed here.
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include <argonaut/audio/channel_sim.hpp>

#include "alloc_hooks.hpp"
#include "hearing_pipeline.hpp"

using namespace argonaut;
using namespace argonaut::tools;

namespace {

constexpr double kRate = 48000;

// Two calls to address 2 from 60 degrees, 1.5 m away in the free field, 1 s of silence first
// (the start-up) and between them, so the second is decoded and located in the steady state.
audio::Buffer two_calls() {
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  const audio::Buffer call = phonemes::synthesize(profile, {1, 2, "no malloc here", {}}, kRate);
  const direction::ArrayGeometry geo = direction::ArrayGeometry::square(0.15);
  audio::RoomConfig rc;
  rc.rt60_s = 0;
  const audio::ShoeboxRoom room(rc);
  std::vector<audio::Vec3> mics;
  for (const auto& m : geo.mics()) mics.push_back({3.0 + m.x, 2.5 + m.y, 1.0});
  const audio::Vec3 src{3.0 + 1.5 * std::cos(1.0471976), 2.5 + 1.5 * std::sin(1.0471976), 1.0};
  const audio::Buffer h = room.render(call, src, mics);
  audio::Buffer out(h.channels(), 0, kRate);
  for (std::size_t c = 0; c < h.channels(); ++c) {
    auto& x = out.channel[c];
    for (int k = 0; k < 2; ++k) {
      x.resize(x.size() + static_cast<std::size_t>(kRate), 0.0f);
      x.insert(x.end(), h.channel[c].begin(), h.channel[c].end());
    }
    x.resize(x.size() + static_cast<std::size_t>(0.5 * kRate), 0.0f);
  }
  return out;
}

}  // namespace

TEST(HearingPipelineAlloc, SteadyStateProcessAndLocateAllocateNothing) {
  const audio::Buffer sound = two_calls();
  const phonemes::Profile profile = phonemes::profile_by_name("default");
  const direction::ArrayGeometry geo = direction::ArrayGeometry::square(0.15);
  HearingConfig cfg;
  cfg.address = 2;
  { const HearingPipeline warm_up(profile, kRate, geo, cfg); }  // FFTW's process-wide plans
  const std::int64_t heap0 = ::argonaut::test::live_heap_bytes();
  auto p = std::make_unique<HearingPipeline>(profile, kRate, geo, cfg);
  const std::int64_t bytes = ::argonaut::test::live_heap_bytes() - heap0;
  std::printf("HearingPipeline, 4 mics at 48 kHz, 20 s history: %lld bytes allocated (the history "
              "and span buffers are reserved, touched only as used)\n",
              static_cast<long long>(bytes));
  RecordProperty("pipeline_bytes", std::to_string(bytes));

  int located = 0, heard = 0;
  phonemes::Frame last{};
  p->on_heard = [&](const HeardEvent& e) {  // a sink that itself allocates nothing
    ++heard;
    located += e.where.bearing ? 1 : 0;
    last = e.frame;
  };
  audio::BlockCutter cut(sound);
  // Start-up: the first second and the first call (the first locate touches the span buffer's
  // pages: page faults, no allocation; it is counted below all the same).
  const std::size_t start = ::argonaut::test::allocation_calls();
  const auto first_call_end = static_cast<std::size_t>(2.0 * kRate) + 48000;
  std::size_t fed = 0;
  while (fed < first_call_end) {
    const audio::BlockView* v = cut.next(256);
    ASSERT_NE(v, nullptr);
    p->process(*v);
    fed += v->frames;
  }
  EXPECT_EQ(::argonaut::test::allocation_calls() - start, 0u) << "allocations in the start-up";
  ASSERT_EQ(heard, 1) << "the first call was not decoded in the start-up";
  const std::size_t before = ::argonaut::test::allocation_calls();
  while (const audio::BlockView* v = cut.next(256)) p->process(*v);
  p->flush();
  const Located again = p->locate(last);
  const std::size_t steady = ::argonaut::test::allocation_calls() - before;
  EXPECT_EQ(steady, 0u) << "allocation calls in the steady state (decode, locate, publish)";
  EXPECT_EQ(heard, 2);
  EXPECT_EQ(located, 2);
  EXPECT_TRUE(again.bearing);
}
