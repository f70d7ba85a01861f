// Process-wide malloc family for allocation tests (see alloc_hooks.hpp). glibc lets a program
// define malloc and friends itself (the "replacing malloc" section of its manual): every call,
// including those from shared libraries and from glibc itself, then lands here; the real
// allocator stays reachable as __libc_malloc etc. Counters are relaxed atomics: the tests read
// them on the thread that did the work, after it.
#include "alloc_hooks.hpp"

#include <malloc.h>

#include <atomic>
#include <cerrno>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#error "alloc_hooks.cpp replaces malloc; the ASan build must not link it (tests/CMakeLists.txt)"
#endif
#if !defined(__GLIBC__)
#error "alloc_hooks.cpp forwards to glibc's __libc_malloc family"
#endif

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
}

namespace {

std::atomic<std::size_t> g_calls{0};
std::atomic<std::int64_t> g_live_bytes{0};

void* noted(void* p) noexcept {
  g_calls.fetch_add(1, std::memory_order_relaxed);
  if (p)
    g_live_bytes.fetch_add(static_cast<std::int64_t>(malloc_usable_size(p)),
                           std::memory_order_relaxed);
  return p;
}

void forget(void* p) noexcept {
  if (p)
    g_live_bytes.fetch_sub(static_cast<std::int64_t>(malloc_usable_size(p)),
                           std::memory_order_relaxed);
}

}  // namespace

extern "C" {

void* malloc(std::size_t size) noexcept {
  return noted(__libc_malloc(size));
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  return noted(__libc_calloc(count, size));
}
void* realloc(void* p, std::size_t size) noexcept {
  forget(p);
  void* q = __libc_realloc(p, size);
  if (!q && p && size != 0) {  // failed: the old block is still live
    g_live_bytes.fetch_add(static_cast<std::int64_t>(malloc_usable_size(p)),
                           std::memory_order_relaxed);
  }
  return noted(q);
}
void free(void* p) noexcept {
  forget(p);
  __libc_free(p);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  return noted(__libc_memalign(alignment, size));
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  return noted(__libc_memalign(alignment, size));
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = noted(__libc_memalign(alignment, size));
  if (!p && size != 0) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t size) noexcept {
  return noted(__libc_valloc(size));
}
void* pvalloc(std::size_t size) noexcept {
  return noted(__libc_pvalloc(size));
}

}  // extern "C"

namespace argonaut::test {

std::size_t allocation_calls() noexcept {
  return g_calls.load(std::memory_order_relaxed);
}
std::int64_t live_heap_bytes() noexcept {
  return g_live_bytes.load(std::memory_order_relaxed);
}

}  // namespace argonaut::test
