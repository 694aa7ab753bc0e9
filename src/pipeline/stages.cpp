#include "unstack/pipeline/stages.hpp"

#include "unstack/pipeline/depth_stage.hpp"
#include "unstack/pipeline/perception_stages.hpp"
#include "unstack/target/spec.hpp"

namespace unstack::pipeline {

Pipeline make_frame_pipeline(const PipelineConfig& config) {
  Pipeline p;
  p.add(DepthStage(config.calibration));
  if (config.level == PipelineLevel::kDepth) return p;
  p.add(ChangeStage(config.change));
  p.add(SmoothStage(config.calibration, config.segment.depth));
  p.add(SegmentStage(config.calibration, config.segment));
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
