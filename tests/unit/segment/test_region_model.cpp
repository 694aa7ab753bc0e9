// The learned region merge (unstack/segment/region_model.hpp, step 10 of the segmenter) and
// `unstack train-regions`. The forest class itself is shared with the edge model and tested
// there (test_edge_model.cpp); here: the region model's own file, its samples, what it joins on
// synthetic training scenes, and the command.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "best_region.hpp"
#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/segment/region_model.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack {
namespace {

TEST(RegionModel, TheCommittedModelReadsThisBuildsFeatures) {
  const auto model = load_region_model();
  ASSERT_TRUE(model);
  EXPECT_EQ(model.get(), load_region_model().get());  // loaded once
  const std::vector<float> p = model->predict({RegionFeatures{}, RegionFeatures{}});
  ASSERT_EQ(p.size(), 2u);
  for (const float v : p) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
  EXPECT_EQ(region_model_path().filename(), "regions.yml.gz");
}

TEST(RegionModel, AnEdgeModelFileIsNoRegionModel) {
  const auto edges = edge_model_path();
  try {
    (void)RegionModel::load(edges);
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), edges.string());
    EXPECT_NE(std::string(e.what()).find("region model reads 19 features"), std::string::npos)
        << e.what();
  }
  testing::TempDir dir;
  const auto missing = dir / "missing.yml.gz";
  try {
    (void)RegionModel::load(missing);
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), missing.string());
    EXPECT_NE(std::string(e.what()).find("unstack train-regions"), std::string::npos) << e.what();
  }
}

SegmenterConfig with_edges() {
  SegmenterConfig c;
  c.edge_model = load_edge_model();
  return c;
}

// The samples: every pixel's region, and pairs of two regions that occur in the frame, each pair
// once and in order.
TEST(RegionModel, SamplesNameTheRegionsOfTheFrame) {
  const synth::SynthRecording rec(synth::SynthSpec{45, synth::SceneKind::kMixed, 1});
  const RegionSamples s =
      Segmenter(rec.info().calibration, with_edges()).region_samples(rec.frame(0));
  ASSERT_EQ(s.patch.size(), static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.height));
  ASSERT_GE(s.edges.size(), 3u);
  const std::set<std::uint32_t> seen(s.patch.begin(), s.patch.end());
  std::set<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (const auto& e : s.edges) {
    EXPECT_TRUE(seen.count(e.a) && seen.count(e.b)) << e.a << " " << e.b;
    EXPECT_LT(e.a, e.b);
    EXPECT_TRUE(pairs.insert({e.a, e.b}).second) << "pair twice: " << e.a << " " << e.b;
    EXPECT_TRUE(std::all_of(e.features.begin(), e.features.end(),
                            [](float v) { return std::isfinite(v); }));
  }
}

/// Best IoU of generator object `id` in frame 0 of synth:SEED under `config`.
double best_iou(std::uint64_t seed, int id, synth::ObjectKind kind, const SegmenterConfig& config) {
  const synth::SynthRecording rec(synth::SynthSpec{seed, synth::SceneKind::kMixed, 1});
  EXPECT_EQ(rec.sequence().at(0).object(id).kind, kind) << "synth:" << seed << " object " << id;
  const Segmentation seg = Segmenter(rec.info().calibration, config).segment(rec.frame(0));
  return testing::best_region(seg.labels, rec.render(0).labels, static_cast<std::uint16_t>(id)).iou;
}

// Objects of the training scenes that the segmenter leaves in pieces and the merge joins (train
// 1-90 and 101-190, generator ids; docs/SEGMENTATION.md, "A learned merge of regions"): two books
// of synth:45 cut at a colour band, bowls of synth:126 and synth:132 cut between floor and wall.
TEST(RegionModel, JoinsTheRegionsOfOneObject) {
  SegmenterConfig merged = with_edges();
  merged.region_model = load_region_model();
  struct Case {
    std::uint64_t seed;
    int id;
    synth::ObjectKind kind;
  };
  for (const Case& k :
       {Case{45, 5, synth::ObjectKind::kBook}, Case{45, 8, synth::ObjectKind::kBook},
        Case{126, 13, synth::ObjectKind::kBowl}, Case{132, 11, synth::ObjectKind::kBowl}}) {
    const double on = best_iou(k.seed, k.id, k.kind, merged);
    const double off = best_iou(k.seed, k.id, k.kind, with_edges());
    std::printf("synth:%llu object %d: best IoU %.3f, without the merge %.3f\n",
                static_cast<unsigned long long>(k.seed), k.id, on, off);
    EXPECT_GE(on, 0.85) << "synth:" << k.seed << " object " << k.id;
    EXPECT_LT(off, 0.65) << "synth:" << k.seed << " object " << k.id;
  }
}

// A threshold the forest never crosses merges nothing: the step's plumbing (samples, one batch
// prediction, the union of pairs) changes no label by itself.
TEST(RegionModel, AThresholdNeverCrossedChangesNothing) {
  const synth::SynthRecording rec(synth::SynthSpec{45, synth::SceneKind::kMixed, 1});
  SegmenterConfig never = with_edges();
  never.region_model = load_region_model();
  never.region_same = 1.0;
  const Segmentation a = Segmenter(rec.info().calibration, with_edges()).segment(rec.frame(0));
  const Segmentation b = Segmenter(rec.info().calibration, never).segment(rec.frame(0));
  ASSERT_EQ(a.labels.size(), b.labels.size());
  EXPECT_TRUE(std::equal(a.labels.data(), a.labels.data() + a.labels.size(), b.labels.data()));
}

TEST(CmdTrainRegions, WritesAModelTheSegmentCommandReads) {
  testing::TempDir dir;
  const auto model = dir / "regions.yml.gz";
  const auto r =
      testing::run_unstack("train-regions --scenes 20 --trees 3 --out " + model.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("20 scenes (synth:1001 ... 1024"), std::string::npos) << r.output;
  EXPECT_NO_THROW((void)RegionModel::load(model));
  const auto seg = testing::run_unstack("segment synth:1 --out " + (dir / "seg").string() +
                                        " --no-structure --region-model " + model.string());
  EXPECT_EQ(seg.exit_code, 0) << seg.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "seg" / "000000.labels.png"));
}

TEST(CmdTrainRegions, AMissingRegionModelIsABadConfigNamingTheFile) {
  testing::TempDir dir;
  const auto missing = (dir / "nope.yml.gz").string();
  const auto r = testing::run_unstack("segment synth:1 --out " + (dir / "seg").string() +
                                      " --no-structure --region-model " + missing);
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "seg")) << "output written before the model loaded";
  const auto bad = testing::run_unstack("train-regions --scenes 0");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  // Three scenes have no two regions of one object: a usage error saying so, and no file.
  const auto few =
      testing::run_unstack("train-regions --scenes 3 --out " + (dir / "few.yml.gz").string());
  EXPECT_EQ(few.exit_code, 2) << few.output;
  EXPECT_NE(few.output.find("of one class only"), std::string::npos) << few.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "few.yml.gz"));
}

}  // namespace
}  // namespace unstack
