#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/io/recordings.hpp"
#include "unstack/io/source.hpp"

namespace unstack {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// The NYU raw pair: unregistered disparity that registers with most valid depth on the RGB grid.
TEST(NyuPair, RegistersWithMostDepthValid) {
  UNSTACK_REQUIRE_REAL_DATA("nyu-basement");
  auto rec = open_recording(testing::real_data("nyu-basement").string());
  EXPECT_EQ(rec->info().kind, "nyu");
  ASSERT_EQ(rec->size(), 1u);
  const auto f = rec->next();
  ASSERT_TRUE(f && f->raw_disparity() && f->rgb());
  const auto& c = rec->info().calibration;
  const double raw_valid = valid_share(*f->raw_disparity(), c.disparity);
  const auto reg = registered_depth(*f, c);
  ASSERT_TRUE(reg);
  EXPECT_GT(raw_valid, 0.85);
  EXPECT_GT(valid_share(*reg), 0.7);
  // The RGB camera sees wider than the depth camera, so its border has no depth; inside the
  // depth camera's view registration keeps about the share of valid readings it was given.
  std::size_t inner = 0, inner_valid = 0;
  for (int v = 60; v < 420; ++v) {
    for (int u = 60; u < 580; ++u) {
      ++inner;
      inner_valid += reg->at(u, v) > 0;
    }
  }
  EXPECT_NEAR(static_cast<double>(inner_valid) / static_cast<double>(inner), raw_valid, 0.05);
  EXPECT_FALSE(rec->next());
}

// The TUM pair: metres = value / 5000, registered, RGB in RGB order.
TEST(TumPair, LoadsMetricRegisteredDepth) {
  UNSTACK_REQUIRE_REAL_DATA("tum-office");
  auto rec = open_recording(testing::real_data("tum-office").string());
  EXPECT_EQ(rec->info().kind, "tum");
  const auto f = rec->next();
  ASSERT_TRUE(f && f->metric_depth() && f->rgb());
  EXPECT_EQ(f->metric_depth_grid(), Grid::kRgbCamera);
  const cv::Mat raw = cv::imread(testing::real_data("tum-office/TUM_depth.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat bgr = cv::imread(testing::real_data("tum-office/TUM_color.png").string(), cv::IMREAD_COLOR);
  for (int v = 0; v < 480; v += 37) {
    for (int u = 0; u < 640; u += 41) {
      ASSERT_FLOAT_EQ(f->metric_depth()->at(u, v), raw.at<std::uint16_t>(v, u) / 5000.0f);
      const auto p = bgr.at<cv::Vec3b>(v, u);
      ASSERT_EQ(f->rgb()->at(u, v), (Rgb8{p[2], p[1], p[0]}));
    }
  }
  EXPECT_GT(valid_share(*f->metric_depth()), 0.5);
}

// A TUM sequence folder pairs depth with the nearest RGB within 20 ms.
TEST(TumSequence, PairsByTimestamp) {
  UNSTACK_REQUIRE_REAL_DATA("tum-office");
  TempDir t;
  fs::create_directories(t / "seq");
  fs::copy(testing::real_data("tum-office/TUM_depth.png"), t / "seq" / "d1.png");
  fs::copy(testing::real_data("tum-office/TUM_color.png"), t / "seq" / "c1.png");
  std::ofstream(t / "seq" / "depth.txt") << "# depth\n1.000 d1.png\n1.100 d1.png\n";
  std::ofstream(t / "seq" / "rgb.txt") << "# rgb\n0.990 c1.png\n";
  auto rec = open_recording((t / "seq").string());
  ASSERT_EQ(rec->size(), 2u);
  EXPECT_TRUE(rec->next()->rgb());
  EXPECT_FALSE(rec->next()->rgb()) << "110 ms away: not paired";
  ASSERT_EQ(rec->info().problems.size(), 1u);
  std::ofstream(t / "seq" / "depth.txt") << "2.0 d1.png\n1.0 d1.png\n";
  EXPECT_THROW(open_recording((t / "seq").string()), InputError);
}

// The OSD learn scenes load in natural order, with labels, and fitted intrinsics near f = 525.
TEST(PcdRecording, OsdLearnScenesWithLabels) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn");
  auto rec = open_recording(testing::real_data("osd-learn").string());
  EXPECT_EQ(rec->info().kind, "pcd");
  ASSERT_EQ(rec->size(), 45u);
  EXPECT_TRUE(rec->info().has_labels);
  const auto& k = rec->info().calibration.rgb;
  EXPECT_NEAR(k.fx, 525, 15);
  EXPECT_NEAR(k.fy, 525, 15);
  for (std::size_t i : {0u, 17u, 44u}) {
    rec->seek(i);
    const auto f = rec->next();
    ASSERT_TRUE(f && f->labels() && f->rgb() && f->metric_depth());
    EXPECT_NE(f->origin().file.find("learn" + std::to_string(i) + ".pcd"), std::string::npos);
    std::set<int> objects;
    bool table = false;
    for (std::uint16_t l : f->labels()->pixels()) {
      if (l >= 1 && l <= 9) table = true;
      if (l >= 20) objects.insert(l / 10);
    }
    EXPECT_TRUE(table) << i;
    EXPECT_GE(objects.size(), 1u) << i;
    EXPECT_GT(valid_share(*f->metric_depth()), 0.5);
  }
}

// Broken PCDs: an unorganised cloud and garbage are refused with the file named.
TEST(PcdRecording, BrokenFiles) {
  TempDir t;
  std::ofstream(t / "flat.pcd") << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
                                   "COUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n"
                                   "DATA ascii\n1 2 3\n4 5 6\n7 8 9\n";
  try {
    auto r = open_recording((t / "flat.pcd").string());
    (void)r->next();
    FAIL() << "an unorganised cloud was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not an organised cloud"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("flat.pcd"), std::string::npos);
  }
  std::ofstream(t / "junk.pcd") << "this is not a point cloud";
  EXPECT_THROW(open_recording((t / "junk.pcd").string()), InputError);
}

// open_recording names the path and says what it expected when nothing fits.
TEST(OpenRecording, RefusesWhatIsNotARecording) {
  TempDir t;
  std::ofstream(t / "notes.txt") << "hello";
  for (const std::string& spec : {(t / "notes.txt").string(), t.path().string(),
                                 (t / "absent").string(), std::string("bogus:x"),
                                 std::string("nyu:only-one-path")}) {
    try {
      (void)open_recording(spec);
      FAIL() << spec;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(spec), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace unstack
