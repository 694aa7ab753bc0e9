// The tree of support and the support order: in which order to remove the objects above a target.
//
// From the relations found by inference (inference.hpp), plan_support_order() builds the tree of
// support rooted at the target, applies the paper's two special cases and returns the removal
// order (reverse level order), with what each step carries away and what it frees. docs/SUPPORT.md
// describes the algorithm and the policies (cycles, ties, containment) in full.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "unstack/core/error.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::support {

/// The relations contain a cycle of support (A on B on ... on A): no object of the cycle can be
/// removed first, so there is no support order. `cycle()` lists the regions along the cycle, each
/// supporting the next, the first repeated at the end (e.g. {1, 2, 1}).
class SupportCycleError : public Error {
 public:
  explicit SupportCycleError(std::vector<RegionId> cycle);
  [[nodiscard]] const std::vector<RegionId>& cycle() const noexcept { return cycle_; }

 private:
  std::vector<RegionId> cycle_;
};

/// A cycle of support among `relations` (relations of type kNone are ignored), in the form of
/// SupportCycleError::cycle(); nullopt when the relations are acyclic. Deterministic: the search
/// starts from the lowest region id.
///
/// @throws std::invalid_argument if a relation names a region >= region_count.
[[nodiscard]] std::optional<std::vector<RegionId>> find_support_cycle(
    std::size_t region_count, std::span<const SupportRelation> relations);

/// One object in the tree of support.
struct TreeNode {
  RegionId id = 0;
  /// Length of the longest support path from the target (the target is level 0). After pruning,
  /// every parent of a node is exactly one level above it.
  std::size_t level = 0;
  std::vector<RegionId> parents;   ///< kept supporters, in index order
  std::vector<RegionId> children;  ///< kept supported objects, in index order
  /// Kept parents that contain this node. Non-empty means the node is not removed on its own: it
  /// is lifted with its container (the first of these to be removed).
  std::vector<RegionId> containers;

  [[nodiscard]] bool carried() const noexcept { return !containers.empty(); }
};

/// The tree of support rooted at the target. Strictly a DAG: an object on two supporters of the
/// same level keeps both edges (the paper's Fig. 3, O9 on O7 and O8).
struct SupportTree {
  RegionId root = 0;
  /// Every object above the target, and the target first, in breadth-first order over the kept
  /// edges with children in index order.
  std::vector<TreeNode> nodes;
  /// The kept edges, ordered by (supporter, supported).
  std::vector<SupportRelation> edges;
  /// Edges dropped by the multi-level rule (an object keeps only the edges to its deepest parents),
  /// ordered by (supporter, supported). They still count as physical support for freeing and for
  /// the stability check.
  std::vector<SupportRelation> pruned;

  /// The node of `id`, or nullptr when `id` is not above the target.
  [[nodiscard]] const TreeNode* find(RegionId id) const noexcept;
};

/// One removal.
struct PlanStep {
  RegionId removed = 0;
  /// Objects lifted together with `removed` because they lie inside it (transitively), index order.
  std::vector<RegionId> carries;
  /// Objects still to be removed that had something resting on them before this step and nothing
  /// after it, in index order (the target included when this step clears it).
  std::vector<RegionId> frees;
  /// Objects above the target that the stability model judges unsupported after this step (empty in
  /// a sound plan).
  std::vector<RegionId> unsupported;
};

/// Decides whether an object still stands once some of its supporters are gone. The extension point
/// for physical checks: a `CentreOfMassStability` (the centre of mass must lie over the support
/// polygon of the remaining supporters) needs region geometry and implements this interface in the
/// geometric part of the support module; the planner only sees this interface.
class StabilityModel {
 public:
  virtual ~StabilityModel() = default;
  /// Whether `object` (above the target, not yet removed) is still supported when exactly
  /// `remaining_supporters` (its supporters not yet removed, index order) are left.
  [[nodiscard]] virtual bool is_supported(RegionId object,
                                          std::span<const RegionId> remaining_supporters) const = 0;
};

/// The topological check: an object stands while at least one of its supporters remains.
class TopologicalStability final : public StabilityModel {
 public:
  [[nodiscard]] bool is_supported(RegionId object,
                                  std::span<const RegionId> remaining_supporters) const override;
};

/// A removal plan for one target.
struct SupportPlan {
  SupportTree tree;
  /// Objects in removal order, first removed first, the target last. Contained objects are absent
  /// (they leave with their container, see PlanStep::carries).
  std::vector<RegionId> order;
  std::vector<PlanStep> steps;  ///< one per entry of `order`, same order
  /// Objects in `order` with nothing resting on them before the first removal, index order.
  std::vector<RegionId> initially_free;

  /// True when no step leaves an object unsupported.
  [[nodiscard]] bool stable() const noexcept;
};

/// Builds the tree of support above `target` from `relations` (those of type kNone are ignored, as
/// are relations between objects not above the target) and plans the removal order:
///  - an object supported from several levels keeps only the edges to its deepest parents;
///  - the order is the breadth-first order of the tree (children in index order), reversed;
///  - an object whose kept edge to a parent is containment is not removed but carried;
///  - after each step, `stability` judges every remaining object above the target.
///
/// @throws SupportCycleError if the relations reachable from the target contain a cycle (a relation
///         that supports the target itself is such a cycle).
/// @throws std::invalid_argument if target or a relation's region is >= region_count, a relation
///         relates a region to itself, or one ordered pair appears twice.
[[nodiscard]] SupportPlan plan_support_order(std::size_t region_count, RegionId target,
                                             std::span<const SupportRelation> relations,
                                             const StabilityModel& stability);

/// plan_support_order() with TopologicalStability.
[[nodiscard]] SupportPlan plan_support_order(std::size_t region_count, RegionId target,
                                             std::span<const SupportRelation> relations);

/// Replays any removal order against `tree`: for each entry of `order`, the objects of the tree
/// (target excluded) that `stability` judges unsupported after removing it (and its carried
/// content), in index order. Lets callers check an order that did not come from
/// plan_support_order(), e.g. one edited by hand. Support counts every relation of the tree, kept
/// and pruned.
///
/// @throws std::invalid_argument if `order` names an object not in the tree, or one already
///         removed or carried away by an earlier entry.
[[nodiscard]] std::vector<std::vector<RegionId>> check_removal_order(
    const SupportTree& tree, std::span<const RegionId> order, const StabilityModel& stability);

}  // namespace unstack::support
