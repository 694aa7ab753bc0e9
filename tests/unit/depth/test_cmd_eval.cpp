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
  // Smoothing reduces the error of valid pixels away from edges.
  EXPECT_LT(dt["other"]["all"]["mae_mm"].get<double>(), raw_mae);
  // Colorization fills every hole, seen or not, and keeps valid pixels exactly.
  EXPECT_DOUBLE_EQ(col["hole"]["all"]["coverage"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(col["unseen"]["all"]["coverage"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(col["other"]["all"]["mae_mm"].get<double>(), raw_mae);
  EXPECT_DOUBLE_EQ(col["edge"]["all"]["mae_mm"].get<double>(),
                   none["edge"]["all"]["mae_mm"].get<double>());
  EXPECT_EQ(m["colorization"]["filled"].get<int>(), col["hole"]["all"]["scored"].get<int>());
  const double inv = m["colorization"]["invented_share"];
  EXPECT_GE(inv, 0.0);
  EXPECT_LE(inv, 1.0);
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
