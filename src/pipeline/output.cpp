#include "unstack/pipeline/output.hpp"

#include <cstdio>
#include <fstream>

#include "unstack/core/error.hpp"

namespace unstack::pipeline {

namespace {
nlohmann::json summary_json(const LatencySummary& s) {
  return {{"p50", s.p50}, {"p95", s.p95}, {"p99", s.p99}, {"max", s.max}, {"count", s.count}};
}
const char* runner_name(RunnerKind k) { return k == RunnerKind::kGraph ? "graph" : "sequential"; }
}  // namespace

nlohmann::json frame_event(const FrameContext& ctx) {
  const Frame& f = ctx.frame();
  nlohmann::json j{{"frame", f.sequence()},
                   {"index", f.origin().index},
                   {"time", f.host_time()},
                   {"rgb", f.rgb().has_value()},
                   {"latency_ms", ctx.latency_ms()}};
  if (f.depth_device_time()) j["depth_device_time"] = *f.depth_device_time();
  for (const auto& [key, value] : ctx.event().items()) j[key] = value;
  return j;
}

nlohmann::json stats_json(const RunResult& r) {
  nlohmann::json stages = nlohmann::json::object();
  for (std::size_t i = 0; i < r.stage_names.size() && i < r.stages.size(); ++i) {
    stages[r.stage_names[i]] = summary_json(r.stages[i]);
  }
  nlohmann::json counters = nlohmann::json::object();
  for (const auto& [k, v] : r.counters) counters[k] = v;
  return {{"frames", r.frames},
          {"dropped", r.dropped},
          {"replans", r.replans},
          {"failed", r.failed},
          {"elapsed_s", r.elapsed_s},
          {"fps", r.elapsed_s > 0 ? static_cast<double>(r.frames) / r.elapsed_s : 0.0},
          {"threads", r.threads},
          {"runner", runner_name(r.runner)},
          {"max_in_flight", r.max_in_flight},
          {"peak_in_flight", r.peak_in_flight},
          {"latency_ms", summary_json(r.latency)},
          {"replan_latency_ms", summary_json(r.replan_latency)},
          {"stages", stages},
          {"counters", counters}};
}

void write_profile_table(std::ostream& out, const RunResult& r) {
  char line[160];
  std::snprintf(line, sizeof line, "%-20s %8s %9s %9s %9s %9s\n", "stage (ms)", "count", "p50",
                "p95", "p99", "max");
  out << line;
  auto row = [&](const std::string& name, const LatencySummary& s) {
    std::snprintf(line, sizeof line, "%-20s %8llu %9.3f %9.3f %9.3f %9.3f\n", name.c_str(),
                  static_cast<unsigned long long>(s.count), s.p50, s.p95, s.p99, s.max);
    out << line;
  };
  for (std::size_t i = 0; i < r.stage_names.size() && i < r.stages.size(); ++i) {
    row(r.stage_names[i], r.stages[i]);
  }
  row("capture-to-output", r.latency);
  row("capture-to-replan", r.replan_latency);
  std::snprintf(
      line, sizeof line,
      "frames %llu, dropped %llu, replans %llu, failed %llu, %.3f s, %.1f frames/s, "
      "runner %s, %d thread(s), in flight <= %zu (peak %zu)\n",
      static_cast<unsigned long long>(r.frames), static_cast<unsigned long long>(r.dropped),
      static_cast<unsigned long long>(r.replans), static_cast<unsigned long long>(r.failed),
      r.elapsed_s, r.elapsed_s > 0 ? static_cast<double>(r.frames) / r.elapsed_s : 0.0,
      runner_name(r.runner), r.threads, r.max_in_flight, r.peak_in_flight);
  out << line;
  if (!r.counters.empty()) {
    std::string c = "counters:";
    for (const auto& [k, v] : r.counters) c += " " + k + " " + std::to_string(v);
    out << c << "\n";
  }
}

void write_chrome_trace(const std::string& path, const RunResult& r) {
  nlohmann::json events = nlohmann::json::array();
  events.push_back(
      {{"name", "process_name"}, {"ph", "M"}, {"pid", 1}, {"args", {{"name", "unstack"}}}});
  for (std::size_t i = 0; i < r.stage_names.size(); ++i) {
    events.push_back({{"name", "thread_name"},
                      {"ph", "M"},
                      {"pid", 1},
                      {"tid", i},
                      {"args", {{"name", r.stage_names[i]}}}});
    events.push_back({{"name", "thread_sort_index"},
                      {"ph", "M"},
                      {"pid", 1},
                      {"tid", i},
                      {"args", {{"sort_index", i}}}});
  }
  for (const auto& e : r.trace) {
    const std::string& name = e.stage < r.stage_names.size() ? r.stage_names[e.stage] : "?";
    events.push_back(
        {{"name", name},
         {"cat", "stage"},
         {"ph", "X"},
         {"pid", 1},
         {"tid", e.stage},
         {"ts", e.start_us},
         {"dur", e.duration_us},
         {"args", {{"frame", e.frame}, {"admitted", e.admitted}, {"thread", e.thread}}}});
  }
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write the trace file");
  out << nlohmann::json{{"traceEvents", events}, {"displayTimeUnit", "ms"}}.dump() << "\n";
  if (!out) throw InputError(path, "write failed");
}

void write_stats(const std::string& path, const RunResult& r) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write the stats file");
  out << stats_json(r).dump(2) << "\n";
  if (!out) throw InputError(path, "write failed");
}

}  // namespace unstack::pipeline
