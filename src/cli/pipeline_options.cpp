#include "cli/pipeline_options.hpp"

#include <iostream>

#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/pipeline/output.hpp"

namespace unstack::cli {

void add_pipeline_options(CLI::App& app, PipelineCliOptions& o) {
  app.add_option("--stages", o.stages,
                 "full (depth, change, smooth, segment, structure, target, plan) or depth (registration "
                 "only)")
      ->capture_default_str()
      ->check(CLI::IsMember({"full", "depth"}));
  app.add_option("--target", o.target,
                 "The object to pick: region:N, px:X,Y, label:N or template:NAME (docs/TARGET.md); "
                 "none: structure classes only, no plan");
  app.add_option("--model", o.model, "Support model: geometric, learned or fused")
      ->capture_default_str()
      ->check(CLI::IsMember({"geometric", "learned", "fused"}));
  app.add_option("--models", o.models, "Folder of structure.yml and support.yml (default config/models)");
  app.add_option("--templates", o.templates, "Folder of target templates (default config/templates)");
  app.add_option("--events", o.events,
                 "Write one JSON line per plan event (first plan and every re-plan) to FILE "
                 "(- = stdout)");
  app.add_option("--settle", o.settle_frames,
                 "Frames without motion before a changed scene is re-planned")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--scene-jobs", o.scene_jobs,
                 "Where a changed scene is re-segmented: background (the frames behind it never "
                 "wait; the new plan comes a few frames later), inline (every frame waits for its "
                 "own; outputs equal the sequential runner's) or auto (background when frames are "
                 "paced: live, --rate other than max)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "background", "inline"}));
  app.add_option("--release-memory", o.release_memory_s,
                 "Every S seconds, return the allocator's free pages to the system, so a long run's "
                 "resident memory stays flat (0 = never)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 3600.0));
}

void apply_run_options(const PipelineCliOptions& o, pipeline::RunOptions& run) {
  run.release_memory_every_s = o.release_memory_s;
}

pipeline::PipelineConfig pipeline_config(const PipelineCliOptions& o, const Calibration& calibration,
                                         bool paced) {
  pipeline::PipelineConfig c;
  c.calibration = calibration;
  c.level = o.stages == "depth" ? pipeline::PipelineLevel::kDepth : pipeline::PipelineLevel::kFull;
  if (!o.target.empty()) c.target = o.target;
  c.templates_dir = o.templates;
  c.plan.model = pipeline::parse_support_model(o.model);
  c.plan.models_dir = o.models;
  set_segmenter_models(c.segment, o.models);
  c.change.settle_frames = o.settle_frames;
  c.async_scene = o.scene_jobs == "background" || (o.scene_jobs == "auto" && paced);
  return c;
}

PlanEventWriter::PlanEventWriter(const std::string& path) : path_(path) {
  if (path.empty() || path == "-") return;
  file_ = std::make_unique<std::ofstream>(path, std::ios::out | std::ios::trunc);
  if (!*file_) throw InputError(path, "cannot write the plan events file");
}

void PlanEventWriter::write(const pipeline::FrameContext& ctx) {
  if (path_.empty() || !ctx.replanned()) return;
  const std::string line = pipeline::frame_event(ctx).dump() + "\n";
  std::ostream& out = file_ ? static_cast<std::ostream&>(*file_) : std::cout;
  out << line << std::flush;
  if (!out) throw InputError(path_, "writing the plan events failed (disk full?)");
  ++written_;
}

}  // namespace unstack::cli
