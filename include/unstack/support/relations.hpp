// Support relations between regions, and the pair classifier that infers them.
//
// Direction convention, used everywhere in this module: a relation names its `supporter` (the
// object underneath, beside or around) and the `supported` object (the one that rests on, leans on
// or lies inside the supporter). The supported object must be removed before its supporter.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <unordered_map>

namespace unstack::support {

/// How the supporter holds the supported object.
enum class SupportType {
  kBelow,    ///< the supported object rests on top of the supporter
  kSide,     ///< the supported object leans against the supporter
  kContain,  ///< the supported object lies inside the supporter
  kNone,     ///< no support
};

/// "below", "side", "contain" or "none".
[[nodiscard]] std::string_view to_string(SupportType type) noexcept;

/// The inverse of to_string(); nullopt for any other text (matching is exact and case-sensitive).
[[nodiscard]] std::optional<SupportType> support_type_from_string(std::string_view text) noexcept;

/// A region of the scene as the support module sees it: a dense index 0..n-1 into the region list
/// the caller gives to inference (the `objects` array of a relations file, the graspable regions of
/// a frame). Ties are always broken by this index, so it is also the "input order".
using RegionId = std::size_t;

/// `supporter` holds `supported` (see the file comment for the direction).
struct SupportRelation {
  RegionId supporter = 0;
  RegionId supported = 0;
  SupportType type = SupportType::kNone;
  double probability = 1.0;  ///< the classifier's confidence in `type`, in [0, 1]

  friend bool operator==(const SupportRelation&, const SupportRelation&) = default;
};

/// The answer of a pair classifier for one ordered pair.
struct PairResult {
  SupportType type = SupportType::kNone;
  double probability = 1.0;  ///< confidence in `type`, in [0, 1]

  friend bool operator==(const PairResult&, const PairResult&) = default;
};

/// Anything that classifies ordered region pairs: a table of known relations, the learned network,
/// a geometric model, a fusion of those. Hierarchical and all-pairs inference only see this.
///
/// Thread safety: none required; inference calls one classifier from one thread. Implementations
/// may cache (hence the non-const call).
class PairClassifier {
 public:
  virtual ~PairClassifier() = default;

  /// For the ordered pair (a, b): how **b supports a**, i.e. b is the candidate supporter and a the
  /// candidate supported object (the paper's "B supports A" for the pair (A, B)). Returns kNone
  /// when b does not support a. Never called with a == b. Not symmetric: classify(a, b) and
  /// classify(b, a) are different questions.
  [[nodiscard]] virtual PairResult classify(RegionId a, RegionId b) = 0;
};

/// A classifier that answers from a fixed list of relations; every pair not in the list is
/// {kNone, 1.0}. Used by `unstack order`, the tests and the benchmarks.
class TableClassifier final : public PairClassifier {
 public:
  /// @throws std::invalid_argument if a relation names a region >= region_count, relates a region
  ///         to itself, or the same ordered (supporter, supported) pair appears twice.
  TableClassifier(std::size_t region_count, std::span<const SupportRelation> relations);

  [[nodiscard]] PairResult classify(RegionId a, RegionId b) override;

  [[nodiscard]] std::size_t region_count() const noexcept { return region_count_; }

 private:
  std::size_t region_count_;
  /// Key supported * region_count + supporter; sparse, so memory grows with the relations only.
  std::unordered_map<std::uint64_t, PairResult> table_;
};

}  // namespace unstack::support
