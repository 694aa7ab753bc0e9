#include "unstack/core/allocator.hpp"

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

// GCC says a sanitizer is on with __SANITIZE_*__, clang with __has_feature.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define UNSTACK_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define UNSTACK_SANITIZED 1
#endif
#endif

namespace unstack {

bool glibc_allocator() {
#if defined(__GLIBC__) && !defined(UNSTACK_SANITIZED)
  return true;
#else
  return false;
#endif
}

bool keep_heap_pages() {
  if (const char* v = std::getenv("UNSTACK_KEEP_HEAP"); v != nullptr && std::strcmp(v, "0") == 0) {
    return false;
  }
  if (!glibc_allocator()) return false;
#if defined(__GLIBC__)
  // mallopt returns 1 on success. Large blocks from the heap, and freed memory kept.
  const bool no_mmap = mallopt(M_MMAP_MAX, 0) == 1;
  const bool no_trim = mallopt(M_TRIM_THRESHOLD, -1) == 1;
  return no_mmap && no_trim;
#else
  return false;
#endif
}

}  // namespace unstack
