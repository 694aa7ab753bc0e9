// The product's pipeline: the one composition of stages that `unstack live` and `unstack replay`
// both run, so that a stage added here reaches every way of running frames.
//
//   depth -> change -> smooth -> segment [-> target] -> plan        (PipelineLevel::kFull)
//   depth                                                          (PipelineLevel::kDepth)
//
// perception_stages.hpp and plan_stage.hpp describe each stage and what it reuses.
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
};

/// The stages every frame goes through, in order.
/// @throws target::SpecError for a bad target spec, the tracker's errors for a bad template,
///         ConfigError for a missing or unreadable model.
[[nodiscard]] Pipeline make_frame_pipeline(const PipelineConfig& config);

/// The full pipeline with default settings for frames of this calibration, no target.
[[nodiscard]] Pipeline make_frame_pipeline(const Calibration& calibration);

}  // namespace unstack::pipeline
