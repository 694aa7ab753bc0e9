#include "unstack/support/inference.hpp"

#include <deque>
#include <stdexcept>
#include <string>

namespace unstack::support {

namespace {

void check_target(std::size_t region_count, RegionId target) {
  if (target >= region_count) {
    throw std::invalid_argument("support inference: target " + std::to_string(target) +
                                " is not one of the " + std::to_string(region_count) + " regions");
  }
}

}  // namespace

InferenceResult infer_hierarchical(PairClassifier& classifier, std::size_t region_count,
                                   RegionId target) {
  check_target(region_count, target);
  InferenceResult result;
  result.target = target;
  result.region_count = region_count;

  std::vector<std::vector<RegionId>> parents(region_count);
  std::vector<bool> queued(region_count, false);
  std::deque<RegionId> queue{target};
  queued[target] = true;
  // Marks the regions a dequeued object is not paired with; reset after each object.
  std::vector<bool> skip(region_count, false);

  while (!queue.empty()) {
    const RegionId x = queue.front();
    queue.pop_front();
    std::vector<RegionId> skipped{x};
    for (const RegionId p : parents[x]) {
      skipped.push_back(p);
      for (const RegionId g : parents[p]) skipped.push_back(g);
    }
    for (const RegionId s : skipped) skip[s] = true;

    for (RegionId r = 0; r < region_count; ++r) {
      if (skip[r]) continue;
      const PairResult answer = classifier.classify(r, x);
      ++result.classifier_calls;
      if (answer.type == SupportType::kNone) continue;
      result.relations.push_back(SupportRelation{x, r, answer.type, answer.probability});
      parents[r].push_back(x);
      if (!queued[r]) {
        queued[r] = true;
        queue.push_back(r);
      }
    }
    for (const RegionId s : skipped) skip[s] = false;
  }
  return result;
}

InferenceResult infer_all_pairs(PairClassifier& classifier, std::size_t region_count,
                                RegionId target) {
  check_target(region_count, target);
  InferenceResult result;
  result.target = target;
  result.region_count = region_count;
  for (RegionId a = 0; a < region_count; ++a) {
    for (RegionId b = 0; b < region_count; ++b) {
      if (a == b) continue;
      const PairResult answer = classifier.classify(a, b);
      ++result.classifier_calls;
      if (answer.type != SupportType::kNone) {
        result.relations.push_back(SupportRelation{b, a, answer.type, answer.probability});
      }
    }
  }
  return result;
}

}  // namespace unstack::support
