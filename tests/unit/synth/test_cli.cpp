// `unstack synth`: the dumps read back with identical pixels, and the ground truth JSON matches the
// generator's own plans.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "test_support.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"

namespace {

using namespace unstack;

TEST(SynthCli, WritesDumpsThatReadBackWithIdenticalPixels) {
  const unstack::testing::TempDir tmp;
  const auto r = unstack::testing::run_unstack(
      "synth --seed 18 --count 2 --kind side --frames 2 --out " + (tmp / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote 2 scenes, 4 frames"), std::string::npos) << r.output;
  for (std::uint64_t seed : {18u, 19u}) {
    const auto dir = tmp / ("out/side-" + std::to_string(seed));
    FakenectRecording dump(dir);
    synth::SynthRecording rec(synth::parse_synth_spec("synth:" + std::to_string(seed) + ":side:2"));
    ASSERT_EQ(dump.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
      const Frame a = *dump.next();
      const Frame b = rec.frame(i);
      EXPECT_TRUE(*a.raw_disparity() == *b.raw_disparity()) << "frame " << i;
      EXPECT_TRUE(*a.rgb() == *b.rgb()) << "frame " << i;
      ASSERT_TRUE(a.accel().has_value());
      EXPECT_EQ(a.accel()->x, b.accel()->x);
      EXPECT_EQ(a.accel()->y, b.accel()->y);
      EXPECT_EQ(a.accel()->z, b.accel()->z);
    }
    std::ifstream f(dir / "ground_truth.json");
    const auto gt = nlohmann::json::parse(f);
    EXPECT_EQ(gt["seed"], seed);
    EXPECT_EQ(gt["split"], seed == 18 ? "validation" : "test");
    const auto& scene = rec.sequence().scene;
    EXPECT_EQ(gt["objects"].size(), scene.objects.size());
    const auto& state = gt["states"][0];
    for (const auto& plan : state["plans"]) {
      const auto p = synth::support_plan(scene.links, plan["target"].get<int>());
      EXPECT_EQ(plan["removal_order"].get<std::vector<int>>(), p.removal_order);
    }
    EXPECT_TRUE(std::filesystem::exists(dir / gt["frames"][1]["labels"].get<std::string>()));
  }
  // A second run into the same folder refuses to overwrite.
  const auto again = unstack::testing::run_unstack("synth --seed 18 --count 1 --kind side --out " +
                                                   (tmp / "out").string());
  EXPECT_EQ(again.exit_code, 3);
  EXPECT_NE(again.output.find("refusing to overwrite"), std::string::npos) << again.output;
}

TEST(SynthCli, UnknownKindIsAUsageError) {
  const unstack::testing::TempDir tmp;
  const auto r =
      unstack::testing::run_unstack("synth --seed 1 --kind pile --out " + tmp.path().string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
}

}  // namespace
