// Labelled frames for training and evaluating the classifiers: synthetic scenes (exact ground
// truth from the scene model) and the labelled real OSD scenes (table and objects), the matching of
// segmented regions to ground-truth objects, and confusion matrices (docs/CLASSIFY.md).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "unstack/classify/structure.hpp"
#include "unstack/core/frame.hpp"
#include "unstack/core/structure.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/scene.hpp"

namespace unstack::classify {

/// A segmented region takes the ground-truth label that covers the largest share of its pixels
/// when that share is at least this (else it has no ground truth and is not scored).
inline constexpr double kMatchShare = 0.5;

/// For each region of `regions` (ids in `segmented`), the non-zero `truth` label covering the
/// largest share of its pixels when that share >= min_share, else 0. Images of one size.
[[nodiscard]] std::vector<std::uint16_t> match_to_truth(const LabelImage& segmented,
                                                        std::span<const Region> regions,
                                                        const LabelImage& truth,
                                                        double min_share = kMatchShare);

/// One frame with its ground truth, processed by the depth stage and the segmenter.
struct LabelledFrame {
  std::string name;  ///< "synth:SEED:KIND" or the file name
  DepthStageResult depth;
  RgbImage rgb;
  /// Ground-truth region ids on the RGB grid, 0 = none. Synthetic: object ids. OSD: 1 for the
  /// table (labels 1-9), label / 10 for objects (labels >= 20).
  LabelImage truth;
  std::vector<Region> truth_regions;          ///< describe_regions(truth, depth.cloud)
  std::vector<StructureClass> truth_classes;  ///< parallel to truth_regions
  Segmentation segmentation;                  ///< the segmenter on `depth`
  /// Synthetic frames: the scene (object ids = truth ids, support links); empty for real frames.
  std::optional<synth::Scene> scene;
};

/// The scene kind used for a synthetic training / test seed: stack, side, contain, mixed by
/// (seed / 10) % 4, so every split gets every kind.
[[nodiscard]] synth::SceneKind kind_for_seed(std::uint64_t seed) noexcept;
/// The first `count` seeds >= 0 of a split (seed % 10: 0-7 train, 8 validation, 9 test).
[[nodiscard]] std::vector<std::uint64_t> split_seeds(synth::Split split, std::size_t count);

/// Frame 0 of synth:SEED:kind_for_seed(SEED), depth stage and segmentation with `segmenter`
/// (which must use the synthetic calibration, Calibration::nyu_default()).
[[nodiscard]] LabelledFrame synth_frame(std::uint64_t seed, const Segmenter& segmenter);
/// The same for any rendered synthetic frame with labels and its scene model (InputError naming
/// `name` when the frame has no labels).
[[nodiscard]] LabelledFrame synth_frame(const Frame& frame, const synth::Scene& scene,
                                        std::string name, const Segmenter& segmenter);

/// A labelled real frame in the OSD convention (evaluation.hpp): table -> furniture, objects ->
/// graspable. Throws InputError when the frame has no labels.
[[nodiscard]] LabelledFrame osd_frame(const Frame& frame, const Segmenter& segmenter);

/// The OSD learn scene number of a frame's file (learn17.pcd -> 17), or -1.
[[nodiscard]] int osd_scene_number(const Frame& frame);

/// A K x K count matrix, rows = truth, columns = prediction.
class ConfusionMatrix {
 public:
  explicit ConfusionMatrix(std::vector<std::string> class_names);
  void add(std::size_t truth, std::size_t predicted, std::size_t count = 1);
  [[nodiscard]] std::size_t count(std::size_t truth, std::size_t predicted) const;
  [[nodiscard]] std::size_t total() const noexcept;
  [[nodiscard]] double accuracy() const noexcept;  ///< 0 when empty
  /// Share of class `truth` predicted right (recall); NaN when the class has no samples.
  [[nodiscard]] double class_accuracy(std::size_t truth) const;
  /// Mean of class_accuracy over the classes that have samples.
  [[nodiscard]] double balanced_accuracy() const;
  [[nodiscard]] const std::vector<std::string>& names() const noexcept { return names_; }
  /// A Markdown table titled `title`: counts, per-class accuracy, overall accuracy.
  [[nodiscard]] std::string format(std::string_view title) const;

 private:
  std::vector<std::string> names_;
  std::vector<std::size_t> counts_;
};

/// "floor", "wall", "furniture", "graspable" (output order of a full structure model).
[[nodiscard]] std::vector<std::string> structure_class_names();

/// Region features with their true structure class.
struct StructureSamples {
  std::vector<RegionFeatures> features;
  std::vector<StructureClass> labels;
  void append(const StructureSamples& other);
  [[nodiscard]] std::size_t size() const noexcept { return labels.size(); }
};

/// The samples of one frame: every ground-truth region (`gt`, may be null), and every segmented
/// region matched to a ground-truth region by match_to_truth (`segmented`, may be null; it takes
/// that region's class). kOther regions (the hand) are left out.
void structure_samples(const LabelledFrame& frame, StructureSamples* gt,
                       StructureSamples* segmented);

/// The classifier's confusion matrix on `samples` (classes in StructureClass order).
[[nodiscard]] ConfusionMatrix evaluate(const StructureClassifier& classifier,
                                       const StructureSamples& samples);

}  // namespace unstack::classify
