// What a run writes: one JSON line per frame (the event stream), the end-of-run summary as JSON
// (--stats), a table (--profile) and a Chrome trace-event file (chrome://tracing, Perfetto).
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "unstack/pipeline/runner.hpp"
#include "unstack/pipeline/stage.hpp"

namespace unstack::pipeline {

/// The event for one output frame: "frame" (sequence), "index" (in the recording), "time" (host
/// capture time, s), "rgb", "latency_ms", "depth_device_time" (Kinect counter, when known), then
/// every field the stages added (e.g. "valid_depth").
[[nodiscard]] nlohmann::json frame_event(const FrameContext& ctx);

/// {"frames","dropped","replans","failed","elapsed_s","fps","threads","runner","max_in_flight",
///  "peak_in_flight","latency_ms":{"p50","p95","p99","max","count"},
///  "stages":{"<stage>":{"p50","p95","p99","max","count"}}}; milliseconds.
[[nodiscard]] nlohmann::json stats_json(const RunResult& result);

/// A fixed-width table of the same figures.
void write_profile_table(std::ostream& out, const RunResult& result);

/// Chrome trace-event JSON: one complete ("X") event per stage call, one track (tid) per stage,
/// named by metadata events, with the frame number in args. Throws InputError when `path` cannot
/// be written.
void write_chrome_trace(const std::string& path, const RunResult& result);
/// Writes stats_json to `path`; throws InputError when it cannot.
void write_stats(const std::string& path, const RunResult& result);

}  // namespace unstack::pipeline
