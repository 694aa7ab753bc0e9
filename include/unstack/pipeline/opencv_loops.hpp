// Where OpenCV's own parallel loops run.
//
// OpenCV (Debian's build uses oneTBB) runs every cv::parallel_for_ (cvtColor, filters, SIFT,
// connected components...) in an arena of its own, a static task_arena inside libopencv_core.
// That arena draws on the same oneTBB workers as the pipeline, but ignores the arena its caller
// runs in: a loop called by the background stage's job, inside the job's one-thread arena, ran
// on the flow graph's workers all the same (seen under ThreadSanitizer: a graph worker reading a
// task_group_context on the job thread's stack), beside the frame path's tasks.
//
// use_caller_arena_for_opencv_loops() replaces OpenCV's parallel_for backend
// (cv::parallel::setParallelForBackend, OpenCV >= 4.5.2) with one that runs each loop as a
// oneapi::tbb::parallel_for in the calling thread's current arena, isolated
// (this_task_arena::isolate: a thread waiting for the loop runs only the loop's own tasks, never
// another frame's stage, whose thread_local scratch it would share). So:
//   - in the graph runner's arena, OpenCV's loops share its `threads` workers;
//   - in the background job's one-thread arena they run on the job's thread alone;
//   - on a thread outside any arena (sequential runner, benchmarks) in oneTBB's default arena,
//     as before.
// The loop's hand-over (parallel_for's wait) is then compiled into unstack, not into
// libopencv_core: under ThreadSanitizer it is instrumented, so TSan sees the order it gives.
//
// Called once per process (std::call_once) by both runners and by BackgroundStage before they
// start a thread; calling it again does nothing. OpenCV asks that the backend be replaced before
// other threads use OpenCV: an application that runs OpenCV on its own threads should call it
// first, from main(). cv::setNumThreads(n) reaches the backend only as a number it records: the
// arena decides (how OpenCV 4.6 treats n = 0 or 1 with a replaced backend is not tested here).
#pragma once

namespace unstack::pipeline {

void use_caller_arena_for_opencv_loops();

}  // namespace unstack::pipeline
