// Step 12 of the segmenter: a region that is two objects, one standing on the other with flush
// fronts, is cut where its colour and its outline change at one height
// (SegmenterConfig::level_split_*; docs/SEGMENTATION.md, "A level split of stacked objects").
#include <gtest/gtest.h>

#include <cstdio>
#include <set>

#include "best_region.hpp"
#include "commands_config.hpp"
#include "test_support.hpp"
#include "unstack/io/recordings.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack {
namespace {

/// The segmenter as the commands run it, with the level split (the default) or without it.
SegmenterConfig as_the_commands(bool split) {
  SegmenterConfig c = testing::commands_config();
  EXPECT_EQ(c.level_split_colour, 0.3) << "the default";
  if (!split) c.level_split_colour = 0;
  return c;
}

// Training scenes (train 1-90, generator ids): synth:2's box 8 and book 9, synth:14's box 7 and
// book 8, stacked with flush fronts and seen as one smooth face; without the split each pair is
// one region, in which the box is below IoU 0.5.
TEST(LevelSplit, CutsStackedObjectsWithFlushFronts) {
  struct Case {
    std::uint64_t seed;
    std::uint16_t top, bottom;  // the box, the book
  };
  for (const Case& k : {Case{2, 8, 9}, Case{14, 7, 8}}) {
    const synth::SynthRecording rec(synth::SynthSpec{k.seed, synth::SceneKind::kMixed, 1});
    const LabelImage truth = rec.render(0).labels;
    const Segmentation on =
        Segmenter(rec.info().calibration, as_the_commands(true)).segment(rec.frame(0));
    const Segmentation off =
        Segmenter(rec.info().calibration, as_the_commands(false)).segment(rec.frame(0));
    const auto top_on = testing::best_region(on.labels, truth, k.top);
    const auto bottom_on = testing::best_region(on.labels, truth, k.bottom);
    const auto top_off = testing::best_region(off.labels, truth, k.top);
    const auto bottom_off = testing::best_region(off.labels, truth, k.bottom);
    std::printf("synth:%llu objects %d / %d: best IoU %.3f / %.3f, without the split %.3f / %.3f\n",
                static_cast<unsigned long long>(k.seed), k.top, k.bottom, top_on.iou, bottom_on.iou,
                top_off.iou, bottom_off.iou);
    EXPECT_EQ(top_off.region, bottom_off.region) << "synth:" << k.seed << ": one region without";
    EXPECT_LT(top_off.iou, 0.5) << "synth:" << k.seed;
    EXPECT_NE(top_on.region, bottom_on.region) << "synth:" << k.seed;
    EXPECT_GE(top_on.iou, 0.8) << "synth:" << k.seed;
    EXPECT_GE(bottom_on.iou, 0.9) << "synth:" << k.seed;
    // The new region is an object region with its own statistics (a scene may have more than
    // one region cut).
    EXPECT_GT(on.regions.size(), off.regions.size()) << "synth:" << k.seed;
    for (const Region& r : on.regions) {
      if (r.id != top_on.region) continue;
      EXPECT_EQ(r.kind, RegionKind::kObject);
      EXPECT_GT(r.pixels, 500u);
      EXPECT_TRUE(r.centroid.allFinite());
    }
  }
}

// Real frames (OSD learn): no region is cut. learn2's cereal box is seen behind a box in front
// of its lower half: its colour changes with its print and its visible outline narrows at the
// occluder, which the occluder test refuses (checked: with level_split_occluded 1 it is cut).
TEST(LevelSplit, CutsNoRealObjectAndNothingBehindAnOccluder) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn2.pcd");
  for (const char* name : {"learn2.pcd", "learn16.pcd", "learn31.pcd", "learn43.pcd"}) {
    auto rec = open_pcd(testing::real_data(std::string("osd-learn/") + name));
    const Frame f = *rec->next();
    const Segmentation on = Segmenter(rec->info().calibration, as_the_commands(true)).segment(f);
    const Segmentation off = Segmenter(rec->info().calibration, as_the_commands(false)).segment(f);
    EXPECT_EQ(on.regions.size(), off.regions.size()) << name;
    std::size_t differ = 0;
    for (std::size_t i = 0; i < on.labels.size(); ++i) {
      differ += on.labels.data()[i] != off.labels.data()[i] ? 1 : 0;
    }
    EXPECT_EQ(differ, 0u) << name;
  }
  auto rec = open_pcd(testing::real_data("osd-learn/learn2.pcd"));
  const Frame f = *rec->next();
  SegmenterConfig unguarded = as_the_commands(true);
  unguarded.level_split_occluded = 1;
  const Segmentation cut = Segmenter(rec->info().calibration, unguarded).segment(f);
  const Segmentation off = Segmenter(rec->info().calibration, as_the_commands(false)).segment(f);
  EXPECT_EQ(cut.regions.size(), off.regions.size() + 1) << "the occluder test is what keeps it";
}

}  // namespace
}  // namespace unstack
