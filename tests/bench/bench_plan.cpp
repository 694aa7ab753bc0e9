// Features + classification + planning for one frame: plan_scene() with the geometric model over
// the ground-truth regions of synthetic scenes (frame rendered and depth-processed once, outside the
// timed loop). docs/EVAL.md reports the figures.
#include <benchmark/benchmark.h>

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

}  // namespace
