// The malloc replacement itself: it must see allocations made inside the C libraries the
// receivers use (FFTW, libsoxr, libfec), not only operator new, or a "no allocation" test
// could pass while a library allocates.
#include <gtest/gtest.h>

extern "C" {
#include <fec.h>  // libfec's header has no extern "C" of its own
}
#include <fftw3.h>
#include <soxr.h>

#include <cstdlib>
#include <cstring>
#include <memory>

#include "alloc_hooks.hpp"

using ::argonaut::test::allocation_calls;
using ::argonaut::test::live_heap_bytes;

namespace {

// Where a test's allocations go, so that the compiler cannot drop a new/delete pair (it may
// elide the allocations of a new-expression whose pointer does not escape).
char* volatile g_escape = nullptr;

// Runs `make` then `destroy`; checks that the hooks saw at least `min_bytes` taken and all of
// them given back.
template <class Make, class Destroy>
void expect_seen(const char* what, std::int64_t min_bytes, Make make, Destroy destroy) {
  const std::size_t calls = allocation_calls();
  const std::int64_t bytes = live_heap_bytes();
  auto* p = make();
  ASSERT_NE(p, nullptr) << what;
  EXPECT_GT(allocation_calls(), calls) << what;
  EXPECT_GE(live_heap_bytes() - bytes, min_bytes) << what;
  destroy(p);
  EXPECT_EQ(live_heap_bytes(), bytes) << what;
}

}  // namespace

TEST(AllocHooks, SeeOperatorNewAndTheCLibrary) {
  expect_seen(
      "operator new", 1000, [] {
        char* p = new char[1000];
        g_escape = p;
        return p;
      },
      [](char* p) { delete[] p; });
  expect_seen("strdup", 40, [] { return strdup("a string that glibc copies with its malloc"); },
              [](char* p) { std::free(p); });
  expect_seen("calloc", 8000, [] { return static_cast<char*>(std::calloc(1000, 8)); },
              [](char* p) { std::free(p); });
  expect_seen(
      "realloc", 64000,
      [] { return static_cast<char*>(std::realloc(std::malloc(10), 64000)); },
      [](char* p) { std::free(p); });
}

TEST(AllocHooks, SeeFftwSoxrAndLibfec) {
  expect_seen("fftwf_malloc", 4096, [] { return static_cast<float*>(fftwf_malloc(4096)); },
              [](float* p) { fftwf_free(p); });
  expect_seen(
      "soxr_create", 1024,
      [] {
        soxr_error_t error = nullptr;
        return soxr_create(48000, 16000, 1, &error, nullptr, nullptr, nullptr);
      },
      [](soxr_t s) { soxr_delete(s); });
  expect_seen(
      "init_rs_char", 256, [] { return init_rs_char(8, 0x11d, 1, 1, 32, 0); },
      [](void* rs) { free_rs_char(rs); });
}
