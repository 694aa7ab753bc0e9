// Pair features and the geometric model on a 20-object scene (docs/FEATURES.md, "Speed").
//
// The scene: a table, a 4 x 4 grid of boxes and 4 boxes stacked on grid boxes (20 objects, 21
// regions), ray-cast at 640 x 480 by the test fixture; plus building that scene.
#include <benchmark/benchmark.h>

#include "../unit/support/test_scene_fixtures.hpp"
#include "unstack/support/features.hpp"
#include "unstack/support/geometric.hpp"
#include "unstack/support/inference.hpp"

namespace {

using namespace unstack::support;

const testing::ToyWorld& world20() {
  static const testing::ToyWorld w = [] {
    testing::ToyWorld t;
    std::uint16_t label = 2;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) {
        const double x = -0.36 + 0.24 * i, y = -0.3 + 0.2 * j, h = 0.06 + 0.02 * ((i + j) % 3);
        t.box(label++, {x - 0.06, y - 0.05, 0}, {x + 0.06, y + 0.05, h});
        if ((i + j) % 4 == 0 && label < 22) {  // 4 stacked boxes
          t.box(label++, {x - 0.03, y - 0.03, h}, {x + 0.03, y + 0.03, h + 0.05});
        }
      }
    }
    return t;
  }();
  return w;
}

const Scene& scene20() {
  static const Scene s = [] {
    const auto& w = world20();
    return w.scene(w.render({0, -1.0, 1.1}, {0, 0, 0.03}, 8.0 / 3.0));
  }();
  return s;
}

void BM_PairFeaturesAllPairs(benchmark::State& state) {
  const Scene& s = scene20();
  for (auto _ : state) {
    for (RegionId a = 0; a < s.size(); ++a) {
      for (RegionId b = 0; b < s.size(); ++b) {
        if (a != b) benchmark::DoNotOptimize(pair_features(s, a, b));
      }
    }
  }
  state.counters["regions"] = static_cast<double>(s.size());
  state.counters["pairs"] = static_cast<double>(s.size() * (s.size() - 1));
}
BENCHMARK(BM_PairFeaturesAllPairs)->Unit(benchmark::kMicrosecond);

void BM_GeometricAllPairs(benchmark::State& state) {
  const Scene& s = scene20();
  for (auto _ : state) {
    GeometricSupportModel m(s);
    for (RegionId a = 0; a < s.size(); ++a) {
      for (RegionId b = 0; b < s.size(); ++b) {
        if (a != b) benchmark::DoNotOptimize(m.classify(a, b));
      }
    }
  }
}
BENCHMARK(BM_GeometricAllPairs)->Unit(benchmark::kMicrosecond);

/// Hierarchical inference from a grid box with a box on it, the geometric model classifying
/// (features included): the per-plan cost of features + classification.
void BM_GeometricHierarchical(benchmark::State& state) {
  const Scene& s = scene20();
  std::size_t calls = 0;
  for (auto _ : state) {
    GeometricSupportModel m(s);
    const InferenceResult r = infer_hierarchical(m, s.size(), 1);
    calls = r.classifier_calls;
    benchmark::DoNotOptimize(r);
  }
  state.counters["calls"] = static_cast<double>(calls);
}
BENCHMARK(BM_GeometricHierarchical)->Unit(benchmark::kMicrosecond);

void BM_BuildScene640x480(benchmark::State& state) {
  const auto& w = world20();
  const auto view = w.render({0, -1.0, 1.1}, {0, 0, 0.03}, 8.0 / 3.0);
  for (auto _ : state) benchmark::DoNotOptimize(w.scene(view));
  state.counters["width"] = view.labels.width();
}
BENCHMARK(BM_BuildScene640x480)->Unit(benchmark::kMillisecond);

}  // namespace
