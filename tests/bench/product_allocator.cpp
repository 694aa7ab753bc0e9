// Every benchmark program runs with the allocator settings of the `unstack` executable
// (unstack/core/allocator.hpp), set before main; UNSTACK_KEEP_HEAP=0 measures glibc's defaults.
#include "unstack/core/allocator.hpp"

namespace {
const bool kHeapKept = unstack::keep_heap_pages();
}  // namespace
