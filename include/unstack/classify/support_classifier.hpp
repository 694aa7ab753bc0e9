// The learned support classifier (the paper's): a 3-layer feed-forward network over the pair
// features of support/features.hpp, sigmoid hidden and output units, cross-entropy loss, trained by
// mini-batch SGD; four outputs below / side / containment / none; features normalised with
// statistics stored in the model (docs/CLASSIFY.md). Our own small Eigen network: OpenCV's
// ml::ANN_MLP has no cross-entropy loss and no mini-batch SGD. Default model:
// config/models/support.yml.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

#include "unstack/classify/structure.hpp"
#include "unstack/classify/training.hpp"
#include "unstack/support/features.hpp"
#include "unstack/support/relations.hpp"
#include "unstack/support/scene.hpp"

namespace unstack::classify {

/// Output order of the network: below, side, contain, none (SupportType's values).
inline constexpr std::size_t kSupportClassCount = 4;

struct SupportTrainingOptions {
  int hidden = 50;             ///< hidden units (paper: 50)
  double learning_rate = 0.5;  ///< step on the batch-mean gradient (paper: 1e-4 on its scale)
  int batch = 100;             ///< paper: 100
  int updates = 10000;         ///< mini-batch updates (paper: 10,000)
  /// Class weight in the loss: (share of the class)^-weight_power, normalised to mean 1 over the
  /// samples: 0 = unweighted, 1 = fully balanced. Most pairs are "none".
  double weight_power = 0.5;
  std::uint64_t seed = 1;  ///< initial weights and batch order
};

/// Pair features with their true support class.
struct SupportSamples {
  std::vector<support::PairFeatures> features;
  std::vector<support::SupportType> labels;
  void append(const SupportSamples& other);
  [[nodiscard]] std::size_t size() const noexcept { return labels.size(); }
};

/// The support scene of a labelled frame's ground-truth regions: synthetic floor, walls and
/// furniture as plane regions, structure classes from the scene model (OSD: table furniture and
/// plane, objects graspable).
[[nodiscard]] support::Scene truth_scene(const LabelledFrame& frame);

/// The samples of a synthetic frame (real frames have no support ground truth: nothing added):
/// every ordered pair of ground-truth regions labelled with synth::support_class (`gt`), and every
/// ordered pair of segmented regions matched (match_to_truth) to two different ground-truth
/// regions, labelled as that pair (`segmented`). Either may be null.
void support_samples(const LabelledFrame& frame, SupportSamples* gt, SupportSamples* segmented);

/// The trained network and its normalisation.
class LearnedSupportModel {
 public:
  LearnedSupportModel();
  ~LearnedSupportModel();
  LearnedSupportModel(LearnedSupportModel&&) noexcept;
  LearnedSupportModel& operator=(LearnedSupportModel&&) noexcept;

  /// Reads a model written by save(); ConfigError(path, key, why) when missing or invalid.
  [[nodiscard]] static LearnedSupportModel load(const std::filesystem::path& path);
  /// OpenCV YAML; InputError naming the file when it cannot be written.
  void save(const std::filesystem::path& path) const;
  /// Deterministic for the same samples and options. std::invalid_argument when empty.
  [[nodiscard]] static LearnedSupportModel train(const SupportSamples& samples,
                                                 const SupportTrainingOptions& options);

  /// The four sigmoid outputs (below, side, contain, none).
  [[nodiscard]] std::array<double, kSupportClassCount> outputs(
      const support::PairFeatures& features) const;
  /// The winning class and its output over the sum of the four.
  [[nodiscard]] support::PairResult predict(const support::PairFeatures& features) const;

  [[nodiscard]] bool empty() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The learned model as a PairClassifier over one scene: classify(a, b) computes
/// support::pair_features(scene, a, b) and runs the network. Keeps references to both.
class LearnedSupportClassifier final : public support::PairClassifier {
 public:
  LearnedSupportClassifier(const LearnedSupportModel& model, const support::Scene& scene);
  [[nodiscard]] support::PairResult classify(support::RegionId a, support::RegionId b) override;
  /// Pairs classified so far.
  [[nodiscard]] std::size_t calls() const noexcept { return calls_; }

 private:
  const LearnedSupportModel& model_;
  const support::Scene& scene_;
  std::size_t calls_ = 0;
};

/// The model's confusion matrix on `samples` (below, side, contain, none).
[[nodiscard]] ConfusionMatrix evaluate(const LearnedSupportModel& model,
                                       const SupportSamples& samples);

/// config/models/support.yml of the source tree, or $UNSTACK_MODELS/support.yml.
[[nodiscard]] std::filesystem::path default_support_model();

/// A predicted structure class (core/structure.hpp) as the support scene's class
/// (support::StructureClass, which adds kUnknown).
[[nodiscard]] support::StructureClass to_support(StructureClass c);

}  // namespace unstack::classify
