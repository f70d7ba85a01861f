// The streaming resampler does not allocate after its constructor, from the first sample on:
// the process-wide malloc replacement (tests/support/alloc_hooks.hpp) counts every call,
// libsoxr's own included. (libsoxr grows its FIFOs with realloc during its first calls; the
// constructor primes it with a second of silence whose output it drops, so that happens there.)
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
  EXPECT_EQ(startup, 0u) << "allocation calls in the first second of input";
  const std::size_t steady = ::argonaut::test::allocation_calls();  // after printing (it allocates)
  for (int i = 0; i < 400; ++i) total += r.process(in, out);
  total += r.flush(out);
  EXPECT_EQ(::argonaut::test::allocation_calls() - steady, 0u);
  EXPECT_GT(total, 500u * 160u - 200u);
}
