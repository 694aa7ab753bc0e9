// Fusion of a learned pair classifier with the geometric model (docs/FEATURES.md, "Fusion").
//
// For the ordered pair (A, B) both give a distribution over below / side / contain / none. The
// fused distribution is, by rule,
//  - kProduct (product of experts):  p ∝ p_learned^w_l * max(p_geometric, floor)^w_g
//  - kAverage (weighted average):    p ∝ w_l p_learned + w_g p_geometric
// then the geometric veto: a support class the scene's geometry rules out (docs/FEATURES.md lists
// the tests, all generous so sensor noise and occlusion do not trigger them) is multiplied by
// veto_factor, and the result renormalised. Every support class vetoed leaves none.
#pragma once

#include <array>

#include "unstack/support/geometric.hpp"
#include "unstack/support/pair_probabilities.hpp"

namespace unstack::support {

struct FusionConfig {
  enum class Rule { kProduct, kAverage };
  Rule rule = Rule::kProduct;
  /// Defaults chosen on the synthetic train split (docs/FEATURES.md, "Fusion"): the learned
  /// model finds more supports, the geometric model rejects more false ones.
  double learned_weight = 1.0;
  double geometric_weight = 0.5;
  /// Lower bound of the geometric probabilities in the product (the geometric model's hard zeros
  /// would otherwise be vetoes of their own).
  double geometric_floor = 0.1;
  bool veto = true;
  double veto_factor = 0.0;
  /// Veto thresholds: no support at all when the surfaces are farther apart than this (metres,
  /// beyond the contact tolerance; support::surface_distance: the samples, or for a plane its
  /// extent) ...
  double veto_distance = 0.05;
  /// ... no "below" when A's bottom is more than this below B's top (metres) ...
  double veto_sunk = 0.05;
  /// ... no "contain" when less than this share of A lies inside B's hull, or B is a plane.
  double veto_containment = 0.05;
  /// ... and no "contain" when A's footprint area is more than this times B's: a container is
  /// wider than what it holds (0 turns the test off).
  double veto_container_width = 1.0;
};

class FusedSupportClassifier final : public ProbabilisticPairClassifier {
 public:
  /// Both classifiers must outlive this one and answer for the same scene (geometric.scene()).
  FusedSupportClassifier(ProbabilisticPairClassifier& learned, GeometricSupportModel& geometric,
                         FusionConfig config = {});

  [[nodiscard]] SupportDistribution distribution(RegionId a, RegionId b) override;

  /// Which classes the geometry rules out for (a, b) (index = SupportType; none never).
  [[nodiscard]] std::array<bool, 4> vetoed(RegionId a, RegionId b, const PairFeatures& f) const;

  [[nodiscard]] const FusionConfig& config() const noexcept { return config_; }

 private:
  ProbabilisticPairClassifier& learned_;
  GeometricSupportModel& geometric_;
  FusionConfig config_;
};

}  // namespace unstack::support
