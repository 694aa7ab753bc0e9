// The geometric support model's support-class accuracy on ground-truth regions of synthetic
// scenes (train and test splits). Every ordered pair of visible regions is classified and
// compared with the construction record. UNSTACK_GEOMETRIC_EVAL_SCENES=N sets the number of
// scenes per split (default 4, the figures in docs/FEATURES.md use 40);
// UNSTACK_GEOMETRIC_EVAL_SKIP=K skips the first K scenes of each split (scenes never looked at).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "unstack/support/geometric.hpp"
#include "unstack/support/synth_scene.hpp"

namespace unstack::support {
namespace {

struct Confusion {
  std::array<std::array<std::size_t, 4>, 4> m{};  // [truth][predicted]
  [[nodiscard]] std::size_t total() const {
    std::size_t t = 0;
    for (const auto& r : m)
      for (const auto v : r) t += v;
    return t;
  }
  [[nodiscard]] double accuracy() const {
    std::size_t c = 0;
    for (std::size_t k = 0; k < 4; ++k) c += m[k][k];
    return total() ? static_cast<double>(c) / static_cast<double>(total()) : 0.0;
  }
  [[nodiscard]] double recall(std::size_t k) const {
    std::size_t t = 0;
    for (const auto v : m[k]) t += v;
    return t ? static_cast<double>(m[k][k]) / static_cast<double>(t) : 0.0;
  }
  [[nodiscard]] std::size_t count(std::size_t k) const {
    std::size_t t = 0;
    for (const auto v : m[k]) t += v;
    return t;
  }
  /// Accuracy over the pairs with a support (truth != none).
  [[nodiscard]] double support_accuracy() const {
    std::size_t c = 0, t = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      c += m[k][k];
      t += count(k);
    }
    return t ? static_cast<double>(c) / static_cast<double>(t) : 0.0;
  }
};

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
  return kinds[(seed + seed / 10) % 4];  // every kind in every split
}

Confusion evaluate(synth::Split split, std::size_t skip, std::size_t scenes) {
  Confusion c;
  std::size_t seen = 0;
  for (std::uint64_t seed = 0; seen < skip + scenes; ++seed) {
    if (synth::split_of_seed(seed) != split) continue;
    if (seen++ < skip) continue;
    const SynthSupportSample s = synth_support_sample(seed, kind_of(seed));
    GeometricSupportModel model(s.regions);
    const std::size_t n = s.regions.size();
    for (RegionId a = 0; a < n; ++a) {
      for (RegionId b = 0; b < n; ++b) {
        if (a == b) continue;
        const auto truth = class_index(s.truth[a * n + b]);
        const auto predicted = class_index(model.classify(a, b).type);
        ++c.m[truth][predicted];
      }
    }
  }
  return c;
}

void print(const char* name, const Confusion& c) {
  std::printf(
      "geometric model, %s split: %zu ordered pairs, accuracy %.4f, accuracy on supported "
      "pairs %.4f\n",
      name, c.total(), c.accuracy(), c.support_accuracy());
  const char* names[4] = {"below", "side", "contain", "none"};
  std::printf("  truth \\ predicted   below    side contain    none   recall\n");
  for (std::size_t k = 0; k < 4; ++k) {
    std::printf("  %-18s %7zu %7zu %7zu %7zu   %.4f\n", names[k], c.m[k][0], c.m[k][1], c.m[k][2],
                c.m[k][3], c.recall(k));
  }
}

// Floors well below the measured figures (docs/FEATURES.md), so a regression fails.
TEST(SupportGeometricSynth, AccuracyOnGroundTruthRegions) {
  const std::size_t n = std::max<std::size_t>(1, env_count("UNSTACK_GEOMETRIC_EVAL_SCENES", 4));
  const std::size_t skip = env_count("UNSTACK_GEOMETRIC_EVAL_SKIP", 0);
  const Confusion train = evaluate(synth::Split::kTrain, skip, n);
  const Confusion test = evaluate(synth::Split::kTest, skip, n);
  print("train", train);
  print("test", test);
  for (const Confusion* c : {&train, &test}) {
    EXPECT_GT(c->accuracy(), 0.9);
    EXPECT_GT(c->recall(class_index(SupportType::kBelow)), 0.6);
    EXPECT_GT(c->recall(class_index(SupportType::kNone)), 0.9);
  }
}

}  // namespace
}  // namespace unstack::support
