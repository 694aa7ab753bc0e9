// `unstack eval-depth` (filters and the colorization fill against exact synthetic depth) and the
// multi-source `unstack eval-segment` on the synthetic test split: the JSON they write, the
// figures' consistency with each other, and the exit codes.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace unstack {
namespace {

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST(CmdEvalDepth, ScoresFiltersAndColorizationAgainstExactDepth) {
  testing::TempDir dir;
  const auto r = testing::run_unstack(
      "eval-depth synth:9 --filters none,domain-transform,colorization --json " +
          (dir / "d.json").string(),
      300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("colorization"), std::string::npos) << r.output;
  const nlohmann::json j = read_json(dir / "d.json");
  EXPECT_EQ(j["frames"], 1);
  // The exact render sees the same surfaces as the frame's RGB-grid labels.
  EXPECT_GT(j["exact_label_agreement"].get<double>(), 0.98);
  const auto& m = j["methods"];
  for (const char* k : {"none", "domain-transform", "colorization"}) ASSERT_TRUE(m.contains(k)) << k;
  const auto& none = m["none"]["regions"];
  const auto& dt = m["domain-transform"]["regions"];
  const auto& col = m["colorization"]["regions"];
  // The noisy input is the exact depth plus Kinect noise: away from edges a few millimetres off.
  // (A misaligned exact render would be centimetres off.)
  const double raw_mae = none["other"]["all"]["mae_mm"];
  EXPECT_GT(raw_mae, 0.3);
  EXPECT_LT(raw_mae, 8.0);
  EXPECT_GT(none["hole"]["all"]["pixels"].get<int>(), 1000);
  EXPECT_EQ(none["hole"]["all"]["scored"].get<int>(), 0);  // no filter, no filling
  // The regions partition the VGA frame (the floor and walls leave no pixel without exact depth).
  int pixels = 0;
  for (const char* reg : {"edge", "hole", "other", "unseen"}) pixels += none[reg]["all"]["pixels"].get<int>();
  EXPECT_EQ(pixels, 640 * 480);
  EXPECT_EQ(none["all"]["all"]["pixels"].get<int>() + none["unseen"]["all"]["pixels"].get<int>(),
            640 * 480);
  // Smoothing reduces the error of valid pixels away from edges.
  EXPECT_LT(dt["other"]["all"]["mae_mm"].get<double>(), raw_mae);
  // Colorization fills every hole, seen or not, and keeps valid pixels exactly.
  EXPECT_DOUBLE_EQ(col["hole"]["all"]["coverage"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(col["unseen"]["all"]["coverage"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(col["other"]["all"]["mae_mm"].get<double>(), raw_mae);
  EXPECT_DOUBLE_EQ(col["edge"]["all"]["mae_mm"].get<double>(),
                   none["edge"]["all"]["mae_mm"].get<double>());
  EXPECT_EQ(m["colorization"]["filled"].get<int>(), col["hole"]["all"]["scored"].get<int>());
  // hole-rt: the seen holes the default stage (domain transform) fills, so it covers them all.
  EXPECT_GT(dt["hole-rt"]["all"]["pixels"].get<int>(), 0);
  EXPECT_DOUBLE_EQ(dt["hole-rt"]["all"]["coverage"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(col["hole-rt"]["all"]["coverage"].get<double>(), 1.0);
  const double inv = m["colorization"]["invented_share"];
  EXPECT_GE(inv, 0.0);
  EXPECT_LE(inv, 1.0);
  EXPECT_GE(m["colorization"]["copied_share"].get<double>(), 0.0);
  EXPECT_LE(m["colorization"]["copied_share"].get<double>(), inv);
  EXPECT_DOUBLE_EQ(m["colorization"]["other_side_share"].get<double>() +
                       m["colorization"]["between_share"].get<double>(),
                   inv);
  EXPECT_GT(m["colorization"]["ms_median"].get<double>(), 0.0);
}

TEST(CmdEvalDepth, ExitCodes) {
  EXPECT_EQ(testing::run_unstack("eval-depth").exit_code, 2);
  EXPECT_EQ(testing::run_unstack("eval-depth synth:9 --filters box,median").exit_code, 2);
  EXPECT_EQ(testing::run_unstack("eval-depth synth:9 --colorization-solver lu").exit_code, 2);
  EXPECT_EQ(testing::run_unstack("eval-depth /nonexistent/x.pcd").exit_code, 3);
  EXPECT_EQ(testing::run_unstack("eval-depth synth:notanumber").exit_code, 3);
  testing::TempDir dir;
  EXPECT_EQ(testing::run_unstack("eval-depth synth:9 --filters none --json " +
                                 (dir / "missing" / "d.json").string())
                .exit_code,
            3);
}

}  // namespace
}  // namespace unstack

namespace unstack {
namespace {

// Several synthetic sources pooled: synthetic object ids are mapped to the OSD convention, the
// summary counts every scored object of every frame, and the per-object categories appear.
TEST(CmdEvalSegmentSynth, PoolsSeveralSyntheticSources) {
  testing::TempDir dir;
  const auto r = testing::run_unstack(
      "eval-segment synth:9 synth:19 --no-pcl --json " + (dir / "s.json").string(), 300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = read_json(dir / "s.json");
  EXPECT_EQ(j["frames"], 2);
  ASSERT_EQ(j["sources"].size(), 2u);
  EXPECT_EQ(j["sources"][0], "synth:9:mixed:1");
  int objects = 0;
  for (const auto& f : j["per_frame"]) {
    EXPECT_TRUE(f.contains("source"));
    objects += f["unstack"]["objects"].get<int>();
    // Every scored object is listed, with its categories and mean depth; an under-segmented
    // one names the objects sharing its best region; the frame's support links are there.
    const auto& po = f["unstack"]["per_object"];
    ASSERT_EQ(po.size(), f["unstack"]["objects"].get<std::size_t>());
    std::size_t with_depth = 0;
    for (const auto& o : po) {
      EXPECT_FALSE(o["categories"].empty()) << o;
      if (o.contains("mean_depth")) {
        ++with_depth;
        EXPECT_GT(o["mean_depth"].get<double>(), 0.3) << o;
        EXPECT_LT(o["mean_depth"].get<double>(), 4.0) << o;
      }
      EXPECT_EQ(o["under"].get<bool>(), !o["under_with"].empty()) << o;
    }
    EXPECT_GE(10 * with_depth, 9 * po.size());
    EXPECT_FALSE(f["links"].empty());
  }
  const auto& s = j["summary"]["unstack"];
  EXPECT_EQ(s["overall"]["objects"].get<int>(), objects);
  EXPECT_GE(objects, 6);  // each mixed scene has several graspable objects in view
  EXPECT_TRUE(s.contains("box"));
  EXPECT_GT(s["overall"]["mean_iou"].get<double>(), 0.5);
  // --synth-test 2 is the same two seeds.
  const auto r2 = testing::run_unstack(
      "eval-segment --synth-test 2 --no-pcl --json " + (dir / "t.json").string(), 300);
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  const nlohmann::json t = read_json(dir / "t.json");
  EXPECT_EQ(t["sources"], j["sources"]);
  EXPECT_EQ(t["summary"]["unstack"]["overall"], s["overall"]);
}

// One source keeps the single-source JSON: "source" is that recording's location.
TEST(CmdEvalSegmentSynth, OneSourceKeepsTheSingleSourceFormat) {
  testing::TempDir dir;
  const auto r = testing::run_unstack(
      "eval-segment synth:29 --no-pcl --json " + (dir / "s.json").string(), 300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = read_json(dir / "s.json");
  EXPECT_EQ(j["source"], "synth:29:mixed:1");
  EXPECT_FALSE(j.contains("sources"));
  EXPECT_FALSE(j["per_frame"][0].contains("source"));
  EXPECT_EQ(testing::run_unstack("eval-segment").exit_code, 2);
  EXPECT_EQ(testing::run_unstack("eval-segment synth:9 /nonexistent/x.pcd").exit_code, 3);
}

// --set: every SegmenterConfig field it names takes effect (the interior merge rule off changes
// nothing here but must be accepted); a bad name or value is a usage error naming it.
TEST(CmdEvalSegmentSynth, SetOverridesAndRejectsBadSettings) {
  const auto ok = testing::run_unstack(
      "eval-segment synth:9 --no-pcl --set interior_share=2 --set interior_inside=0.9", 300);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  for (const char* bad : {"interior_bogus=1", "interior_share=abc", "interior_share"}) {
    const auto r = testing::run_unstack(std::string("eval-segment synth:9 --no-pcl --set ") + bad, 60);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--set"), std::string::npos) << r.output;
  }
}

}  // namespace
}  // namespace unstack
