// The learned edge veto's model (unstack/segment/edge_model.hpp) and `unstack train-edges`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/segment/edge_model.hpp"

namespace unstack {
namespace {

/// Two classes that differ in contact (feature 2) and in the one-plane RMS ratio (feature 8),
/// the rest noise: fixed seed.
void two_classes(std::vector<EdgeFeatures>& f, std::vector<std::uint8_t>& same) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 400; ++i) {
    const bool one = i % 2 == 0;
    EdgeFeatures x{};
    for (float& v : x) v = u(rng);
    x[2] = one ? 0.9f + 0.1f * u(rng) : 0.3f * u(rng);
    x[8] = one ? 0.5f * u(rng) : 2.0f + u(rng);
    f.push_back(x);
    same.push_back(one ? 1 : 0);
  }
}

TEST(EdgeModel, TrainingIsDeterministicAndSeparatesTwoClasses) {
  std::vector<EdgeFeatures> f;
  std::vector<std::uint8_t> same;
  two_classes(f, same);
  const EdgeModelTraining small{10, 4, 5};
  const auto a = EdgeModel::train(f, same, small);
  const auto b = EdgeModel::train(f, same, small);
  const std::vector<float> pa = a->predict(f), pb = b->predict(f);
  ASSERT_EQ(pa.size(), f.size());
  EXPECT_EQ(pa, pb);
  // Every sample on its side of 0.5 (ten trees of depth 4, each split drawn from a random
  // subset of the features, most of them noise here).
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (same[i]) {
      EXPECT_GT(pa[i], 0.5f) << i;
    } else {
      EXPECT_LT(pa[i], 0.5f) << i;
    }
  }
  // Saved and loaded, it predicts the same.
  testing::TempDir dir;
  a->save(dir / "m.yml.gz");
  EXPECT_EQ(EdgeModel::load(dir / "m.yml.gz")->predict(f), pa);
}

TEST(EdgeModel, OneClassOrNoSamplesAreRefused) {
  std::vector<EdgeFeatures> f(10, EdgeFeatures{});
  EXPECT_THROW((void)EdgeModel::train(f, std::vector<std::uint8_t>(10, 1)), std::invalid_argument);
  EXPECT_THROW((void)EdgeModel::train({}, {}), std::invalid_argument);
  EXPECT_THROW((void)EdgeModel::train(f, std::vector<std::uint8_t>(3, 1)), std::invalid_argument);
}

TEST(EdgeModel, AMissingOrUnreadableFileIsAConfigErrorNamingIt) {
  testing::TempDir dir;
  const auto missing = dir / "missing.yml.gz";
  try {
    (void)EdgeModel::load(missing);
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), missing.string());
  }
  const auto junk = dir / "junk.yml";
  std::ofstream(junk) << "%YAML:1.0\nnot_a_model: 3\n";
  try {
    (void)EdgeModel::load(junk);
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), junk.string());
  }
}

TEST(EdgeModel, TheCommittedModelReadsThisBuildsFeatures) {
  const auto model = load_edge_model();
  ASSERT_TRUE(model);
  EXPECT_EQ(model.get(), load_edge_model().get());  // loaded once
  const std::vector<float> p = model->predict({EdgeFeatures{}, EdgeFeatures{}});
  ASSERT_EQ(p.size(), 2u);
  for (const float v : p) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
}

TEST(CmdTrainEdges, WritesAModelTheSegmentCommandReads) {
  testing::TempDir dir;
  const auto model = dir / "edges.yml.gz";
  const auto r = testing::run_unstack("train-edges --scenes 2 --trees 3 --out " + model.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 scenes (synth:1001 ... 1002"), std::string::npos) << r.output;
  EXPECT_NO_THROW((void)EdgeModel::load(model));
  const auto seg = testing::run_unstack("segment synth:1 --out " + (dir / "seg").string() +
                                        " --no-structure --edge-model " + model.string());
  EXPECT_EQ(seg.exit_code, 0) << seg.output;
}

TEST(CmdTrainEdges, AMissingEdgeModelIsABadConfigNamingTheFile) {
  testing::TempDir dir;
  const auto missing = (dir / "nope.yml.gz").string();
  const auto r = testing::run_unstack("segment synth:1 --out " + (dir / "seg").string() +
                                      " --no-structure --edge-model " + missing);
  EXPECT_EQ(r.exit_code, 4) << r.output;  // like a missing structure.yml
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "seg")) << "output written before the model loaded";
  const auto bad = testing::run_unstack("train-edges --scenes 0");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
}

}  // namespace
}  // namespace unstack
