// The streaming resampler does not allocate in steady state: the process-wide malloc
// replacement (tests/support/alloc_hooks.hpp) counts every call, libsoxr's own included.
// libsoxr grows its internal FIFOs with realloc during its first calls (up to its 16 KiB
// FIFO_MIN and a filter block), which a counting operator new never saw: those start-up
// allocations are counted and printed here, not hidden (a known defect of the real-time path,
// reported in issue 9's infra notes); from the second second of input on, none is allowed.
#include <gtest/gtest.h>
#include <argonaut/audio/resample.hpp>

#include <cstdio>
#include <vector>

#include "alloc_hooks.hpp"

using namespace argonaut::audio;

TEST(Resampler, ProcessAndFlushDoNotAllocateInSteadyState) {
  Resampler r(48000, 16000);
  std::vector<float> in(480, 0.25f), out(r.max_output(480));
  const std::size_t start = ::argonaut::test::allocation_calls();
  std::size_t total = 0;
  for (int i = 0; i < 100; ++i) total += r.process(in, out);  // the first second
  const std::size_t startup = ::argonaut::test::allocation_calls() - start;
  std::printf("libsoxr start-up: %zu allocation calls in the first second of input\n", startup);
  RecordProperty("startup_allocations", static_cast<int>(startup));
  const std::size_t steady = ::argonaut::test::allocation_calls();  // after printing (it allocates)
  for (int i = 0; i < 400; ++i) total += r.process(in, out);
  total += r.flush(out);
  EXPECT_EQ(::argonaut::test::allocation_calls() - steady, 0u);
  EXPECT_GT(total, 500u * 160u - 200u);
}
