// Support inference: which regions rest on the target, directly or through others.
//
// Two schemes over any PairClassifier (relations.hpp):
//  - hierarchical (the paper's): a FIFO queue from the target, pairing each dequeued object with
//    every region except its parents and grandparents; the queried pairs grow with the number of
//    objects above the target, not with the scene;
//  - all pairs, the reference: every ordered pair, n(n-1) classifier calls.
// Both terminate on any classifier answers, including cyclic ones: every region is dequeued at
// most once. Cycles are reported by the planner (order.hpp), not here.
#pragma once

#include <cstddef>
#include <vector>

#include "unstack/support/relations.hpp"

namespace unstack::support {

/// What inference found.
struct InferenceResult {
  RegionId target = 0;
  std::size_t region_count = 0;
  /// Every queried pair the classifier answered with a support (type != kNone), in query order.
  std::vector<SupportRelation> relations;
  /// Number of PairClassifier::classify() calls made.
  std::size_t classifier_calls = 0;
};

/// The paper's hierarchical inference. Queries classify(r, target) for every other region r; each r
/// the target supports becomes its child and is queued. Each object x taken from the queue (FIFO)
/// is queried as classify(r, x) for every region r other than x, x's parents and x's grandparents
/// (those known when x is dequeued); each r that x supports becomes x's child and is queued unless
/// it was queued before. Regions are visited in index order, so the result is deterministic.
///
/// @throws std::invalid_argument if target >= region_count.
[[nodiscard]] InferenceResult infer_hierarchical(PairClassifier& classifier,
                                                 std::size_t region_count, RegionId target);

/// The reference: classify(a, b) for every ordered pair a != b, in index order (a outer).
/// `relations` then holds every support in the scene, including those not above the target.
///
/// @throws std::invalid_argument if target >= region_count.
[[nodiscard]] InferenceResult infer_all_pairs(PairClassifier& classifier, std::size_t region_count,
                                              RegionId target);

}  // namespace unstack::support
