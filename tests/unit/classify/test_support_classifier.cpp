// The learned support classifier: ground-truth pair labels, training (deterministic, learns well
// above chance despite the imbalance), the PairClassifier adapter, model files.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_frames.hpp"
#include "test_support.hpp"
#include "unstack/classify/support_classifier.hpp"
#include "unstack/classify/support_model.hpp"
#include "unstack/core/error.hpp"
#include "unstack/support/inference.hpp"

namespace unstack::classify {
namespace {

using support::SupportType;
using unstack::testing::TempDir;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

SupportSamples pairs_of(synth::Split split, bool segmented) {
  SupportSamples s;
  for (const LabelledFrame& f : frames(split)) {
    support_samples(f, segmented ? nullptr : &s, segmented ? &s : nullptr);
  }
  return s;
}

// Every ground-truth link of a scene appears as a labelled pair, the rest are "none".
TEST(SupportSamples, GroundTruthPairsCarryTheSceneLinks) {
  const LabelledFrame& f = frames(synth::Split::kTest).front();
  SupportSamples gt;
  support_samples(f, &gt, nullptr);
  const std::size_t n = f.truth_regions.size();
  ASSERT_EQ(gt.size(), n * (n - 1));
  std::size_t links = 0;
  for (const auto& l : f.scene->active_links()) {
    // Both ends visible in the frame.
    bool a = false, b = false;
    for (const Region& r : f.truth_regions) {
      a = a || r.id == l.supported;
      b = b || r.id == l.supporter;
    }
    links += (a && b) ? 1 : 0;
  }
  std::size_t labelled = 0;
  for (const SupportType t : gt.labels) labelled += t != SupportType::kNone ? 1 : 0;
  EXPECT_EQ(labelled, links);
  EXPECT_GT(links, 3u);
}

TEST(LearnedSupportModel, TrainingIsDeterministicAndLearns) {
  SupportSamples train = pairs_of(synth::Split::kTrain, false);
  train.append(pairs_of(synth::Split::kTrain, true));
  const SupportSamples test = pairs_of(synth::Split::kTest, false);
  SupportTrainingOptions o;
  o.updates = 3000;
  const LearnedSupportModel a = LearnedSupportModel::train(train, o);
  const LearnedSupportModel b = LearnedSupportModel::train(train, o);
  TempDir dir;
  a.save(dir / "a.yml");
  b.save(dir / "b.yml");
  EXPECT_EQ(slurp(dir / "a.yml"), slurp(dir / "b.yml"));
  const ConfusionMatrix m = evaluate(a, test);
  const std::string table = m.format("held out");
  EXPECT_GT(m.class_accuracy(static_cast<std::size_t>(SupportType::kBelow)), 0.7) << table;
  EXPECT_GT(m.class_accuracy(static_cast<std::size_t>(SupportType::kNone)), 0.85) << table;
  // Chance is 0.25; side and contain have only a handful of pairs in 12 training scenes.
  EXPECT_GT(m.balanced_accuracy(), 0.45) << table;

  const LearnedSupportModel loaded = LearnedSupportModel::load(dir / "a.yml");
  for (std::size_t i = 0; i < test.size(); i += 7) {
    const auto p = a.outputs(test.features[i]);
    const auto q = loaded.outputs(test.features[i]);
    for (std::size_t k = 0; k < kSupportClassCount; ++k) EXPECT_DOUBLE_EQ(p[k], q[k]);
  }
}

TEST(LearnedSupportClassifier, ClassifiesScenePairsThroughThePairFeatures) {
  SupportSamples train = pairs_of(synth::Split::kTrain, false);
  SupportTrainingOptions o;
  o.updates = 500;
  const LearnedSupportModel model = LearnedSupportModel::train(train, o);
  const LabelledFrame& f = frames(synth::Split::kTest).front();
  const support::Scene scene = truth_scene(f);
  LearnedSupportClassifier c(model, scene);
  const support::PairResult r = c.classify(1, 0);
  EXPECT_EQ(r, model.predict(support::pair_features(scene, 1, 0)));
  EXPECT_EQ(c.calls(), 1u);
  const auto rels = support::infer_all_pairs(c, scene.size(), 0);
  EXPECT_EQ(c.calls(), 1 + scene.size() * (scene.size() - 1));
  EXPECT_EQ(rels.classifier_calls, scene.size() * (scene.size() - 1));
}

TEST(LearnedSupportModel, MissingAndCorruptModelFilesAreConfigErrors) {
  TempDir dir;
  EXPECT_THROW((void)LearnedSupportModel::load(dir / "none.yml"), ConfigError);
  std::ofstream(dir / "s.yml") << "%YAML:1.0\n---\nformat: unstack-structure-classifier\n";
  try {
    (void)LearnedSupportModel::load(dir / "s.yml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "format");
    EXPECT_NE(std::string(e.what()).find((dir / "s.yml").string()), std::string::npos);
  }
}

TEST(LearnedSupportModel, CommittedModelLoads) {
  const LearnedSupportModel m = LearnedSupportModel::load(default_support_model());
  EXPECT_FALSE(m.empty());
}

// The support model by kind, over one scene: the geometric model needs no network; learned and
// fused do; the learned model answers with the network's normalised outputs and the fusion with
// something in between, as distributions.
TEST(SceneSupportModel, BuildsEachKindOverAScene) {
  EXPECT_EQ(parse_support_model("learned"), SupportModelKind::kLearned);
  EXPECT_EQ(to_string(parse_support_model("fused")), "fused");
  EXPECT_EQ(to_string(SupportModelKind::kGeometric), "geometric");
  EXPECT_THROW((void)parse_support_model("svm"), std::invalid_argument);
  const LabelledFrame& f = frames(synth::Split::kTest).front();
  const support::Scene scene = truth_scene(f);
  ASSERT_GE(scene.size(), 3U);
  EXPECT_THROW(SceneSupportModel(scene, SupportModelKind::kFused, nullptr), std::invalid_argument);
  const LearnedSupportModel net = LearnedSupportModel::load(default_support_model());
  SceneSupportModel geometric(scene, SupportModelKind::kGeometric, nullptr);
  SceneSupportModel learned(scene, SupportModelKind::kLearned, &net);
  SceneSupportModel fused(scene, SupportModelKind::kFused, &net);
  EXPECT_EQ(fused.kind(), SupportModelKind::kFused);
  std::size_t learned_differs = 0;
  for (support::RegionId a = 0; a < scene.size(); ++a) {
    for (support::RegionId b = 0; b < scene.size(); ++b) {
      if (a == b) continue;
      const auto pl = learned.classifier().distribution(a, b);
      const auto expected = support::normalised(net.outputs(support::pair_features(scene, a, b)));
      for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(pl[k], expected[k], 1e-12);
      const auto pg = geometric.classifier().distribution(a, b);
      const auto pf = fused.classifier().distribution(a, b);
      EXPECT_NEAR(pf[0] + pf[1] + pf[2] + pf[3], 1.0, 1e-9);
      learned_differs += std::abs(pl[3] - pg[3]) > 1e-6;
    }
  }
  EXPECT_GT(learned_differs, 0U);
}

}  // namespace
}  // namespace unstack::classify
