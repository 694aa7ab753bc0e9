// Process-wide allocator settings for frame-rate work.
//
// The segmenter and the pipeline allocate frame-sized buffers (a 640 x 480 label, parent or patch
// vector is 0.3-1.2 MB) for every frame. glibc serves blocks above its mmap threshold with a
// fresh mmap and returns freed memory at the top of the heap to the kernel, so such a buffer can
// come back as new pages, each touched page a page fault, frame after frame. On synth:75 (31,500
// patches) that took a segmentation from 19 to 52 ms, depending on what ran before it
// (docs/SEGMENTATION.md, Speed, "Session 21: the allocator"). keep_heap_pages() makes large
// blocks come from the heap and keeps freed memory in the process; the pipeline's periodic
// malloc_trim (RunOptions::release_memory_every_s) still hands free pages back.
#pragma once

namespace unstack {

/// Sets glibc's M_MMAP_MAX to 0 and M_TRIM_THRESHOLD to -1 (no trimming) for the whole process.
/// Call it once at start, before the frames flow. Returns whether the settings took: false when
/// the environment variable UNSTACK_KEEP_HEAP is "0" (the allocator's defaults stay), off glibc,
/// or under a sanitizer's allocator. Safe to call more than once.
bool keep_heap_pages();

/// Whether this build allocates with glibc's malloc (false off glibc and under a sanitizer,
/// whose allocator replaces it): where keep_heap_pages() can take.
bool glibc_allocator();

}  // namespace unstack
