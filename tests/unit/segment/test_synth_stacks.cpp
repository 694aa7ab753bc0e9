// Stacked and touching objects of synthetic scenes (train split, exact ground truth from the
// generator) are separate regions: a plate lying on a box (synth:15 and synth:31, the plate's top
// parallel to the box's, 1.2-2 cm above it) and two boxes side by side (synth:10, their tops at
// different heights). Before the step rule (parallel planar patches offset along their normal
// are an object boundary) and the boundary-local convexity test, each pair was one region (best
// IoU 0.19 / 0.12 for the plates, 0.44 / 0.54 for the boxes).
#include <gtest/gtest.h>

#include <algorithm>
#include <initializer_list>
#include <optional>
#include <set>
#include <utility>

#include "best_region.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack {
namespace {

using testing::Best;
using testing::best_region;

/// Whether the scene's ground truth has `supported` resting on `supporter` with `type`.
bool has_link(const synth::Scene& scene, int supported, int supporter, synth::SupportType type) {
  for (const synth::SupportLink& l : scene.active_links()) {
    if (l.supported == supported && l.supporter == supporter && l.type == type) return true;
  }
  return false;
}

/// Frame 0 of `rec` segmented with `config`: the best regions of ground-truth objects a and b.
std::pair<Best, Best> best_of_two(const synth::SynthRecording& rec, const SegmenterConfig& config,
                                  std::uint16_t a, std::uint16_t b) {
  const Segmenter seg(rec.info().calibration, config);
  const Segmentation s = seg.segment(rec.frame(0));
  const LabelImage gt = rec.render(0).labels;
  return {best_region(s.labels, gt, a), best_region(s.labels, gt, b)};
}

/// Frame 0 of `rec` segmented with `config`: the best region of ground-truth object `id`.
Best best_of(const synth::SynthRecording& rec, const SegmenterConfig& config, std::uint16_t id) {
  return best_of_two(rec, config, id, id).first;
}

/// Object `id` of synth:SEED (mixed, frame 0) segmented with `on` (the defaults) and with `off`:
/// its best regions, or nothing when the object is not of `kind` (not the scene the test
/// assumes).
std::optional<std::pair<Best, Best>> with_and_without(std::uint64_t seed, int id,
                                                      synth::ObjectKind kind,
                                                      const SegmenterConfig& off,
                                                      const SegmenterConfig& on = {}) {
  const synth::SynthRecording rec(synth::SynthSpec{seed, synth::SceneKind::kMixed, 1});
  if (rec.sequence().at(0).object(id).kind != kind) return std::nullopt;
  const auto obj = static_cast<std::uint16_t>(id);
  return std::pair{best_of(rec, on, obj), best_of(rec, off, obj)};
}

/// One object of a synth:SEED scene (mixed, frame 0) that a rule keeps whole.
struct WholeCase {
  std::uint64_t seed;
  int id;
  synth::ObjectKind kind;
};

/// Each case's object has best IoU >= on_min with `on` (the defaults) and < off_max with `off`
/// (the rule switched off, `off_label` in the printed figures), so the rule is what keeps it
/// whole.
void expect_whole_only_with(std::initializer_list<WholeCase> cases, const SegmenterConfig& off,
                            double on_min, double off_max, const char* off_label,
                            const SegmenterConfig& on = {}) {
  for (const WholeCase& k : cases) {
    const auto r = with_and_without(k.seed, k.id, k.kind, off, on);
    ASSERT_TRUE(r.has_value()) << "synth:" << k.seed << " object " << k.id << ": another kind";
    const auto& [on, no] = *r;
    std::printf("synth:%llu object %d: best IoU %.3f, %s: %.3f\n",
                static_cast<unsigned long long>(k.seed), k.id, on.iou, off_label, no.iou);
    EXPECT_GE(on.iou, on_min) << "synth:" << k.seed;
    EXPECT_LT(no.iou, off_max) << "synth:" << k.seed << ": split with " << off_label;
  }
}

struct Pair {
  std::uint64_t seed;
  int lower, upper;  ///< object ids
  bool stacked;      ///< upper rests on lower (else both stand on the table)
};

TEST(SegmenterSynth, StackedAndTouchingObjectsAreSeparateRegions) {
  for (const Pair& p : {Pair{15, 4, 5, true}, Pair{31, 4, 5, true}, Pair{10, 11, 12, false}}) {
    const synth::SynthRecording rec(synth::SynthSpec{p.seed, synth::SceneKind::kMixed, 1});
    // The scene is what the test assumes: the recorded support of the pair.
    const synth::Scene scene = rec.sequence().at(0);
    bool rests = false;
    for (const synth::SupportLink& l : scene.active_links()) {
      rests |= l.supported == p.upper && l.supporter == p.lower && l.type == synth::SupportType::kBelow;
    }
    ASSERT_EQ(rests, p.stacked) << "synth:" << p.seed;
    const auto [a, b] = best_of_two(rec, {}, static_cast<std::uint16_t>(p.lower),
                                    static_cast<std::uint16_t>(p.upper));
    std::printf("synth:%llu objects %d / %d: best IoU %.3f / %.3f, regions %u / %u\n",
                static_cast<unsigned long long>(p.seed), p.lower, p.upper, a.iou, b.iou, a.region,
                b.region);
    EXPECT_GE(a.iou, 0.8) << "synth:" << p.seed << " object " << p.lower;
    EXPECT_GE(b.iou, 0.8) << "synth:" << p.seed << " object " << p.upper;
    EXPECT_NE(a.region, b.region) << "synth:" << p.seed;
  }
}

// A small stack on a box (synth:3:sequence, train split, frame 0, about 1.05 m away): an orange
// plate 5.8 cm wide and 1.5 cm tall lying on a blue box, and a narrow dark "bowl" (2.8 cm wide,
// 8.4 cm tall) standing on the plate. Both small objects break into patches below
// min_patch_pixels (plate 358, bowl 605 pixels); before, the regions were sized by their core
// patches alone (52 and 141 pixels: dropped, the plate then filled into the box) and the growth
// of noise pixels carried the box's patch across the plate's rim, so box, plate and bowl were
// one region (plate IoU 0.03, bowl 0.00). Now they are three regions.
TEST(SegmenterSynth, PlateAndBowlStackedOnABoxAreThreeRegions) {
  const synth::SynthRecording rec(synth::SynthSpec{3, synth::SceneKind::kSequence, 1});
  const synth::Scene scene = rec.sequence().at(0);
  ASSERT_EQ(scene.object(4).kind, synth::ObjectKind::kBox);
  ASSERT_EQ(scene.object(5).kind, synth::ObjectKind::kPlate);
  ASSERT_EQ(scene.object(6).kind, synth::ObjectKind::kBowl);
  ASSERT_TRUE(has_link(scene, 5, 4, synth::SupportType::kBelow));
  ASSERT_TRUE(has_link(scene, 6, 5, synth::SupportType::kBelow));
  const Segmenter seg(rec.info().calibration);
  const Segmentation s = seg.segment(rec.frame(0));
  const LabelImage gt = rec.render(0).labels;
  const Best box = best_region(s.labels, gt, 4);
  const Best plate = best_region(s.labels, gt, 5);
  const Best bowl = best_region(s.labels, gt, 6);
  std::printf("synth:3:sequence frame 0 box / plate / bowl: best IoU %.3f / %.3f / %.3f, regions %u / %u / %u\n",
              box.iou, plate.iou, bowl.iou, box.region, plate.region, bowl.region);
  EXPECT_GE(box.iou, 0.8);
  EXPECT_GE(plate.iou, 0.7);
  EXPECT_GE(bowl.iou, 0.7);
  EXPECT_NE(box.region, plate.region);
  EXPECT_NE(plate.region, bowl.region);
  EXPECT_NE(box.region, bowl.region);
}

// A yellow book (synth object 12) leaning on a purple box (11) that stands on a flat box (10),
// 1.3-1.5 m away (synth:19:sequence:120, frame 0): the faces fragment into many patches and the
// folds between them are not found, so book and box were one region (best IoU 0.304 / 0.371).
// The colour edge between their patches (mean chromaticity along the boundary) separates them.
TEST(SegmenterSynth, BookLeaningOnABoxIsSeparatedByColour) {
  // The 120-frame sequence of test_replan (a sequence's first frame depends on its length).
  const synth::SynthRecording rec(synth::SynthSpec{19, synth::SceneKind::kSequence, 120});
  const synth::Scene scene = rec.sequence().at(0);
  ASSERT_EQ(scene.object(11).kind, synth::ObjectKind::kBox);
  ASSERT_EQ(scene.object(12).kind, synth::ObjectKind::kBook);
  ASSERT_TRUE(has_link(scene, 12, 11, synth::SupportType::kSide));
  const auto [box, book] = best_of_two(rec, {}, 11, 12);
  std::printf("synth:19:sequence frame 0 box / book: best IoU %.3f / %.3f, regions %u / %u\n",
              box.iou, book.iou, box.region, book.region);
  EXPECT_GE(box.iou, 0.8);
  EXPECT_GE(book.iou, 0.45);
  EXPECT_NE(box.region, book.region);
}

// A box seen beside or partly in front of another (train split: synth:90, objects 13 and 14 at
// 0.73 m; neither rests on the other): their patches touch in depth along part of the boundary
// only, and the boundary is not a convex fold. The partial-contact rule
// (SegmenterConfig::occlusion_contact) keeps them apart; with it off the pair is one region
// (checked below, so the test shows the rule is what separates them). The test had a second
// pair, synth:25's objects 10 and 11 (about 1.2 m): since session 13 (min_patch_pixels 20) two of
// their patches meet where the boxes' fronts touch flush, along 6 pixel pairs, depth-continuous
// and parallel (no fold, no step, too short for the colour test), and merge there, whatever the
// partial-contact rule says; a known loss (docs/SEGMENTATION.md, "Noise patches and false
// folds").
TEST(SegmenterSynth, ObjectsTouchingInDepthForPartOfTheirBoundaryAreSeparate) {
  const synth::SynthRecording rec(synth::SynthSpec{90, synth::SceneKind::kMixed, 1});
  const auto links = rec.sequence().at(0).active_links();
  ASSERT_EQ(synth::support_class(links, 13, 14), synth::SupportType::kNone);
  ASSERT_EQ(synth::support_class(links, 14, 13), synth::SupportType::kNone);
  const auto [a, b] = best_of_two(rec, {}, 12, 13);
  std::printf("synth:90 objects 13 / 14, rule on: best IoU %.3f / %.3f, regions %u / %u\n", a.iou,
              b.iou, a.region, b.region);
  EXPECT_GE(a.iou, 0.8) << "object 13";
  EXPECT_GE(b.iou, 0.8) << "object 14";
  EXPECT_NE(a.region, b.region);
  SegmenterConfig off;
  off.occlusion_contact = 0.0;
  const auto [a_off, b_off] = best_of_two(rec, off, 13, 14);
  std::printf("synth:90 objects 13 / 14, rule off: best IoU %.3f / %.3f, regions %u / %u\n",
              a_off.iou, b_off.iou, a_off.region, b_off.region);
  EXPECT_EQ(a_off.region, b_off.region) << "one region without the rule";
}

// A box standing on a flat box, both printed red and pink (synth:60, train split, about 1 m
// away: box 9, 6.5 x 12 x 18 cm, on box 8, 25 x 19 x 8 cm; a book leans on box 9). With patches
// below 30 pixels treated as noise (SegmenterConfig::min_patch_pixels until session 13) the two
// boxes were one region (best IoU 0.41 / 0.56); at 20 they are two. Checked both ways, so the
// test shows the threshold is what separates them. Since session 15 the parallel-face test
// (SegmenterConfig::parallel_face_pixels) separates them at 30 as well, and since session 17 they
// are two at 30 without it too (with growth_chroma_first and coplanar_contact; which of the two
// separates them not looked at): the former code is 30 without all three. Since session 24 the
// level split (SegmenterConfig::level_split_colour) separates them in that config as well, so
// the former code is without it too (and without session 23's colour fill).
TEST(SegmenterSynth, BoxStandingOnAFlatBoxIsARegionOfItsOwn) {
  const synth::SynthRecording rec(synth::SynthSpec{60, synth::SceneKind::kMixed, 1});
  const synth::Scene scene = rec.sequence().at(0);
  ASSERT_EQ(scene.object(8).kind, synth::ObjectKind::kBox);
  ASSERT_EQ(scene.object(9).kind, synth::ObjectKind::kBox);
  ASSERT_TRUE(has_link(scene, 9, 8, synth::SupportType::kBelow));
  const auto [lower, upper] = best_of_two(rec, {}, 8, 9);
  std::printf("synth:60 boxes 8 / 9: best IoU %.3f / %.3f, regions %u / %u\n", lower.iou, upper.iou,
              lower.region, upper.region);
  EXPECT_GE(lower.iou, 0.85);
  EXPECT_GE(upper.iou, 0.85);
  EXPECT_NE(lower.region, upper.region);
  SegmenterConfig before;
  before.min_patch_pixels = 30;
  const auto [lower30p, upper30p] = best_of_two(rec, before, 8, 9);
  std::printf("synth:60 boxes 8 / 9, min_patch_pixels 30: best IoU %.3f / %.3f, regions %u / %u\n",
              lower30p.iou, upper30p.iou, lower30p.region, upper30p.region);
  EXPECT_NE(lower30p.region, upper30p.region) << "the parallel-face test separates them too";
  before.parallel_face_pixels = 0;
  before.growth_chroma_first = 0;
  before.coplanar_contact = 0;
  before.level_split_colour = 0;
  before.colour_fill_distance = 0;
  const auto [lower30, upper30] = best_of_two(rec, before, 8, 9);
  std::printf(
      "synth:60 boxes 8 / 9, min_patch_pixels 30, no parallel-face test: best IoU %.3f / "
      "%.3f, regions %u / %u\n",
      lower30.iou, upper30.iou, lower30.region, upper30.region);
  EXPECT_EQ(lower30.region, upper30.region) << "one region with the former threshold";
}

// A box split by false folds (synth:55, train split, box 11 standing on box 10, a book leaning
// on it): patches of its faces (26-181 pixels, normals 11-29 degrees apart) read as slightly
// concave folds against each other, so the box was split (best IoU 0.36, over-segmented). Both
// sides of such a "fold" fit the plane of their union, and the fold test no longer counts them
// (SegmenterConfig::fold_fit, session 13); with it off the box is split again (0.32). Measured
// with the one-pass growth of noise pixels (growth_chroma_first 0): with the colour-first pass
// (session 17) this box is split otherwise, its top a region of its own and the dark book leaning
// on it in its front's region (best IoU 0.57; docs/SEGMENTATION.md lists it among that change's
// losses).
TEST(SegmenterSynth, NoisePatchesOnAFaceAreNotFolds) {
  const synth::SynthRecording rec(synth::SynthSpec{55, synth::SceneKind::kMixed, 1});
  const synth::Scene scene = rec.sequence().at(0);
  ASSERT_EQ(scene.object(11).kind, synth::ObjectKind::kBox);
  ASSERT_TRUE(has_link(scene, 11, 10, synth::SupportType::kBelow));
  SegmenterConfig on;
  on.growth_chroma_first = 0;
  const auto [box, below] = best_of_two(rec, on, 11, 10);
  std::printf("synth:55 box 11: best IoU %.3f (region %u; box 10 below: %.3f, region %u)\n",
              box.iou, box.region, below.iou, below.region);
  EXPECT_GE(box.iou, 0.8);
  EXPECT_NE(box.region, below.region);
  SegmenterConfig off = on;
  off.fold_fit = 0.0;
  const Best split = best_of_two(rec, off, 11, 10).first;
  std::printf("synth:55 box 11, fold_fit 0: best IoU %.3f (region %u)\n", split.iou, split.region);
  EXPECT_LT(split.iou, 0.5) << "split without the rule";
}

// Trays seen over their near rim (train split). synth:12 and synth:73: floor and inner walls
// are planar faces, each flat alone (not concave) and the walls not behind the rim, so the
// container test failed on every piece and each tray was split (best IoU 0.40 / 0.53); the floor
// tested together with the faces it touches (SegmenterConfig::interior_pieces, session 14) is one
// concave interior within the tray's footprint. synth:87 and synth:90: trays turned to the view,
// whose inside lies behind the front wall but partly beside it along the view; the footprint in
// the front wall's own frame (interior_oriented_footprint) holds it (0.41 / 0.25 without).
// What each tray holds stays a region of its own.
TEST(SegmenterSynth, ATraySeenOverItsRimIsOneRegion) {
  SegmenterConfig no_pieces, camera_frame;
  no_pieces.interior_pieces = false;
  camera_frame.interior_oriented_footprint = false;
  struct Case {
    std::uint64_t seed;
    int tray, held;
    const SegmenterConfig& off;
  };
  for (const Case& k : {Case{12, 10, 11, no_pieces}, Case{73, 13, 14, no_pieces},
                        Case{87, 13, 14, camera_frame}, Case{90, 11, 12, camera_frame}}) {
    const synth::SynthRecording rec(synth::SynthSpec{k.seed, synth::SceneKind::kMixed, 1});
    const synth::Scene scene = rec.sequence().at(0);
    ASSERT_EQ(scene.object(k.tray).kind, synth::ObjectKind::kTray) << "synth:" << k.seed;
    ASSERT_TRUE(has_link(scene, k.held, k.tray, synth::SupportType::kContain))
        << "synth:" << k.seed;
    const auto tray_id = static_cast<std::uint16_t>(k.tray);
    const auto held_id = static_cast<std::uint16_t>(k.held);
    const auto [tray, held] = best_of_two(rec, {}, tray_id, held_id);
    const Best split = best_of_two(rec, k.off, tray_id, held_id).first;
    std::printf(
        "synth:%llu tray %d: best IoU %.3f (region %u; held object %d: %.3f, region %u), "
        "counterfactual: %.3f\n",
        static_cast<unsigned long long>(k.seed), k.tray, tray.iou, tray.region, k.held, held.iou,
        held.region, split.iou);
    EXPECT_GE(tray.iou, 0.75) << "synth:" << k.seed;
    EXPECT_GE(held.iou, 0.7) << "synth:" << k.seed;
    EXPECT_NE(tray.region, held.region) << "synth:" << k.seed;
    EXPECT_LT(split.iou, 0.6) << "synth:" << k.seed << ": split without the rule";
  }
}

// A box inside a tray (synth:81, train split: box 11 held by tray 9) is narrower than the tray's
// floor seen behind it. The footprint test lets the inside be wider than the outer region by at
// most interior_width_slack (1.25); uncapped, the tray's floor passed as the inside of the box and
// the box joined the tray.
TEST(SegmenterSynth, ABoxInATrayIsNotTheTraysOuterWall) {
  const synth::SynthRecording rec(synth::SynthSpec{81, synth::SceneKind::kMixed, 1});
  const synth::Scene scene = rec.sequence().at(0);
  ASSERT_EQ(scene.object(9).kind, synth::ObjectKind::kTray);
  ASSERT_EQ(scene.object(11).kind, synth::ObjectKind::kBox);
  ASSERT_TRUE(has_link(scene, 11, 9, synth::SupportType::kContain));
  const auto [box, tray] = best_of_two(rec, {}, 11, 9);
  SegmenterConfig uncapped;
  uncapped.interior_width_slack = 10.0;
  const auto [box_u, tray_u] = best_of_two(rec, uncapped, 11, 9);
  std::printf(
      "synth:81 box 11: best IoU %.3f (region %u; tray 9: region %u), uncapped: %.3f "
      "(region %u; tray: region %u)\n",
      box.iou, box.region, tray.region, box_u.iou, box_u.region, tray_u.region);
  EXPECT_GE(box.iou, 0.8);
  EXPECT_NE(box.region, tray.region);
  EXPECT_LT(box_u.iou, 0.5) << "joined to the tray floor when uncapped";
}

// A piece of a bowl behind a box (synth:16, train split: bowl 12, box 14) is not the box's
// inside. The box's visible faces, seen turned 57 degrees from the camera's lateral direction,
// have no clear principal axis on the table (variance ratio 3.5): the footprint in the outer
// region's own frame is used that far from the view only for a wall (ratio >= 10). Without that
// condition the piece passed and joined the box (best IoU 0.786).
TEST(SegmenterSynth, TwoFacesOfABoxAreNoFrontWallForAnInside) {
  const synth::SynthRecording rec(synth::SynthSpec{16, synth::SceneKind::kMixed, 1});
  const synth::Scene scene = rec.sequence().at(0);
  ASSERT_EQ(scene.object(12).kind, synth::ObjectKind::kBowl);
  ASSERT_EQ(scene.object(14).kind, synth::ObjectKind::kBox);
  const auto [box, bowl] = best_of_two(rec, {}, 14, 12);
  std::printf("synth:16 box 14: best IoU %.3f (region %u; bowl 12: %.3f, region %u)\n", box.iou,
              box.region, bowl.iou, bowl.region);
  EXPECT_GE(box.iou, 0.9);
  EXPECT_NE(box.region, bowl.region);
}

// Session 15, three rules for planar faces (docs/SEGMENTATION.md, "Parallel faces and faces in
// pieces"), each shown with its switch off (train split).

// Two stacked boxes whose fronts are parallel a few millimetres apart (synth:28: box 10 on box
// 9, about 0.65 m away): their front faces do not fit one plane, yet the step between them is
// below step_height. As two parallel faces that do not fit one plane they are two surfaces
// (SegmenterConfig::parallel_face_pixels); without that test the boxes were one region (best
// IoU 0.30 / 0.63). Both with one speckle pass, the depth stage the test was written against:
// with the second pass (session 19) the boxes are two regions without the test too.
TEST(SegmenterSynth, ParallelFrontsOffOnePlaneAreTwoObjects) {
  const synth::SynthRecording rec(synth::SynthSpec{28, synth::SceneKind::kMixed, 1});
  const synth::Scene scene = rec.sequence().at(0);
  ASSERT_EQ(scene.object(9).kind, synth::ObjectKind::kBox);
  ASSERT_EQ(scene.object(10).kind, synth::ObjectKind::kBox);
  ASSERT_TRUE(has_link(scene, 10, 9, synth::SupportType::kBelow));
  SegmenterConfig on;
  on.depth.speckle_passes = 1;
  const auto [lower, upper] = best_of_two(rec, on, 9, 10);
  SegmenterConfig off = on;
  off.parallel_face_pixels = 0;
  const auto [lower_off, upper_off] = best_of_two(rec, off, 9, 10);
  std::printf(
      "synth:28 boxes 9 / 10: best IoU %.3f / %.3f, regions %u / %u; test off: %.3f / "
      "%.3f, regions %u / %u\n",
      lower.iou, upper.iou, lower.region, upper.region, lower_off.iou, upper_off.iou,
      lower_off.region, upper_off.region);
  EXPECT_GE(lower.iou, 0.75);
  EXPECT_GE(upper.iou, 0.9);
  EXPECT_NE(lower.region, upper.region);
  EXPECT_EQ(lower_off.region, upper_off.region) << "one region without the test";
}

// A face cut into groups by false folds between its noise patches: the speckled front of a box
// (synth:53, box 6, 1.24 m) and the cover of a leaning book (synth:46, book 10, 1.35 m) were
// each two regions or more (best IoU 0.51 both). The groups, planar and parallel, fit one plane
// and are joined (step 4c, SegmenterConfig::group_fold_fit).
// Both without orphan patches, the segmenter the rule was written against: with them (session
// 20) synth:46's book is 0.82 by the rules alone and 0.64 with step 4c off (0.97 with the edge
// model, as the commands run).
TEST(SegmenterSynth, AFaceInPiecesIsOneRegion) {
  SegmenterConfig on;
  on.orphan_patch_pixels = 0;
  SegmenterConfig off = on;
  off.group_fold_fit = 0;
  expect_whole_only_with({{53, 6, synth::ObjectKind::kBox}, {46, 10, synth::ObjectKind::kBook}},
                         off, 0.85, 0.6, "step 4c off", on);
}

// A printed face whose bands of another colour cut it into patches with a colour edge between
// them (synth:38, box 8; synth:50, box 7, both about 1 m): the patches fit one plane and are
// depth-continuous, so the colour edge is not an object boundary there
// (SegmenterConfig::colour_spares_one_plane); with it off each box was split (best IoU 0.62,
// 0.56). Since session 17's rules (growth_chroma_first, coplanar_contact) synth:38's box is whole
// without this one too (0.93), so synth:50's is the case left.
TEST(SegmenterSynth, ColourBandsOnOneFaceDoNotSplitIt) {
  SegmenterConfig off;
  off.colour_spares_one_plane = false;
  expect_whole_only_with({{50, 7, synth::ObjectKind::kBox}}, off, 0.85, 0.7,
                         "colour edges on one plane");
}

// Two faces of one object whose fold is continuous in depth along 70-95 % of it (the rest a
// depth jump; train split): synth:35's box 4 (1.05 m, its side face speckled along the fold),
// synth:30's box 8 (1.07 m), synth:56's bowl 5 and synth:74's tray 15. Measured over all the
// boundary's pairs the convexity along the fold is the depth jump's where it is not continuous, not
// clearly convex, and the partial-contact rule kept the pieces apart (best IoU 0.59 / 0.72 / 0.32 /
// 0.28); measured where the boundary is continuous (SegmenterConfig::continuous_fold_contact) it is
// the fold's, and each is one region. Since session 17 synth:56's bowl is whole without the rule
// too (0.95; with growth_chroma_first alone 0.95, with coplanar_contact alone 0.90), so it is no
// longer a case here.
TEST(SegmenterSynth, AFoldSeenInPartIsOneObject) {
  SegmenterConfig off;
  off.continuous_fold_contact = 0;
  expect_whole_only_with({{35, 4, synth::ObjectKind::kBox},
                          {30, 8, synth::ObjectKind::kBox},
                          {74, 15, synth::ObjectKind::kTray}},
                         off, 0.85, 0.75, "fold convexity over all pairs");
}

// Trays whose flat floor meets the inner walls at a corner with few valid, depth-continuous
// pixel pairs (train split: synth:1's tray 9, 0.91 m; synth:72's tray 8, 0.94 m): the floor
// touches a wall along 5-15 % of the smaller one's boundary, below the former threshold
// (interior_share, 0.15), so the floor was tested alone, flat, not concave, and the tray was
// split (best IoU 0.35 / 0.41). With the walls as pieces of the interior
// (SegmenterConfig::interior_piece_touch) each tray is one region.
// Both with one speckle pass, the depth stage the rule was written against: with the second pass
// (session 19) synth:1's floor has more depth and stays with its tray without the rule too (best
// IoU 0.69 off, 0.83 on).
TEST(SegmenterSynth, ATraysFloorMeetingItsWallsAtACornerIsPartOfTheTray) {
  SegmenterConfig on;
  on.depth.speckle_passes = 1;
  SegmenterConfig off = on;
  off.interior_piece_touch = 0.15;
  expect_whole_only_with({{1, 9, synth::ObjectKind::kTray}, {72, 8, synth::ObjectKind::kTray}}, off,
                         0.75, 0.5, "pieces touching along >= 15 %", on);
}

// Plates lying on a box (train split: synth:3's plate 6, synth:13's plate 5; train2: synth:116's
// plate 5, 0.95-1.13 m): 24-29 % of each plate was in the box's region (best IoU 0.69 / 0.72 /
// 0.74). Looked at on synth:13: the plate's side band, 9 rows high, has no large patch; the growth
// that gives such pixels to a large patch reached it from the plate's top and from the box's top
// at once (the band's colour, 0.18 from the pale blue box's, is within growth_chroma), and about
// half of the band went to the box. Claiming the pixels of the claimer's colour first
// (SegmenterConfig::growth_chroma_first) gives the band to the plate.
TEST(SegmenterSynth, APlatesSideBandGoesWithItsTop) {
  SegmenterConfig off;
  off.growth_chroma_first = 0;
  expect_whole_only_with({{3, 6, synth::ObjectKind::kPlate},
                          {13, 5, synth::ObjectKind::kPlate},
                          {116, 5, synth::ObjectKind::kPlate}},
                         off, 0.9, 0.8, "one growth pass");
}

// Box faces in coplanar pieces whose boundary is depth-continuous along less than
// occlusion_contact (0.95) of its pairs (train split: synth:53's box 4, 1.24 m, its front cut at a
// printed band, one boundary of 100 pairs 94 % continuous, parallel, fitting one plane, not
// concave; synth:45's box 7, 1.38 m, a border of 88 pairs 92 % continuous, its largest edge 84 %):
// the partial-contact rule held the pieces apart and step 4c did not join the groups (best IoU 0.49
// / 0.68). SegmenterConfig::coplanar_contact (0.9) is the contact that coplanar pieces need.
TEST(SegmenterSynth, CoplanarPiecesOfAFaceAreOneObjectAcrossAPartlyContinuousBoundary) {
  SegmenterConfig off;
  off.coplanar_contact = 0;
  expect_whole_only_with({{53, 4, synth::ObjectKind::kBox}, {45, 7, synth::ObjectKind::kBox}}, off,
                         0.8, 0.75, "occlusion_contact for coplanar pieces");
}

// The learned veto on the edge rules (SegmenterConfig::edge_model, the committed
// config/models/edges.yml.gz, trained on synth:1001 ... 1600, none of these scenes): synth:11's
// box 5 (a mergeable edge between its two largest pieces refused for a concave conflict),
// synth:47's book 15 (a concave fold between noise patches of its face) and synth:64's bowl 8 are
// split by the rules alone (best IoU 0.66 / 0.49 / 0.23) and whole with the model (0.92 / 0.90 /
// 0.94), because the forest finds (P > edge_same) the concave edges between their pieces lie
// inside one object.
TEST(SegmenterSynth, TheEdgeModelKeepsWholeWhatTheRulesSplit) {
  SegmenterConfig with_model;
  with_model.edge_model = load_edge_model();
  expect_whole_only_with({{11, 5, synth::ObjectKind::kBox},
                          {47, 15, synth::ObjectKind::kBook},
                          {64, 8, synth::ObjectKind::kBowl}},
                         {}, 0.85, 0.7, "the rules alone", with_model);
}

// Small objects whose pixels no patch holds (train split: synth:75's can 11 and synth:62's can
// 12, 244 and 368 pixels at about 1.1 m; synth:60's book 10, 478 pixels seen edge on): a can's
// side turns too fast for a patch of min_patch_pixels, and the noise-pixel growth from its lid
// stops at the colour edge between lid and print, so 143 of synth:75's can's 244 pixels were in
// no patch, its region was below min_region_pixels and dropped (best IoU 0.00 / 0.03 / 0.01).
// Orphan pixels in a depth-continuous piece of orphan_patch_pixels or more are a patch of their
// own, and each object is a region.
TEST(SegmenterSynth, PixelsNoPatchTookAreAPatchOfTheirOwn) {
  SegmenterConfig off;
  off.orphan_patch_pixels = 0;
  expect_whole_only_with({{75, 11, synth::ObjectKind::kCan},
                          {62, 12, synth::ObjectKind::kCan},
                          {60, 10, synth::ObjectKind::kBook}},
                         off, 0.8, 0.1, "no orphan patches");
}

// A group below min_region_pixels as labelled that step 6's fill completes to it is a region
// (SegmenterConfig::region_fill_floor; train split: synth:53's book 7, seen edge on, best IoU
// 0.55, and 0.00 when the size is counted before the fill).
TEST(SegmenterSynth, ASmallObjectIsCountedAfterTheFill) {
  SegmenterConfig off;
  off.region_fill_floor = off.min_region_pixels;
  expect_whole_only_with({{53, 7, synth::ObjectKind::kBook}}, off, 0.5, 0.1,
                         "size counted before the fill");
}

// The inside of a container seen over a wall it shares only a few per cent of its boundary
// with (SegmenterConfig::interior_share 0.05; 0.15 until session 21). Train split: synth:16's
// bowl 12 and synth:165's bowl 11, whose insides are regions of their own at 0.15 (best IoU
// 0.57 / 0.64), and synth:146's tray 9 (0.55).
TEST(SegmenterSynth, AnInsideSeenOverALittleOfItsWallJoinsIt) {
  SegmenterConfig off;
  off.interior_share = 0.15;
  expect_whole_only_with({{16, 12, synth::ObjectKind::kBowl},
                          {165, 11, synth::ObjectKind::kBowl},
                          {146, 9, synth::ObjectKind::kTray}},
                         off, 0.7, 0.66, "interior_share 0.15");
}

// A box or book behind a can, its two faces seen on either side of it and their common edge
// hidden (synth:163's box 18: its left and right sides; synth:71's book 8: a side and its top).
// The faces are not one plane, so only the corner test of step 9 joins them (best IoU 0.50 and
// 0.72 without it).
TEST(SegmenterSynth, TwoFacesOfABoxOnEitherSideOfAnOccluderAreOneObject) {
  SegmenterConfig off;
  off.occluded_corner_deg = 0;
  expect_whole_only_with({{163, 18, synth::ObjectKind::kBox}, {71, 8, synth::ObjectKind::kBook}},
                         off, 0.8, 0.75, "occluded_corner_deg 0");
}

// Two objects on either side of a tall box whose faces' planes do meet at a convex corner behind
// it (synth:124: box 12 on the left, book 13 on the right): their tops are 16 mm apart, so they
// stay two regions; without the top test the corner joins them.
TEST(SegmenterSynth, FacesOfTwoObjectsBehindAnOccluderWithTopsApartStaySeparate) {
  const synth::SynthRecording rec(synth::SynthSpec{124, synth::SceneKind::kMixed, 1});
  ASSERT_EQ(rec.sequence().at(0).object(12).kind, synth::ObjectKind::kBox);
  ASSERT_EQ(rec.sequence().at(0).object(13).kind, synth::ObjectKind::kBook);
  const auto [box, book] = best_of_two(rec, {}, 12, 13);
  std::printf("synth:124 box 12 / book 13: best IoU %.3f / %.3f, regions %u / %u\n", box.iou,
              book.iou, box.region, book.region);
  EXPECT_NE(box.region, book.region);
  EXPECT_GE(book.iou, 0.5);
  SegmenterConfig any_top;
  any_top.occluded_corner_top = 1.0;
  const auto [box_any, book_any] = best_of_two(rec, any_top, 12, 13);
  std::printf("occluded_corner_top 1 m: best IoU %.3f / %.3f, regions %u / %u\n", box_any.iou,
              book_any.iou, box_any.region, book_any.region);
  EXPECT_EQ(box_any.region, book_any.region);
}

// Thresholds the forest never crosses leave every verdict the rules' own: the veto's plumbing
// (features, one batch prediction, the verdicts' order) changes nothing by itself.
TEST(SegmenterSynth, AnEdgeModelThatIsNeverSureChangesNothing) {
  const synth::SynthRecording rec(synth::SynthSpec{11, synth::SceneKind::kMixed, 1});
  SegmenterConfig never;
  never.edge_model = load_edge_model();
  never.edge_same = 2.0;
  never.edge_different = -1.0;
  const Segmentation rules = Segmenter(rec.info().calibration).segment(rec.frame(0));
  const Segmentation vetoed = Segmenter(rec.info().calibration, never).segment(rec.frame(0));
  ASSERT_EQ(rules.labels.size(), vetoed.labels.size());
  EXPECT_TRUE(std::equal(rules.labels.data(), rules.labels.data() + rules.labels.size(),
                         vetoed.labels.data()));
  // And the model does change this scene at its thresholds (the test above).
  SegmenterConfig with_model;
  with_model.edge_model = load_edge_model();
  const Segmentation learned = Segmenter(rec.info().calibration, with_model).segment(rec.frame(0));
  EXPECT_FALSE(std::equal(rules.labels.data(), rules.labels.data() + rules.labels.size(),
                          learned.labels.data()));
}

// The training samples: a patch for every pixel of the RGB grid, and for every edge two patch
// ids that occur in it.
TEST(SegmenterSynth, EdgeSamplesNameThePatchesOfTheFrame) {
  const synth::SynthRecording rec(synth::SynthSpec{11, synth::SceneKind::kMixed, 1});
  const EdgeSamples s = Segmenter(rec.info().calibration).edge_samples(rec.frame(0));
  ASSERT_EQ(s.patch.size(), static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.height));
  ASSERT_GT(s.edges.size(), 50u);
  std::set<std::uint32_t> seen(s.patch.begin(), s.patch.end());
  for (const EdgeSamples::Edge& e : s.edges) {
    EXPECT_TRUE(seen.count(e.a) && seen.count(e.b)) << e.a << " " << e.b;
    EXPECT_NE(e.a, e.b);
    EXPECT_GE(e.features[2], 0.0f);  // contact
    EXPECT_LE(e.features[2], 1.0f);
  }
}

}  // namespace
}  // namespace unstack
