// Support inference + planning on a 20-object scene (the budget for features +
// classification + planning is 2 ms; this measures the planning half with a table classifier).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "unstack/support/inference.hpp"
#include "unstack/support/order.hpp"

namespace {

using unstack::support::RegionId;
using unstack::support::SupportRelation;
using unstack::support::SupportType;

constexpr std::size_t kObjects = 20;

/// A fixed 20-object scene: the target (0) and 19 objects on four levels (5, 5, 5, 4), each on one
/// or two objects of the level below, some also on an object two levels down (multi-level), some
/// contained; seed fixed so every run plans the same scene.
std::vector<SupportRelation> scene() {
  std::mt19937 rng(42);
  std::vector<SupportRelation> rels;
  const auto level_of = [](RegionId id) { return id == 0 ? 0 : 1 + (id - 1) / 5; };
  const auto first_of = [](std::size_t level) -> RegionId {
    return level == 0 ? 0 : 1 + 5 * (level - 1);
  };
  const auto size_of = [](std::size_t level) -> RegionId {
    return level == 0 ? 1 : (level == 4 ? 4 : 5);
  };
  for (RegionId id = 1; id < kObjects; ++id) {
    const std::size_t level = level_of(id);
    const auto pick = [&](std::size_t l) {
      return first_of(l) + static_cast<RegionId>(rng() % size_of(l));
    };
    const SupportType type = (rng() % 5 == 0)   ? SupportType::kContain
                             : (rng() % 4 == 0) ? SupportType::kSide
                                                : SupportType::kBelow;
    const RegionId a = pick(level - 1);
    rels.push_back({a, id, type, 0.9});
    const RegionId b = pick(level - 1);
    if (b != a && rng() % 2 == 0) rels.push_back({b, id, SupportType::kBelow, 0.8});
    if (level >= 2 && rng() % 4 == 0)
      rels.push_back({pick(level - 2), id, SupportType::kBelow, 0.7});
  }
  return rels;
}

void BM_HierarchicalInferenceAndPlan(benchmark::State& state) {
  const auto rels = scene();
  unstack::support::TableClassifier table(kObjects, rels);
  for (auto _ : state) {
    const auto inference = unstack::support::infer_hierarchical(table, kObjects, 0);
    auto plan = unstack::support::plan_support_order(kObjects, 0, inference.relations);
    benchmark::DoNotOptimize(plan);
    state.counters["calls"] = static_cast<double>(inference.classifier_calls);
    state.counters["steps"] = static_cast<double>(plan.steps.size());
  }
}
BENCHMARK(BM_HierarchicalInferenceAndPlan);

void BM_AllPairsInferenceAndPlan(benchmark::State& state) {
  const auto rels = scene();
  unstack::support::TableClassifier table(kObjects, rels);
  for (auto _ : state) {
    const auto inference = unstack::support::infer_all_pairs(table, kObjects, 0);
    auto plan = unstack::support::plan_support_order(kObjects, 0, inference.relations);
    benchmark::DoNotOptimize(plan);
    state.counters["calls"] = static_cast<double>(inference.classifier_calls);
  }
}
BENCHMARK(BM_AllPairsInferenceAndPlan);

void BM_PlanOnly(benchmark::State& state) {
  const auto rels = scene();
  for (auto _ : state) {
    auto plan = unstack::support::plan_support_order(kObjects, 0, rels);
    benchmark::DoNotOptimize(plan);
  }
}
BENCHMARK(BM_PlanOnly);

}  // namespace
