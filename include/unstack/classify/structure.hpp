// The structure classifier: floor / wall / furniture / graspable per region, a multinomial
// (one-vs-rest) logistic regression over region_features() trained by mini-batch gradient descent
// with OpenCV's ml::LogisticRegression, features normalised with statistics stored in the model
// (docs/CLASSIFY.md). The default model is config/models/structure.yml.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "unstack/classify/region_features.hpp"
#include "unstack/core/structure.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::classify {

/// One region's class and the model's confidence in it, in [0, 1] (the winning one-vs-rest
/// sigmoid over the sum of the four).
struct StructurePrediction {
  std::uint16_t id = 0;  ///< region id (0 when predicted from bare features)
  StructureClass cls = StructureClass::kOther;
  double probability = 0.0;
};

/// Z-score normalisation with stored statistics: (x - mean) / scale, scale = max(std, 1e-6).
struct FeatureScaler {
  std::vector<double> mean;
  std::vector<double> scale;
  /// Statistics of the rows of `rows` (row-major, `dims` values per row).
  [[nodiscard]] static FeatureScaler fit(std::span<const float> rows, std::size_t dims);
  void apply(std::span<float> row) const;
};

struct StructureTrainingOptions {
  /// OpenCV's alpha: each mini-batch step moves theta by alpha / batch times the mean gradient
  /// (OpenCV 4 divides by the batch size twice), so the effective step is alpha / batch.
  double learning_rate = 20.0;
  int iterations = 7000;
  int batch = 100;
  bool l2 = false;  ///< OpenCV REG_L2 (lambda 1 per batch) instead of no regularisation
  /// Replicate samples of the rarer classes so every class has as many as the most common one.
  bool balance = true;
  std::uint64_t seed = 1;  ///< order of the samples (OpenCV walks them in order)
};

class StructureClassifier {
 public:
  StructureClassifier();
  ~StructureClassifier();
  StructureClassifier(StructureClassifier&&) noexcept;
  StructureClassifier& operator=(StructureClassifier&&) noexcept;

  /// Reads a model written by save(). Throws ConfigError(path, key, why) when the file is missing,
  /// unreadable, not a structure model, or has the wrong feature count.
  [[nodiscard]] static StructureClassifier load(const std::filesystem::path& path);
  /// Writes the model as OpenCV YAML (normalisation, class list, training settings, the
  /// LogisticRegression's own node). Throws InputError naming the file when it cannot be written.
  void save(const std::filesystem::path& path) const;

  /// Trains on `features` with labels `labels` (parallel; kOther samples are ignored). Needs at
  /// least two classes, else std::invalid_argument. Deterministic for the same input and options.
  [[nodiscard]] static StructureClassifier train(std::span<const RegionFeatures> features,
                                                 std::span<const StructureClass> labels,
                                                 const StructureTrainingOptions& options);

  [[nodiscard]] StructurePrediction predict(const RegionFeatures& features) const;
  [[nodiscard]] std::vector<StructurePrediction> predict(
      std::span<const RegionFeatures> features) const;
  /// Every region of `segmentation` (same order), from the depth stage result it was made from.
  [[nodiscard]] std::vector<StructurePrediction> predict(const Segmentation& segmentation,
                                                         const DepthStageResult& depth,
                                                         const RgbImage& rgb) const;

  [[nodiscard]] bool empty() const noexcept;
  /// The classes the model knows, in the order of its outputs.
  [[nodiscard]] const std::vector<StructureClass>& classes() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The default model's path: $UNSTACK_MODELS/structure.yml when that variable is set, else
/// config/models/structure.yml of the source tree this binary was built from.
[[nodiscard]] std::filesystem::path default_structure_model();
/// The model file of `default_model`'s name in `models_dir`, or `default_model` itself when
/// `models_dir` is empty: how `--models DIR` and the pipeline's models folder pick a model.
[[nodiscard]] std::filesystem::path model_in(const std::filesystem::path& models_dir,
                                             const std::filesystem::path& default_model);

}  // namespace unstack::classify
