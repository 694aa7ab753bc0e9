// The outputs of the real CLI: `replay --overlay --video --dot` on a synthetic sequence with scene
// changes, headless `--view`, and `order --dot`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "test_support.hpp"
#include "unstack/viz/dot.hpp"
#include "unstack/viz/overlay.hpp"

namespace unstack::viz {
namespace {

using testing::run_unstack;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::filesystem::path> pngs(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".png") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ReplayOutputs, SequenceWritesOverlaysPerPlanEventVideoAndDot) {
  testing::TempDir dir;
  const auto r = run_unstack("replay synth:3:sequence:40 --overlay " + (dir / "ov").string() +
                                 " --video " + (dir / "run.mp4").string() + " --dot " +
                                 (dir / "tree.dot").string(),
                             300);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Frame 0 is always a plan event; the sequence's removal and addition change the plan later.
  const auto files = pngs(dir / "ov");
  ASSERT_GE(files.size(), 2u) << r.output;
  EXPECT_EQ(files.front().filename(), "frame-000000.png");
  EXPECT_LT(files.size(), 40u) << "a PNG per plan event, not per frame";
  const cv::Mat first = cv::imread(files.front().string());
  EXPECT_EQ(first.cols, 640);
  EXPECT_EQ(first.rows, 480);

  cv::VideoCapture cap((dir / "run.mp4").string());
  ASSERT_TRUE(cap.isOpened());
  EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 30.0, 0.5);
  int frames = 0;
  cv::Mat img;
  while (cap.read(img)) ++frames;
  EXPECT_EQ(frames, 40);

  const std::string dot = slurp(dir / "tree.dot");
  EXPECT_NE(dot.find("digraph support"), std::string::npos);
  EXPECT_NE(dot.find("penwidth=3"), std::string::npos) << "the target";
  EXPECT_EQ(std::filesystem::exists(dir / "tree.png"), graphviz_available());
}

TEST(ReplayOutputs, ViewWithoutADisplayRunsHeadless) {
  testing::TempDir dir;
  const char* old = std::getenv("DISPLAY");
  const std::string saved = old ? old : "";
  unsetenv("DISPLAY");
  const auto r = run_unstack("replay synth:5:stack --view --overlay " + (dir / "ov").string(), 120);
  if (old) setenv("DISPLAY", saved.c_str(), 1);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no display, --view runs headless"), std::string::npos) << r.output;
  EXPECT_EQ(pngs(dir / "ov").size(), 1u);
}

TEST(ReplayOutputs, UnwritableOverlayFolderIsAnInputError) {
  const auto r = run_unstack("replay synth:5:stack --overlay /proc/no/such/dir", 60);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("/proc/no/such/dir"), std::string::npos) << r.output;
}

TEST(OrderDot, WritesTheTreeOfSupportOfFig3) {
  testing::TempDir dir;
  const auto r = run_unstack(std::string("order --relations ") + UNSTACK_TEST_DATA_DIR +
                                 "/relations/fig3.json --target O --dot " + (dir / "fig3.dot").string(),
                             60);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string dot = slurp(dir / "fig3.dot");
  // docs/SUPPORT.md: O5 and O6 leave inside O2, so the order has 8 steps, the target last.
  EXPECT_NE(dot.find("label=\"O\\nstep 8\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("label=\"O3\\nstep 1\""), std::string::npos) << dot;
  EXPECT_NE(dot.find("->"), std::string::npos);
  EXPECT_EQ(std::filesystem::exists(dir / "fig3.png"), graphviz_available());
  if (graphviz_available()) {
    EXPECT_FALSE(cv::imread((dir / "fig3.png").string()).empty());
  }
}

}  // namespace
}  // namespace unstack::viz

namespace unstack::viz {
namespace {

// Progress (src/cli/common.cpp): the bar with count, rate and time left when forced (it is drawn
// on terminals only), one summary line with UNSTACK_PROGRESS=lines, nothing in a log otherwise.
TEST(Progress, BarOnRequestSummaryLineOrQuiet) {
  const auto bar = run_unstack("replay synth:1:sequence:4", 120);
  ASSERT_EQ(bar.exit_code, 0) << bar.output;
  EXPECT_EQ(bar.output.find("replay: 4 done"), std::string::npos) << "quiet in a log";
  setenv("UNSTACK_PROGRESS", "bar", 1);
  const auto forced = run_unstack("replay synth:1:sequence:4", 120);
  setenv("UNSTACK_PROGRESS", "lines", 1);
  const auto lines = run_unstack("replay synth:1:sequence:4", 120);
  unsetenv("UNSTACK_PROGRESS");
  EXPECT_NE(forced.output.find("\rreplay ["), std::string::npos) << forced.output;
  EXPECT_NE(forced.output.find("/4 "), std::string::npos) << forced.output;
  EXPECT_NE(forced.output.find("/s"), std::string::npos) << forced.output;
  EXPECT_NE(forced.output.find(" left"), std::string::npos) << forced.output;
  EXPECT_NE(lines.output.find("replay: 4 done in "), std::string::npos) << lines.output;
  EXPECT_EQ(lines.output.find('\r'), std::string::npos) << lines.output;
}

}  // namespace
}  // namespace unstack::viz
