// Incremental segmentation on a synthetic sequence (synth:9:sequence:8: a leaf removed, one
// added, one moved, a hand passing): with a change mask over the event's object (its ground-truth
// pixels before and after, dilated by 4), every other object keeps its region id and an added or
// moved object gets a region with IoU >= 0.5. And the window is segmented against the plane the
// whole frame was, not the largest plane region (synth:12:sequence:30, where that is a wall), and
// grows to an object the change reaches, so that the object is not cut by the window's edge
// (synth:32:sequence:30).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "commands_config.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack {
namespace {

/// The change mask of an event: the pixels of `obj` (and of the hand, when there is one) in
/// either frame, dilated by 4 pixels.
MaskImage event_mask(const LabelImage& gt0, const LabelImage& gt1, std::uint16_t obj,
                     std::uint16_t hand) {
  const int w = gt0.width(), h = gt0.height();
  std::vector<std::uint8_t> mask(gt0.size(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::uint16_t a = gt0.at(x, y), b = gt1.at(x, y);
      const bool hit = a == obj || b == obj || (hand && (a == hand || b == hand));
      if (!hit) continue;
      for (int yy = std::max(0, y - 4); yy <= std::min(h - 1, y + 4); ++yy) {
        for (int xx = std::max(0, x - 4); xx <= std::min(w - 1, x + 4); ++xx) {
          mask[static_cast<std::size_t>(yy * w + xx)] = 1;
        }
      }
    }
  }
  return MaskImage(w, h, std::move(mask));
}

/// Each ground-truth object's best IoU with a region of `labels`.
std::map<std::uint16_t, double> best_iou(const LabelImage& labels, const LabelImage& gt) {
  std::map<std::uint16_t, std::size_t> area_gt, area;
  std::map<std::pair<std::uint16_t, std::uint16_t>, std::size_t> inter;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const std::uint16_t g = gt.data()[i], l = labels.data()[i];
    if (g) ++area_gt[g];
    if (l) ++area[l];
    if (g && l) ++inter[{g, l}];
  }
  std::map<std::uint16_t, double> best;
  for (const auto& [g, a] : area_gt) best[g] = 0;
  for (const auto& [key, k] : inter) {
    const double iou =
        static_cast<double>(k) / static_cast<double>(area_gt[key.first] + area[key.second] - k);
    best[key.first] = std::max(best[key.first], iou);
  }
  return best;
}

std::uint16_t majority(const LabelImage& labels, const LabelImage& gt, std::uint16_t id) {
  std::map<std::uint16_t, std::size_t> count;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (gt.data()[i] == id && labels.data()[i] != 0) ++count[labels.data()[i]];
  }
  std::uint16_t best = 0;
  std::size_t n = 0;
  for (const auto& [l, k] : count) {
    if (k > n) {
      n = k;
      best = l;
    }
  }
  return best;
}

TEST(SegmenterIncremental, SyntheticSequenceKeepsIdsOfUnchangedObjects) {
  const synth::SynthRecording rec(synth::SynthSpec{9, synth::SceneKind::kSequence, 8});
  const Segmenter seg(rec.info().calibration);
  int checked = 0;
  for (const synth::SequenceEvent& e : rec.sequence().events) {
    using T = synth::SequenceEvent::Type;
    if (e.frame < 1 || e.frame >= 8 || !(e.type == T::kRemove || e.type == T::kAdd || e.type == T::kMove)) {
      continue;
    }
    const auto i0 = static_cast<std::size_t>(e.frame - 1), i1 = static_cast<std::size_t>(e.frame);
    const LabelImage gt0 = rec.render(i0).labels, gt1 = rec.render(i1).labels;
    const auto hand = static_cast<std::uint16_t>(rec.sequence().hand_id);
    const auto obj = static_cast<std::uint16_t>(e.object);
    const MaskImage change = event_mask(gt0, gt1, obj, hand);
    const std::uint8_t* mask = change.data();
    const Segmentation s0 = seg.segment(rec.frame(i0));
    const Segmentation s1 = seg.segment_incremental(rec.frame(i1), s0, change);
    // The region statistics (updated from the replaced pixels only) equal a full description
    // of the stitched labels and depth.
    {
      const std::vector<Region> full =
          describe_regions(s1.labels, depth_to_cloud(s1.depth, rec.info().calibration.rgb));
      ASSERT_EQ(full.size(), s1.regions.size()) << "event frame " << e.frame;
      for (std::size_t k = 0; k < full.size(); ++k) {
        const Region& a = full[k];
        const Region& b = s1.regions[k];
        EXPECT_EQ(a.id, b.id);
        EXPECT_EQ(a.pixels, b.pixels) << "region " << a.id;
        EXPECT_EQ(a.x0, b.x0);
        EXPECT_EQ(a.x1, b.x1);
        EXPECT_EQ(a.y0, b.y0);
        EXPECT_EQ(a.y1, b.y1);
        EXPECT_LT((a.centroid - b.centroid).norm(), 1e-5) << "region " << a.id;
        EXPECT_LT((a.box_min - b.box_min).norm(), 1e-6) << "region " << a.id;
        EXPECT_LT((a.box_max - b.box_max).norm(), 1e-6) << "region " << a.id;
      }
    }
    std::map<std::uint16_t, std::size_t> area0, area1, in_mask;
    for (std::size_t i = 0; i < gt0.size(); ++i) {
      ++area0[gt0.data()[i]];
      ++area1[gt1.data()[i]];
      if (mask[i]) ++in_mask[gt1.data()[i]];
    }
    for (const auto& [id, a1] : area1) {
      if (id == 0 || id == obj || id == hand || a1 < 500 || area0[id] < 500) continue;
      if (in_mask[id] * 20 > a1) continue;  // more than 5 % inside the change
      const std::uint16_t l0 = majority(s0.labels, gt0, id), l1 = majority(s1.labels, gt1, id);
      EXPECT_EQ(l0, l1) << "object " << id << " at event frame " << e.frame;
      ++checked;
    }
    if (e.type != T::kRemove && area1[obj] >= 500) {
      const double best = best_iou(s1.labels, gt1).at(obj);
      std::printf("event frame %d (%s): changed object %u best IoU %.3f\n", e.frame,
                  synth::to_string(e.type), unsigned{obj}, best);
      EXPECT_GE(best, 0.5) << "changed object " << obj << " at frame " << e.frame;
    }
  }
  std::printf("unchanged objects checked for a stable id: %d\n", checked);
  EXPECT_GT(checked, 0);
}

// synth:12:sequence:30, frame 15 (an object added): the frame's largest plane region is the wall,
// not the table the depth stage found. The window around the change is segmented against the
// frame's own plane (Segmentation::plane), so it keeps the 385-pixel sliver of object 10 between
// a box and a can that the whole frame's segmentation finds (IoU 0.83). Against the wall as the
// dominant plane it was lost (IoU 0.00).
TEST(SegmenterIncremental, SegmentsTheWindowAgainstThePlaneTheFrameWasSegmentedAgainst) {
  const synth::SynthRecording rec(synth::SynthSpec{12, synth::SceneKind::kSequence, 30});
  const Segmenter seg(rec.info().calibration, testing::commands_config());
  const synth::SequenceEvent* event = nullptr;
  for (const synth::SequenceEvent& e : rec.sequence().events) {
    if (e.frame == 15 && e.type == synth::SequenceEvent::Type::kAdd) event = &e;
  }
  ASSERT_NE(event, nullptr);
  const LabelImage gt0 = rec.render(14).labels, gt1 = rec.render(15).labels;
  const MaskImage change = event_mask(gt0, gt1, static_cast<std::uint16_t>(event->object),
                                      static_cast<std::uint16_t>(rec.sequence().hand_id));
  // The previous segmentation is the whole frame's own, so the window should reproduce it.
  const Segmentation full = seg.segment(rec.frame(15));
  ASSERT_TRUE(full.plane.has_value());
  const Region* largest = nullptr;
  for (const Region& r : full.regions) {
    if (r.kind == RegionKind::kPlane && (!largest || r.pixels > largest->pixels)) largest = &r;
  }
  ASSERT_NE(largest, nullptr);
  // The case this test is about: the largest plane region is not the frame's plane.
  EXPECT_LT(std::abs(largest->normal.dot(full.plane->normal)), 0.9);

  const Segmentation inc = seg.segment_incremental(rec.frame(15), full, change);
  ASSERT_TRUE(inc.plane.has_value());
  EXPECT_EQ(inc.plane->normal, full.plane->normal);
  EXPECT_EQ(inc.plane->offset, full.plane->offset);
  const auto iou_full = best_iou(full.labels, gt1), iou_inc = best_iou(inc.labels, gt1);
  EXPECT_GE(iou_full.at(10), 0.5);
  EXPECT_GE(iou_inc.at(10), 0.5) << "the sliver of object 10 (full: " << iou_full.at(10) << ")";
  // No object the whole frame's segmentation finds is lost in the window.
  for (const auto& [id, v] : iou_full) {
    if (v < 0.5) continue;
    EXPECT_GE(iou_inc.at(id), 0.5) << "object " << id << " (full: " << v << ")";
  }
}

// synth:32:sequence:30, frame 22 (an object moved): the change's mask covers 69 of the 395 pixels
// of object 5, beside the moved object. The window grows to the bounding box of that object's
// previous region (at least incremental_region_share, a tenth, of its pixels changed), so the
// object is segmented whole, as in the whole frame (IoU 0.95). Without the growth the window's
// edge crossed it: it kept its previous labels outside the window and, seen at the crop's border,
// lost them inside (IoU 0.47).
TEST(SegmenterIncremental, GrowsTheWindowToAnObjectTheChangeReaches) {
  const synth::SynthRecording rec(synth::SynthSpec{32, synth::SceneKind::kSequence, 30});
  const synth::SequenceEvent* event = nullptr;
  for (const synth::SequenceEvent& e : rec.sequence().events) {
    if (e.frame == 22 && e.type == synth::SequenceEvent::Type::kMove) event = &e;
  }
  ASSERT_NE(event, nullptr);
  const LabelImage gt1 = rec.render(22).labels;
  const MaskImage change =
      event_mask(rec.render(21).labels, gt1, static_cast<std::uint16_t>(event->object),
                 static_cast<std::uint16_t>(rec.sequence().hand_id));
  std::size_t changed = 0, area = 0;
  for (std::size_t i = 0; i < gt1.size(); ++i) {
    if (gt1.data()[i] != 5) continue;
    ++area;
    changed += change.data()[i] ? 1 : 0;
  }
  // Object 5 is reached by the change, with more than a tenth of it and not all of it.
  EXPECT_GT(10 * changed, area);
  EXPECT_LT(2 * changed, area);

  SegmenterConfig grow = testing::commands_config();
  ASSERT_EQ(grow.incremental_region_share, 0.1);
  SegmenterConfig cut = grow;
  cut.incremental_region_share = 0;  // the window is the change's box alone
  const Segmenter with(rec.info().calibration, grow), without(rec.info().calibration, cut);
  const Segmentation full = with.segment(rec.frame(22));
  const double iou_full = best_iou(full.labels, gt1).at(5);
  const double iou_grown =
      best_iou(with.segment_incremental(rec.frame(22), full, change).labels, gt1).at(5);
  const double iou_cut =
      best_iou(without.segment_incremental(rec.frame(22), full, change).labels, gt1).at(5);
  std::printf("object 5: whole frame %.3f, window grown %.3f, window cut %.3f\n", iou_full,
              iou_grown, iou_cut);
  EXPECT_GE(iou_full, 0.9);
  EXPECT_GE(iou_grown, iou_full - 0.02);
  EXPECT_LT(iou_cut, 0.5);  // the case: without the growth the window cuts the object
}

}  // namespace
}  // namespace unstack
