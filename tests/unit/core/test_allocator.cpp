// keep_heap_pages(): large blocks come from the heap, not from a fresh mmap each.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "unstack/core/allocator.hpp"

namespace {

TEST(Allocator, TheOptOutLeavesTheDefaults) {
  setenv("UNSTACK_KEEP_HEAP", "0", 1);
  EXPECT_FALSE(unstack::keep_heap_pages());
  unsetenv("UNSTACK_KEEP_HEAP");
}

#if defined(__GLIBC__)
// The number of mmapped blocks while a 40 MB block is held. The block goes through a volatile
// pointer so that the compiler cannot drop the malloc and free pair.
void* volatile held = nullptr;
int mmapped_while_holding_40mb() {
  held = std::malloc(40u << 20);
  std::memset(held, 1, 4096);
  const int n = static_cast<int>(mallinfo2().hblks);
  std::free(held);
  held = nullptr;
  return n;
}
#endif

TEST(Allocator, LargeBlocksComeFromTheHeapOnceSet) {
  if (!unstack::glibc_allocator()) GTEST_SKIP() << "not glibc's allocator (a sanitizer build)";
  unsetenv("UNSTACK_KEEP_HEAP");  // the opt-out of the shell that runs the tests
#if defined(__GLIBC__)
  // The default serves a 40 MB block with its own mmap (glibc's threshold rises as mmapped
  // blocks are freed, but never above 32 MB), so it counts as one more mmapped block.
  const int before = static_cast<int>(mallinfo2().hblks);
  EXPECT_GT(mmapped_while_holding_40mb(), before) << "the default did not mmap a 40 MB block";
  ASSERT_TRUE(unstack::keep_heap_pages());
  EXPECT_EQ(mmapped_while_holding_40mb(), static_cast<int>(mallinfo2().hblks));
  EXPECT_TRUE(unstack::keep_heap_pages()) << "a second call";
#endif
}

}  // namespace
