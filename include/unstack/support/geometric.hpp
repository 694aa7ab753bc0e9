// The geometric support model: contact, gravity and stability, no training (docs/FEATURES.md).
//
// For the ordered pair (A, B), "how does B support A", from the scene's geometry in the
// gravity-aligned frame:
//  - below:   B is what A stands on: A's bottom within a noise-aware gap of B's top, touching
//             it, their footprints overlapping, no higher surface touched (an object on a plate
//             is within tolerance of the table too); or, when nothing visible touches A's bottom
//             (table legs behind the top, a bottom hidden behind another object), the highest
//             surface under A (gravity: something holds it). And A's centre of mass over the
//             union of what A stands on (a bridge on two boxes has its centre over the gap, yet
//             rests on both);
//  - side:    A touches B laterally, only with its upper part (its lowest contact point is high up
//             on A), A's top leans towards B (its top band is offset from its base towards B),
//             A's faces are tilted (median elevation of its sideways normals), and neither rests
//             on the other from below;
//  - contain: most of A's points lie inside B's 3D hull, A's bottom is below B's top (inside, not
//             on it), B is not a plane and is wider than A; the hidden-contact rule above does
//             not apply to an object inside something;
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
  /// ... and A's bottom sunk below B's top (ramp from sunk_low to sunk_high, metres): a plate on
  /// a box lies within the box's hull tolerance, yet on top of it.
  double sunk_low = 0.005;
  double sunk_high = 0.02;
  /// Lowest relative contact height on A for a lean: ramp from lean_low to lean_high.
  double lean_low = 0.3;
  double lean_high = 0.6;
  /// Minimum horizontal offset of A's top band from its base towards B for a lean, metres.
  double lean_offset = 0.01;
  /// Tilt of A's sideways faces (median elevation of their normals, degrees) for a lean: ramp.
  double tilt_low = 10.0;
  double tilt_high = 13.0;
  /// Contact distance allowed beyond the tolerance for a lean on a wall (its points near the
  /// leaner are often lost to the sensor), metres.
  double wall_reach = 0.03;
  /// Of several surfaces A's bottom touches, only those within this of the highest hold it (m).
  double higher_surface = 0.01;
  /// Below score when A's contact is hidden (nothing visible touches its bottom, B is the
  /// surface under it).
  double hidden_contact = 0.75;
};

class GeometricSupportModel final : public ProbabilisticPairClassifier {
 public:
  /// Keeps a reference to `scene`, which must outlive the model.
  explicit GeometricSupportModel(const Scene& scene, GeometricConfig config = {});
  GeometricSupportModel(Scene&&, GeometricConfig = {}) = delete;  // would dangle

  [[nodiscard]] SupportDistribution distribution(RegionId a, RegionId b) override;
  /// The same from features already computed for (a, b).
  [[nodiscard]] SupportDistribution distribution(RegionId a, RegionId b, const PairFeatures& f);

  /// Whether `b` is one of the surfaces `a` stands on: its bottom touches b's top (gap and
  /// samples within tolerance, footprints overlapping) and no touched surface is higher; or,
  /// when nothing visible touches a's bottom, b is the highest surface under it.
  [[nodiscard]] bool rests_on(RegionId a, RegionId b);
  /// Median elevation of a's sideways normals, degrees (0 for upright faces).
  [[nodiscard]] double tilt_deg(RegionId a);

  [[nodiscard]] const Scene& scene() const noexcept { return scene_; }
  [[nodiscard]] const GeometricConfig& config() const noexcept { return config_; }

 private:
  struct RegionInfo {
    bool done = false;
    std::vector<RegionId> supporters;  ///< what the region stands on
    bool hidden = false;               ///< supporters found by the hidden-contact rule
    double com = 1.0;  ///< 1 when its centre of mass is over its supporters' contact hull, else 0.4
    double tilt = 0.0;
  };
  /// Per-region analysis, computed on first use (n pair features per region).
  const RegionInfo& info(RegionId a);

  const Scene& scene_;
  GeometricConfig config_;
  std::vector<RegionInfo> info_;
};

}  // namespace unstack::support
