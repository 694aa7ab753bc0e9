// The segmenter on a rendered scene with exact ground truth (a box standing on a box, a third box
// apart, on a table), on OSD frames against PCL's organised pipeline, and the incremental call.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <random>

#include "test_support.hpp"
#include "unstack/io/recordings.hpp"
#include "unstack/segment/evaluation.hpp"
#include "unstack/segment/pcl_baselines.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack {
namespace {

struct Box {
  Eigen::Vector3d lo, hi;  // world, metres, z up
  std::uint16_t label;
  Rgb8 colour;
  std::optional<Rgb8> top = std::nullopt;  ///< colour of the faces across z, if another
};

struct Rendered {
  DepthImage depth;
  RgbImage rgb;
  LabelImage truth;
  Eigen::Vector3d up_in_camera;
};

/// Ray casts boxes on a table (z = 0) from a camera 0.9 m above it looking 1 m ahead and down,
/// with 1 mm Gaussian depth noise (fixed seed). Labels in the OSD convention.
Rendered render(const std::vector<Box>& boxes, const Intrinsics& k) {
  const Eigen::Vector3d eye(0, 0, 0.9), target(0, 1.0, 0);
  const Eigen::Vector3d f = (target - eye).normalized();
  const Eigen::Vector3d r = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = f.cross(r);
  std::vector<float> depth(640 * 480, 0.0f);
  std::vector<Rgb8> rgb(640 * 480, Rgb8{120, 100, 80});
  std::vector<std::uint16_t> truth(640 * 480, 0);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3d dir = r * ((u - k.cx) / k.fx) + down * ((v - k.cy) / k.fy) + f;
      double best = 1e9;
      std::uint16_t label = 0;
      Rgb8 colour{120, 100, 80};
      if (dir.z() < 0) {
        const double t = -eye.z() / dir.z();
        const Eigen::Vector3d p = eye + t * dir;
        if (std::abs(p.x()) < 1.0 && p.y() > 0 && p.y() < 2.5) {
          best = t;
          label = 1;
        }
      }
      for (const Box& b : boxes) {
        double t0 = 0, t1 = 1e9;
        int entry = -1;  // the axis of the face the ray enters by
        bool hit = true;
        for (int a = 0; a < 3 && hit; ++a) {
          if (std::abs(dir(a)) < 1e-12) {
            hit = eye(a) >= b.lo(a) && eye(a) <= b.hi(a);
            continue;
          }
          double ta = (b.lo(a) - eye(a)) / dir(a), tb = (b.hi(a) - eye(a)) / dir(a);
          if (ta > tb) std::swap(ta, tb);
          if (ta > t0) {
            t0 = ta;
            entry = a;
          }
          t1 = std::min(t1, tb);
          hit = t0 <= t1;
        }
        if (hit && t0 < best) {
          best = t0;
          label = b.label;
          colour = entry == 2 && b.top ? *b.top : b.colour;
        }
      }
      const auto i = static_cast<std::size_t>(v * 640 + u);
      if (label != 0) {
        depth[i] = static_cast<float>(best) + noise(rng);  // camera z = t (dir has unit f part)
        truth[i] = label;
        rgb[i] = colour;
      }
    }
  }
  Rendered out{DepthImage(640, 480, std::move(depth)), RgbImage(640, 480, std::move(rgb)),
               LabelImage(640, 480, std::move(truth)), Eigen::Vector3d::Zero()};
  // World up in the camera frame (x = r, y = down, z = f).
  out.up_in_camera = Eigen::Vector3d(r.z(), down.z(), f.z());
  return out;
}

Intrinsics vga() { return Intrinsics{525.0, 525.0, 319.5, 239.5, 640, 480}; }

std::vector<Box> stacked_scene() {
  return {{{-0.10, 0.90, 0.0}, {0.10, 1.10, 0.10}, 20, {200, 40, 40}},
          {{-0.05, 0.95, 0.10}, {0.05, 1.05, 0.25}, 30, {40, 200, 40}},
          {{0.25, 0.90, 0.0}, {0.35, 1.00, 0.15}, 40, {40, 40, 200}}};
}

// A box standing on a box is two regions, the table is a plane, gravity points down.
TEST(Segmenter, SplitsABoxStandingOnABox) {
  const Rendered s = render(stacked_scene(), vga());
  const Segmenter seg(Calibration::registered(vga(), "test"));
  const DepthStageResult d = seg.depth_stage().process(s.depth, s.rgb);
  const Segmentation out = seg.segment(d, s.rgb);
  const auto scores = score_osd_objects(s.truth, out.labels);
  ASSERT_EQ(scores.size(), 3u);
  for (const ObjectScore& o : scores) {
    EXPECT_GT(o.best_iou, 0.85) << "object " << o.object;
    EXPECT_FALSE(o.under) << "object " << o.object;
    EXPECT_FALSE(o.over) << "object " << o.object;
  }
  // Every plane region lies on the table; the largest has the table's normal.
  const Region* largest = nullptr;
  for (const Region& r : out.regions) {
    if (r.kind != RegionKind::kPlane) continue;
    std::size_t on_table = 0;
    for (std::size_t i = 0; i < out.labels.size(); ++i) {
      on_table += out.labels.data()[i] == r.id && s.truth.data()[i] == 1;
    }
    EXPECT_GT(static_cast<double>(on_table), 0.95 * static_cast<double>(r.pixels))
        << r.id << " centroid " << r.centroid.transpose() << " min " << r.box_min.transpose()
        << " max " << r.box_max.transpose() << " n " << r.normal.transpose();
    if (!largest || r.pixels > largest->pixels) largest = &r;
  }
  ASSERT_NE(largest, nullptr);
  EXPECT_GT(largest->normal.dot(s.up_in_camera), std::cos(3.0 * M_PI / 180.0));
  ASSERT_TRUE(out.gravity.has_value());
  EXPECT_GT(out.gravity->dot(-s.up_in_camera), std::cos(3.0 * M_PI / 180.0));
}

/// The scored objects of a rendered scene segmented with `config`.
std::vector<ObjectScore> segment_and_score(const Rendered& s, const SegmenterConfig& config) {
  const Segmenter seg(Calibration::registered(vga(), "test"), config);
  const DepthStageResult d = seg.depth_stage().process(s.depth, s.rgb);
  return score_osd_objects(s.truth, seg.segment(d, s.rgb).labels);
}

// A box whose top is printed in another colour than its sides (blue on red) is one region: a clear convex fold, depth-continuous along its length, is an edge of one object
// whatever the colours. With that exemption off the colour edge cuts the top off.
TEST(Segmenter, KeepsABoxWithDifferentlyColouredFacesWhole) {
  const std::vector<Box> boxes = {
      {{-0.10, 0.90, 0.0}, {0.10, 1.10, 0.15}, 20, {200, 40, 40}, Rgb8{40, 40, 200}}};
  const Rendered s = render(boxes, vga());
  const auto whole = segment_and_score(s, {});
  ASSERT_EQ(whole.size(), 1u);
  EXPECT_GT(whole[0].best_iou, 0.9);
  EXPECT_FALSE(whole[0].over);
  SegmenterConfig off;
  off.colour_spares_convex_folds = false;
  const auto cut = segment_and_score(s, off);
  ASSERT_EQ(cut.size(), 1u);
  std::printf("with the exemption: best IoU %.3f; without: %.3f\n", whole[0].best_iou,
              cut[0].best_iou);
  EXPECT_TRUE(cut[0].over);
  EXPECT_LT(cut[0].best_iou, 0.9);
}

// A wide box seen on both sides of a taller, narrower box standing in front of it is one region
// (its two visible parts are joined across the occluder); with the join off it is two.
TEST(Segmenter, JoinsTheTwoVisiblePartsOfAnOccludedBox) {
  const std::vector<Box> boxes = {{{-0.20, 1.20, 0.0}, {0.20, 1.30, 0.20}, 20, {200, 200, 60}},
                                  {{-0.05, 0.90, 0.0}, {0.05, 1.00, 0.50}, 30, {200, 60, 40}}};
  const Rendered s = render(boxes, vga());
  const auto on = segment_and_score(s, {});
  ASSERT_EQ(on.size(), 2u);
  for (const ObjectScore& o : on) {
    EXPECT_GT(o.best_iou, 0.85) << "object " << o.object;
    EXPECT_FALSE(o.over) << "object " << o.object;
    EXPECT_FALSE(o.under) << "object " << o.object;
  }
  SegmenterConfig off;
  off.occluded_max_gap = 0.0;
  const auto split = segment_and_score(s, off);
  ASSERT_EQ(split.size(), 2u);
  EXPECT_EQ(split[0].object, 2);
  EXPECT_TRUE(split[0].over);
  EXPECT_LT(split[0].best_iou, 0.7);
}

// Two boxes side by side behind an occluder, their faces 10 cm apart along the view, are two
// objects: the face of one continued across the occluder does not meet the other.
TEST(Segmenter, KeepsTwoBoxesBehindAnOccluderApartWhenTheirFacesDoNotMeet) {
  const std::vector<Box> boxes = {{{-0.22, 1.30, 0.0}, {-0.01, 1.40, 0.20}, 20, {200, 200, 60}},
                                  {{0.01, 1.20, 0.0}, {0.22, 1.30, 0.20}, 30, {200, 200, 60}},
                                  {{-0.05, 0.90, 0.0}, {0.05, 1.00, 0.50}, 40, {200, 60, 40}}};
  const Rendered s = render(boxes, vga());
  const auto scores = segment_and_score(s, {});
  ASSERT_EQ(scores.size(), 3u);
  for (const ObjectScore& o : scores) {
    EXPECT_GT(o.best_iou, 0.85) << "object " << o.object;
    EXPECT_FALSE(o.under) << "object " << o.object;
  }
}

// Region statistics: pixel counts add up and 3D boxes contain the centroids.
TEST(Segmenter, RegionStatisticsAreConsistent) {
  const Rendered s = render(stacked_scene(), vga());
  const Segmenter seg(Calibration::registered(vga(), "test"));
  const Segmentation out = seg.segment(seg.depth_stage().process(s.depth, s.rgb), s.rgb);
  std::size_t labelled = 0;
  for (std::uint16_t l : out.labels.pixels()) labelled += l != 0;
  std::size_t sum = 0;
  for (const Region& r : out.regions) {
    sum += r.pixels;
    EXPECT_TRUE((r.centroid.array() >= r.box_min.array() - 1e-9).all());
    EXPECT_TRUE((r.centroid.array() <= r.box_max.array() + 1e-9).all());
    EXPECT_NE(out.find(r.id), nullptr);
  }
  EXPECT_EQ(sum, labelled);
  EXPECT_EQ(out.find(60000), nullptr);
}

// Unchanged frame: the incremental call returns the same labels and ids. A change over one
// object keeps every region it does not touch, pixel for pixel.
TEST(Segmenter, IncrementalKeepsUntouchedRegionsAndIds) {
  const Rendered s = render(stacked_scene(), vga());
  FrameData fd;
  fd.metric_depth = s.depth;
  fd.rgb = s.rgb;
  const Frame frame(fd);
  const Segmenter seg(Calibration::registered(vga(), "test"));
  const Segmentation first = seg.segment(frame);
  const Segmentation same = seg.segment_incremental(frame, first, MaskImage::filled(640, 480, 0));
  EXPECT_EQ(same.labels, first.labels);
  ASSERT_EQ(same.regions.size(), first.regions.size());

  // Mark the separate box (truth 40) as changed.
  std::vector<std::uint8_t> mask(640 * 480, 0);
  std::uint16_t changed_id = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (s.truth.data()[i] == 40) {
      mask[i] = 1;
      changed_id = first.labels.data()[i];
    }
  }
  ASSERT_NE(changed_id, 0);
  const Segmentation next = seg.segment_incremental(frame, first, MaskImage(640, 480, mask));
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const std::uint16_t l = first.labels.data()[i];
    if (l != 0 && l != changed_id && s.truth.data()[i] != 1) {
      ASSERT_EQ(next.labels.data()[i], l) << "pixel " << i;
    }
  }
}

// OSD scenes of every category against PCL's organised planes + connected components, in the
// same run: the segmenter must reach a sane floor and beat PCL on mean IoU and on IoU >= 0.5.
TEST(Segmenter, BeatsPclOrganisedPipelineOnOsdScenes) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn20.pcd");
  std::vector<ObjectScore> ours, pcl;
  for (const char* name :
       {"learn3.pcd", "learn20.pcd", "learn22.pcd", "learn29.pcd", "learn36.pcd", "learn40.pcd"}) {
    auto rec = open_pcd(testing::real_data(std::string("osd-learn/") + name));
    const Frame f = *rec->next();
    const Segmenter seg(rec->info().calibration);
    const auto s = score_osd_objects(*f.labels(), seg.segment(f).labels);
    ours.insert(ours.end(), s.begin(), s.end());
    const Cloud cloud = depth_to_cloud(*f.metric_depth(), rec->info().calibration.rgb);
    const auto p = score_osd_objects(*f.labels(), pcl_planes_connected_components(cloud, *f.rgb()));
    pcl.insert(pcl.end(), p.begin(), p.end());
  }
  const ScoreSummary a = summarise(ours), b = summarise(pcl);
  std::printf("ours: mean IoU %.3f, IoU>=.5 %.3f, under %.3f; PCL OCC: %.3f, %.3f, %.3f\n",
              a.mean_iou, a.iou50, a.under, b.mean_iou, b.iou50, b.under);
  EXPECT_GE(a.objects, 10u);
  EXPECT_GT(a.mean_iou, 0.8);
  EXPECT_GT(a.iou50, 0.9);
  EXPECT_GT(a.mean_iou, b.mean_iou);
  EXPECT_GE(a.iou50, b.iou50);
  EXPECT_LE(a.under, b.under);
}

/// The score of ground-truth object `object` of an OSD learn frame segmented with `config`.
ObjectScore osd_object_score(const std::string& name, int object, const SegmenterConfig& config) {
  auto rec = open_pcd(testing::real_data("osd-learn/" + name));
  const Frame f = *rec->next();
  const Segmenter seg(rec->info().calibration, config);
  for (const ObjectScore& o : score_osd_objects(*f.labels(), seg.segment(f).labels)) {
    if (o.object == object) return o;
  }
  ADD_FAILURE() << name << ": no object " << object;
  return ObjectScore{};
}

// learn28 and learn31 (a box behind a standing box that hides its middle): the OSD labels give
// both visible parts the same object; the segmenter joins them (IoU >= 0.8, not over-segmented)
// and, with the join off, splits them.
TEST(Segmenter, JoinsOccludedObjectPartsInOsdLearn28And31) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn28.pcd");
  for (const char* name : {"learn28.pcd", "learn31.pcd"}) {
    auto object3 = [&](const SegmenterConfig& config) { return osd_object_score(name, 3, config); };
    const ObjectScore on = object3({});
    EXPECT_GE(on.best_iou, 0.8) << name;
    EXPECT_FALSE(on.over) << name;
    EXPECT_FALSE(on.under) << name;
    SegmenterConfig off;
    off.occluded_max_gap = 0.0;
    const ObjectScore split = object3(off);
    EXPECT_TRUE(split.over) << name;
    EXPECT_LT(split.best_iou, 0.6) << name;
  }
}

// learn14 (a white box lying on its side, its front face green, behind an orange box): the fold
// between its top and its front breaks into one-pixel strips, one per row, whose mean normals
// make one pair of strips look concave; strips are not faces, so the box stays one region
// (IoU >= 0.8, not over-segmented). With the width test off its front face is cut off, when the
// fold-fit test (SegmenterConfig::fold_fit, session 13: both strips fit one plane) is off too:
// that test alone also keeps this box whole.
TEST(Segmenter, AFoldBrokenIntoStripsDoesNotSplitABoxInOsdLearn14) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn14.pcd");
  const ObjectScore whole = osd_object_score("learn14.pcd", 3, {});
  EXPECT_GE(whole.best_iou, 0.8);
  EXPECT_FALSE(whole.over);
  EXPECT_FALSE(whole.under);
  SegmenterConfig off;
  off.planar_min_width = 0.0;
  off.fold_fit = 0.0;
  const ObjectScore cut = osd_object_score("learn14.pcd", 3, off);
  EXPECT_TRUE(cut.over);
  EXPECT_LT(cut.best_iou, 0.8);
}

// learn6 (a small box standing in front of a larger one): the fold between the small box's foot
// and the table breaks into strips, and the lower ones, bent towards the table, meet the box's
// front at a concave link; joined to the one object they border, they are no object of their
// own: as many object regions as objects, each with IoU >= 0.9. With the join off the band is a
// third object region, when the fold-fit test (session 13) is off too: with it on, the band
// joins the box even without the strip join.
TEST(Segmenter, TheBandAlongABoxFootIsNotAnObjectInOsdLearn6) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn6.pcd");
  auto rec = open_pcd(testing::real_data("osd-learn/learn6.pcd"));
  const Frame f = *rec->next();
  auto objects = [&](const SegmenterConfig& config) {
    const Segmenter seg(rec->info().calibration, config);
    const Segmentation s = seg.segment(f);
    std::size_t n = 0;
    for (const Region& r : s.regions) n += r.kind == RegionKind::kObject ? 1 : 0;
    for (const ObjectScore& o : score_osd_objects(*f.labels(), s.labels)) {
      EXPECT_GE(o.best_iou, 0.9) << "object " << o.object;
    }
    return n;
  };
  EXPECT_EQ(objects({}), 2u);
  SegmenterConfig off;
  off.join_strip_groups = false;
  off.fold_fit = 0.0;
  EXPECT_EQ(objects(off), 3u);
}

// Containers seen over their near rim. The pot of learn36-38 (handles at both sides): its
// inside is a curved back wall and a flat floor meeting in a fold, the outer wall in front, the
// handles and rim pieces regions of their own. The floor alone is flat and the wall alone shares
// no boundary with the outer wall, so the container test failed on both (best IoU 0.45 / 0.46 /
// 0.79, 36 and 37 over-segmented); tested together (SegmenterConfig::interior_pieces) they are
// one inside. In learn36 the outer wall is narrower than the inside (its left end is a handle
// region), hence the width slack; in learn37 the nearest 1 % of the outer wall lies 2 cm in
// front of the rest, hence the 5 % near quantile. learn35's bowl: its inside reaches 3.4 cm
// beside the outer band in the camera's frame, not in the band's own
// (interior_oriented_footprint). Each counterfactual splits its container again.
TEST(Segmenter, AContainerSeenOverItsRimIsOneRegionInOsdLearn35To38) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn36.pcd");
  struct Case {
    const char* name;
    int object;
    SegmenterConfig off;
  };
  SegmenterConfig no_pieces, no_slack, nearest, camera_frame;
  no_pieces.interior_pieces = false;
  no_slack.interior_width_slack = 1.0;
  nearest.interior_near_quantile = 0.01;
  camera_frame.interior_oriented_footprint = false;
  for (const Case& k : {Case{"learn35.pcd", 4, camera_frame}, Case{"learn36.pcd", 4, no_pieces},
                        Case{"learn36.pcd", 4, no_slack}, Case{"learn37.pcd", 4, nearest},
                        Case{"learn38.pcd", 5, no_pieces}}) {
    const ObjectScore on = osd_object_score(k.name, k.object, {});
    const ObjectScore off = osd_object_score(k.name, k.object, k.off);
    std::printf("%s object %d: best IoU %.3f, counterfactual %.3f\n", k.name, k.object, on.best_iou,
                off.best_iou);
    EXPECT_GE(on.best_iou, 0.85) << k.name;
    EXPECT_FALSE(on.over) << k.name;
    EXPECT_FALSE(on.under) << k.name;
    EXPECT_LT(off.best_iou, 0.8) << k.name;
  }
}

// learn20 (a box standing on a flat box): both boxes are found, each with IoU >= 0.5.
TEST(Segmenter, SplitsStackedBoxesInOsdLearn20) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn20.pcd");
  auto rec = open_pcd(testing::real_data("osd-learn/learn20.pcd"));
  const Frame f = *rec->next();
  const Segmenter seg(rec->info().calibration);
  const auto s = score_osd_objects(*f.labels(), seg.segment(f).labels);
  ASSERT_EQ(s.size(), 2u);
  for (const ObjectScore& o : s) {
    EXPECT_GE(o.best_iou, 0.5) << "object " << o.object;
    EXPECT_FALSE(o.under) << "object " << o.object;
  }
}

}  // namespace
}  // namespace unstack
