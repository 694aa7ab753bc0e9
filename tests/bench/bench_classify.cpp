// The learned classifiers on one frame: structure classes of every region of a segmented VGA
// synthetic frame (features incl. SIFT, and the logistic regression alone), and the support network
// on every ordered pair of a 20-region scene (pair features + network, and the network alone).
// Uses the committed models (config/models/).
#include <benchmark/benchmark.h>

#include <stdexcept>

#include "unstack/classify/structure.hpp"
#include "unstack/classify/support_classifier.hpp"
#include "unstack/classify/training.hpp"
#include "unstack/support/inference.hpp"

namespace {

using namespace unstack;
using namespace unstack::classify;

struct Fixture {
  LabelledFrame frame;
  StructureClassifier structure;
  LearnedSupportModel support;
  support::Scene scene20;  ///< 20 regions of a segmented frame
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    const Segmenter segmenter(Calibration::nyu_default());
    // The first test-split scene whose segmentation has at least 20 regions.
    for (const std::uint64_t seed : split_seeds(synth::Split::kTest, 40)) {
      x.frame = synth_frame(seed, segmenter);
      if (x.frame.segmentation.regions.size() >= 20) break;
    }
    const Segmentation& s = x.frame.segmentation;
    if (s.regions.size() < 20) throw std::runtime_error("no test scene with 20 regions");
    std::vector<support::RegionSpec> specs;
    for (std::size_t i = 0; i < 20; ++i) specs.push_back({s.regions[i].id, s.regions[i].kind, {}});
    x.scene20 = support::build_scene(s.labels, x.frame.depth.cloud, x.frame.depth.normals,
                                     s.gravity, s.gravity_source, specs);
    x.structure = StructureClassifier::load(default_structure_model());
    x.support = LearnedSupportModel::load(default_support_model());
    return x;
  }();
  return f;
}

void BM_StructureClassesOfFrame(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    auto p = f.structure.predict(f.frame.segmentation, f.frame.depth, f.frame.rgb);
    benchmark::DoNotOptimize(p.data());
  }
  state.counters["regions"] = static_cast<double>(f.frame.segmentation.regions.size());
}
BENCHMARK(BM_StructureClassesOfFrame)->Unit(benchmark::kMillisecond);

void BM_StructureLogisticRegressionOnly(benchmark::State& state) {
  const Fixture& f = fixture();
  const auto x = region_features(f.frame.segmentation.labels, f.frame.segmentation.regions,
                                 f.frame.depth, f.frame.rgb);
  for (auto _ : state) {
    auto p = f.structure.predict(x);
    benchmark::DoNotOptimize(p.data());
  }
  state.counters["regions"] = static_cast<double>(x.size());
}
BENCHMARK(BM_StructureLogisticRegressionOnly)->Unit(benchmark::kMicrosecond);

// All 380 ordered pairs of the 20-region scene: pair features + network per pair.
void BM_SupportAllPairs20(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    LearnedSupportClassifier c(f.support, f.scene20);
    auto r = support::infer_all_pairs(c, f.scene20.size(), 0);
    benchmark::DoNotOptimize(r.relations.data());
  }
  state.counters["pairs"] = static_cast<double>(f.scene20.size() * (f.scene20.size() - 1));
}
BENCHMARK(BM_SupportAllPairs20)->Unit(benchmark::kMicrosecond);

void BM_SupportNetworkOnly380(benchmark::State& state) {
  const Fixture& f = fixture();
  std::vector<support::PairFeatures> x;
  for (support::RegionId a = 0; a < f.scene20.size(); ++a) {
    for (support::RegionId b = 0; b < f.scene20.size(); ++b) {
      if (a != b) x.push_back(support::pair_features(f.scene20, a, b));
    }
  }
  for (auto _ : state) {
    for (const auto& v : x) benchmark::DoNotOptimize(f.support.predict(v));
  }
  state.counters["pairs"] = static_cast<double>(x.size());
}
BENCHMARK(BM_SupportNetworkOnly380)->Unit(benchmark::kMicrosecond);

}  // namespace
