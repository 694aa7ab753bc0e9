// Step 11 of the segmenter: pixels without depth join the surface whose colour they continue
// (SegmenterConfig::colour_fill_*; docs/SEGMENTATION.md, "Surfaces without depth by colour").
#include <gtest/gtest.h>

#include <cstdio>

#include "best_region.hpp"
#include "commands_config.hpp"
#include "test_support.hpp"
#include "unstack/io/recordings.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack {
namespace {

/// The segmenter as the commands run it (the fill on, 10 pixels, the default) or without the
/// fill.
SegmenterConfig as_the_commands(bool fill) {
  SegmenterConfig c = testing::commands_config();
  EXPECT_EQ(c.colour_fill_distance, 10) << "the default";
  if (!fill) c.colour_fill_distance = 0;
  return c;
}

/// The pixels whose label differs between a and b and that have no depth in a.depth; those that
/// differ and have depth are counted in `with_depth` (the fill must leave none).
std::size_t changed_without_depth(const Segmentation& a, const Segmentation& b,
                                  std::size_t& with_depth) {
  std::size_t changed = 0;
  with_depth = 0;
  for (std::size_t i = 0; i < a.labels.size(); ++i) {
    if (a.labels.data()[i] == b.labels.data()[i]) continue;
    if (a.depth.data()[i] > 0.0f) {
      ++with_depth;
    } else {
      ++changed;
    }
  }
  return changed;
}

// IR-dark objects of the training scenes (train 1-90, generator ids): depth on part of their
// surface only, in speckle. synth:81's book 15 (5321 pixels) and synth:26's can 10 (3884) were
// below IoU 0.5 because their regions held only the pixels with depth.
TEST(ColourFill, CompletesSurfacesThatReturnedDepthOnPartOfThem) {
  struct Case {
    std::uint64_t seed;
    std::uint16_t id;
    synth::ObjectKind kind;
  };
  for (const Case& k :
       {Case{81, 15, synth::ObjectKind::kBook}, Case{26, 10, synth::ObjectKind::kCan}}) {
    const synth::SynthRecording rec(synth::SynthSpec{k.seed, synth::SceneKind::kMixed, 1});
    ASSERT_EQ(rec.sequence().at(0).object(k.id).kind, k.kind);
    const LabelImage truth = rec.render(0).labels;
    const Segmentation on =
        Segmenter(rec.info().calibration, as_the_commands(true)).segment(rec.frame(0));
    const Segmentation off =
        Segmenter(rec.info().calibration, as_the_commands(false)).segment(rec.frame(0));
    const double iou_on = testing::best_region(on.labels, truth, k.id).iou;
    const double iou_off = testing::best_region(off.labels, truth, k.id).iou;
    std::printf("synth:%llu object %d: best IoU %.3f, without the fill %.3f\n",
                static_cast<unsigned long long>(k.seed), k.id, iou_on, iou_off);
    EXPECT_GE(iou_on, 0.55) << "synth:" << k.seed;
    EXPECT_LT(iou_off, 0.5) << "synth:" << k.seed;
    // Only pixels without depth change, and they do change.
    std::size_t with_depth = 0;
    EXPECT_GT(changed_without_depth(on, off, with_depth), 500u) << "synth:" << k.seed;
    EXPECT_EQ(with_depth, 0u) << "synth:" << k.seed;
  }
}

// Real Kinect frames whose objects have depth everywhere (OSD learn): the holes along their
// outlines (shadows, the table's end behind them) are not theirs in the hand-made labels, and the
// fill must leave them alone. learn16's dark box under a wall without depth took a band of it
// with colour_fill_share 0.1 or colour_fill_distance 16; learn31's can and the box behind it took
// their shadows with a row and column fill (session 23's trials).
TEST(ColourFill, LeavesTheOutlinesOfRealObjectsAlone) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn16.pcd");
  for (const char* name : {"learn16.pcd", "learn31.pcd"}) {
    auto rec = open_pcd(testing::real_data(std::string("osd-learn/") + name));
    const Frame f = *rec->next();
    const Segmentation on = Segmenter(rec->info().calibration, as_the_commands(true)).segment(f);
    const Segmentation off = Segmenter(rec->info().calibration, as_the_commands(false)).segment(f);
    std::size_t with_depth = 0;
    EXPECT_EQ(changed_without_depth(on, off, with_depth), 0u) << name;
    EXPECT_EQ(with_depth, 0u) << name;
  }
}

// The fill makes no region and removes none; a region's pixel count then includes the pixels
// without a point, its 3D centroid only the points.
TEST(ColourFill, RegionsCountTheirPixelsWithoutDepthButNotTheirPoints) {
  const synth::SynthRecording rec(synth::SynthSpec{81, synth::SceneKind::kMixed, 1});
  const Segmentation on =
      Segmenter(rec.info().calibration, as_the_commands(true)).segment(rec.frame(0));
  const Segmentation off =
      Segmenter(rec.info().calibration, as_the_commands(false)).segment(rec.frame(0));
  ASSERT_EQ(on.regions.size(), off.regions.size());
  bool grew = false;
  for (std::size_t k = 0; k < on.regions.size(); ++k) {
    const Region& a = on.regions[k];
    const Region& b = off.regions[k];
    ASSERT_EQ(a.id, b.id);
    EXPECT_GE(a.pixels, b.pixels) << "region " << a.id;
    grew |= a.pixels > b.pixels;
    // The points are the same: only pixels without depth joined.
    EXPECT_NEAR((a.centroid - b.centroid).norm(), 0.0, 1e-9) << "region " << a.id;
  }
  EXPECT_TRUE(grew);
}

}  // namespace
}  // namespace unstack
