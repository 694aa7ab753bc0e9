// The frame planner: from the regions of one frame, a target and a pair classifier to a removal
// plan (support matrix, tree of support, order, what each step frees, the physical check, timings).
//
// Ids. The caller names regions by their label ids (the values of N.labels.png, >= 1); inside,
// the support module works on dense indices 0..n-1 in the order of `region_labels` (the "input
// order" every tie is broken by). A FramePlan keeps both: `regions[i]` is the label id of index i,
// and to_json() writes label ids only. docs/PLAN.md gives the N.plan.json schema.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "unstack/core/error.hpp"
#include "unstack/support/order.hpp"
#include "unstack/support/relations.hpp"
#include "unstack/support/stability.hpp"

namespace unstack::plan {

using support::RegionId;

/// A frame cannot be planned: the problem names the target or the scene (`kind` says which).
class PlanError : public Error {
 public:
  enum class Kind : std::uint8_t { kEmptyScene, kUnknownTarget };
  PlanError(Kind kind, const std::string& what) : Error(what), kind_(kind) {}
  [[nodiscard]] Kind kind() const noexcept { return kind_; }
  /// Bad input, not a bug: exit code 3.
  [[nodiscard]] ExitCode exit_code() const noexcept override { return ExitCode::kInput; }

 private:
  Kind kind_;
};

enum class Inference : std::uint8_t {
  kHierarchical,  ///< the paper's scheme (support/inference.hpp)
  kAllPairs,      ///< every ordered pair, the reference
};
[[nodiscard]] const char* to_string(Inference inference) noexcept;

struct PlanOptions {
  Inference inference = Inference::kHierarchical;
  /// Check every step physically (the centre of mass test when geometry is given, the topological
  /// one otherwise) and reorder where a step would leave an object unsupported.
  bool physical_check = true;
  /// Required distance (metres) of a centre of mass inside its support polygon.
  double stability_margin = 0.0;
  /// A support cycle among the classifier's answers is broken by dropping its least probable edge
  /// (recorded in FramePlan::dropped); false: the SupportCycleError propagates.
  bool break_cycles = true;
};

/// One classifier call: how `supporter` supports `supported` (label ids), with its confidence.
struct PairQuery {
  std::uint16_t supported = 0;
  std::uint16_t supporter = 0;
  support::SupportType type = support::SupportType::kNone;
  double probability = 1.0;
};

/// One removal, in label ids.
struct FrameStep {
  std::uint16_t remove = 0;
  std::vector<std::uint16_t> carries;      ///< lifted with it (inside it), ascending
  std::vector<std::uint16_t> frees;        ///< left with nothing on them by this step
  std::vector<std::uint16_t> unsupported;  ///< left without support (empty in a sound plan)
  /// Why the physical check moved this step forward, or why a problem remains; empty otherwise.
  std::string note;
};

struct PlanTimings {
  double classify_ms = 0;  ///< time inside the classifier
  double infer_ms = 0;     ///< inference, classifier included
  double order_ms = 0;     ///< tree and order
  double check_ms = 0;     ///< physical check and reordering
  double total_ms = 0;
};

/// The plan of one frame for one target.
struct FramePlan {
  std::uint16_t target = 0;             ///< label id
  std::vector<std::uint16_t> regions;   ///< label id of each dense index, input order
  Inference inference = Inference::kHierarchical;
  std::size_t classifier_calls = 0;
  std::size_t all_pairs_calls = 0;      ///< n(n-1), for comparison
  std::vector<PairQuery> queries;       ///< every classifier call, in call order (the matrix)
  /// Supports broken to remove cycles (FramePlan::queries still lists them).
  std::vector<PairQuery> dropped;
  support::SupportPlan support;         ///< dense indices: the tree, the paper's order, its steps
  /// The removal order actually proposed (label ids), first removed first, the target last: the
  /// paper's order, reordered by the physical check where needed.
  std::vector<std::uint16_t> order;
  std::vector<FrameStep> steps;         ///< one per entry of `order`
  bool physically_checked = false;
  bool geometric_check = false;         ///< true when the centre of mass test was available
  bool reordered = false;               ///< the physical check changed the paper's order
  bool stable = true;                   ///< no step leaves an object unsupported
  std::vector<std::string> notes;       ///< problems the planner could not fix, in words
  PlanTimings timings;

  /// The label id of dense index `i`.
  [[nodiscard]] std::uint16_t label(RegionId i) const { return regions.at(i); }
};

/// Plans one frame.
///  - `region_labels`: the regions that take part (normally the graspable objects and the target),
///    label ids, distinct and >= 1; their order is the input order;
///  - `classifier` answers classify(a, b) on dense indices into `region_labels`;
///  - `geometry` (optional) enables the centre of mass test: bodies 0..n-1 are the regions (same
///    indices), further bodies are parts of the scene that are never removed (the table, walls,
///    objects beside the plan); without it the check is topological over the found relations.
///
/// @throws PlanError (kEmptyScene) if `region_labels` is empty, (kUnknownTarget) if `target_label`
///         is not among them.
/// @throws std::invalid_argument if labels repeat or are 0, or `geometry` has fewer than n bodies.
/// @throws support::SupportCycleError if the answers contain a cycle and break_cycles is false.
[[nodiscard]] FramePlan plan_frame(std::span<const std::uint16_t> region_labels,
                                   std::uint16_t target_label, support::PairClassifier& classifier,
                                   const PlanOptions& options = {},
                                   const support::SupportGeometry* geometry = nullptr);

/// The physical check and reordering on its own (used by plan_frame). Starting from `order`
/// (dense indices, target last, contents absent), simulates the removals over every body of
/// `geometry`: before each removal it checks that every remaining non-fixed body still rests
/// (check_rest) once the object and its `carries` are gone. When some body X would fall, X (and
/// what rests on X, first) is removed before it, if X is not the target and nothing else forbids
/// it; otherwise the step is kept and the problem recorded. Returns the new order with its steps.
/// Notes name bodies by `names[i]` (label ids; default geometry.labels), else by index. Only
/// bodies below `removable` (0: all) may be moved forward.
struct PhysicalOrder {
  std::vector<RegionId> order;
  /// One per entry of `order`: carries and frees as in support::PlanStep (objects outside the tree
  /// carry nothing); `unsupported` lists the bodies (of the whole scene) left without support.
  std::vector<support::PlanStep> steps;
  std::vector<std::string> notes;  ///< one per step: what was moved before it, or why not; or ""
  bool reordered = false;
  bool stable = true;
};
[[nodiscard]] PhysicalOrder physical_order(const support::SupportGeometry& geometry,
                                           const support::SupportPlan& plan, RegionId target,
                                           double margin = 0.0,
                                           std::span<const std::uint16_t> names = {},
                                           std::size_t removable = 0);

/// N.plan.json (docs/PLAN.md), label ids only.
[[nodiscard]] nlohmann::ordered_json to_json(const FramePlan& plan);

}  // namespace unstack::plan
