// The viewer window under a virtual X server: `unstack replay synth:19:stack --view --paused`,
// screenshots with xwd, clicks and keys with xdotool. Checked for content, not byte for byte: the
// target outline around the target, one yellow step disc per removal step where the ground truth
// puts it, the target following a click, a snapshot on `s`, a clean exit on `q`.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

#include "test_support.hpp"
#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/viz/ground_truth.hpp"
#include "unstack/viz/overlay.hpp"
#include "unstack/viz/sinks.hpp"
#include "xwd.hpp"

namespace unstack::viz {
namespace {

using namespace std::chrono_literals;

std::string sh(const std::string& cmd, int* status = nullptr) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int st = pclose(p);
  if (status) *status = st;
  return out;
}

bool have(const std::string& program) {
  int st = -1;
  sh("command -v " + program + " >/dev/null 2>&1", &st);
  return st == 0;
}

// Polls `ok` every 200 ms until it holds or `timeout` (times time_scale()) passes.
template <class F>
bool wait_for(F ok, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::duration<double>(testing::scaled(static_cast<double>(timeout.count())));
  while (std::chrono::steady_clock::now() < end) {
    if (ok()) return true;
    std::this_thread::sleep_for(200ms);
  }
  return ok();
}

// An Xvfb server on a free display number, stopped (by its pid) with the object.
class Xvfb {
 public:
  Xvfb() {
    for (int n = 40 + static_cast<int>(getpid() % 50); n < 140; ++n) {
      if (!std::filesystem::exists("/tmp/.X11-unix/X" + std::to_string(n)) &&
          !std::filesystem::exists("/tmp/.X" + std::to_string(n) + "-lock")) {
        display_ = n;
        break;
      }
    }
    const std::string out = sh("Xvfb :" + std::to_string(display_) +
                               " -screen 0 1024x768x24 -nolisten tcp >/dev/null 2>&1 & echo $!");
    pid_ = std::atoi(out.c_str());
    // Ready when it answers a client, not when its socket appears: under load a viewer
    // started in between found no display and ran headless (seen once in a local ctest -j2).
    ready_ = pid_ > 0 &&
             wait_for(
                 [&] {
                   return std::filesystem::exists("/tmp/.X11-unix/X" + std::to_string(display_)) &&
                          sh("DISPLAY=:" + std::to_string(display_) +
                             " timeout 5 xdotool getdisplaygeometry >/dev/null "
                             "2>&1 && echo ok") == "ok\n";
                 },
                 15s);
  }
  ~Xvfb() {
    if (pid_ > 0) kill(pid_, SIGTERM);
  }
  [[nodiscard]] bool ready() const { return ready_; }
  [[nodiscard]] std::string display() const { return ":" + std::to_string(display_); }

 private:
  int display_ = 99;
  int pid_ = 0;
  bool ready_ = false;
};

struct Window {
  int x = 0, y = 0, w = 0, h = 0;
};

int shell_value(const std::string& text, const std::string& key) {
  const auto p = text.find(key + "=");
  return p == std::string::npos ? -1 : std::atoi(text.c_str() + p + key.size() + 1);
}

// Screenshot cropped to the window.
std::optional<RgbImage> grab(const std::string& display, const Window& win,
                             const std::filesystem::path& file) {
  sh("timeout 10 xwd -root -silent -display " + display + " > " + file.string() + " 2>/dev/null");
  const auto screen = testing::read_xwd(file.string());
  if (!screen || win.w <= 0) return std::nullopt;
  std::vector<Rgb8> px;
  for (int y = win.y; y < win.y + win.h; ++y) {
    for (int x = win.x; x < win.x + win.w; ++x) {
      px.push_back(screen->contains(x, y) ? screen->at(x, y) : Rgb8{});
    }
  }
  return RgbImage(win.w, win.h, std::move(px));
}

int count_in_box(const RgbImage& img, Rgb8 c, const RegionView& r) {
  int n = 0;
  for (int y = std::max(0, r.y0 - 2); y <= std::min(img.height() - 1, r.y1 + 2); ++y) {
    for (int x = std::max(0, r.x0 - 2); x <= std::min(img.width() - 1, r.x1 + 2); ++x) {
      n += img.at(x, y) == c;
    }
  }
  return n;
}

std::vector<cv::Point2d> discs(const RgbImage& img) {
  cv::Mat m(img.height(), img.width(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) {
      if (img.at(x, y) == palette::kStepFill) m.at<std::uint8_t>(y, x) = 255;
    }
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(m, labels, stats, centroids, 8);
  std::vector<cv::Point2d> out;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= 60) {
      out.emplace_back(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
    }
  }
  return out;
}

// Every step disc of `view` has a yellow component within 3 px of where the overlay puts it.
void expect_step_discs(const RgbImage& shot, const SceneView& view) {
  const auto found = discs(shot);
  EXPECT_EQ(found.size(), view.order.size() + 1) << "one disc per step, and the legend's";
  for (const std::uint16_t id : view.order) {
    const RegionView* r = view.find(id);
    ASSERT_NE(r, nullptr);
    bool near = false;
    for (const auto& c : found) near = near || std::hypot(c.x - r->anchor_x, c.y - r->anchor_y) < 3;
    EXPECT_TRUE(near) << "no step disc on object " << id;
  }
}

TEST(ViewerXvfb, ShowsTargetAndStepsFollowsAClickSnapshotsAndQuits) {
  if (!have("Xvfb")) GTEST_SKIP() << "Xvfb is not installed (scripts/setup.sh installs xvfb)";
  ASSERT_TRUE(have("xwd")) << "xwd missing: scripts/setup.sh installs x11-apps";
  ASSERT_TRUE(have("xdotool")) << "xdotool missing: scripts/setup.sh installs it";
  Xvfb x;
  ASSERT_TRUE(x.ready()) << "Xvfb did not start";
  const std::string disp = x.display();

  // What the window must show: the ground truth of the scene.
  synth::SynthRecording rec(synth::SynthSpec{19, synth::SceneKind::kStack, 1});
  const Frame f = rec.frame(0);
  const synth::Scene scene = rec.sequence().at(0);
  const SceneView view = ground_truth_view(scene, *f.rgb(), *f.labels());
  ASSERT_TRUE(view.target.has_value());
  ASSERT_GE(view.order.size(), 2u);

  testing::TempDir dir;
  const auto rc_file = dir / "rc";
  const std::string cmd = "( DISPLAY=" + disp + " timeout " + std::to_string(testing::scaled_s(180)) + " " + UNSTACK_EXE +
                          " replay synth:19:stack --view --paused --snapshots " + dir.path().string() +
                          " > " + (dir / "log").string() + " 2>&1; echo $? > " + rc_file.string() +
                          " ) &";
  ASSERT_EQ(std::system(cmd.c_str()), 0);

  Window win;
  std::string wid;
  ASSERT_TRUE(wait_for(
      [&] {
        wid = sh("DISPLAY=" + disp + " timeout 5 xdotool search --onlyvisible --name '^unstack$' 2>/dev/null | head -1");
        if (wid.empty()) return false;
        wid.erase(wid.find_last_not_of("\n") + 1);
        const std::string g =
            sh("DISPLAY=" + disp + " timeout 5 xdotool getwindowgeometry --shell " + wid);
        win = {shell_value(g, "X"), shell_value(g, "Y"), shell_value(g, "WIDTH"),
               shell_value(g, "HEIGHT")};
        return win.w >= 640 && win.h >= 480;
      },
      90s))
      << "no viewer window; log:\n"
      << sh("cat " + (dir / "log").string());
  EXPECT_EQ(win.w, 640);
  EXPECT_EQ(win.h, 480);

  const RegionView& target = *view.find(*view.target);
  const int perimeter = (target.x1 - target.x0) + (target.y1 - target.y0);
  std::optional<RgbImage> shot;
  ASSERT_TRUE(wait_for(
      [&] {
        shot = grab(disp, win, dir / "screen.xwd");
        return shot && count_in_box(*shot, palette::kTarget, target) > perimeter;
      },
      60s))
      << "the target outline never appeared";
  // Kept in the test's working folder (the build tree): CI's record of what the window showed.
  write_png(*shot, "viewer-xvfb.png");
  expect_step_discs(*shot, view);

  // Click another graspable object with something on it: it becomes the target.
  std::optional<SceneView> clicked;
  for (const RegionView& r : view.regions) {
    if (r.id == *view.target || r.structure != "graspable") continue;
    SceneView v = ground_truth_view(scene, *f.rgb(), *f.labels(), r.id);
    if (!clicked || v.order.size() > clicked->order.size()) clicked = v;
  }
  ASSERT_TRUE(clicked.has_value());
  const RegionView& other = *clicked->find(*clicked->target);
  sh("DISPLAY=" + disp + " timeout 5 xdotool mousemove --sync " +
     std::to_string(win.x + other.anchor_x) + " " + std::to_string(win.y + other.anchor_y) +
     " click 1");
  const int other_perimeter = (other.x1 - other.x0) + (other.y1 - other.y0);
  ASSERT_TRUE(wait_for(
      [&] {
        shot = grab(disp, win, dir / "screen.xwd");
        return shot && count_in_box(*shot, palette::kTarget, other) > other_perimeter;
      },
      30s))
      << "clicking object " << other.id << " did not make it the target";
  expect_step_discs(*shot, *clicked);

  // `s` writes a snapshot, `q` ends the run with exit code 0.
  sh("DISPLAY=" + disp + " timeout 5 xdotool key s");
  EXPECT_TRUE(wait_for(
      [&] {
        for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
          if (e.path().filename().string().rfind("snapshot-", 0) == 0) return true;
        }
        return false;
      },
      20s))
      << "no snapshot written";
  sh("DISPLAY=" + disp + " timeout 5 xdotool key q");
  ASSERT_TRUE(wait_for([&] { return std::filesystem::exists(rc_file) &&
                                    std::filesystem::file_size(rc_file) > 0; },
                       60s))
      << "unstack did not exit after q";
  EXPECT_EQ(std::atoi(sh("cat " + rc_file.string()).c_str()), 0) << sh("cat " + (dir / "log").string());
}

}  // namespace
}  // namespace unstack::viz
