// Allocation accounting for tests: alloc_hooks.cpp replaces malloc, calloc, realloc, free and
// the aligned allocators of glibc for the whole process (they forward to __libc_malloc & co.),
// so it sees operator new (libstdc++ calls malloc) and every allocation inside C libraries:
// libfec, FFTW (fftwf_malloc is posix_memalign) and libsoxr. Only for tests linked with the
// argonaut_alloc_hooks object library, never in the ASan build (its interceptors own malloc).
#pragma once

#include <cstddef>
#include <cstdint>

namespace argonaut::test {

/// Calls of malloc, calloc, realloc, memalign, aligned_alloc, posix_memalign, valloc and pvalloc
/// (hence of every operator new) since the process started, on any thread.
[[nodiscard]] std::size_t allocation_calls() noexcept;

/// Usable bytes (malloc_usable_size) of the blocks allocated and not yet freed, on any thread.
[[nodiscard]] std::int64_t live_heap_bytes() noexcept;

}  // namespace argonaut::test
