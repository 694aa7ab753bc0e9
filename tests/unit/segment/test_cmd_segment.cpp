// `unstack segment`: the files it writes and their agreement with each other.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.hpp"

namespace unstack {
namespace {

TEST(CmdSegment, WritesLabelsOverlayAndJsonPerFrame) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn20.pcd");
  testing::TempDir dir;
  const auto r =
      testing::run_unstack("segment " + testing::real_data("osd-learn/learn20.pcd").string() +
                           " --out " + dir.path().string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat labels = cv::imread((dir / "000000.labels.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(labels.empty());
  EXPECT_EQ(labels.type(), CV_16UC1);
  EXPECT_EQ(labels.cols, 640);
  EXPECT_EQ(labels.rows, 480);
  const cv::Mat overlay = cv::imread((dir / "000000.overlay.png").string(), cv::IMREAD_COLOR);
  EXPECT_EQ(overlay.cols, 640);
  std::ifstream in(dir / "000000.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  std::map<int, std::size_t> counted;
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) {
      if (const int l = labels.at<std::uint16_t>(y, x)) ++counted[l];
    }
  }
  ASSERT_EQ(j["regions"].size(), counted.size());
  for (const auto& reg : j["regions"]) {
    EXPECT_EQ(reg["pixels"].get<std::size_t>(), counted[reg["id"].get<int>()]);
    EXPECT_EQ(reg["centroid"].size(), 3u);
    EXPECT_TRUE(reg["kind"] == "plane" || reg["kind"] == "object");
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "000001.json"));
}

TEST(CmdSegment, FailsWithInputExitCodeOnAMissingSource) {
  testing::TempDir dir;
  const auto r = testing::run_unstack("segment /nonexistent/x.pcd --out " + dir.path().string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
}

}  // namespace
}  // namespace unstack

namespace unstack {
namespace {

// `unstack eval-segment` on a few OSD scenes (boxes, stacked, occluded, cylinders) with both PCL
// peers: the JSON summary has every method, and ours clears a floor and beats PCL's best on mean IoU.
TEST(CmdEvalSegment, ScoresOursAndPclOnOsdScenes) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn20.pcd");
  testing::TempDir dir;
  const auto r = testing::run_unstack("eval-segment " + testing::real_data("osd-learn").string() +
                                          " --frames 3 20 29 36 --json " + (dir / "e.json").string(),
                                      300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir / "e.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["frames"], 4);
  const auto& s = j["summary"];
  for (const char* m : {"unstack", "pcl-planes-occ", "pcl-supervoxel-lccp"}) {
    ASSERT_TRUE(s.contains(m)) << m;
    EXPECT_GT(s[m]["overall"]["objects"].get<int>(), 5) << m;
  }
  const double ours = s["unstack"]["overall"]["mean_iou"];
  EXPECT_GT(ours, 0.8);
  EXPECT_GT(ours, s["pcl-planes-occ"]["overall"]["mean_iou"].get<double>());
  EXPECT_GT(ours, s["pcl-supervoxel-lccp"]["overall"]["mean_iou"].get<double>());
  EXPECT_GE(s["unstack"]["overall"]["iou50"].get<double>(), 0.85);
  EXPECT_GE(s["unstack"]["overall"]["iou50"].get<double>(),
            s["pcl-planes-occ"]["overall"]["iou50"].get<double>());
}

TEST(CmdEvalSegment, RefusesARecordingWithoutLabels) {
  const auto r = testing::run_unstack("eval-segment /nonexistent/dir.pcd");
  EXPECT_EQ(r.exit_code, 3) << r.output;
}

}  // namespace
}  // namespace unstack
