// The product's pipeline: the one composition of stages that `unstack live` and `unstack replay`
// both run, so that a stage added here reaches every way of running frames.
//
//   depth -> change -> smooth -> segment -> structure [-> target] -> plan    (kFull)
//   depth -> change -> scene[smooth -> segment -> structure] [-> target] -> plan
//                                                          (kFull with async_scene: live, paced)
//   depth                                                                    (kDepth)
//
// With `async_scene` the re-segmentation after a settled change runs as a background job
// (background_stage.hpp): the frames behind it go on with the scene in force and are never held
// up, and the first frame after the job publishes the new scene, which the target stage and the
// plan stage then use. Without it (as fast as possible, tests) every frame waits for its own
// re-segmentation, so the outputs are the sequential runner's exactly.
// perception_stages.hpp, structure_stage.hpp and plan_stage.hpp describe each stage.
#pragma once

#include <optional>
#include <string>

#include "unstack/change/change_detector.hpp"
#include "unstack/core/calibration.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/pipeline/plan_stage.hpp"
#include "unstack/pipeline/target_stage.hpp"
#include "unstack/pipeline/stage.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::pipeline {

enum class PipelineLevel : std::uint8_t {
  kDepth,  ///< registration only (raw throughput, recording checks)
  kFull,   ///< everything up to the plan
};

struct PipelineConfig {
  Calibration calibration = Calibration::nyu_default();
  PipelineLevel level = PipelineLevel::kFull;
  change::ChangeConfig change;
  SegmenterConfig segment;  ///< its `depth` member configures the smooth stage too
  /// The target spec (target/spec.hpp); none: no target stage, the plan stage reports structure
  /// classes only.
  std::optional<std::string> target;
  std::string templates_dir;  ///< empty: the installed config/templates
  PlanStageConfig plan;
  /// Re-segment in the background (live and paced replay: frames must never wait for it).
  bool async_scene = false;
};

/// The stages every frame goes through, in order.
/// @throws target::SpecError for a bad target spec, the tracker's errors for a bad template,
///         ConfigError for a missing or unreadable model.
[[nodiscard]] Pipeline make_frame_pipeline(const PipelineConfig& config);

/// The full pipeline with default settings for frames of this calibration, no target.
[[nodiscard]] Pipeline make_frame_pipeline(const Calibration& calibration);

}  // namespace unstack::pipeline
