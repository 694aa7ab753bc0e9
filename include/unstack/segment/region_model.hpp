// The learned region merge of the segmenter (docs/SEGMENTATION.md, "A learned merge of regions",
// session 22): a random forest (forest_model.hpp) that reads measures of two adjacent object
// regions of the finished segmentation (their sizes, their boundary's depth contact, convexity
// and colour, one plane's fit, their heights against gravity) and gives the probability that both
// are one object's. Step 10 merges the pairs above SegmenterConfig::region_same.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>

#include "unstack/segment/forest_model.hpp"

namespace unstack {

/// The measures of two adjacent object regions, in the order the model reads them.
inline constexpr std::size_t kRegionFeatures = 20;

struct RegionPairKind {
  static constexpr std::size_t features = kRegionFeatures;
  static constexpr const char* what = "region model";
  static constexpr const char* trainer = "unstack train-regions";
  static constexpr const char* file = "regions.yml.gz";
};

using RegionModel = ForestModel<RegionPairKind>;
using RegionFeatures = RegionModel::Features;

/// The features' names, in order (documentation; the model file stores only their count).
[[nodiscard]] const std::array<const char*, kRegionFeatures>& region_feature_names();

/// The committed model: `regions.yml.gz` in `models_dir`, or when that is empty in
/// $UNSTACK_MODELS, else config/models of the source tree. Loaded once per path and shared.
/// Throws ConfigError naming the file when it is missing or unreadable.
[[nodiscard]] inline std::shared_ptr<const RegionModel> load_region_model(
    const std::filesystem::path& models_dir = {}) {
  return load_forest_model<RegionPairKind>(models_dir);
}

/// The path load_region_model(models_dir) reads.
[[nodiscard]] inline std::filesystem::path region_model_path(
    const std::filesystem::path& models_dir = {}) {
  return forest_model_path<RegionPairKind>(models_dir);
}

}  // namespace unstack
