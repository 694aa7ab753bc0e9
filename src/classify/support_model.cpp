#include "unstack/classify/support_model.hpp"

#include <stdexcept>
#include <string>

#include "unstack/classify/support_classifier.hpp"
#include "unstack/support/features.hpp"
#include "unstack/support/scene.hpp"

namespace unstack::classify {

std::string_view to_string(SupportModelKind kind) noexcept {
  switch (kind) {
    case SupportModelKind::kGeometric:
      return "geometric";
    case SupportModelKind::kLearned:
      return "learned";
    case SupportModelKind::kFused:
      return "fused";
  }
  return "fused";
}

SupportModelKind parse_support_model(std::string_view text) {
  if (text == "geometric") return SupportModelKind::kGeometric;
  if (text == "learned") return SupportModelKind::kLearned;
  if (text == "fused") return SupportModelKind::kFused;
  throw std::invalid_argument("support model must be geometric, learned or fused, not '" +
                              std::string(text) + "'");
}

std::vector<StructurePrediction> apply_structure_classes(const StructureClassifier& model,
                                                         const Segmentation& segmentation,
                                                         const DepthStageResult& depth,
                                                         const RgbImage& rgb, support::Scene& scene) {
  const RgbImage grey = rgb.empty() ? RgbImage::filled(depth.depth.width(), depth.depth.height(),
                                                       {128, 128, 128})
                                    : RgbImage{};
  std::vector<StructurePrediction> out = model.predict(segmentation, depth, rgb.empty() ? grey : rgb);
  for (const StructurePrediction& p : out) {
    if (const auto i = scene.index_of_label(p.id)) {
      scene.regions[*i].structure = to_support(p.cls);
    }
  }
  return out;
}

SceneSupportModel::SceneSupportModel(const support::Scene& scene, SupportModelKind kind,
                                     const LearnedSupportModel* learned)
    : kind_(kind), geometric_(scene) {
  active_ = &geometric_;
  if (kind == SupportModelKind::kGeometric) return;
  if (learned == nullptr) {
    throw std::invalid_argument(std::string("the ") + std::string(to_string(kind)) +
                                " support model needs the learned network");
  }
  // The network's outputs as class probabilities, so they can be fused (support/fusion.hpp).
  learned_.emplace([learned, &scene](support::RegionId a, support::RegionId b) {
    return support::normalised(learned->outputs(support::pair_features(scene, a, b)));
  });
  active_ = &*learned_;
  if (kind == SupportModelKind::kFused) {
    fused_.emplace(*learned_, geometric_);
    active_ = &*fused_;
  }
}

}  // namespace unstack::classify
