// Latency profiling: per-stage call durations, capture-to-output latency, and the Chrome trace.
//
// Percentiles use the nearest-rank method on all samples (no sampling, no interpolation): the
// p-th percentile of n sorted samples is the ceil(p / 100 * n)-th smallest. All figures are
// milliseconds.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "unstack/pipeline/stage.hpp"

namespace unstack::pipeline {

struct LatencySummary {
  std::uint64_t count = 0;
  double p50 = 0, p95 = 0, p99 = 0, max = 0;  ///< milliseconds; all 0 when count == 0
};

/// Nearest-rank percentile `p` (0 < p <= 100) of `samples`; 0 when empty. Sorts a copy.
[[nodiscard]] double percentile(std::vector<double> samples, double p);
[[nodiscard]] LatencySummary summarize(std::vector<double> samples);

/// One stage call, for the trace: microseconds since the run started.
struct TraceEvent {
  std::uint32_t stage = 0;     ///< index in the pipeline; the trace track
  std::uint64_t frame = 0;     ///< the frame's sequence number
  std::uint64_t admitted = 0;  ///< its admission number
  double start_us = 0, duration_us = 0;
  std::uint32_t thread = 0;  ///< small id of the thread that ran the call
};

/// Collects durations from the runners. Thread-safe: record() may be called from any thread.
class Profiler {
 public:
  Profiler(std::size_t stages, bool keep_trace, Clock::time_point start);
  void record_stage(std::size_t stage, const FrameContext& ctx, Clock::time_point begin,
                    Clock::time_point end);
  /// A call timed outside the runner (FrameContext::Timing): a row named `t.name` after the
  /// pipeline's stages, made on first use; its trace track index is the row's.
  void record_timing(const FrameContext::Timing& t);
  void record_output(double latency_ms);
  /// Capture (of the frame the plan was made from) to the output of a frame carrying a new plan.
  void record_replan(double latency_ms);
  /// The pipeline's stages, then the rows record_timing() made, in order of first use.
  [[nodiscard]] std::vector<LatencySummary> stage_summaries() const;
  [[nodiscard]] std::vector<std::string> timing_names() const;
  [[nodiscard]] LatencySummary replan_summary() const;
  [[nodiscard]] LatencySummary output_summary() const;
  [[nodiscard]] std::vector<TraceEvent> trace() const;

 private:
  mutable std::mutex m_;
  Clock::time_point start_;
  bool keep_trace_;
  std::vector<std::vector<double>> stage_ms_;
  std::vector<double> output_ms_;
  std::vector<double> replan_ms_;
  std::vector<std::string> timing_names_;  // rows stage_ms_.size() - timing_names_.size() ...
  std::vector<TraceEvent> trace_;
};

}  // namespace unstack::pipeline
