// The plan stage of the product pipeline, after segmentation and the target
// (perception_stages.hpp, target_stage.hpp):
//
//   plan (stateful)     support relations and the removal order, re-planned
//                       only when the segmentation changed or the target moved to other regions;
//                       pair answers are cached by (region id, region version), so a re-plan after
//                       a local change asks the classifier only about pairs with a changed region.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "unstack/classify/support_model.hpp"
#include "unstack/pipeline/stage.hpp"
#include "unstack/pipeline/structure_stage.hpp"
#include "unstack/plan/frame_plan.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::classify {
class LearnedSupportModel;
}  // namespace unstack::classify

namespace unstack::support {
struct Scene;
}  // namespace unstack::support

namespace unstack::pipeline {

/// Which pair classifier the plan stage uses (classify/support_model.hpp).
using classify::SupportModelKind;
using classify::parse_support_model;
using classify::to_string;

struct PlanStageConfig {
  SupportModelKind model = SupportModelKind::kFused;
  /// Folder of support.yml (and structure.yml, for the structure stage); empty = the installed
  /// config/models.
  std::filesystem::path models_dir;
  plan::PlanOptions options;
};

/// Output of PlanStage: the plan in force (null before the first plan or without a target) and the
/// structure classes of the segmentation in force, by region id (StructureStage's).
struct PlanOut {
  std::shared_ptr<const plan::FramePlan> plan;
  std::shared_ptr<const std::map<std::uint16_t, RegionStructure>> structure;
  bool fresh = false;  ///< made on this frame
};

/// Output of SceneGeometryStage, on every frame: the support scene (support/scene.hpp: regions in
/// the gravity frame, contacts, depth gaps) of the segmentation in force, every region as is.
struct SceneGeometry {
  std::shared_ptr<const support::Scene> scene;
  std::shared_ptr<const Segmentation> of;  ///< the segmentation it was built from
};

/// Stateful: builds the support scene once per segmentation, before the target is known, so that
/// the plan stage only has to merge a split target (rare) and classify. With background
/// re-segmentation (stages.hpp) this runs in the scene job, off the frame path.
class SceneGeometryStage {
 public:
  static constexpr bool kStateful = true;
  [[nodiscard]] std::string_view name() const { return "geometry"; }
  void process(FrameContext& ctx);

 private:
  SceneGeometry current_;
};

/// Counts of the pair cache, for tests and the profile.
struct PairCacheStats {
  std::uint64_t hits = 0;
  std::uint64_t misses = 0;
  /// Answers kept after the last plan: only those about regions of that plan's scene as they are
  /// (older versions of a region never come back), so the cache stays bounded in a long run.
  std::uint64_t entries = 0;
};

/// Stateful; after the structure stage (SceneStructure). Without a target stage in the pipeline it
/// plans nothing. Event fields: "plan" (N.plan.json form,
/// on frames that re-planned), "order" (the order in force, every frame), "plan_state"
/// ("new", "kept", "target-lost", "no-target", "no-scene", "error" with "plan_error": a frame
/// that cannot be planned keeps the plan in force and the stream running).
class PlanStage {
 public:
  static constexpr bool kStateful = true;
  /// @throws ConfigError naming the model file when a model is missing or unreadable.
  explicit PlanStage(PlanStageConfig config);
  [[nodiscard]] std::string_view name() const { return "plan"; }
  void process(FrameContext& ctx);

  [[nodiscard]] PairCacheStats cache_stats() const noexcept;

 private:
  struct State;
  PlanStageConfig config_;
  std::shared_ptr<const classify::LearnedSupportModel> learned_;
  std::shared_ptr<State> state_;
};

}  // namespace unstack::pipeline
