// A sub-pipeline run off the frame path: the expensive, occasional work of a frame (re-smoothing
// and re-segmenting the scene after a settled change) must not hold up the frames behind it.
//
//   depth -> change -> scene[smooth -> segment -> structure] -> target -> plan
//                          ^ runs on the stage's worker thread, one job at a time
//
// On a frame that triggers it (the change verdict says re-plan), BackgroundStage copies the
// frame's context as a job. In async mode the job runs on a worker thread while the frame goes on
// at once with the results in force; the first frame after the job finished publishes them
// (fresh), with the job's event fields, counters and stage timings, and every later frame carries
// them until the next job finishes. Jobs run one at a time in trigger order; a job still waiting
// when a newer one triggers is superseded (counted "scene_jobs_superseded"): the newest scene is
// the one worth having, and the backlog can never grow. In sync mode (as-fast-as-possible replay,
// tests) the job runs inline and publishes on its own frame, so outputs equal the flat pipeline's.
//
// Threading: process() is called by one thread at a time (a stateful stage). The one exception to
// "a stage owns no threads" (stage.hpp): the stage starts one worker thread with its first job,
// at a lower scheduling priority (nice +5) than the runner's threads, so that the frame path
// preempts it; inside it, a one-thread oneTBB arena keeps the parallel loops of the job on that
// thread (OpenCV's too: opencv_loops.hpp). The job touches only the inner stages and its own
// context copy; the hand-over is one mutex. drain() drops a waiting job and waits for the
// running one (the runners call it after the last frame; no result is published after it); the
// destructor joins the worker.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "unstack/pipeline/stage.hpp"

namespace unstack::pipeline {

class BackgroundStage {
 public:
  static constexpr bool kStateful = true;
  /// True on frames whose context becomes a job.
  using Trigger = std::function<bool(const FrameContext& frame)>;
  /// Puts the results in force into `frame`: `done` is the context of the last finished job (null
  /// before the first), `fresh` is true on the one frame that publishes it first.
  using Publish = std::function<void(const FrameContext* done, bool fresh, FrameContext& frame)>;

  /// Stage timings of the inner stages are named "<name>/<stage>".
  BackgroundStage(std::string name, Pipeline inner, Trigger trigger, Publish publish, bool async);
  BackgroundStage(BackgroundStage&&) noexcept;
  BackgroundStage& operator=(BackgroundStage&&) = delete;
  /// Waits for the job in flight, if any.
  ~BackgroundStage();
  [[nodiscard]] std::string_view name() const { return name_; }
  /// Rethrows, on the next frame, an exception a background job threw.
  void process(FrameContext& ctx);
  /// Drops the waiting job and waits for the running one (after the last frame).
  void drain();

 private:
  struct Job;
  struct Shared;
  std::string name_;
  bool async_;
  Trigger trigger_;
  Publish publish_;
  std::shared_ptr<const Job> in_force_;
  std::shared_ptr<Shared> shared_;
};

}  // namespace unstack::pipeline
