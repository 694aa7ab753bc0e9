// `unstack plan` and `unstack eval` end to end, on synthetic scenes (exact ground truth) and an OSD
// scene with the checked support ground truth (tests/data/osd-support).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <nlohmann/json.hpp>

#include "test_support.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/ground_truth.hpp"

namespace unstack {
namespace {

using testing::run_unstack;
using testing::TempDir;

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// Synthetic scene 19 (stack): on the ground-truth regions, every graspable target with something on
// it gets the order of synth::support_plan, with the ground-truth classifier (a check of the
// planner) and with the geometric model, for the two stacks of the scene.
TEST(PlanCli, SynthStacksMatchTheGroundTruthOrder) {
  const synth::Scene scene = synth::generate_scene(19, synth::SceneKind::kStack);
  const auto links = scene.active_links();
  for (const int target : {4, 7}) {
    const std::vector<int> expected = synth::support_plan(links, target).removal_order;
    ASSERT_GE(expected.size(), 3u);
    for (const std::string classifier : {"truth", "geometric"}) {
      TempDir out;
      const auto r = run_unstack("plan synth:19:stack --target label:" + std::to_string(target) +
                                 " --regions ground-truth --classifier " + classifier + " --out " +
                                 out.path().string());
      ASSERT_EQ(r.exit_code, 0) << r.output;
      for (const char* f : {"000000.labels.png", "000000.overlay.png", "000000.json"}) {
        EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
      }
      const auto j = read_json(out / "000000.plan.json");
      EXPECT_EQ(j["format"], "unstack-plan/1");
      EXPECT_EQ(j["target"], target);
      EXPECT_EQ(j["order"].get<std::vector<int>>(), expected) << classifier << " " << j.dump();
      EXPECT_EQ(j["stable"], true);
      EXPECT_LT(j["classifier_calls"].get<int>(), j["all_pairs_calls"].get<int>());
      EXPECT_EQ(j["steps"].size(), expected.size());
    }
  }
}

// Bad targets: clear errors with the right exit codes, never a hang.
TEST(PlanCli, BadTargetsAreClearErrors) {
  TempDir out;
  auto r = run_unstack("plan synth:19:stack --target region:999 --out " + out.path().string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("target 999 is not one of the"), std::string::npos) << r.output;
  r = run_unstack("plan synth:19:stack --target px:9999,1 --out " + out.path().string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("the pixel lies outside the 640x480 image"), std::string::npos)
      << r.output;
  r = run_unstack("plan synth:19:stack --target foo --out " + out.path().string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("'foo' is not a target"), std::string::npos) << r.output;
  // A graspable with nothing on it: the order of just the target (object 13, a free can).
  TempDir out2;
  r = run_unstack("plan synth:19:stack --target label:13 --regions ground-truth --out " +
                  out2.path().string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(read_json(out2 / "000000.plan.json")["order"], nlohmann::json::array({13}));
}

// OSD learn17 (two stacked boxes): the checked ground truth says 3 lies on 2; planning for 2 over
// the ground-truth regions gives [3, 2] with the ground truth and with the geometric model.
TEST(PlanCli, OsdStackedBoxes) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn17.pcd");
  const std::string truth = std::string(UNSTACK_TEST_DATA_DIR) + "/osd-support";
  const auto gt = read_json(truth + "/learn17.json");
  std::vector<int> expected;
  for (const auto& t : gt["targets"]) {
    if (t["target"] == 2) expected = t["order"].get<std::vector<int>>();
  }
  ASSERT_EQ(expected, (std::vector<int>{3, 2}));
  for (const std::string classifier : {"truth", "geometric"}) {
    TempDir out;
    const auto r = run_unstack("plan " + testing::real_data("osd-learn/learn17.pcd").string() +
                               " --target label:2 --regions ground-truth --classifier " +
                               classifier + " --support-truth " + truth + " --out " +
                               out.path().string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(read_json(out / "000000.plan.json")["order"].get<std::vector<int>>(), expected)
        << classifier;
  }
}

// The evaluation harness on the ground-truth classifier: every pair right by construction (this
// checks the harness, it is not a classifier's accuracy), orders exact on ground-truth regions.
TEST(EvalCli, HarnessIsExactWithTheGroundTruthClassifier) {
  TempDir out;
  const auto r = run_unstack("eval --split test --seeds 2 --kinds stack --no-segmented "
                             "--classifier truth --json " + (out / "e.json").string(), 300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = read_json(out / "e.json");
  const auto& c = j["results"]["synth-test|ground-truth"];
  EXPECT_GT(c["pairs"].get<int>(), 50);
  EXPECT_DOUBLE_EQ(c["support_accuracy"].get<double>(), 1.0);
  EXPECT_EQ(c["order_exact"], c["targets"]);
  EXPECT_LT(c["calls_per_plan"].get<double>(), c["calls_per_plan_all_pairs"].get<double>());
  // Per object (Silberman's protocol): every supported object's supporter found, of its type.
  EXPECT_GT(c["support_objects"].get<int>(), 2);
  EXPECT_DOUBLE_EQ(c["supporter_accuracy"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(c["supporter_type_accuracy"].get<double>(), 1.0);
}

// The product's model (fused) on both region kinds, with structure classes from the committed
// structure model: both cells, structure and support figures in range; a model that is not one
// is a usage error; a missing models folder is a config error naming the file.
TEST(EvalCli, FusedModelReportsStructureAndSupportOnBothRegionKinds) {
  TempDir out;
  const auto r = run_unstack("eval --split test --seeds 1 --kinds stack --json " +
                             (out / "e.json").string(), 300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = read_json(out / "e.json");
  EXPECT_EQ(j["classifier"], "fused");
  for (const char* cell : {"synth-test|ground-truth", "synth-test|segmented"}) {
    const auto& c = j["results"][cell];
    ASSERT_TRUE(c.contains("structure_accuracy")) << cell;
    EXPECT_GE(c["structure_accuracy"].get<double>(), 0.9) << cell;
    EXPECT_GT(c["support_objects"].get<int>(), 0) << cell;
    EXPECT_LE(c["supporter_type_accuracy"].get<double>(), c["supporter_accuracy"].get<double>());
  }
  EXPECT_GE(j["results"]["synth-test|ground-truth"]["supporter_type_accuracy"].get<double>(), 0.5);
  const auto bad = run_unstack("eval --classifier svm --seeds 1", 60);
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  const auto missing = run_unstack("eval --seeds 1 --models " + (out / "nowhere").string(), 60);
  EXPECT_EQ(missing.exit_code, 4) << missing.output;
  EXPECT_NE(missing.output.find("support.yml"), std::string::npos) << missing.output;
}

// `--errors FILE`: one JSON line per wrong object and wrong order of each cell, and one per pair
// whose truth or answer is a support, each naming its frame and region kind. With the ground-truth
// classifier nothing is wrong, so only right pairs are written; with the product's model the
// lines agree with the cell figures of the same run (wrong objects = objects - type-right ones,
// wrong orders = targets - exact ones, a target the segmentation lost included).
TEST(EvalCli, ErrorsFileHasOneLinePerWrongObjectAndOrder) {
  TempDir out;
  const auto count_lines = [](const std::filesystem::path& p) {
    std::map<std::string, std::map<std::string, int>> n;  // region kind -> line kind -> count
    std::ifstream in(p);
    std::string line;
    while (std::getline(in, line)) {
      const auto e = nlohmann::json::parse(line);  // every line is one JSON value
      EXPECT_EQ(e["frame"].get<std::string>().rfind("synth:", 0), 0u) << line;
      if (e["kind"] == "pair" && e["regions"] == "ground-truth") {
        n["truth-pairs"][e["truth"] == e["got"] ? "right" : "wrong"] += 1;
      }
      n[e["regions"].get<std::string>()][e["kind"].get<std::string>()] += 1;
    }
    return n;
  };
  const auto truth = run_unstack("eval --split test --seeds 2 --kinds stack --no-segmented "
                                 "--classifier truth --errors " + (out / "t.jsonl").string(), 300);
  ASSERT_EQ(truth.exit_code, 0) << truth.output;
  auto t = count_lines(out / "t.jsonl");
  EXPECT_GT(t["ground-truth"]["pair"], 10);
  EXPECT_EQ(t["ground-truth"]["object"], 0);
  EXPECT_EQ(t["ground-truth"]["order"], 0);
  EXPECT_EQ(t["truth-pairs"]["wrong"], 0);
  EXPECT_EQ(t.count("segmented"), 0u);

  const auto fused = run_unstack("eval --split test --seeds 2 --kinds stack,side --json " +
                                 (out / "f.json").string() + " --errors " +
                                 (out / "f.jsonl").string(), 300);
  ASSERT_EQ(fused.exit_code, 0) << fused.output;
  const auto j = read_json(out / "f.json");
  auto f = count_lines(out / "f.jsonl");
  int wrong_somewhere = 0;
  for (const char* kind : {"ground-truth", "segmented"}) {
    const auto& c = j["results"][std::string("synth-test|") + kind];
    const int objects = c["support_objects"].get<int>();
    const int wrong_objects = static_cast<int>(
        std::lround(objects * (1.0 - c["supporter_type_accuracy"].get<double>())));
    const int wrong_orders = c["targets"].get<int>() - c["order_exact"].get<int>();
    EXPECT_EQ(f[kind]["object"], wrong_objects) << kind;
    EXPECT_EQ(f[kind]["order"], wrong_orders) << kind;
    EXPECT_GT(f[kind]["pair"], 0) << kind;
    wrong_somewhere += wrong_objects + wrong_orders;
  }
  // The segmented cell of these scenes has errors (otherwise the counts above prove little).
  EXPECT_GT(wrong_somewhere, 0);
}

}  // namespace
}  // namespace unstack
