// process() must not allocate: a counting global operator new around the steady state.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include <argonaut/phonemes.hpp>

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::size_t> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

using namespace argonaut;
using namespace argonaut::phonemes;

TEST(NoAllocation, ProcessAndFlushDoNotAllocate) {
  for (const std::string name : {"default", "letters"}) {
    const Profile p = profile_by_name(name);
    Message m{1, 2, "no malloc here", {}};
    audio::Buffer sound = synthesize(p, m, 48000);
    sound.channel[0].insert(sound.channel[0].begin(), 4800, 0.0f);
    sound.channel[0].resize(sound.channel[0].size() + 4800, 0.0f);
    Receiver rx(p, 48000);
    struct Count final : FrameSink {
      int ok = 0;
      void on_frame(const Frame& f) override { ok += f.ok; }
    } sink;
    audio::BlockCutter cut(sound);
    const auto* first = cut.next(256);
    rx.process(*first, sink);  // warm up
    g_allocations = 0;
    g_counting = true;
    while (const auto* v = cut.next(256)) rx.process(*v, sink);
    rx.flush(sink);
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0u) << name;
    EXPECT_EQ(sink.ok, 1) << name;
  }
}
