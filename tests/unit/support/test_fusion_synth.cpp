// Which support model wins where: the learned network (config/models/support.yml), the geometric
// model and their fusion (product and average), on every ordered pair of ground-truth regions of
// synthetic scenes of the train and test splits. UNSTACK_FUSION_EVAL_SCENES=N scenes per split
// (default 4; docs/FEATURES.md uses 40), UNSTACK_FUSION_EVAL_SKIP=K skips the first K.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "unstack/classify/support_classifier.hpp"
#include "unstack/support/fusion.hpp"
#include "unstack/support/synth_scene.hpp"

namespace unstack::support {
namespace {

using Matrix = std::array<std::array<std::size_t, 4>, 4>;  // [truth][predicted]

std::size_t env_count(const char* name, std::size_t fallback) {
  if (const char* e = std::getenv(name)) {
    const long v = std::strtol(e, nullptr, 10);
    if (v >= 0) return static_cast<std::size_t>(v);
  }
  return fallback;
}

synth::SceneKind kind_of(std::uint64_t seed) {
  constexpr std::array<synth::SceneKind, 4> kinds{synth::SceneKind::kStack, synth::SceneKind::kSide,
                                                  synth::SceneKind::kContain,
                                                  synth::SceneKind::kMixed};
  return kinds[(seed + seed / 10) % 4];
}

/// The fusion weights: the defaults of FusionConfig, or UNSTACK_FUSION_WG (geometric weight) and
/// UNSTACK_FUSION_FLOOR (geometric floor) to compare settings.
FusionConfig fusion_config(FusionConfig::Rule rule) {
  FusionConfig c;
  c.rule = rule;
  if (const char* e = std::getenv("UNSTACK_FUSION_WG"))
    c.geometric_weight = std::strtod(e, nullptr);
  if (const char* e = std::getenv("UNSTACK_FUSION_FLOOR"))
    c.geometric_floor = std::strtod(e, nullptr);
  return c;
}

constexpr std::array<const char*, 4> kModels{"learned", "geometric", "fused-product",
                                             "fused-average"};

std::array<Matrix, 4> evaluate(const classify::LearnedSupportModel& net, synth::Split split,
                               std::size_t skip, std::size_t scenes) {
  std::array<Matrix, 4> m{};
  std::size_t seen = 0;
  for (std::uint64_t seed = 0; seen < skip + scenes; ++seed) {
    if (synth::split_of_seed(seed) != split) continue;
    if (seen++ < skip) continue;
    const SynthSupportSample s = synth_support_sample(seed, kind_of(seed));
    GeometricSupportModel geo(s.regions);
    FunctionPairClassifier learned([&](RegionId a, RegionId b) {
      return normalised(net.outputs(pair_features(s.regions, a, b)));
    });
    FusedSupportClassifier product(learned, geo, fusion_config(FusionConfig::Rule::kProduct));
    const FusionConfig avg_cfg = fusion_config(FusionConfig::Rule::kAverage);
    FusedSupportClassifier average(learned, geo, avg_cfg);
    std::array<ProbabilisticPairClassifier*, 4> models{&learned, &geo, &product, &average};
    const std::size_t n = s.regions.size();
    for (RegionId a = 0; a < n; ++a) {
      for (RegionId b = 0; b < n; ++b) {
        if (a == b) continue;
        const auto t = class_index(s.truth[a * n + b]);
        for (std::size_t k = 0; k < models.size(); ++k) {
          ++m[k][t][class_index(models[k]->classify(a, b).type)];
        }
      }
    }
  }
  return m;
}

double recall(const Matrix& m, std::size_t k) {
  std::size_t t = 0;
  for (const auto v : m[k]) t += v;
  return t ? static_cast<double>(m[k][k]) / static_cast<double>(t) : 0.0;
}
double accuracy(const Matrix& m) {
  std::size_t c = 0, t = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    c += m[i][i];
    for (const auto v : m[i]) t += v;
  }
  return t ? static_cast<double>(c) / static_cast<double>(t) : 0.0;
}
double support_accuracy(const Matrix& m) {
  std::size_t c = 0, t = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    c += m[i][i];
    for (const auto v : m[i]) t += v;
  }
  return t ? static_cast<double>(c) / static_cast<double>(t) : 0.0;
}

TEST(SupportFusionSynth, LearnedGeometricAndFusedOnGroundTruthRegions) {
  const auto path = classify::default_support_model();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no trained support model at " << path;
  const auto net = classify::LearnedSupportModel::load(path);
  const std::size_t n = std::max<std::size_t>(1, env_count("UNSTACK_FUSION_EVAL_SCENES", 4));
  const std::size_t skip = env_count("UNSTACK_FUSION_EVAL_SKIP", 0);
  const bool train_only = std::getenv("UNSTACK_FUSION_TRAIN_ONLY") != nullptr;
  for (const auto split : {synth::Split::kTrain, synth::Split::kTest}) {
    if (train_only && split == synth::Split::kTest) continue;
    const auto m = evaluate(net, split, skip, n);
    std::printf("%s split, %zu scenes from scene %zu:\n", synth::to_string(split), n, skip);
    std::printf("  model           accuracy  supported   below    side contain    none\n");
    for (std::size_t k = 0; k < m.size(); ++k) {
      std::printf("  %-15s %8.4f %10.4f %7.4f %7.4f %7.4f %7.4f\n", kModels[k], accuracy(m[k]),
                  support_accuracy(m[k]), recall(m[k], 0), recall(m[k], 1), recall(m[k], 2),
                  recall(m[k], 3));
    }
    for (std::size_t k = 0; k < m.size(); ++k) EXPECT_GT(accuracy(m[k]), 0.8) << kModels[k];
  }
}

}  // namespace
}  // namespace unstack::support
