// The physical check: does an object still rest on something once some objects are gone?
//
// Geometry lives in a gravity-aligned frame G: z up (against gravity), x and y horizontal, metres.
// An object is *stably supported* by a set of present supporters when its centre of mass, projected
// along gravity, lies inside the convex hull of its contact points with those supporters (also
// projected), with at least `margin` metres to spare. Side contacts count like any other: a book
// leaning on a box has contacts along its bottom edge (on the table) and at its top edge (on the
// box); their hull holds its centre of mass only while both are there.
//
// When an object has no geometry (`BodyGeometry::known == false`) or no contact points with any of
// its supporters, the check falls back to the topology: supported while one supporter remains.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "unstack/support/order.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::support {

/// One body of the scene (index = RegionId).
struct BodyGeometry {
  Eigen::Vector3d centre_of_mass = Eigen::Vector3d::Zero();  ///< frame G, metres
  bool known = false;  ///< false: no geometry, the topological fallback decides
  /// Never removed and never falls (the table, the floor, walls): it needs no support.
  bool fixed = false;
};

/// Where `supporter` touches `supported`: contact points projected on the horizontal plane of G
/// (x, y, metres). An empty point list is a contact known from the relations only.
struct ContactPatch {
  RegionId supporter = 0;
  RegionId supported = 0;
  std::vector<Eigen::Vector2d> points;
};

/// What the physical check knows of a scene.
struct SupportGeometry {
  std::vector<BodyGeometry> bodies;  ///< one per region, index = RegionId
  std::vector<ContactPatch> contacts;
  /// Optional: a label id per body, for messages (empty: bodies are named by index).
  std::vector<std::uint16_t> labels;

  /// Geometry that knows only relations: every body unknown, one empty contact per relation of
  /// type != kNone (the topological fallback for every object).
  [[nodiscard]] static SupportGeometry from_relations(std::size_t region_count,
                                                      std::span<const SupportRelation> relations);
};

/// Convex hull of `points` (Andrew's monotone chain), counter-clockwise, no repeated point, no
/// collinear vertex. Fewer than three distinct points give those points.
[[nodiscard]] std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points);

/// Signed distance from `p` to the boundary of the convex polygon `hull` (counter-clockwise, as
/// convex_hull() returns): positive inside, negative outside. A hull of one point or a segment has
/// no inside: the result is minus the distance to it. An empty hull gives -infinity.
[[nodiscard]] double hull_margin(std::span<const Eigen::Vector2d> hull, const Eigen::Vector2d& p);

/// The verdict on one object.
struct RestVerdict {
  bool supported = true;
  /// Signed distance (metres) of the centre of mass inside the support polygon; NaN when the
  /// topological fallback decided.
  double margin = 0;
  bool geometric = false;  ///< true when the centre of mass test decided
  std::string reason;      ///< why it is not supported (empty when supported)
};

/// Whether `object` rests stably on the supporters for which `present[s]` is true. Fixed objects
/// always rest. `present` has one entry per body.
///
/// @throws std::invalid_argument if `object` or a contact's region is out of range.
[[nodiscard]] RestVerdict check_rest(const SupportGeometry& geometry, RegionId object,
                                     const std::vector<bool>& present, double margin = 0.0);

/// The centre of mass test as a StabilityModel for plan_support_order(). The planner passes only
/// the supporters inside the tree of support; supporters outside it (`removable` false: the table,
/// clutter beside the target) are never removed by the plan, so they always count as present.
class CentreOfMassStability final : public StabilityModel {
 public:
  /// `removable`: one entry per body, true for the objects the plan may remove (the tree).
  CentreOfMassStability(SupportGeometry geometry, std::vector<bool> removable, double margin = 0.0);

  [[nodiscard]] bool is_supported(RegionId object,
                                  std::span<const RegionId> remaining_supporters) const override;

 private:
  SupportGeometry geometry_;
  std::vector<bool> removable_;
  double margin_;
};

}  // namespace unstack::support
