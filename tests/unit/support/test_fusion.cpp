// Fusion of a (stub) learned classifier with the geometric model on hand-built scenes.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numeric>

#include "test_scene_fixtures.hpp"
#include "unstack/support/fusion.hpp"

namespace unstack::support {
namespace {

using testing::ToyWorld;

/// Answers a fixed distribution per pair (default: certain none); counts its calls.
class StubLearned final : public ProbabilisticPairClassifier {
 public:
  std::map<std::pair<RegionId, RegionId>, SupportDistribution> answers;
  std::size_t calls = 0;
  SupportDistribution distribution(RegionId a, RegionId b) override {
    ++calls;
    const auto it = answers.find({a, b});
    return it == answers.end() ? SupportDistribution{0, 0, 0, 1} : it->second;
  }
};

Scene box_on_box() {
  ToyWorld w;
  w.box(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.1}).box(3, {-0.05, -0.05, 0.1}, {0.05, 0.05, 0.16});
  return w.scene();
}

// The learned model hesitates between side and below; the geometry is sure it is below.
TEST(SupportFusion, GeometryResolvesAnUncertainLearnedAnswer) {
  const Scene s = box_on_box();
  StubLearned learned;
  learned.answers[{2, 1}] = {0.35, 0.45, 0.0, 0.2};
  GeometricSupportModel geo(s);
  FusedSupportClassifier fused(learned, geo);
  EXPECT_EQ(learned.classify(2, 1).type, SupportType::kSide);
  const PairResult r = fused.classify(2, 1);
  EXPECT_EQ(r.type, SupportType::kBelow);
  EXPECT_GT(r.probability, 0.5);
  const auto p = fused.distribution(2, 1);
  EXPECT_NEAR(std::accumulate(p.begin(), p.end(), 0.0), 1.0, 1e-12);
}

// The product rule, computed by hand from the two distributions.
TEST(SupportFusion, ProductRuleIsTheNormalisedWeightedProduct) {
  const Scene s = box_on_box();
  StubLearned learned;
  const SupportDistribution pl{0.5, 0.2, 0.1, 0.2};
  learned.answers[{2, 1}] = pl;
  GeometricSupportModel geo(s);
  FusionConfig cfg;
  cfg.learned_weight = 0.5;
  cfg.geometric_weight = 2.0;
  cfg.veto = false;
  FusedSupportClassifier fused(learned, geo, cfg);
  const SupportDistribution pg = geo.distribution(2, 1);
  SupportDistribution expect{};
  double sum = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    expect[k] = std::pow(pl[k], 0.5) * std::pow(std::max(pg[k], cfg.geometric_floor), 2.0);
    sum += expect[k];
  }
  const auto p = fused.distribution(2, 1);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(p[k], expect[k] / sum, 1e-12) << k;
}

TEST(SupportFusion, AverageRuleIsTheNormalisedWeightedSum) {
  const Scene s = box_on_box();
  StubLearned learned;
  const SupportDistribution pl{0.1, 0.6, 0.1, 0.2};
  learned.answers[{1, 2}] = pl;
  GeometricSupportModel geo(s);
  FusionConfig cfg;
  cfg.rule = FusionConfig::Rule::kAverage;
  cfg.learned_weight = 3.0;
  cfg.geometric_weight = 1.0;
  cfg.veto = false;
  FusedSupportClassifier fused(learned, geo, cfg);
  const SupportDistribution pg = geo.distribution(1, 2);
  const auto p = fused.distribution(1, 2);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(p[k], (3 * pl[k] + pg[k]) / 4.0, 1e-12) << k;
}

// A confident learned "below" between two boxes 20 cm apart is physically impossible: vetoed.
TEST(SupportFusion, GeometricVetoRulesOutSupportWithoutContact) {
  ToyWorld w;
  w.box(2, {-0.2, -0.05, 0}, {-0.1, 0.05, 0.1}).box(3, {0.1, -0.05, 0}, {0.2, 0.05, 0.1});
  const Scene s = w.scene();
  StubLearned learned;
  learned.answers[{2, 1}] = {0.97, 0.01, 0.01, 0.01};
  GeometricSupportModel geo(s);
  FusedSupportClassifier fused(learned, geo);
  const auto f = pair_features(s, 2, 1);
  const auto v = fused.vetoed(2, 1, f);
  EXPECT_TRUE(v[0] && v[1] && v[2]);
  EXPECT_FALSE(v[3]);
  EXPECT_EQ(fused.classify(2, 1), (PairResult{SupportType::kNone, 1.0}));
  // Without the veto (and with the learned model trusted more) the learned answer survives.
  FusionConfig off;
  off.veto = false;
  off.geometric_weight = 0.2;
  FusedSupportClassifier trusting(learned, geo, off);
  EXPECT_EQ(trusting.classify(2, 1).type, SupportType::kBelow);
}

// Contain is vetoed on a plane supporter and where nothing of A is inside B; the ball in the
// tray keeps it.
TEST(SupportFusion, ContainmentVeto) {
  ToyWorld w;
  w.tray(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.08}, 0.01).sphere(3, {0, 0, 0.05}, 0.04);
  const Scene s = w.scene();
  StubLearned learned;
  learned.answers[{2, 1}] = {0.2, 0.1, 0.6, 0.1};
  learned.answers[{1, 0}] = {0.3, 0.0, 0.6, 0.1};  // the tray "in" the table
  GeometricSupportModel geo(s);
  FusedSupportClassifier fused(learned, geo);
  EXPECT_EQ(fused.classify(2, 1).type, SupportType::kContain);
  EXPECT_TRUE(fused.vetoed(1, 0, pair_features(s, 1, 0))[2]);
  EXPECT_EQ(fused.classify(1, 0).type, SupportType::kBelow);
  EXPECT_EQ(learned.calls, 2U);  // one learned call per fused call (vetoed() asks nothing)
}

// A narrow bowl (a tray) resting on a wide plate: part of the plate lies inside the bowl's hull
// (the rim of its floor; on synth:3 a round bowl's hull holds 28 % of the plate), yet the plate is
// wider than the bowl and cannot be inside it. The share test is turned off here so that the
// width test alone decides. A confident learned "the bowl contains the plate" is vetoed; the same
// learned answer for a ball inside the bowl is kept.
TEST(SupportFusion, NoContainmentOfAnObjectWiderThanTheContainer) {
  ToyWorld w;
  w.box(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.02})                   // the plate
      .tray(3, {-0.04, -0.04, 0.02}, {0.04, 0.04, 0.1}, 0.005)  // the bowl on it
      .sphere(4, {0, 0, 0.05}, 0.025);                          // a ball in the bowl
  const Scene s = w.scene();
  const RegionId plate = 1;
  const RegionId bowl = 2;
  const RegionId ball = 3;
  ASSERT_GT(s.region(plate).footprint_area, 2 * s.region(bowl).footprint_area);
  const auto f = pair_features(s, plate, bowl);
  ASSERT_GT(feature(f, PairFeature::kContainment), 0.0);  // partly in the bowl's hull
  StubLearned learned;
  learned.answers[{plate, bowl}] = {0.05, 0.04, 0.8, 0.11};  // what the network said on synth:3
  learned.answers[{bowl, plate}] = {0.8, 0.0, 0.1, 0.1};
  learned.answers[{ball, bowl}] = {0.05, 0.04, 0.8, 0.11};
  GeometricSupportModel geo(s);
  FusionConfig cfg;
  cfg.veto_containment = 0.0;
  FusedSupportClassifier fused(learned, geo, cfg);
  EXPECT_TRUE(fused.vetoed(plate, bowl, f)[class_index(SupportType::kContain)]);
  EXPECT_NE(fused.classify(plate, bowl).type, SupportType::kContain);
  EXPECT_EQ(fused.classify(bowl, plate).type, SupportType::kBelow);
  EXPECT_FALSE(
      fused.vetoed(ball, bowl, pair_features(s, ball, bowl))[class_index(SupportType::kContain)]);
  EXPECT_EQ(fused.classify(ball, bowl).type, SupportType::kContain);
  // With the width test off, the learned containment survives the fusion: the test is what
  // rules it out.
  FusionConfig off = cfg;
  off.veto_container_width = 0;
  FusedSupportClassifier without(learned, geo, off);
  EXPECT_EQ(without.classify(plate, bowl).type, SupportType::kContain);
  FusionConfig bad;
  bad.veto_container_width = -1;
  EXPECT_THROW(FusedSupportClassifier(learned, geo, bad), std::invalid_argument);
}

// A plane's sample is spread over the whole plane, so the nearest table sample may lie far from
// an object standing on the table (here the table is sampled as sparsely as a synthetic table's
// 160 points over ~80,000 pixels). The no-contact veto measures the distance to the plane's extent
// instead: the box on the table keeps a learned "below"; a box floating 15 cm above the table is
// still vetoed; between two objects the sample distance is used as before.
TEST(SupportFusion, NoContactVetoMeasuresAPlaneByItsExtentNotItsSparseSample) {
  ToyWorld w;
  w.box(2, {0.20, 0.10, 0}, {0.24, 0.14, 0.04})          // a small box on the table
      .box(3, {-0.25, 0.0, 0.15}, {-0.20, 0.05, 0.20})  // a box floating above it
      .box(4, {0.0, -0.1, 0}, {0.1, 0.0, 0.1})
      .box(5, {0.02, -0.08, 0.1}, {0.08, -0.02, 0.14});  // a box on box 4
  SceneConfig sparse;
  sparse.max_points = 20;
  const Scene s = w.scene(sparse);
  const RegionId table = 0, small = 1, floating = 2, lower = 3, upper = 4;
  ASSERT_TRUE(s.region(table).is_plane());
  const PairFeatures f = pair_features(s, small, table);
  const double tol = contact_tolerance(s, small, table);
  const FusionConfig defaults;
  // The artefact: no table sample near the box.
  ASSERT_GT(feature(f, PairFeature::kMinDistance), tol + defaults.veto_distance);
  EXPECT_LT(surface_distance(s, small, table, f), 0.01);
  const PairFeatures ff = pair_features(s, floating, table);
  EXPECT_NEAR(surface_distance(s, floating, table, ff), 0.15, 0.01);
  const PairFeatures fu = pair_features(s, upper, lower);
  EXPECT_EQ(surface_distance(s, upper, lower, fu), feature(fu, PairFeature::kMinDistance));

  StubLearned learned;
  learned.answers[{small, table}] = {0.9, 0.0, 0.0, 0.1};
  learned.answers[{floating, table}] = {0.9, 0.0, 0.0, 0.1};
  GeometricSupportModel geo(s);
  FusedSupportClassifier fused(learned, geo);
  EXPECT_FALSE(fused.vetoed(small, table, f)[class_index(SupportType::kBelow)]);
  EXPECT_EQ(fused.classify(small, table).type, SupportType::kBelow);
  const auto vf = fused.vetoed(floating, table, ff);
  EXPECT_TRUE(vf[0] && vf[1] && vf[2]);
  EXPECT_EQ(fused.classify(floating, table).type, SupportType::kNone);
}

// A learned model's raw outputs through FunctionPairClassifier and normalised().
TEST(SupportFusion, FunctionAdapterAndNormalisation) {
  EXPECT_EQ(normalised({2, 1, 1, 0}), (SupportDistribution{0.5, 0.25, 0.25, 0}));
  EXPECT_EQ(normalised({0, 0, 0, 0}), (SupportDistribution{0, 0, 0, 1}));
  const Scene s = box_on_box();
  GeometricSupportModel geo(s);
  FunctionPairClassifier learned([](RegionId a, RegionId b) {
    return normalised(a == 2 && b == 1 ? SupportDistribution{0.3, 0.5, 0, 0.2}
                                       : SupportDistribution{0, 0, 0, 1});
  });
  EXPECT_EQ(learned.classify(2, 1).type, SupportType::kSide);
  FusedSupportClassifier fused(learned, geo);
  EXPECT_EQ(fused.classify(2, 1).type, SupportType::kBelow);  // the geometry is sure
  EXPECT_EQ(fused.classify(1, 2).type, SupportType::kNone);
}

TEST(SupportFusion, RejectsBadWeights) {
  const Scene s = box_on_box();
  StubLearned learned;
  GeometricSupportModel geo(s);
  FusionConfig zero;
  zero.learned_weight = 0;
  zero.geometric_weight = 0;
  EXPECT_THROW(FusedSupportClassifier(learned, geo, zero), std::invalid_argument);
  FusionConfig bad;
  bad.veto_factor = 2;
  EXPECT_THROW(FusedSupportClassifier(learned, geo, bad), std::invalid_argument);
}

}  // namespace
}  // namespace unstack::support
