// Detection by template: SIFT + RANSAC, region merging, and the bad-input messages.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "test_support.hpp"
#include "unit/target/scene_frames.hpp"
#include "unit/target/synth_templates.hpp"
#include "unstack/io/recordings.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/target/detector.hpp"

namespace {

using namespace unstack;
namespace ut = unstack::testing;
using namespace unstack::target;

double share_on(const Detection& d, const LabelImage& gt, auto is_object) {
  int on = 0;
  for (const auto& p : d.inlier_points) {
    const int x = static_cast<int>(p[0] + 0.5f), y = static_cast<int>(p[1] + 0.5f);
    on += gt.contains(x, y) && is_object(gt.at(x, y));
  }
  return d.inlier_points.empty() ? 0.0 : static_cast<double>(on) / static_cast<double>(d.inlier_points.size());
}

double iou(const LabelImage& gt, auto is_object, const LabelImage& seg, const std::vector<std::uint16_t>& ids) {
  std::size_t i = 0, u = 0;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    const bool a = is_object(gt.data()[k]);
    const bool b = std::find(ids.begin(), ids.end(), seg.data()[k]) != ids.end();
    i += a && b;
    u += a || b;
  }
  return u ? static_cast<double>(i) / static_cast<double>(u) : 0.0;
}

// synth:29 (test split): object 9 is a book seen at about 1 m; its template is the book rendered
// alone 0.6 m away from a direction 8.6 degrees around the vertical from the scene camera's.
struct SynthCase {
  synth::SynthRecording rec{{29, synth::SceneKind::kMixed, 1}};
  Frame frame = rec.frame(0);
  static constexpr int kObject = 9;
  ut::RgbaTemplate templ = ut::studio_template(rec.sequence().scene.object(kObject),
                                                         rec.sequence().scene.T_WD, 0.15, 0.6);
};

TEST(Detector, FindsATemplateRenderedFromTheGeneratorsTexturesOnTheRightObject) {
  const SynthCase c;
  const Template t = Template::from_image(c.templ.rgb, c.templ.mask, "synth-29-9");
  const Segmentation seg = ut::segmentation_of(*c.frame.labels());
  const Detection d = Detector().detect(t, *c.frame.rgb(), seg);
  ASSERT_TRUE(d.found) << d.why;
  EXPECT_GE(d.inliers, 8);
  EXPECT_GE(d.inlier_ratio, 0.2);
  const auto is_obj = [](std::uint16_t l) { return l == SynthCase::kObject; };
  EXPECT_GE(share_on(d, *c.frame.labels(), is_obj), 0.9);
  EXPECT_EQ(d.regions, std::vector<std::uint16_t>{SynthCase::kObject});
}

TEST(Detector, MergesEveryRegionOfASplitObject) {
  const SynthCase c;
  const Template t = Template::from_image(c.templ.rgb, c.templ.mask, "synth-29-9");
  // Ground truth with the book cut in two along the middle column of its pixels: id 9 left,
  // id 900 right (an over-segmentation).
  const LabelImage& gt = *c.frame.labels();
  int x0 = gt.width(), x1 = -1;
  for (int y = 0; y < gt.height(); ++y) {
    for (int x = 0; x < gt.width(); ++x) {
      if (gt.at(x, y) == SynthCase::kObject) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
      }
    }
  }
  auto px = gt.copy_pixels();
  for (int y = 0; y < gt.height(); ++y) {
    for (int x = (x0 + x1) / 2; x < gt.width(); ++x) {
      auto& l = px[static_cast<std::size_t>(y * gt.width() + x)];
      if (l == SynthCase::kObject) l = 900;
    }
  }
  const Segmentation seg = ut::segmentation_of(LabelImage(gt.width(), gt.height(), std::move(px)));
  const Detection d = Detector().detect(t, *c.frame.rgb(), seg);
  ASSERT_TRUE(d.found) << d.why;
  EXPECT_EQ(d.regions, (std::vector<std::uint16_t>{SynthCase::kObject, 900}));
  EXPECT_LE(d.x0, x0 + 2);
  EXPECT_GE(d.x1, x1 - 2);
}

TEST(Detector, TheRealSegmenterOutputIsMergedToCoverTheObject) {
  const SynthCase c;
  const Template t = Template::from_image(c.templ.rgb, c.templ.mask, "synth-29-9");
  const Segmentation seg = Segmenter(Calibration::nyu_default()).segment(c.frame);
  const Detection d = Detector().detect(t, *c.frame.rgb(), seg);
  ASSERT_TRUE(d.found) << d.why;
  const auto is_obj = [](std::uint16_t l) { return l == SynthCase::kObject; };
  EXPECT_GE(iou(*c.frame.labels(), is_obj, seg.labels, d.regions), 0.6);
}

TEST(Detector, ReportsNotFoundForAnObjectThatIsNotInTheScene) {
  const SynthCase c;
  // A package of another test scene (synth:39) is not in synth:29.
  const synth::SynthRecording other({39, synth::SceneKind::kMixed, 1});
  const auto tt = ut::studio_template(other.sequence().scene.object(11), other.sequence().scene.T_WD, 0.15, 0.6);
  const Template t = Template::from_image(tt.rgb, tt.mask, "synth-39-11");
  const Detection d = Detector().detect(t, *c.frame.rgb(), ut::segmentation_of(*c.frame.labels()));
  EXPECT_FALSE(d.found);
  EXPECT_TRUE(d.regions.empty());
  EXPECT_FALSE(d.why.empty());
}

TEST(Detector, AMissingTemplateNamesTheFile) {
  try {
    (void)Template::load("/nonexistent/dir/cereal.png");
    FAIL() << "no error";
  } catch (const TemplateError& e) {
    EXPECT_EQ(e.exit_code(), ExitCode::kInput);
    EXPECT_EQ(e.path(), "/nonexistent/dir/cereal.png");
    EXPECT_NE(std::string(e.what()).find("template image not found"), std::string::npos) << e.what();
  }
}

TEST(Detector, AnUnreadableTemplateNamesTheFile) {
  const ut::TempDir dir;
  const std::string path = (dir / "garbage.png").string();
  std::ofstream(path) << "this is not a png";
  try {
    (void)Template::load(path);
    FAIL() << "no error";
  } catch (const TemplateError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find("cannot read the template image"), std::string::npos) << e.what();
  }
}

TEST(Detector, AFeaturelessTemplateSaysSoAndSuggestsARegionOrPixelTarget) {
  const ut::TempDir dir;
  const std::string path = (dir / "plain.png").string();
  ASSERT_TRUE(cv::imwrite(path, cv::Mat(120, 160, CV_8UC3, cv::Scalar(40, 180, 200))));
  try {
    (void)Template::load(path);
    FAIL() << "no error";
  } catch (const TemplateError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(path), std::string::npos) << w;
    EXPECT_NE(w.find("template has 0 SIFT features, fewer than the 12 needed"), std::string::npos) << w;
    EXPECT_NE(w.find("--target region:N or --target px:X,Y"), std::string::npos) << w;
  }
}

// Real data: the template is a crop of one OSD learn scene's object (its ground-truth box),
// written to a temporary folder at test time; the object is found in the scene and the merged
// regions of our segmentation cover it.
TEST(Detector, FindsAnObjectCroppedFromARealOsdScene) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn3.pcd");
  auto rec = open_pcd(ut::real_data("osd-learn/learn3.pcd"));
  const Frame f = *rec->next();
  ASSERT_TRUE(f.labels() && f.rgb());
  const LabelImage& gt = *f.labels();
  const std::uint16_t object = 2;  // labels 20..29
  const auto is_obj = [&](std::uint16_t l) { return l >= 10 && l / 10 == object; };
  int x0 = gt.width(), y0 = gt.height(), x1 = -1, y1 = -1;
  for (int y = 0; y < gt.height(); ++y) {
    for (int x = 0; x < gt.width(); ++x) {
      if (!is_obj(gt.at(x, y))) continue;
      x0 = std::min(x0, x);
      y0 = std::min(y0, y);
      x1 = std::max(x1, x);
      y1 = std::max(y1, y);
    }
  }
  ASSERT_GT(x1 - x0, 30);
  cv::Mat crop(y1 - y0 + 1, x1 - x0 + 1, CV_8UC3);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const Rgb8 p = f.rgb()->at(x, y);
      crop.at<cv::Vec3b>(y - y0, x - x0) = {p.b, p.g, p.r};
    }
  }
  const ut::TempDir dir;
  const std::string path = (dir / "osd-learn3-object2.png").string();
  ASSERT_TRUE(cv::imwrite(path, crop));
  const Template t = Template::load(path);
  const Segmentation seg = Segmenter(rec->info().calibration).segment(f);
  const Detection d = Detector().detect(t, *f.rgb(), seg);
  ASSERT_TRUE(d.found) << d.why;
  EXPECT_GE(d.inliers, 20);
  // The crop is the object's box: a few inliers fall on the table inside it.
  EXPECT_GE(share_on(d, gt, is_obj), 0.8);
  EXPECT_GE(iou(gt, is_obj, seg.labels, d.regions), 0.6);
}

}  // namespace
