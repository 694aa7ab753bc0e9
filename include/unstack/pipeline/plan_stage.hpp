// The plan stage of the product pipeline, after segmentation and the target
// (perception_stages.hpp, target_stage.hpp):
//
//   plan (stateful)     structure classes, support relations and the removal order, re-planned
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

#include "unstack/pipeline/stage.hpp"
#include "unstack/plan/frame_plan.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::classify {
class StructureClassifier;
class LearnedSupportModel;
}  // namespace unstack::classify

namespace unstack::pipeline {

/// Which pair classifier the plan stage uses.
enum class SupportModelKind : std::uint8_t {
  kGeometric,  ///< contact + gravity + stability, no training
  kLearned,    ///< the paper's network (config/models/support.yml)
  kFused,      ///< both (the default)
};
[[nodiscard]] std::string_view to_string(SupportModelKind kind) noexcept;
/// "geometric", "learned", "fused"; throws std::invalid_argument otherwise.
[[nodiscard]] SupportModelKind parse_support_model(std::string_view text);

struct PlanStageConfig {
  SupportModelKind model = SupportModelKind::kFused;
  /// Folder of structure.yml and support.yml; empty = the installed config/models.
  std::filesystem::path models_dir;
  plan::PlanOptions options;
};

/// A region's structure class as the plan stage found it.
struct RegionStructure {
  std::string name;  ///< "floor", "wall", "furniture", "graspable", "other"
  double probability = 0.0;
};

/// Output of PlanStage: the plan in force (null before the first plan or without a target) and the
/// structure classes of the segmentation in force, by region id.
struct PlanOut {
  std::shared_ptr<const plan::FramePlan> plan;
  std::shared_ptr<const std::map<std::uint16_t, RegionStructure>> structure;
  bool fresh = false;  ///< made on this frame
};

/// Counts of the pair cache, for tests and the profile.
struct PairCacheStats {
  std::uint64_t hits = 0;
  std::uint64_t misses = 0;
};

/// Stateful. Without a target stage in the pipeline it plans nothing and reports the regions'
/// structure classes only. Event fields: "structure" (per region id), "plan" (N.plan.json form,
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
  std::shared_ptr<const classify::StructureClassifier> structure_;
  std::shared_ptr<const classify::LearnedSupportModel> learned_;
  std::shared_ptr<State> state_;
};

}  // namespace unstack::pipeline
