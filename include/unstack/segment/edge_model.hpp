// The learned patch-edge classifier of the segmenter (docs/SEGMENTATION.md, "A learned veto on
// the edge rules", session 18): a random forest (OpenCV ml, regression on 0 / 1) that reads the
// measures step 4 already computes for an edge between two patches and gives the probability that
// both patches are one object's. The segmenter overrides its hand-written edge rules only where
// the forest leans far enough one way (SegmenterConfig::edge_same, edge_different).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace unstack {

/// The measures of one edge between two patches, in the order the model reads them.
inline constexpr std::size_t kEdgeFeatures = 19;
using EdgeFeatures = std::array<float, kEdgeFeatures>;

/// The features' names, in order (documentation; the model file does not store them, only their
/// count, which load() checks).
[[nodiscard]] const std::array<const char*, kEdgeFeatures>& edge_feature_names();

/// Random-forest settings for training.
struct EdgeModelTraining {
  int trees = 30;
  int max_depth = 10;
  int min_samples = 10;
};

class EdgeModel {
 public:
  /// Loads a model written by save(). Throws ConfigError naming the file (like the other model
  /// files) when it is missing, cannot be read or has another number of features.
  [[nodiscard]] static std::shared_ptr<const EdgeModel> load(const std::filesystem::path& file);
  /// Trains on features with labels 1 (one object) and 0 (two objects). Deterministic for the
  /// same samples (OpenCV's fixed RNG state). Throws std::invalid_argument on empty or
  /// one-class samples.
  [[nodiscard]] static std::shared_ptr<const EdgeModel> train(
      const std::vector<EdgeFeatures>& features, const std::vector<std::uint8_t>& same,
      const EdgeModelTraining& settings = {});

  /// Writes the model (OpenCV FileStorage; a name ending in .gz is compressed). Throws Error
  /// naming the file on failure.
  void save(const std::filesystem::path& file) const;

  /// P(one object) for each row.
  [[nodiscard]] std::vector<float> predict(const std::vector<EdgeFeatures>& rows) const;

  struct Impl;
  explicit EdgeModel(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

 private:
  std::shared_ptr<Impl> impl_;
};

/// The committed model: `edges.yml.gz` in `models_dir`, or when that is empty in
/// $UNSTACK_MODELS, else config/models of the source tree. Loaded once per path and shared.
/// Throws ConfigError naming the file when it is missing or unreadable.
[[nodiscard]] std::shared_ptr<const EdgeModel> load_edge_model(
    const std::filesystem::path& models_dir = {});

/// The path load_edge_model(models_dir) reads.
[[nodiscard]] std::filesystem::path edge_model_path(const std::filesystem::path& models_dir = {});

}  // namespace unstack
