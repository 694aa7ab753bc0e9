// The structure classifier: features on synthetic geometry, matching, confusion matrices, training
// (deterministic, learns), model files (round trip, clear errors) and the committed model.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "test_frames.hpp"
#include "test_support.hpp"
#include "unstack/classify/region_features.hpp"
#include "unstack/classify/structure.hpp"
#include "unstack/classify/training.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/source.hpp"

namespace unstack::classify {
namespace {

using unstack::testing::TempDir;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t index_of(std::string_view name) {
  const auto& names = region_feature_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return i;
  }
  ADD_FAILURE() << "no feature " << name;
  return 0;
}

TEST(RegionFeatures, NamesAreUniqueAndCountMatches) {
  const auto& names = region_feature_names();
  const std::set<std::string_view> unique(names.begin(), names.end());
  EXPECT_EQ(unique.size(), kRegionFeatureCount);
  for (const auto n : names) EXPECT_FALSE(n.empty());
}

// Floor normals point up, wall normals sideways; the floor is the lowest surface and the table top
// lies at the scene's table height above it.
TEST(RegionFeatures, GeometryOfSyntheticFloorWallTable) {
  const LabelledFrame& f = frames(synth::Split::kTest).front();
  const std::vector<RegionFeatures> x = region_features(f.truth, f.truth_regions, f.depth, f.rgb);
  ASSERT_EQ(x.size(), f.truth_regions.size());
  const std::size_t up = index_of("normal_up"), top = index_of("height_top");
  bool saw_floor = false, saw_wall = false, saw_table = false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    for (const float v : x[i]) ASSERT_TRUE(std::isfinite(v));
    const synth::SceneObject& o = f.scene->object(f.truth_regions[i].id);
    if (f.truth_regions[i].pixels < 2000) continue;
    switch (o.structure) {
      case StructureClass::kFloor:
        saw_floor = true;
        EXPECT_GT(x[i][up], 0.9f);
        EXPECT_LT(std::abs(x[i][index_of("height_mean")]), 0.03f);
        break;
      case StructureClass::kWall:
        saw_wall = true;
        EXPECT_LT(x[i][index_of("normal_abs_up")], 0.2f);
        break;
      case StructureClass::kFurniture:
        saw_table = true;
        EXPECT_GT(x[i][up], 0.8f);
        EXPECT_NEAR(x[i][top], o.dims.z(), 0.05);  // the top above the floor
        break;
      default:
        break;
    }
  }
  EXPECT_TRUE(saw_floor);
  EXPECT_TRUE(saw_wall);
  EXPECT_TRUE(saw_table);
}

TEST(RegionFeatures, RejectsMismatchedSizes) {
  const LabelledFrame& f = frames(synth::Split::kTest).front();
  const LabelImage small = LabelImage::filled(10, 10, 1);
  const RegionFeatureExtractor e(f.depth, f.rgb);
  EXPECT_THROW((void)e.features(small, f.truth_regions), std::invalid_argument);
}

TEST(MatchToTruth, TakesTheMajorityLabelAboveTheShare) {
  // Region 1: 6 pixels of truth 5, 2 of truth 7 -> 5. Region 2: 2 of truth 7, 2 of nothing -> 0
  // (truth covers 50 %: at the threshold, matched). Region 3: 1 of 7, 3 unlabelled -> 0.
  const LabelImage seg(4, 4, {1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3});
  const LabelImage truth(4, 4, {5, 5, 5, 5, 5, 5, 7, 7, 7, 7, 0, 0, 7, 0, 0, 0});
  std::vector<Region> regions(3);
  regions[0].id = 1;
  regions[1].id = 2;
  regions[2].id = 3;
  const auto m = match_to_truth(seg, regions, truth, 0.5);
  EXPECT_EQ(m, (std::vector<std::uint16_t>{5, 7, 0}));
  EXPECT_EQ(match_to_truth(seg, regions, truth, 0.8), (std::vector<std::uint16_t>{0, 0, 0}));
}

TEST(ConfusionMatrix, CountsAndAccuracies) {
  ConfusionMatrix m({"a", "b", "c"});
  m.add(0, 0, 3);
  m.add(0, 1);
  m.add(1, 1, 2);
  EXPECT_EQ(m.total(), 6u);
  EXPECT_DOUBLE_EQ(m.accuracy(), 5.0 / 6.0);
  EXPECT_DOUBLE_EQ(m.class_accuracy(0), 0.75);
  EXPECT_TRUE(std::isnan(m.class_accuracy(2)));
  EXPECT_DOUBLE_EQ(m.balanced_accuracy(), 0.875);
  const std::string t = m.format("demo");
  EXPECT_NE(t.find("| a | 3 | 1 | 0 | 75.0 % |"), std::string::npos) << t;
  EXPECT_NE(t.find("overall accuracy 83.33 % of 6"), std::string::npos) << t;
}

StructureSamples samples_of(synth::Split split) {
  StructureSamples s;
  for (const LabelledFrame& f : frames(split)) structure_samples(f, &s, &s);
  return s;
}

// Trained on 12 training scenes, tested on 4 test scenes: far above chance (25 % balanced), and
// the same model file twice.
TEST(StructureClassifier, TrainingIsDeterministicAndLearns) {
  const StructureSamples train = samples_of(synth::Split::kTrain);
  const StructureSamples test = samples_of(synth::Split::kTest);
  ASSERT_GT(train.size(), 100u);
  ASSERT_GT(test.size(), 30u);
  StructureTrainingOptions o;
  o.iterations = 2000;
  const StructureClassifier a = StructureClassifier::train(train.features, train.labels, o);
  const StructureClassifier b = StructureClassifier::train(train.features, train.labels, o);
  TempDir dir;
  a.save(dir / "a.yml");
  b.save(dir / "b.yml");
  EXPECT_EQ(slurp(dir / "a.yml"), slurp(dir / "b.yml"));
  const ConfusionMatrix m = evaluate(a, test);
  EXPECT_GT(m.balanced_accuracy(), 0.8) << m.format("held out");
  EXPECT_GT(m.accuracy(), 0.85) << m.format("held out");

  // A different seed gives a different sample order, hence a different file.
  o.seed = 2;
  const StructureClassifier c = StructureClassifier::train(train.features, train.labels, o);
  c.save(dir / "c.yml");
  EXPECT_NE(slurp(dir / "a.yml"), slurp(dir / "c.yml"));

  // Round trip: the loaded model predicts exactly what the trained one does.
  const StructureClassifier loaded = StructureClassifier::load(dir / "a.yml");
  ASSERT_EQ(loaded.classes(), a.classes());
  for (std::size_t i = 0; i < test.size(); ++i) {
    const StructurePrediction p = a.predict(test.features[i]);
    const StructurePrediction q = loaded.predict(test.features[i]);
    EXPECT_EQ(p.cls, q.cls);
    EXPECT_NEAR(p.probability, q.probability, 1e-6);
    EXPECT_GE(p.probability, 0.0);
    EXPECT_LE(p.probability, 1.0);
  }
}

TEST(StructureClassifier, TrainingNeedsTwoClasses) {
  std::vector<RegionFeatures> x(3);
  const std::vector<StructureClass> y(3, StructureClass::kWall);
  EXPECT_THROW((void)StructureClassifier::train(x, y, {}), std::invalid_argument);
}

TEST(StructureClassifier, MissingModelFileIsAConfigErrorNamingIt) {
  TempDir dir;
  const auto path = dir / "nope.yml";
  try {
    (void)StructureClassifier::load(path);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), path.string());
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("model file not found"), std::string::npos);
    EXPECT_EQ(e.exit_code(), ExitCode::kConfig);
  }
}

TEST(StructureClassifier, CorruptModelFilesAreConfigErrorsNamingTheKey) {
  TempDir dir;
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const auto expect_key = [](const std::filesystem::path& p, const std::string& key) {
    try {
      (void)StructureClassifier::load(p);
      ADD_FAILURE() << "no error for " << p;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.path(), p.string());
      EXPECT_EQ(e.key(), key) << e.what();
    }
  };
  expect_key(write("garbage.yml", "\x01\x02 not yaml {{{ [[["), "");
  expect_key(write("other.yml", "%YAML:1.0\n---\nformat: something-else\nversion: 1\n"), "format");
  expect_key(
      write("version.yml", "%YAML:1.0\n---\nformat: unstack-structure-classifier\nversion: 99\n"),
      "version");
  // A real model with its features truncated.
  const StructureSamples train = samples_of(synth::Split::kTrain);
  StructureTrainingOptions o;
  o.iterations = 50;
  StructureClassifier::train(train.features, train.labels, o).save(dir / "good.yml");
  std::string text = slurp(dir / "good.yml");
  const auto pos = text.find("feature_count: 56");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 17, "feature_count: 12");
  expect_key(write("count.yml", text), "feature_count");
}

// The committed model (config/models/structure.yml) on the test split: the targets.
TEST(StructureClassifier, CommittedModelMeetsTheTargetsOnSyntheticTestScenes) {
  const StructureClassifier model = StructureClassifier::load(default_structure_model());
  StructureSamples gt, seg;
  for (const LabelledFrame& f : frames(synth::Split::kTest)) structure_samples(f, &gt, &seg);
  const ConfusionMatrix mg = evaluate(model, gt), ms = evaluate(model, seg);
  EXPECT_GE(mg.accuracy(), 0.97) << mg.format("ground truth");
  EXPECT_GE(ms.accuracy(), 0.90) << ms.format("segmented");
}

TEST(StructureClassifier, CommittedModelOnOsdScenes) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn");
  const StructureClassifier model = StructureClassifier::load(default_structure_model());
  auto rec = open_recording(unstack::testing::real_data("osd-learn").string());
  const Segmenter segmenter(rec->info().calibration);
  StructureSamples gt, seg;
  const std::set<int> held_out = {3, 19, 27, 35};  // odd scene numbers: not trained on
  int used = 0;
  for (std::size_t i = 0; i < rec->size(); ++i) {
    rec->seek(i);
    const auto f = rec->next();
    ASSERT_TRUE(f);
    if (held_out.count(osd_scene_number(*f)) == 0) continue;
    structure_samples(osd_frame(*f, segmenter), &gt, &seg);
    ++used;
  }
  ASSERT_EQ(used, 4);
  const ConfusionMatrix mg = evaluate(model, gt), ms = evaluate(model, seg);
  EXPECT_GE(mg.accuracy(), 0.97) << mg.format("ground truth");
  EXPECT_GE(ms.accuracy(), 0.90) << ms.format("segmented");
}

}  // namespace
}  // namespace unstack::classify
