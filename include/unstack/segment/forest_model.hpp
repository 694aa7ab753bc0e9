// The random forests of the segmenter (OpenCV ml, regression on 0 / 1): each reads a fixed set of
// measures of a pair (two patches at an edge: edge_model.hpp; two regions at a boundary:
// region_model.hpp) and gives the probability that both are one object's. One class template,
// instantiated once per kind of pair; a kind names its feature count, its model file and the
// command that trains it.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

namespace unstack {

/// Random-forest settings for training.
struct ForestTraining {
  int trees = 30;
  int max_depth = 10;
  int min_samples = 10;
};

/// A forest over the features of one kind of pair. Kind provides `features` (the count),
/// `what` ("edge model"), `trainer` ("unstack train-edges") and `file` ("edges.yml.gz").
template <class Kind>
class ForestModel {
 public:
  using Features = std::array<float, Kind::features>;

  /// Loads a model written by save(). Throws ConfigError naming the file (like the other model
  /// files) when it is missing, cannot be read or has another number of features.
  [[nodiscard]] static std::shared_ptr<const ForestModel> load(const std::filesystem::path& file);
  /// Trains on features with labels 1 (one object) and 0 (two objects). Deterministic for the
  /// same samples (OpenCV's fixed RNG state). Throws std::invalid_argument on empty or
  /// one-class samples.
  [[nodiscard]] static std::shared_ptr<const ForestModel> train(
      const std::vector<Features>& features, const std::vector<std::uint8_t>& same,
      const ForestTraining& settings = {});

  /// Writes the model (OpenCV FileStorage; a name ending in .gz is compressed). Throws Error
  /// naming the file on failure.
  void save(const std::filesystem::path& file) const;

  /// P(one object) for each row.
  [[nodiscard]] std::vector<float> predict(const std::vector<Features>& rows) const;

  struct Impl;
  explicit ForestModel(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

 private:
  std::shared_ptr<Impl> impl_;
};

/// The committed model of a kind: Kind::file in `models_dir`, or when that is empty in
/// $UNSTACK_MODELS, else config/models of the source tree. Loaded once per path and shared.
/// Throws ConfigError naming the file when it is missing or unreadable.
template <class Kind>
[[nodiscard]] std::shared_ptr<const ForestModel<Kind>> load_forest_model(
    const std::filesystem::path& models_dir = {});

/// The path load_forest_model<Kind>(models_dir) reads.
template <class Kind>
[[nodiscard]] std::filesystem::path forest_model_path(const std::filesystem::path& models_dir = {});

}  // namespace unstack
