// Features + classification + planning for one frame: plan_scene() over the ground-truth regions
// of synthetic scenes (frames rendered and depth-processed once, outside the timed loop), with the
// geometric model on one scene, and with every support model on a 20-object scene (issue 5's
// "under 2 ms"). docs/EVAL.md reports the figures.
#include <benchmark/benchmark.h>

#include <vector>

#include "unstack/classify/support_classifier.hpp"
#include "unstack/classify/support_model.hpp"
#include "unstack/plan/scene_plan.hpp"
#include "unstack/support/geometric.hpp"
#include "unstack/support/synth_scene.hpp"
#include "unstack/synth/ground_truth.hpp"

namespace {

using namespace unstack;

const support::SynthSupportSample& sample() {
  static const support::SynthSupportSample s =
      support::synth_support_sample(9, synth::SceneKind::kMixed);
  return s;
}

/// The graspable region with the most objects on it (by the ground truth).
std::uint16_t busiest_target(const support::SynthSupportSample& s) {
  std::uint16_t best = 0;
  std::size_t most = 0;
  for (const auto& r : s.regions.regions) {
    if (!plan::takes_part(r)) continue;
    const auto p = synth::support_plan(s.scene.active_links(), r.label);
    if (best == 0 || p.removal_order.size() > most) {
      best = r.label;
      most = p.removal_order.size();
    }
  }
  return best;
}

void BM_PlanGeometric(benchmark::State& state) {
  const auto& s = sample();
  const std::uint16_t target = busiest_target(s);
  plan::PlanOptions opt;
  opt.inference = state.range(0) ? plan::Inference::kAllPairs : plan::Inference::kHierarchical;
  std::size_t parts = 0;
  for (const auto& r : s.regions.regions) parts += plan::takes_part(r);
  for (auto _ : state) {
    support::GeometricSupportModel model(s.regions);
    benchmark::DoNotOptimize(plan::plan_scene(s.regions, target, model, opt));
  }
  state.counters["regions"] = static_cast<double>(s.regions.size());
  state.counters["objects"] = static_cast<double>(parts);
}
BENCHMARK(BM_PlanGeometric)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

/// Synthetic test scenes (mixed kind, seeds 9, 19, ...) side by side until they hold 20 objects
/// that take part in planning (the last scene's surplus dropped), as `unstack eval --scaling`
/// composes them; the target is the first scene's busiest object.
struct Composed {
  support::Scene scene;
  std::uint16_t target = 0;
};
const Composed& twenty_objects() {
  static const Composed c = [] {
    std::vector<support::SynthSupportSample> pool;
    std::size_t have = 0;
    for (std::uint64_t seed = 9; have < 20; seed += 10) {
      pool.push_back(support::synth_support_sample(seed, synth::SceneKind::kMixed));
      for (const auto& r : pool.back().regions.regions) have += plan::takes_part(r);
    }
    std::vector<const support::Scene*> parts;
    for (const auto& p : pool) parts.push_back(&p.regions);
    const support::Scene all = support::compose_side_by_side(parts, 3.0);
    std::vector<support::RegionId> keep;
    std::size_t objects = 0;
    for (support::RegionId i = 0; i < all.size(); ++i) {
      const bool part = plan::takes_part(all.region(i));
      if (!part || objects < 20) keep.push_back(i);
      objects += part;
    }
    return Composed{support::subset(all, keep), busiest_target(pool.front())};
  }();
  return c;
}

/// Arg 0: model (0 geometric, 1 learned, 2 fused); arg 1: 0 hierarchical, 1 all pairs. Every
/// iteration builds the model over the scene and plans: pair features, classification, inference,
/// tree, order and the physical check.
void BM_Plan20Objects(benchmark::State& state) {
  const Composed& c = twenty_objects();
  static const classify::LearnedSupportModel net =
      classify::LearnedSupportModel::load(classify::default_support_model());
  const auto kind = static_cast<classify::SupportModelKind>(state.range(0));
  plan::PlanOptions opt;
  opt.inference = state.range(1) ? plan::Inference::kAllPairs : plan::Inference::kHierarchical;
  std::size_t calls = 0, order = 0, parts = 0;
  plan::PlanTimings sum;
  for (auto _ : state) {
    classify::SceneSupportModel model(c.scene, kind, &net);
    const plan::FramePlan p = plan::plan_scene(c.scene, c.target, model.classifier(), opt);
    calls = p.classifier_calls;
    order = p.order.size();
    sum.classify_ms += p.timings.classify_ms;
    sum.check_ms += p.timings.check_ms;
    sum.total_ms += p.timings.total_ms;
    benchmark::DoNotOptimize(p);
  }
  const auto per = [&](double ms) { return ms / static_cast<double>(state.iterations()); };
  state.counters["classify_ms"] = per(sum.classify_ms);
  state.counters["check_ms"] = per(sum.check_ms);
  state.counters["plan_total_ms"] = per(sum.total_ms);
  for (const auto& r : c.scene.regions) parts += plan::takes_part(r);
  state.SetLabel(std::string(classify::to_string(kind)) +
                 (state.range(1) ? " all-pairs" : " hierarchical"));
  state.counters["objects"] = static_cast<double>(parts);
  state.counters["regions"] = static_cast<double>(c.scene.size());
  state.counters["calls"] = static_cast<double>(calls);
  state.counters["order"] = static_cast<double>(order);
}
BENCHMARK(BM_Plan20Objects)
    ->ArgsProduct({{0, 1, 2}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
