// Pairwise support features of an ordered region pair (A, B): "does B support A" (the direction of
// PairClassifier::classify(a, b), relations.hpp). Not symmetric. docs/FEATURES.md defines every
// feature with its unit; the names below are the stable identifiers (model files store them).
//
// Geometry in the scene's gravity-aligned frame G (scene.hpp): z up, metres.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string_view>

#include "unstack/support/relations.hpp"
#include "unstack/support/scene.hpp"

namespace unstack::support {

/// Index of each feature in PairFeatures.
enum class PairFeature : std::size_t {
  // Silberman et al. 2012
  kVerticalGap,             ///< A.bottom - B.top, m
  kHorizontalSupportShare,  ///< area(A.footprint n B.support_polygon) / area(A.footprint), 0..1
  kBordering,               ///< 1 when A and B touch in the image, else 0
  kLogSizeRatio2d,          ///< ln(A.pixels / B.pixels)
  kCentroidDistHorizontal,  ///< |A.centroid - B.centroid| in (x, y), m
  kCentroidDistVertical,    ///< A.centroid.z - B.centroid.z, m (signed)
  kHeightA,                 ///< A.bottom above the ground, m
  kHeightB,                 ///< B.bottom above the ground, m
  kFootprintShare,          ///< area(A.footprint n B.footprint) / area(A.footprint), 0..1
  kAzimuthCos,              ///< cos of the azimuth of A - B (centroids) against the view, -1..1
  kAzimuthSin,              ///< sin of it, -1..1
  kUpShareB,                ///< B.up_share, 0..1
  kSideShareB,              ///< B.side_share, 0..1
  // the paper's five
  kProximity,            ///< centroid distance / (A.radius + B.radius)
  kMinDistance,          ///< min 3D distance between the point samples, m
  kBoundaryRatio,        ///< share of A's image boundary touching B, 0..1
  kDepthBoundary,        ///< mean |z_B - z_A| along the shared boundary, m (0.5 if none)
  kDepthBoundarySigned,  ///< mean z_B - z_A along it, m (> 0: B behind A; 0 if none)
  kContainment,          ///< share of A's points inside B's 3D hull (26-DOP), 0..1
  kRelativeStability,    ///< +1 B stable and A not, -1 the reverse, 0 otherwise
  // ours
  kComOverBTop,      ///< signed distance of A's centroid (x, y) to B.support_polygon, m
  kContactHeight,    ///< lowest relative height in A of A's points touching B, 0..1 (-1 none)
  kVerticalOverlap,  ///< share of A's height range inside B's, 0..1
  kHorizontalGap,    ///< distance between the footprints, m (0 when they overlap)
  kBIsPlane,         ///< 1 when B is a plane region, else 0
  kCount
};

inline constexpr std::size_t kPairFeatureCount = static_cast<std::size_t>(PairFeature::kCount);

using PairFeatures = std::array<float, kPairFeatureCount>;

/// Stable snake_case names, index = PairFeature ("vertical_gap", ...).
[[nodiscard]] const std::array<std::string_view, kPairFeatureCount>& pair_feature_names() noexcept;

/// Value of one feature in an array.
[[nodiscard]] inline float feature(const PairFeatures& f, PairFeature which) noexcept {
  return f[static_cast<std::size_t>(which)];
}

/// Clamps applied so no feature is infinite or NaN (docs/FEATURES.md).
inline constexpr float kDistanceCap = 1.0F;  ///< distances, gaps and heights capped to +-1 m
inline constexpr float kNoBoundaryDepth = 0.5F;

/// The tolerance (metres) under which two surfaces of A and B count as touching: 1 cm plus three
/// Kinect axial noise sigmas at the pair's mean depth (kinect_sigma_z).
[[nodiscard]] double contact_tolerance(const Scene& scene, RegionId a, RegionId b);

/// How far apart the surfaces of A and B are (metres), for contact tests: the `min_distance`
/// feature of `f` (= pair_features(scene, a, b)), except against a plane B. A plane's sample is
/// SceneConfig::max_points points spread over the whole plane (on a synthetic table a few cm
/// apart), so the distance to the nearest sample says little about a contact with it; then the
/// smaller of that and the distance of A's footprint to the plane's footprint combined with A's
/// bottom above the plane's top: sqrt(horizontal_gap^2 + max(vertical_gap, 0)^2).
[[nodiscard]] double surface_distance(const Scene& scene, RegionId a, RegionId b,
                                      const PairFeatures& f);

/// Whether a region is stable on its own: its centroid's (x, y) lies within the stability
/// tolerance (1 cm) of its base polygon. Planes are stable.
[[nodiscard]] bool is_stable(const SceneRegion& region);

/// The features of the ordered pair (a, b), "does b support a". Deterministic, finite.
/// @throws std::out_of_range when a or b >= scene.size(); std::invalid_argument when a == b.
[[nodiscard]] PairFeatures pair_features(const Scene& scene, RegionId a, RegionId b);

}  // namespace unstack::support
