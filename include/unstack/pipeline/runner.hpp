// The two runners composing the same stages (stage.hpp):
//  - run_sequential: one thread, one frame at a time; never drops. Tests, evaluation, the
//    reference for as-fast-as-possible replay.
//  - run_graph: a oneTBB flow graph. A reader thread pulls frames from the source into a
//    one-frame mailbox; the calling thread admits them into a limiter_node bounding the frames in
//    flight; stateless stages run in parallel on different frames, a sequencer_node restores
//    admission order before each stateful stage and the sink, which are serial. With
//    `drop_when_busy` (live, paced replay) a frame arriving while the mailbox is still full
//    replaces the waiting one, which is dropped and counted: the oldest unstarted frame goes, never
//    a growing queue. Without it (as fast as possible) the reader waits and nothing is dropped, so
//    the outputs equal run_sequential's.
// Both return errors (source or stage) in RunResult::error after draining the admitted frames,
// so the caller can still write its summary; no wait in either runner is unbounded except on the
// source's own next() (a LiveSource bounds that with its watchdog).
#pragma once

#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "unstack/io/source.hpp"
#include "unstack/pipeline/profile.hpp"
#include "unstack/pipeline/stage.hpp"

namespace unstack::pipeline {

enum class RunnerKind : std::uint8_t { kSequential, kGraph };

struct RunOptions {
  RunnerKind runner = RunnerKind::kGraph;
  /// Worker threads for the graph; 0 = all hardware threads. Set explicitly: on a 2-core machine
  /// oneTBB's defaults give one worker (KINECT.md); the runner raises the global limit to N + 1.
  int threads = 0;
  /// Frames admitted and not yet output; 0 = threads + 1.
  std::size_t max_in_flight = 0;
  /// Live / paced replay: drop the oldest unstarted frame when the graph is busy.
  bool drop_when_busy = false;
  /// Stop after this many frames were admitted (then drained and output).
  std::optional<std::uint64_t> max_frames;
  /// Polled between frames (e.g. SIGINT); true = stop admitting, drain, return.
  std::function<bool()> should_stop;
  /// Latency starts at the frame's host_time (live sources stamp it at capture on this host's
  /// clock) instead of the moment the source yielded it (recordings carry recorded times).
  bool latency_from_host_time = false;
  /// Keep one TraceEvent per stage call (for the Chrome trace).
  bool trace = false;
  /// Every this many seconds of a run, hand the allocator's free pages back to the system
  /// (glibc malloc_trim; docs/HARDENING.md, "Soak"). Frame buffers (about 1 MiB each) live on
  /// the malloc heaps of several threads; the holes between them stay resident otherwise, and
  /// how many there are depends on how the threads interleave. 0 = never.
  double release_memory_every_s = 10.0;
};

/// Called once per frame, serially, in admission order, after the last stage.
using Sink = std::function<void(const FrameContext&)>;

struct RunResult {
  std::uint64_t frames = 0;   ///< frames output
  std::uint64_t dropped = 0;  ///< frames read from the source but never admitted
  std::uint64_t replans = 0;  ///< frames a stage marked as a re-plan
  std::uint64_t failed = 0;   ///< admitted frames a stage threw on (not output)
  /// Sums of the stages' named counters over the output frames (FrameContext::count).
  std::map<std::string, std::uint64_t> counters;
  double elapsed_s = 0;
  int threads = 1;
  std::size_t max_in_flight = 1;
  std::size_t peak_in_flight = 0;  ///< the most frames ever admitted and not yet output
  RunnerKind runner = RunnerKind::kSequential;
  /// The pipeline's stages, then the calls timed in the background (FrameContext::Timing, e.g.
  /// "scene/segment"), each with its summary in `stages`.
  std::vector<std::string> stage_names;
  std::vector<LatencySummary> stages;  ///< per stage, in pipeline order
  LatencySummary latency;              ///< capture to output, every frame
  /// Frames carrying a new plan: from the capture of the frame the plan was made from (an earlier
  /// one when the scene was re-segmented in the background) to this frame's output.
  LatencySummary replan_latency;
  std::vector<TraceEvent> trace;
  std::exception_ptr error;  ///< the first source or stage error, rethrow after writing outputs
};

RunResult run_sequential(FrameSource& source, const Pipeline& pipeline, const Sink& sink,
                         const RunOptions& options);
RunResult run_graph(FrameSource& source, const Pipeline& pipeline, const Sink& sink,
                    const RunOptions& options);
/// Dispatches on options.runner.
RunResult run(FrameSource& source, const Pipeline& pipeline, const Sink& sink,
              const RunOptions& options);

}  // namespace unstack::pipeline
