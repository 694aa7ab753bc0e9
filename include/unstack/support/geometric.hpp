// The geometric support model: contact, gravity and stability, no training (docs/FEATURES.md).
//
// For the ordered pair (A, B), "how does B support A", from the scene's geometry in the
// gravity-aligned frame:
//  - below:   A's bottom within a noise-aware gap of B's top, their footprints overlapping, and
//             A's centre of mass over the union of what A stands on (B and every other region A
//             rests on: a bridge on two boxes has its centre over the gap, yet rests on both);
//  - side:    A touches B laterally, only with its upper part (its lowest contact point is high up
//             on A), A's top leans towards B (its top band is offset from its base towards B),
//             and neither rests on the other from below;
//  - contain: most of A's points lie inside B's 3D hull, B is not a plane and is wider than A;
//  - none:    otherwise.
// Each rule gives a soft score in [0, 1]; the distribution is the normalised scores with
// none = prod(1 - score).
#pragma once

#include <vector>

#include "unstack/support/features.hpp"
#include "unstack/support/pair_probabilities.hpp"
#include "unstack/support/scene.hpp"

namespace unstack::support {

struct GeometricConfig {
  /// Scale of the soft gap test beyond contact_tolerance(), metres.
  double gap_softness = 0.01;
  /// Footprint overlap (share of the smaller of A's footprint and B's support polygon) for a
  /// full below score.
  double overlap_full = 0.2;
  /// Containment share ramp: score 0 at containment_low, 1 at containment_high.
  double containment_low = 0.3;
  double containment_high = 0.6;
  /// Lowest relative contact height on A for a lean: ramp from lean_low to lean_high.
  double lean_low = 0.3;
  double lean_high = 0.6;
  /// Minimum horizontal offset of A's top band from its base towards B for a lean, metres.
  double lean_offset = 0.01;
};

class GeometricSupportModel final : public ProbabilisticPairClassifier {
 public:
  /// Keeps a reference to `scene`, which must outlive the model.
  explicit GeometricSupportModel(const Scene& scene, GeometricConfig config = {});

  [[nodiscard]] SupportDistribution distribution(RegionId a, RegionId b) override;
  /// The same from features already computed for (a, b).
  [[nodiscard]] SupportDistribution distribution(RegionId a, RegionId b, const PairFeatures& f);

  /// Whether `a` rests on `b` by the contact test alone (gap and overlap), used for the
  /// centre-of-mass test over all of a's supporters.
  [[nodiscard]] bool rests_on(RegionId a, RegionId b) const;

  [[nodiscard]] const Scene& scene() const noexcept { return scene_; }
  [[nodiscard]] const GeometricConfig& config() const noexcept { return config_; }

 private:
  /// 1 when a's centre of mass lies over the hull of its contact areas with everything it rests
  /// on (cached per region), else a low value.
  double centre_of_mass_score(RegionId a);

  const Scene& scene_;
  GeometricConfig config_;
  std::vector<double> com_cache_;  ///< per region, < 0 = not computed
};

}  // namespace unstack::support
