// OpenCV's parallel_for backend, replaced (contract and why in opencv_loops.hpp).
#include "unstack/pipeline/opencv_loops.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <opencv2/core/parallel/parallel_backend.hpp>

#include <memory>
#include <mutex>
#include <utility>

namespace unstack::pipeline {

namespace {

class CallerArenaBackend final : public cv::parallel::ParallelForAPI {
 public:
  void parallel_for(int tasks, FN_parallel_for_body_cb_t body, void* data) override {
    oneapi::tbb::this_task_arena::isolate([&] {
      oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<int>(0, tasks),
                                [&](const oneapi::tbb::blocked_range<int>& r) {
                                  body(r.begin(), r.end(), data);
                                });
    });
  }
  // Both relative to the calling thread's arena, as OpenCV's own TBB backend's are to its arena:
  // code that sizes per-thread buffers with getNumThreads() and indexes them with getThreadNum()
  // inside the loop stays in bounds.
  [[nodiscard]] int getThreadNum() const override {
    return oneapi::tbb::this_task_arena::current_thread_index();
  }
  [[nodiscard]] int getNumThreads() const override {
    return oneapi::tbb::this_task_arena::max_concurrency();
  }
  // Recorded only: the size of the arena the loop runs in (the runner's `threads`) decides.
  int setNumThreads(int n) override { return std::exchange(requested_, n); }
  [[nodiscard]] const char* getName() const override { return "unstack: caller's oneTBB arena"; }

 private:
  int requested_ = 0;
};

}  // namespace

void use_caller_arena_for_opencv_loops() {
  static std::once_flag once;
  std::call_once(once, [] {
    // propagateNumThreads = false: leaves OpenCV's thread count (and its own arena) untouched.
    cv::parallel::setParallelForBackend(std::make_shared<CallerArenaBackend>(), false);
  });
}

}  // namespace unstack::pipeline
