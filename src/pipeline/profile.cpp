#include "unstack/pipeline/profile.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>

namespace unstack::pipeline {

namespace {
std::uint32_t small_thread_id() {
  static std::atomic<std::uint32_t> next{0};
  thread_local const std::uint32_t id = next.fetch_add(1);
  return id;
}
double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
}  // namespace

double percentile(std::vector<double> samples, double p) {
  if (samples.empty()) return 0.0;
  std::sort(samples.begin(), samples.end());
  const double n = static_cast<double>(samples.size());
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * n));
  rank = std::clamp<std::size_t>(rank, 1, samples.size());
  return samples[rank - 1];
}

LatencySummary summarize(std::vector<double> samples) {
  LatencySummary s;
  s.count = samples.size();
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  s.p50 = percentile(samples, 50);
  s.p95 = percentile(samples, 95);
  s.p99 = percentile(samples, 99);
  s.max = samples.back();
  return s;
}

Profiler::Profiler(std::size_t stages, bool keep_trace, Clock::time_point start)
    : start_(start), keep_trace_(keep_trace), stage_ms_(stages) {}

void Profiler::record_stage(std::size_t stage, const FrameContext& ctx, Clock::time_point begin,
                            Clock::time_point end) {
  const double ms = ms_between(begin, end);
  std::lock_guard lock(m_);
  stage_ms_.at(stage).push_back(ms);
  if (keep_trace_) {
    trace_.push_back({static_cast<std::uint32_t>(stage), ctx.frame().sequence(), ctx.admitted(),
                      ms_between(start_, begin) * 1000.0, ms * 1000.0, small_thread_id()});
  }
}

void Profiler::record_timing(const FrameContext::Timing& t) {
  const double ms = ms_between(t.begin, t.end);
  std::lock_guard lock(m_);
  const std::size_t first = stage_ms_.size() - timing_names_.size();
  std::size_t row = first;
  while (row < stage_ms_.size() && timing_names_[row - first] != t.name) ++row;
  if (row == stage_ms_.size()) {
    timing_names_.push_back(t.name);
    stage_ms_.emplace_back();
  }
  stage_ms_[row].push_back(ms);
  if (keep_trace_) {
    trace_.push_back({static_cast<std::uint32_t>(row), t.frame, t.admitted,
                      ms_between(start_, t.begin) * 1000.0, ms * 1000.0, small_thread_id()});
  }
}

void Profiler::record_replan(double latency_ms) {
  std::lock_guard lock(m_);
  replan_ms_.push_back(latency_ms);
}

LatencySummary Profiler::replan_summary() const {
  std::lock_guard lock(m_);
  return summarize(replan_ms_);
}

std::vector<std::string> Profiler::timing_names() const {
  std::lock_guard lock(m_);
  return timing_names_;
}

void Profiler::record_output(double latency_ms) {
  std::lock_guard lock(m_);
  output_ms_.push_back(latency_ms);
}

std::vector<LatencySummary> Profiler::stage_summaries() const {
  std::lock_guard lock(m_);
  std::vector<LatencySummary> out;
  for (const auto& v : stage_ms_) out.push_back(summarize(v));
  return out;
}

LatencySummary Profiler::output_summary() const {
  std::lock_guard lock(m_);
  return summarize(output_ms_);
}

std::vector<TraceEvent> Profiler::trace() const {
  std::lock_guard lock(m_);
  return trace_;
}

}  // namespace unstack::pipeline
