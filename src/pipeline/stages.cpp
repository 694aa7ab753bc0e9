#include "unstack/pipeline/stages.hpp"

#include "unstack/pipeline/background_stage.hpp"
#include "unstack/pipeline/depth_stage.hpp"
#include "unstack/pipeline/plan_stage.hpp"
#include "unstack/pipeline/perception_stages.hpp"
#include "unstack/pipeline/structure_stage.hpp"
#include "unstack/target/spec.hpp"

#include <utility>

namespace unstack::pipeline {

Pipeline make_frame_pipeline(const PipelineConfig& config) {
  // The support scene is built only for a plan: without a target nothing is planned and the
  // geometry stage (~9 ms per new segmentation) would be wasted.
  const bool plans = config.target.has_value();
  Pipeline p;
  p.add(DepthStage(config.calibration));
  if (config.level == PipelineLevel::kDepth) return p;
  p.add(ChangeStage(config.change));
  if (config.async_scene) {
    Pipeline scene;
    scene.add(SmoothStage(config.calibration, config.segment.depth))
        .add(SegmentStage(config.calibration, config.segment))
        .add(StructureStage(config.plan.models_dir));
    if (plans) scene.add(SceneGeometryStage());
    auto replan = [](const FrameContext& ctx) { return ctx.at<SceneChange>().verdict.replan; };
    auto publish = [](const FrameContext* done, bool fresh, FrameContext& ctx) {
      SceneSegmentation seg;
      SceneStructure structure;
      SceneGeometry geometry;
      if (done != nullptr) {
        seg = done->at<SceneSegmentation>();
        structure = done->at<SceneStructure>();
        if (const auto* g = done->get<SceneGeometry>()) geometry = *g;
      }
      seg.fresh = seg.fresh && fresh;
      structure.fresh = structure.fresh && fresh;
      if (!seg.fresh) {
        seg.incremental = false;
        seg.resegmented = 0;
        ctx.event()["segmented"] = "reused";
        if (seg.segmentation) ctx.event()["regions"] = seg.segmentation->regions.size();
      }
      ctx.put(std::move(seg));
      ctx.put(std::move(structure));
      ctx.put(std::move(geometry));
    };
    p.add(BackgroundStage("scene", std::move(scene), replan, publish, true));
  } else {
    p.add(SmoothStage(config.calibration, config.segment.depth));
    p.add(SegmentStage(config.calibration, config.segment));
    p.add(StructureStage(config.plan.models_dir));
    if (plans) p.add(SceneGeometryStage());
  }
  if (config.target) {
    const std::string dir =
        config.templates_dir.empty() ? target::default_templates_dir() : config.templates_dir;
    p.add(TargetStage(target::parse_target(*config.target), dir));
  }
  p.add(PlanStage(config.plan));
  return p;
}

Pipeline make_frame_pipeline(const Calibration& calibration) {
  PipelineConfig c;
  c.calibration = calibration;
  return make_frame_pipeline(c);
}

}  // namespace unstack::pipeline
