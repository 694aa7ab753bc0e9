// The overlay draws what the view says: one arrow per relation in its type's colour and style, the
// right step number on each object, the target outlined. Checked on the pixels, not only on what
// the renderer reports.
#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/imgproc.hpp>

#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/viz/ground_truth.hpp"
#include "unstack/viz/overlay.hpp"
#include "unstack/viz/sinks.hpp"

namespace unstack::viz {
namespace {

using support::SupportType;

cv::Mat mask_of(const RgbImage& img, Rgb8 c) {
  cv::Mat m(img.height(), img.width(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) {
      if (img.at(x, y) == c) m.at<std::uint8_t>(y, x) = 255;
    }
  }
  return m;
}

// Connected components of colour `c` with at least `min_area` pixels, as their centroids.
std::vector<cv::Point2d> components(const RgbImage& img, Rgb8 c, int min_area) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask_of(img, c), labels, stats, centroids, 8);
  std::vector<cv::Point2d> out;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) >= min_area) {
      out.emplace_back(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
    }
  }
  return out;
}

// A hand-made scene: four boxes side by side on a "table", three supports of each type, a target.
//   table(1) below-> box 2; box 2 below-> box 3 (on top); box 4 leans on box 2 (side);
//   bowl 5 contains 6.
SceneView hand_made_view() {
  const int w = 640, h = 480;
  std::vector<std::uint16_t> px(static_cast<std::size_t>(w) * h, 0);
  const auto fill = [&](int x0, int y0, int x1, int y1, std::uint16_t id) {
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) px[static_cast<std::size_t>(y) * w + x] = id;
    }
  };
  fill(0, 400, 639, 479, 1);    // table
  fill(100, 300, 220, 399, 2);  // box 2 on the table
  fill(120, 180, 200, 299, 3);  // box 3 on box 2
  fill(221, 250, 300, 399, 4);  // box 4 leaning on box 2
  fill(420, 250, 560, 399, 5);  // bowl 5
  fill(460, 150, 520, 249, 6);  // 6 in bowl 5 (sticking out)
  SceneView v;
  v.labels = LabelImage(w, h, std::move(px));
  v.rgb = RgbImage::filled(w, h, Rgb8{90, 90, 90});
  v.regions = regions_from_labels(v.labels);
  for (RegionView& r : v.regions) {
    r.name = "obj " + std::to_string(r.id);
    r.structure = r.id == 1 ? "furniture" : "graspable";
    r.plane = r.id == 1;
  }
  v.target = 2;
  v.target_state = "tracked";
  v.relations = {{1, 2, SupportType::kBelow, 1.0}, {2, 3, SupportType::kBelow, 0.9},
                 {2, 4, SupportType::kSide, 0.8}, {5, 6, SupportType::kContain, 0.7}};
  v.order = {3, 4, 2};
  v.title = "hand-made";
  return v;
}

TEST(Overlay, ReportsOneArrowPerRelationAndOneStepPerOrderEntry) {
  const SceneView v = hand_made_view();
  const Overlay o = render_overlay(v);
  ASSERT_EQ(o.image.width(), 640);
  ASSERT_EQ(o.image.height(), 480);
  ASSERT_EQ(o.report.arrows.size(), 4u);
  EXPECT_EQ(o.report.arrows[2].type, SupportType::kSide);
  ASSERT_EQ(o.report.steps.size(), 3u);
  EXPECT_EQ(o.report.steps[0].id, 3);
  EXPECT_EQ(o.report.steps[0].step, 1);
  EXPECT_EQ(o.report.steps[2].id, 2);
  EXPECT_EQ(o.report.steps[2].step, 3);
  EXPECT_EQ(o.report.outlined_regions, 6);
  EXPECT_TRUE(o.report.target_outlined);
}

TEST(Overlay, SolidArrowsAreOneComponentEachInTheirColour) {
  OverlayOptions only_arrows;
  only_arrows.outlines = only_arrows.classes = only_arrows.steps = only_arrows.legend =
      only_arrows.title = only_arrows.latency = false;
  const Overlay o = render_overlay(hand_made_view(), only_arrows);
  // Two "below" arrows (1->2, 2->3), drawn apart: two solid orange components.
  EXPECT_EQ(components(o.image, palette::kBelow, 30).size(), 2u);
  // The side arrow is dashed: several cyan pieces, the contain arrow dotted: many magenta dots.
  EXPECT_GE(components(o.image, palette::kSide, 5).size(), 2u);
  EXPECT_GE(components(o.image, palette::kContain, 5).size(), 2u);
  // Nothing else carries these colours.
  SceneView none = hand_made_view();
  none.relations.clear();
  const Overlay empty = render_overlay(none, only_arrows);
  EXPECT_EQ(cv::countNonZero(mask_of(empty.image, palette::kBelow)), 0);
  EXPECT_EQ(cv::countNonZero(mask_of(empty.image, palette::kSide)), 0);
  EXPECT_EQ(cv::countNonZero(mask_of(empty.image, palette::kContain)), 0);
}

// A reference disc with the number `k`, drawn the way the overlay draws step numbers.
double disc_match(const RgbImage& img, const DrawnStep& s, int k) {
  const int r = s.radius;
  cv::Mat ref(2 * r + 1, 2 * r + 1, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Point c(r, r);
  cv::circle(ref, c, r, cv::Scalar(palette::kStepFill.b, palette::kStepFill.g, palette::kStepFill.r),
             cv::FILLED, cv::LINE_8);
  const std::string text = std::to_string(k);
  const cv::Size ts = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, nullptr);
  cv::putText(ref, text, c + cv::Point(-ts.width / 2, ts.height / 2), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  // Mean absolute difference inside the disc.
  double sum = 0;
  int n = 0;
  for (int dy = -r + 1; dy <= r - 1; ++dy) {
    for (int dx = -r + 1; dx <= r - 1; ++dx) {
      if (dx * dx + dy * dy > (r - 1) * (r - 1)) continue;
      const Rgb8 a = img.at(s.x + dx, s.y + dy);
      const auto& b = ref.at<cv::Vec3b>(r + dy, r + dx);
      sum += std::abs(a.r - b[2]) + std::abs(a.g - b[1]) + std::abs(a.b - b[0]);
      ++n;
    }
  }
  return sum / n;
}

TEST(Overlay, EachObjectCarriesItsStepNumberOnAYellowDisc) {
  OverlayOptions o;
  o.legend = false;
  const SceneView v = hand_made_view();
  const Overlay ov = render_overlay(v, o);
  const auto discs = components(ov.image, palette::kStepFill, 60);
  ASSERT_EQ(discs.size(), v.order.size());
  for (const DrawnStep& s : ov.report.steps) {
    // The disc is at the object's anchor, inside the object.
    EXPECT_EQ(v.label_at(s.x, s.y), s.id);
    // And it shows its own number better than any other.
    const double own = disc_match(ov.image, s, s.step);
    EXPECT_LT(own, 1.0) << "step " << s.step;
    for (int k = 1; k <= 9; ++k) {
      if (k != s.step) {
        EXPECT_GT(disc_match(ov.image, s, k), own + 5) << s.step << " vs " << k;
      }
    }
  }
}

TEST(Overlay, TargetOutlineLiesOnTheTargetBorderOnly) {
  OverlayOptions o;
  o.legend = o.classes = o.title = false;
  const SceneView v = hand_made_view();
  const Overlay ov = render_overlay(v, o);
  const cv::Mat green = mask_of(ov.image, palette::kTarget);
  const RegionView& t = *v.find(2);
  const cv::Rect box(t.x0 - 2, t.y0 - 2, t.x1 - t.x0 + 5, t.y1 - t.y0 + 5);
  const int inside = cv::countNonZero(green(box));
  EXPECT_GT(inside, 2 * ((t.x1 - t.x0) + (t.y1 - t.y0)));  // at least the perimeter, thickened
  EXPECT_EQ(cv::countNonZero(green) - inside, 0);
  SceneView other = v;
  other.target = 5;
  const cv::Mat green5 = mask_of(render_overlay(other, o).image, palette::kTarget);
  EXPECT_EQ(cv::countNonZero(green5(box)), 0);
}

// A generated scene with its ground truth: one arrow per kept edge of the tree of support, one
// disc per removal step, numbered in the ground-truth order.
TEST(Overlay, SyntheticStackSceneShowsTheGroundTruthPlan) {
  synth::SynthRecording rec(synth::SynthSpec{19, synth::SceneKind::kStack, 1});
  const synth::RenderedFrame f = rec.render(0);
  const synth::Scene scene = rec.sequence().at(0);
  const SceneView v = ground_truth_view(scene, f.rgb, f.labels);
  ASSERT_TRUE(v.target.has_value());
  const synth::SupportPlan plan = synth::support_plan(scene.active_links(), *v.target);
  ASSERT_GE(plan.removal_order.size(), 2u) << "seed 19 stack: expected something on the target";
  OverlayOptions o;
  o.legend = false;
  const Overlay ov = render_overlay(v, o);
  if (const char* dump = std::getenv("UNSTACK_VIZ_DUMP")) write_png(ov.image, dump);
  std::size_t visible_edges = 0;
  for (const auto& e : plan.tree) {
    if (v.find(static_cast<std::uint16_t>(e.parent)) && v.find(static_cast<std::uint16_t>(e.child))) {
      ++visible_edges;
    }
  }
  EXPECT_EQ(ov.report.arrows.size(), visible_edges);
  EXPECT_EQ(ov.report.steps.size(), plan.removal_order.size());
  for (std::size_t i = 0; i < ov.report.steps.size(); ++i) {
    EXPECT_EQ(ov.report.steps[i].id, plan.removal_order[i]);
    EXPECT_EQ(ov.report.steps[i].step, static_cast<int>(i) + 1);
  }
  // Pixels: every arrow's shaft is mostly its type's colour (the discs and heads drawn later may
  // cover its ends), and one yellow disc per step.
  for (const DrawnArrow& a : ov.report.arrows) {
    const Rgb8 c = relation_colour(a.type);
    int hit = 0, n = 0;
    for (double s = 0.15; s <= 0.6; s += 0.05) {
      const int x = static_cast<int>(std::lround(a.x0 + s * (a.x1 - a.x0)));
      const int y = static_cast<int>(std::lround(a.y0 + s * (a.y1 - a.y0)));
      bool near = false;
      for (int dy = -1; dy <= 1 && !near; ++dy) {
        for (int dx = -1; dx <= 1 && !near; ++dx) near = ov.image.at(x + dx, y + dy) == c;
      }
      hit += near;
      ++n;
    }
    EXPECT_GE(hit, a.type == SupportType::kBelow ? n / 2 : n / 3)
        << a.supporter << "->" << a.supported;
  }
  EXPECT_EQ(components(ov.image, palette::kStepFill, 60).size(), plan.removal_order.size());
  EXPECT_TRUE(ov.report.target_outlined);
}

TEST(Regions, AnchorLiesInsideEvenForARing) {
  const int w = 100, h = 100;
  std::vector<std::uint16_t> px(w * h, 0);
  for (int y = 10; y < 90; ++y) {
    for (int x = 10; x < 90; ++x) {
      if (x < 30 || x >= 70 || y < 30 || y >= 70) px[y * w + x] = 7;  // a square ring
    }
  }
  const auto regions = regions_from_labels(LabelImage(w, h, std::move(px)));
  ASSERT_EQ(regions.size(), 1u);
  const RegionView& r = regions[0];
  EXPECT_EQ(r.id, 7);
  EXPECT_EQ(r.x0, 10);
  EXPECT_EQ(r.x1, 89);
  const bool in_ring = r.anchor_x < 30 || r.anchor_x >= 70 || r.anchor_y < 30 || r.anchor_y >= 70;
  EXPECT_TRUE(in_ring) << r.anchor_x << "," << r.anchor_y;
}

}  // namespace
}  // namespace unstack::viz
