// Planning over a support::Scene (support/scene.hpp): which regions take part, the contact
// geometry of the physical check, and the per-frame call the pipeline makes.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "unstack/plan/frame_plan.hpp"
#include "unstack/support/scene.hpp"

namespace unstack::plan {

/// Whether a region takes part in inference: objects whose structure class is graspable or
/// unknown (planes, furniture, floor, walls and "other" do not).
[[nodiscard]] bool takes_part(const support::SceneRegion& region) noexcept;

/// Whether a region is fixed for the physical check: planes, furniture, floor and walls never move
/// and need no support.
[[nodiscard]] bool is_fixed(const support::SceneRegion& region) noexcept;

struct ContactOptions {
  /// A resting contact: the supported region's bottom within this of the supporter's top, metres.
  double gap = 0.025;
  /// A side contact: subsampled points of the two regions within this distance, metres, above the
  /// lower `side_low` share of the supported region's height.
  double side_distance = 0.015;
  double side_low = 0.25;
};

/// The contact geometry of a scene (frame G) for the physical check, bodies in the order given
/// by `order` (scene indices; every region of the scene, once each). Centre of mass: the region's
/// centroid. Resting contact of A on B (A's bottom within `gap` of B's top): A's footprint clipped
/// to B's support polygon (a plane's footprint). Side contact (B not resting on A's top): A's
/// subsampled points above its lowest `side_low` near B's, projected. Fixed bodies: is_fixed().
[[nodiscard]] support::SupportGeometry scene_geometry(const support::Scene& scene,
                                                      const std::vector<support::RegionId>& order,
                                                      const ContactOptions& options = {});

/// Plans a scene: the regions that take_part() (and the target) in scene order are the planning
/// regions; `classifier` answers on *scene* indices (e.g. GeometricSupportModel(scene)); the
/// physical check uses scene_geometry() over every region (the others fixed or never removed).
///
/// @throws PlanError (kUnknownTarget) when no region has `target_label`, (kEmptyScene) when the
///         scene has no region.
[[nodiscard]] FramePlan plan_scene(const support::Scene& scene, std::uint16_t target_label,
                                   support::PairClassifier& classifier,
                                   const PlanOptions& options = {});

}  // namespace unstack::plan
