// The pipeline options shared by `unstack replay` and `unstack live`: which stages, the target,
// the support model, and the plan-event stream.
#pragma once

#include <CLI/CLI.hpp>
#include <fstream>
#include <memory>
#include <string>

#include "unstack/core/calibration.hpp"
#include "unstack/pipeline/runner.hpp"
#include "unstack/pipeline/stage.hpp"
#include "unstack/pipeline/stages.hpp"

namespace unstack::cli {

struct PipelineCliOptions {
  std::string stages = "full";  ///< "full" or "depth"
  std::string target;           ///< target spec; empty = none
  std::string model = "fused";  ///< geometric | learned | fused
  std::string models;           ///< folder of the model files; empty = config/models
  std::string templates;        ///< folder of the templates; empty = config/templates
  std::string events;           ///< plan events (JSON lines) to this file, "-" = stdout
  int settle_frames = 4;
  std::string scene_jobs = "auto";  ///< auto | background | inline
  double release_memory_s = 10.0;   ///< RunOptions::release_memory_every_s
};

void add_pipeline_options(CLI::App& app, PipelineCliOptions& options);

/// The run options the pipeline options set (release_memory_every_s).
void apply_run_options(const PipelineCliOptions& options, pipeline::RunOptions& run);

/// The pipeline configuration for frames of `calibration`. `paced`: frames arrive at their own
/// rate and are dropped when the graph is busy (live, paced replay): --scene-jobs auto then
/// re-segments in the background.
[[nodiscard]] pipeline::PipelineConfig pipeline_config(const PipelineCliOptions& options,
                                                       const Calibration& calibration, bool paced);

/// Writes one JSON line per plan event (a frame that re-planned), flushed line by line, so the
/// file is valid JSON lines up to the last event even when the run is interrupted.
class PlanEventWriter {
 public:
  /// Empty path: writes nothing. Throws InputError naming the file when it cannot be opened.
  explicit PlanEventWriter(const std::string& path);
  void write(const pipeline::FrameContext& ctx);
  [[nodiscard]] std::size_t written() const noexcept { return written_; }

 private:
  std::string path_;
  std::unique_ptr<std::ofstream> file_;
  std::size_t written_ = 0;
};

}  // namespace unstack::cli
