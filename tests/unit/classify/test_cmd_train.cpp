// `unstack train` and the structure class in `unstack segment`'s N.json, through the real CLI.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"

namespace {

using unstack::testing::run_unstack;
using unstack::testing::TempDir;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CmdTrain, TrainsBothModelsDeterministicallyAndPrintsConfusionMatrices) {
  TempDir a, b;
  const std::string args =
      " --scenes 6 --test-scenes 2 --seed 3 --structure-iterations 500 "
      "--support-updates 300";
  const auto ra = run_unstack("train --out " + a.path().string() + args, 600);
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  EXPECT_NE(ra.output.find("synthetic test, ground-truth regions"), std::string::npos) << ra.output;
  EXPECT_NE(ra.output.find("| truth \\ predicted | floor | wall | furniture | graspable |"),
            std::string::npos)
      << ra.output;
  EXPECT_NE(ra.output.find("| truth \\ predicted | below | side | contain | none |"),
            std::string::npos)
      << ra.output;
  const auto rb = run_unstack("train --only structure --out " + b.path().string() + args, 600);
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  EXPECT_EQ(slurp(a / "structure.yml"), slurp(b / "structure.yml"));
  EXPECT_FALSE(std::filesystem::exists(b / "support.yml"));
  EXPECT_TRUE(std::filesystem::exists(a / "support.yml"));
}

TEST(CmdTrain, RejectsBadOptions) {
  EXPECT_EQ(run_unstack("train --only nothing").exit_code, 2);
  EXPECT_EQ(run_unstack("train --scenes 0").exit_code, 2);
  TempDir d;
  const auto r = run_unstack("train --out " + d.path().string() + " --scenes 1 --real " +
                             (d / "missing").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  // A segmenter model that is not there is a config error that names the file.
  const auto m = run_unstack("train --out " + d.path().string() + " --scenes 1 --edge-model " +
                             (d / "no-edges.yml.gz").string());
  EXPECT_EQ(m.exit_code, 4) << m.output;
  EXPECT_NE(m.output.find((d / "no-edges.yml.gz").string()), std::string::npos) << m.output;
}

// The segmented regions the structure model learns from are the product's: the committed edge
// and region models are loaded (the rules alone segment otherwise, and the model differs).
TEST(CmdTrain, SegmentsAsTheCommandsDo) {
  TempDir a, b;
  const std::string args =
      " --only structure --scenes 4 --test-scenes 0 --structure-iterations 200";
  const auto ra = run_unstack("train --out " + a.path().string() + args, 600);
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  const auto rb = run_unstack(
      "train --out " + b.path().string() + args + " --edge-model none --region-model none", 600);
  ASSERT_EQ(rb.exit_code, 0) << rb.output;
  EXPECT_NE(slurp(a / "structure.yml"), slurp(b / "structure.yml"));
}

TEST(CmdSegment, WritesStructureClassesWithTheDefaultModel) {
  TempDir out;
  const auto r = run_unstack("segment synth:19:stack --out " + out.path().string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(slurp(out / "000000.json"));
  ASSERT_FALSE(j["regions"].empty());
  std::set<std::string> classes;
  for (const auto& region : j["regions"]) {
    ASSERT_TRUE(region.contains("structure_class")) << region.dump();
    const double p = region["structure_probability"].get<double>();
    EXPECT_GE(p, 0.0);
    EXPECT_LE(p, 1.0);
    classes.insert(region["structure_class"].get<std::string>());
    EXPECT_TRUE(region.contains("centroid"));  // the existing keys stay
  }
  EXPECT_TRUE(classes.count("graspable")) << j.dump(1);
  EXPECT_TRUE(classes.count("furniture")) << j.dump(1);
}

TEST(CmdSegment, MissingOrCorruptStructureModelIsAConfigError) {
  TempDir out;
  const auto missing = out / "missing.yml";
  auto r = run_unstack("segment synth:19 --out " + out.path().string() + " --structure-model " +
                       missing.string());
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find(missing.string()), std::string::npos) << r.output;
  std::ofstream(out / "bad.yml") << "format: [unterminated";
  r = run_unstack("segment synth:19 --out " + out.path().string() + " --structure-model " +
                  (out / "bad.yml").string());
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find((out / "bad.yml").string()), std::string::npos) << r.output;
  r = run_unstack("segment synth:19 --no-structure --out " + out.path().string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(slurp(out / "000000.json").find("structure_class"), std::string::npos);
}

}  // namespace
