#include "unstack/pipeline/target_stage.hpp"

#include "unstack/pipeline/perception_stages.hpp"

namespace unstack::pipeline {

TargetStage::TargetStage(const target::TargetSpec& spec, const std::string& templates_dir)
    : tracker_(std::make_shared<target::TargetTracker>(spec, target::TrackerConfig{}, templates_dir)) {}

void TargetStage::process(FrameContext& ctx) {
  const auto& seg = ctx.at<SceneSegmentation>();
  TargetOut out;
  if (seg.segmentation) {
    out.state = tracker_->update(ctx.frame(), *seg.segmentation);
  } else {
    out.state.frame = ctx.frame().sequence();
    out.state.status = target::TrackStatus::kLost;
    out.state.method = "none";
    out.state.note = "no depth yet";
  }
  ctx.event()["target"] = out.state.to_json();
  if (out.state.sift_ran) ctx.count("sift_runs");
  ctx.put(std::move(out));
}

}  // namespace unstack::pipeline
