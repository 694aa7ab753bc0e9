// `unstack track SOURCE --target T --out FILE.jsonl`: states per frame, exit codes, messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.hpp"

namespace {

using unstack::testing::run_unstack;
using unstack::testing::TempDir;

std::vector<nlohmann::json> read_lines(const std::filesystem::path& p) {
  std::vector<nlohmann::json> v;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) v.push_back(nlohmann::json::parse(line));
  return v;
}

/// IoU of two [x0, y0, x1, y1] boxes (inclusive pixel bounds).
double bbox_iou(const nlohmann::json& a, const nlohmann::json& b) {
  const int ix =
      std::min(a[2].get<int>(), b[2].get<int>()) - std::max(a[0].get<int>(), b[0].get<int>()) + 1;
  const int iy =
      std::min(a[3].get<int>(), b[3].get<int>()) - std::max(a[1].get<int>(), b[1].get<int>()) + 1;
  if (ix <= 0 || iy <= 0) return 0.0;
  const auto area = [](const nlohmann::json& r) {
    return static_cast<double>(r[2].get<int>() - r[0].get<int>() + 1) *
           (r[3].get<int>() - r[1].get<int>() + 1);
  };
  const double inter = static_cast<double>(ix) * iy;
  return inter / (area(a) + area(b) - inter);
}

// synth:3:sequence removes box 9 at frame 7 (n/4 of 30 frames; docs/SYNTH.md). Its committed
// template config/templates/synth-3-9.png was rendered from the generator's textures
// (docs/TARGET.md). Expected: found by SIFT, tracked without SIFT, lost from its removal on, with
// the last known box.
TEST(TrackCli, FollowsATemplateTargetUntilItIsRemoved) {
  const TempDir dir;
  const auto out = dir / "track.jsonl";
  const auto r = run_unstack("track synth:3:sequence:30 --max-frames 12 --target template:synth-3-9 --out " +
                             out.string(), 300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto lines = read_lines(out);
  ASSERT_EQ(lines.size(), 12u);
  EXPECT_EQ(lines[0]["status"], "found");
  EXPECT_EQ(lines[0]["sift"], true);
  EXPECT_GE(lines[0]["inliers"].get<int>(), 20);
  for (int i = 1; i <= 6; ++i) {
    EXPECT_EQ(lines[static_cast<std::size_t>(i)]["status"], "tracked") << i;
    EXPECT_EQ(lines[static_cast<std::size_t>(i)]["sift"], false) << i;
    // The box's region (a 245-pixel piece of its foot is a region of its own in frame 6, and
    // the tracker rightly takes it too), where it was found: the box does not move before it
    // is removed.
    EXPECT_FALSE(lines[static_cast<std::size_t>(i)]["regions"].empty()) << i;
    EXPECT_GE(bbox_iou(lines[static_cast<std::size_t>(i)]["bbox"], lines[0]["bbox"]), 0.9) << i;
  }
  for (int i = 7; i < 12; ++i) {
    const auto& l = lines[static_cast<std::size_t>(i)];
    EXPECT_EQ(l["status"], "lost") << i;
    EXPECT_EQ(l["last_bbox"], lines[6]["bbox"]) << i;
    EXPECT_TRUE(l["regions"].empty());
  }
  EXPECT_EQ(lines[7]["sift"], true) << "the target's region vanished: SIFT must look again";
  EXPECT_NE(r.output.find("12 frames: 1 found, 6 tracked, 5 lost"), std::string::npos) << r.output;
}

TEST(TrackCli, APixelTargetIsFoundAndTrackedInAStaticScene) {
  const auto r = run_unstack("track synth:3:mixed:3 --target px:470,280", 300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"status\":\"found\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"method\":\"spec\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("3 frames: 1 found, 2 tracked, 0 lost"), std::string::npos) << r.output;
}

TEST(TrackCli, BadTargetSyntaxIsAUsageError) {
  const auto r = run_unstack("track synth:3 --target box:3");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("bad --target 'box:3': unknown kind 'box'"), std::string::npos) << r.output;
}

TEST(TrackCli, AMissingTemplateIsAnInputErrorNamingTheFile) {
  const auto r = run_unstack("track synth:3 --target template:no-such-thing");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("config/templates/no-such-thing.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("template image not found"), std::string::npos) << r.output;
}

TEST(TrackCli, AFeaturelessTemplateSuggestsARegionOrPixelTarget) {
  const TempDir dir;
  const auto png = dir / "plain.png";
  ASSERT_TRUE(cv::imwrite(png.string(), cv::Mat(80, 80, CV_8UC3, cv::Scalar(90, 90, 90))));
  const auto r = run_unstack("track synth:3 --target template:" + png.string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(png.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--target region:N or --target px:X,Y"), std::string::npos) << r.output;
}

TEST(TrackCli, HelpNamesEveryTargetForm) {
  const auto r = run_unstack("track --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* s : {"region:N", "px:X,Y", "label:N", "template:NAME", "--out", "--lost-retry"}) {
    EXPECT_NE(r.output.find(s), std::string::npos) << s;
  }
}

}  // namespace
