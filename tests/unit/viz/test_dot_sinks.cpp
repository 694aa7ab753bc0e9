// DOT graphs of the tree of support, the PNG / MP4 sinks and the headless viewer.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/viz/dot.hpp"
#include "unstack/viz/sinks.hpp"
#include "unstack/viz/viewer.hpp"

namespace unstack::viz {
namespace {

using support::SupportType;

SceneView small_view() {
  SceneView v;
  v.regions = {{1, "table 1", "furniture", 1.0, 0, 0, 10, 10, 5, 5, true},
               {2, "box 2", "graspable", 0.9, 0, 0, 10, 10, 5, 5, false},
               {3, "book \"3\"", "graspable", 1.0, 0, 0, 10, 10, 5, 5, false},
               {4, "bowl 4", "graspable", 1.0, 0, 0, 10, 10, 5, 5, false},
               {5, "can 5", "graspable", 1.0, 0, 0, 10, 10, 5, 5, false}};
  v.target = 2;
  v.relations = {{2, 3, SupportType::kBelow, 1.0},
                 {2, 4, SupportType::kSide, 0.75},
                 {4, 5, SupportType::kContain, 1.0}};
  v.order = {3, 4, 2};
  return v;
}

TEST(Dot, OneStyledEdgePerRelationAndStepsOnNodes) {
  const std::string dot = support_dot(small_view());
  EXPECT_NE(dot.find("digraph support {"), std::string::npos);
  EXPECT_NE(dot.find("n2 -> n3 [style=solid"), std::string::npos) << dot;
  EXPECT_NE(dot.find("n2 -> n4 [style=dashed"), std::string::npos);
  EXPECT_NE(dot.find("label=\"side 0.75\""), std::string::npos);
  EXPECT_NE(dot.find("n4 -> n5 [style=dotted"), std::string::npos);
  EXPECT_NE(dot.find("label=\"box 2\\ngraspable\\nstep 3\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("label=\"book \\\"3\\\"\\ngraspable\\nstep 1\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("n3 -> n4 -> n2"), std::string::npos);  // the order, as invisible edges
  EXPECT_NE(dot.find("penwidth=3"), std::string::npos);     // the target
  EXPECT_EQ(dot.find("n1 "), std::string::npos);            // the table takes no part
}

TEST(Dot, RendersToPngWithGraphviz) {
  if (!graphviz_available()) GTEST_SKIP() << "Graphviz `dot` not installed";
  testing::TempDir dir;
  render_dot_png(support_dot(small_view()), dir / "tree.png");
  const cv::Mat png = cv::imread((dir / "tree.png").string());
  ASSERT_FALSE(png.empty());
  EXPECT_GT(png.rows, 100);
  EXPECT_THROW(render_dot_png("digraph {", dir / "bad.png"), InputError);
}

Frame frame_at(std::int64_t index) {
  FrameData d;
  d.sequence = static_cast<std::uint64_t>(index);
  d.origin.index = index;
  return Frame(std::move(d));
}

SceneView coloured_view(std::int64_t frame, Rgb8 c) {
  SceneView v;
  v.rgb = RgbImage::filled(320, 240, c);
  v.frame = frame;
  return v;
}

TEST(Sinks, OverlayFolderGetsOnePngPerPlanEvent) {
  testing::TempDir dir;
  OverlayDirSink sink(dir / "overlays");
  for (int i = 0; i < 5; ++i) {
    const SceneView v = coloured_view(i, {10, 20, 30});
    sink.on_frame(frame_at(i), v, render_overlay(v), i == 0 || i == 3);
  }
  EXPECT_EQ(sink.written(), 2u);
  EXPECT_TRUE(std::filesystem::exists(dir / "overlays/frame-000000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "overlays/frame-000003.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "overlays/frame-000001.png"));
  const cv::Mat png = cv::imread((dir / "overlays/frame-000003.png").string());
  EXPECT_EQ(png.cols, 320);
}

TEST(Sinks, VideoHoldsEveryFrameAtItsRate) {
  testing::TempDir dir;
  const auto path = dir / "run.mp4";
  {
    VideoSink sink(path, 15.0);
    for (int i = 0; i < 12; ++i) {
      // First half red, second half blue: the video must show the change.
      const SceneView v = coloured_view(i, i < 6 ? Rgb8{220, 0, 0} : Rgb8{0, 0, 220});
      OverlayOptions o;
      sink.on_frame(frame_at(i), v, render_overlay(v, o), i == 0);
    }
    sink.finish();
    EXPECT_EQ(sink.written(), 12u);
  }
  cv::VideoCapture cap(path.string());
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH)), 320);
  EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 15.0, 0.01);
  int frames = 0;
  cv::Mat img;
  std::vector<cv::Vec3b> centre;
  while (cap.read(img)) {
    centre.push_back(img.at<cv::Vec3b>(120, 160));
    ++frames;
  }
  EXPECT_EQ(frames, 12);
  ASSERT_EQ(centre.size(), 12u);
  EXPECT_GT(centre[2][2], 100);  // red (BGR), dimmed by the overlay
  EXPECT_LT(centre[2][0], 40);
  EXPECT_GT(centre[9][0], 100);  // blue
  EXPECT_LT(centre[9][2], 40);
}

TEST(Sinks, VideoRefusesAFolderItCannotWrite) {
  VideoSink sink("/nonexistent-dir/x.mp4", 30);
  const SceneView v = coloured_view(0, {1, 2, 3});
  EXPECT_THROW(sink.on_frame(frame_at(0), v, render_overlay(v), true), InputError);
}

TEST(Sinks, DotFileHoldsTheLatestPlan) {
  testing::TempDir dir;
  DotSink sink(dir / "tree.dot");
  SceneView v = small_view();
  sink.on_frame(frame_at(0), v, Overlay{}, true);
  v.order = {5, 4};
  sink.on_frame(frame_at(1), v, Overlay{}, true);
  sink.finish();
  std::ifstream f(dir / "tree.dot");
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_NE(text.str().find("n5 -> n4;"), std::string::npos) << text.str();
  EXPECT_EQ(std::filesystem::exists(dir / "tree.png"), graphviz_available());
}

TEST(Viewer, RunsHeadlessWithoutADisplay) {
  const char* old = std::getenv("DISPLAY");
  const std::string saved = old ? old : "";
  unsetenv("DISPLAY");
  EXPECT_FALSE(display_available());
  {
    Viewer viewer(ViewerOptions{"test", true, "."});  // paused: would block with a window
    EXPECT_FALSE(viewer.has_window());
    const SceneView v = coloured_view(0, {1, 2, 3});
    viewer.on_frame(frame_at(0), v, render_overlay(v), true);  // returns at once
    EXPECT_FALSE(viewer.quit_requested());
    EXPECT_FALSE(viewer.requested_target().has_value());
    viewer.finish();
  }
  setenv("DISPLAY", ":987654", 1);  // set, but no server: still headless, no abort
  EXPECT_FALSE(display_available());
  if (old) {
    setenv("DISPLAY", saved.c_str(), 1);
  } else {
    unsetenv("DISPLAY");
  }
}

}  // namespace
}  // namespace unstack::viz
