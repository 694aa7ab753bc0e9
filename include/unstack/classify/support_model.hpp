// The support model a plan uses over one scene, by kind: the geometric model (no training), the
// paper's learned network (config/models/support.yml) or the fusion of both (the default;
// support/fusion.hpp). One place builds it, so the pipeline's plan stage and `unstack eval`
// measure the same classifier.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "unstack/classify/structure.hpp"

#include "unstack/support/fusion.hpp"
#include "unstack/support/geometric.hpp"
#include "unstack/support/pair_probabilities.hpp"

namespace unstack::support {
struct Scene;
}  // namespace unstack::support

namespace unstack::classify {

class LearnedSupportModel;

/// The structure classes of a segmentation's regions (`rgb` empty: a grey image, as the pipeline's
/// structure stage uses for a frame without colour), written into the regions of `scene` built from
/// that segmentation (a region the model does not classify keeps its class). Returns the
/// predictions, e.g. for N.json.
std::vector<StructurePrediction> apply_structure_classes(const StructureClassifier& model,
                                                         const Segmentation& segmentation,
                                                         const DepthStageResult& depth,
                                                         const RgbImage& rgb, support::Scene& scene);

/// Which pair classifier a plan uses.
enum class SupportModelKind : std::uint8_t {
  kGeometric,  ///< contact + gravity + stability, no training
  kLearned,    ///< the paper's network (config/models/support.yml)
  kFused,      ///< both (the default)
};
[[nodiscard]] std::string_view to_string(SupportModelKind kind) noexcept;
/// "geometric", "learned", "fused"; throws std::invalid_argument otherwise.
[[nodiscard]] SupportModelKind parse_support_model(std::string_view text);

/// The model of `kind` over `scene`. The scene and the learned network must outlive it; `learned`
/// may be null only for kGeometric (std::invalid_argument otherwise). Not copyable or movable
/// (the fusion refers to its two parts).
class SceneSupportModel {
 public:
  SceneSupportModel(const support::Scene& scene, SupportModelKind kind,
                    const LearnedSupportModel* learned);
  SceneSupportModel(support::Scene&&, SupportModelKind, const LearnedSupportModel*) = delete;
  SceneSupportModel(const SceneSupportModel&) = delete;
  SceneSupportModel& operator=(const SceneSupportModel&) = delete;

  /// classify(a, b) / distribution(a, b): how b supports a (scene indices).
  [[nodiscard]] support::ProbabilisticPairClassifier& classifier() noexcept { return *active_; }
  [[nodiscard]] SupportModelKind kind() const noexcept { return kind_; }

 private:
  SupportModelKind kind_;
  support::GeometricSupportModel geometric_;
  std::optional<support::FunctionPairClassifier> learned_;
  std::optional<support::FusedSupportClassifier> fused_;
  support::ProbabilisticPairClassifier* active_ = nullptr;
};

}  // namespace unstack::classify
