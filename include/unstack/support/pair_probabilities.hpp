// A pair classifier that gives a probability for each support class, so classifiers can be
// combined (fusion.hpp). The learned network and the geometric model implement it.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <utility>

#include "unstack/support/relations.hpp"

namespace unstack::support {

/// Probabilities of below, side, contain, none (SupportType order), summing to 1.
using SupportDistribution = std::array<double, 4>;

[[nodiscard]] inline std::size_t class_index(SupportType t) noexcept {
  return static_cast<std::size_t>(t);
}

/// The most probable class and its probability (ties: the lower SupportType value).
[[nodiscard]] PairResult most_probable(const SupportDistribution& p) noexcept;

class ProbabilisticPairClassifier : public PairClassifier {
 public:
  /// For the ordered pair (a, b), "how does b support a": the class probabilities. a != b.
  [[nodiscard]] virtual SupportDistribution distribution(RegionId a, RegionId b) = 0;
  /// most_probable(distribution(a, b)).
  [[nodiscard]] PairResult classify(RegionId a, RegionId b) override {
    return most_probable(distribution(a, b));
  }
};

/// A ProbabilisticPairClassifier from a function, e.g. to hand a learned model's outputs to the
/// fusion: FunctionPairClassifier f([&](RegionId a, RegionId b) { return ...; }).
class FunctionPairClassifier final : public ProbabilisticPairClassifier {
 public:
  using Function = std::function<SupportDistribution(RegionId, RegionId)>;
  explicit FunctionPairClassifier(Function f) : f_(std::move(f)) {}
  [[nodiscard]] SupportDistribution distribution(RegionId a, RegionId b) override {
    return f_(a, b);
  }

 private:
  Function f_;
};

/// `outputs` (any non-negative scores, e.g. sigmoid outputs) divided by their sum; all zero gives
/// certain none.
[[nodiscard]] SupportDistribution normalised(const SupportDistribution& outputs) noexcept;

}  // namespace unstack::support
