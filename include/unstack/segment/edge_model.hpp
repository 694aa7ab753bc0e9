// The learned patch-edge classifier of the segmenter (docs/SEGMENTATION.md, "A learned veto on
// the edge rules", session 18): a random forest (forest_model.hpp) that reads the measures step 4
// already computes for an edge between two patches and gives the probability that both patches
// are one object's. The segmenter overrides its hand-written edge rules only where the forest
// leans far enough one way (SegmenterConfig::edge_same, edge_different).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <memory>

#include "unstack/segment/forest_model.hpp"

namespace unstack {

/// The measures of one edge between two patches, in the order the model reads them.
inline constexpr std::size_t kEdgeFeatures = 19;

struct EdgeKind {
  static constexpr std::size_t features = kEdgeFeatures;
  static constexpr const char* what = "edge model";
  static constexpr const char* trainer = "unstack train-edges";
  static constexpr const char* file = "edges.yml.gz";
};

using EdgeModel = ForestModel<EdgeKind>;
using EdgeFeatures = EdgeModel::Features;
using EdgeModelTraining = ForestTraining;

/// The features' names, in order (documentation; the model file does not store them, only their
/// count, which load() checks).
[[nodiscard]] const std::array<const char*, kEdgeFeatures>& edge_feature_names();

/// The committed model: `edges.yml.gz` in `models_dir`, or when that is empty in
/// $UNSTACK_MODELS, else config/models of the source tree. Loaded once per path and shared.
/// Throws ConfigError naming the file when it is missing or unreadable.
[[nodiscard]] inline std::shared_ptr<const EdgeModel> load_edge_model(
    const std::filesystem::path& models_dir = {}) {
  return load_forest_model<EdgeKind>(models_dir);
}

/// The path load_edge_model(models_dir) reads.
[[nodiscard]] inline std::filesystem::path edge_model_path(
    const std::filesystem::path& models_dir = {}) {
  return forest_model_path<EdgeKind>(models_dir);
}

}  // namespace unstack
