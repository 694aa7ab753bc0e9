// Ground truth derived from a scene's construction record (its SupportLinks), never from images
// and never by the inference code under test.
//
// Convention (docs/SYNTH.md, DESIGN.md "Support order", the paper's Fig. 3): the tree of support of
// a target T holds every object resting on T directly or through others. An object's level is the
// length of the longest support chain from T to it; it keeps only the edges to its supporters on
// the deepest level (level - 1). The removal order is the breadth-first order of that tree from T
// (children in id order, each node visited once, from its first kept parent), reversed, with every
// object held by containment skipped (it is lifted with its container), ending with T.
#pragma once

#include <string>
#include <vector>

#include "unstack/synth/scene.hpp"

namespace unstack::synth {

/// How `supporter` supports `supported` according to `links` (kNone when it does not, directly).
[[nodiscard]] SupportType support_class(const std::vector<SupportLink>& links, int supported,
                                        int supporter);

struct TreeEdge {
  int child = 0;
  int parent = 0;
  SupportType type = SupportType::kBelow;
  friend bool operator==(const TreeEdge&, const TreeEdge&) = default;
};

struct SupportPlan {
  int target = 0;
  /// Objects resting on the target directly or indirectly, in id order (the target excluded).
  std::vector<int> dependents;
  /// Level of each dependent, parallel to `dependents` (1 = rests directly on the target).
  std::vector<int> levels;
  /// The kept edges of the tree of support, sorted by (child, parent).
  std::vector<TreeEdge> tree;
  /// Breadth-first order from the target (target first).
  std::vector<int> level_order;
  /// What to remove, in order, so that the target can be picked; the target is last.
  std::vector<int> removal_order;
};

/// The plan for `target` under the convention above. Links whose supporter is not reachable from
/// the target are ignored; cycles in `links` (a construction bug) throw std::logic_error.
[[nodiscard]] SupportPlan support_plan(const std::vector<SupportLink>& links, int target);

/// Simulated removal, an independent check of a plan: starting from the target and all its
/// dependents, removes the objects of `order` one by one; each removal must leave no remaining
/// object resting on the removed one, except the contents it carries away (objects it contains,
/// and whatever rests only on those). The set must be empty at the end. Returns an empty string
/// when the order is feasible, otherwise why not.
[[nodiscard]] std::string check_removal_order(const std::vector<SupportLink>& links, int target,
                                              const std::vector<int>& order);

/// A "greedy" removal order found by simulation alone: repeatedly remove the dependent with the
/// greatest height (world z of its top, from `top_z` indexed by id) that nothing remaining rests
/// on, contents going with their container; target last. Used to cross-check plans on generated
/// scenes.
[[nodiscard]] std::vector<int> simulate_removal(const std::vector<SupportLink>& links, int target,
                                                const std::vector<double>& top_z);

}  // namespace unstack::synth
