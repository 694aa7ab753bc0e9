// Tracking: a target followed through frames, covered by an occluder and uncovered again, with
// each kind of target spec; costs and JSON.
#include <gtest/gtest.h>

#include <map>

#include "test_support.hpp"
#include "unit/target/scene_frames.hpp"
#include "unit/target/synth_templates.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/target/tracker.hpp"

namespace {

using namespace unstack;
using namespace unstack::target;
namespace ut = unstack::testing;
using Eigen::Vector3d;

constexpr std::uint64_t kSeed = 29;  // test split
constexpr int kBook = 9;             // a book seen at about 1 m (test_detector.cpp)
constexpr int kFrames = 16;

// synth:29 with a skin-coloured plate (a hand's palm, 14 x 14 cm) held between the camera and
// the book: absent in frames 0-4, sliding in at 5, covering the book in 6-9, sliding out at 10,
// gone from 11 on.
struct CoverSequence {
  synth::Scene scene = synth::generate_scene(kSeed, synth::SceneKind::kMixed);
  std::vector<Frame> frames;
  std::vector<double> visible;  // share of the book's frame-0 pixels seen in each frame

  CoverSequence() {
    const Vector3d cam = scene.T_WD.translation();
    const synth::SceneObject& book = scene.object(kBook);
    const Vector3d c = book.T_WO * Vector3d(0, 0, 0.5 * book.dims.z());
    synth::SceneObject hand;
    hand.id = static_cast<int>(scene.objects.size()) + 1;
    hand.kind = synth::ObjectKind::kHand;
    hand.structure = synth::StructureClass::kOther;
    hand.dims = Vector3d(0.14, 0.14, 0.02);
    hand.parts.push_back({synth::Shape::kBox, Eigen::Isometry3d::Identity(), hand.dims, 0});
    hand.material.pattern = 5;
    hand.material.base = {215, 160, 130};
    hand.T_WO.linear() = scene.T_WD.linear();  // faces the camera
    scene.objects.push_back(hand);
    const Vector3d right = scene.T_WD.linear().col(0);
    std::size_t px0 = 0;
    for (int i = 0; i < kFrames; ++i) {
      synth::Scene s = scene;
      synth::SceneObject& h = s.objects.back();
      const double offset = i == 5 || i == 10 ? 0.07 : 0.0;  // half in / half out (metres)
      h.present = i >= 5 && i <= 10;
      h.T_WO.translation() = cam + 0.5 * (c - cam) + right * offset;
      frames.push_back(ut::frame_of(s, static_cast<std::uint64_t>(i), 1000 + static_cast<std::uint64_t>(i)));
      std::size_t n = 0;
      for (auto l : frames.back().labels()->pixels()) n += l == kBook;
      if (i == 0) px0 = n;
      visible.push_back(static_cast<double>(n) / static_cast<double>(px0));
    }
  }
};

const CoverSequence& cover() {
  static const CoverSequence c;
  return c;
}

Template book_template() {
  const synth::Scene scene = synth::generate_scene(kSeed, synth::SceneKind::kMixed);
  const auto t = ut::studio_template(scene.object(kBook), scene.T_WD, 0.15, 0.6);
  return Template::from_image(t.rgb, t.mask, "synth-29-9");
}

TEST(Tracker, TheOccluderCoversTheBookInTheMiddleFrames) {
  const auto& c = cover();
  for (int i : {0, 1, 2, 3, 4, 11, 12, 13, 14, 15}) EXPECT_GE(c.visible[static_cast<std::size_t>(i)], 0.95) << i;
  for (int i : {6, 7, 8, 9}) EXPECT_LE(c.visible[static_cast<std::size_t>(i)], 0.05) << i;
}

// The expected states: found by SIFT, tracked without SIFT while nothing changes, lost while
// covered (with the last known position), found again by SIFT when uncovered, tracked after.
void expect_cover_states(const std::vector<TargetState>& st, const char* found_method) {
  ASSERT_EQ(st.size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(st[0].status, TrackStatus::kFound);
  EXPECT_EQ(st[0].method, found_method);
  // The last known position is where the target was last seen (frame 4, or 5 when the half-in
  // occluder still left enough of it).
  const auto& seen_last = st[5].status == TrackStatus::kLost ? st[4] : st[5];
  const std::array<int, 4> box0{seen_last.x0, seen_last.y0, seen_last.x1, seen_last.y1};
  for (int i = 1; i <= 4; ++i) {
    const auto& s = st[static_cast<std::size_t>(i)];
    EXPECT_EQ(s.status, TrackStatus::kTracked) << i << " " << s.note;
    EXPECT_FALSE(s.sift_ran) << i;
    EXPECT_EQ(s.regions, std::vector<std::uint16_t>{kBook}) << i;
  }
  for (int i = 6; i <= 9; ++i) {
    const auto& s = st[static_cast<std::size_t>(i)];
    EXPECT_EQ(s.status, TrackStatus::kLost) << i;
    EXPECT_TRUE(s.regions.empty()) << i;
    EXPECT_TRUE(s.ever_found);
    EXPECT_EQ((std::array<int, 4>{s.x0, s.y0, s.x1, s.y1}), box0) << i << ": the last known position";
  }
  // Found again by SIFT as soon as enough of it is seen: half out (10) or fully out (11).
  const std::size_t back = st[10].status == TrackStatus::kLost ? 11 : 10;
  EXPECT_EQ(st[back].status, TrackStatus::kFound) << st[back].note;
  EXPECT_TRUE(st[back].sift_ran);
  EXPECT_EQ(st[back].regions, std::vector<std::uint16_t>{kBook});
  for (int i = static_cast<int>(back) + 1; i <= 15; ++i) {
    EXPECT_EQ(st[static_cast<std::size_t>(i)].status, TrackStatus::kTracked) << i;
    EXPECT_FALSE(st[static_cast<std::size_t>(i)].sift_ran) << i;
  }
}

TEST(Tracker, TemplateTargetIsLostWhileCoveredAndFoundAgainWhenUncovered) {
  const auto& c = cover();
  TargetTracker tracker(parse_target("template:synth-29-9"), book_template());
  std::vector<TargetState> st;
  for (const Frame& f : c.frames) st.push_back(tracker.update(f, ut::segmentation_of(*f.labels())));
  expect_cover_states(st, "sift");
  EXPECT_TRUE(st[0].sift_ran);
  EXPECT_GE(st[0].inliers, 8);
}

TEST(Tracker, PixelTargetLearnsItsAppearanceAndIsFoundAgainAfterTheCover) {
  const auto& c = cover();
  const Segmentation s0 = ut::segmentation_of(*c.frames[0].labels());
  const Region* book = s0.find(kBook);
  ASSERT_NE(book, nullptr);
  // A pixel of the book near its box centre.
  int px = -1, py = -1;
  for (int r = 0; r < 20 && px < 0; ++r) {
    const int x = (book->x0 + book->x1) / 2 + r, y = (book->y0 + book->y1) / 2;
    if (s0.labels.at(x, y) == kBook) {
      px = x;
      py = y;
    }
  }
  ASSERT_GE(px, 0);
  TargetTracker tracker(parse_target("px:" + std::to_string(px) + "," + std::to_string(py)));
  std::vector<TargetState> st;
  for (const Frame& f : c.frames) st.push_back(tracker.update(f, ut::segmentation_of(*f.labels())));
  expect_cover_states(st, "spec");
  EXPECT_FALSE(st[0].sift_ran);
}

TEST(Tracker, LabelTargetFollowsTheGroundTruth) {
  const auto& c = cover();
  TargetTracker tracker(parse_target("label:9"));
  for (std::size_t i = 0; i < c.frames.size(); ++i) {
    const TargetState s = tracker.update(c.frames[i], ut::segmentation_of(*c.frames[i].labels()));
    if (c.visible[i] == 0.0) {
      EXPECT_EQ(s.status, TrackStatus::kLost) << i;
      EXPECT_NE(s.note.find("label 9 not in this frame"), std::string::npos) << s.note;
    } else {
      EXPECT_EQ(s.status, TrackStatus::kFound) << i;
      EXPECT_EQ(s.regions, std::vector<std::uint16_t>{kBook}) << i;
    }
  }
}

// A label: target whose object is not segmented (its pixels lie on the table's plane region, or
// a region holds only a sliver of them) is lost, never the table: planning for the table would
// order everything on it. An object region that holds the object with more (under-segmented) is
// still the target.
TEST(Tracker, LabelTargetOnNoObjectRegionIsLostNotThePlane) {
  const Frame& f = cover().frames[0];
  const LabelImage& gt = *f.labels();
  std::map<std::uint16_t, std::size_t> area;
  for (const std::uint16_t l : gt.pixels()) ++area[l];
  ASSERT_GT(area[kBook], 1000u);
  // The largest other label: the region the book's pixels are given to.
  std::uint16_t host = 0;
  for (const auto& [l, k] : area) {
    if (l != 0 && l != kBook && (host == 0 || k > area[host])) host = l;
  }
  ASSERT_GT(area[host], 2 * area[kBook]);
  std::vector<std::uint16_t> px(gt.pixels().begin(), gt.pixels().end());
  std::size_t sliver = 0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    if (px[i] != kBook) continue;
    // A twentieth of the book (its first pixels in raster order) stays with a small object
    // region that is mostly elsewhere: the pixels of label 1 (the floor or table of the scene)
    // are far more than twice as many.
    px[i] = sliver * 20 < area[kBook] ? std::uint16_t{1} : host;
    if (px[i] == 1) ++sliver;
  }
  ASSERT_GT(area[1], 2 * sliver);

  // The host region a plane: the book's pixels lie on a plane and a sliver of an object region.
  Segmentation on_plane = ut::segmentation_of(LabelImage(gt.width(), gt.height(), px));
  for (Region& r : on_plane.regions) {
    if (r.id == host) r.kind = RegionKind::kPlane;
  }
  TargetTracker lost(parse_target("label:9"));
  const TargetState a = lost.update(f, on_plane);
  EXPECT_EQ(a.status, TrackStatus::kLost);
  EXPECT_TRUE(a.regions.empty());
  EXPECT_NE(a.note.find("label 9 (" + std::to_string(area[kBook]) + " pixels) is not segmented"),
            std::string::npos)
      << a.note;
  EXPECT_NE(a.to_json().dump().find("last_bbox"), std::string::npos);

  // The host region an object: the book under-segmented into it is still found there.
  const Segmentation merged = ut::segmentation_of(LabelImage(gt.width(), gt.height(), px));
  TargetTracker found(parse_target("label:9"));
  const TargetState b = found.update(f, merged);
  EXPECT_EQ(b.status, TrackStatus::kFound);
  EXPECT_EQ(b.regions, std::vector<std::uint16_t>{host});
}

TEST(Tracker, FollowsTheRealSegmentationThroughTheCover) {
  const auto& c = cover();
  const Segmenter segmenter(Calibration::nyu_default());
  TargetTracker tracker(parse_target("template:synth-29-9"), book_template());
  std::vector<TargetState> st;
  for (const Frame& f : c.frames) {
    const Segmentation seg = segmenter.segment(f);
    st.push_back(tracker.update(f, seg));
    if (st.back().status != TrackStatus::kLost) {
      // The target's regions cover the book where it has depth (in frame 5 the hand's projector
      // shadow falls on a quarter of it: no segmenter can label those pixels), and not much
      // more: up to 1.8x the book's area (its region is 5.5k px for its 5.4k in frame 0; the
      // segmenter before session 9 merged it with a neighbour, 8.7k px, and split that region
      // differently from frame to frame).
      std::size_t on = 0, all = 0, book = 0;
      const auto& ids = st.back().regions;
      ASSERT_EQ(seg.depth.size(), seg.labels.size());
      for (std::size_t k = 0; k < seg.labels.size(); ++k) {
        const std::uint16_t l = seg.labels.data()[k];
        const bool is_book = f.labels()->data()[k] == kBook && seg.depth.data()[k] > 0.0f;
        book += is_book;
        if (std::find(ids.begin(), ids.end(), l) == ids.end()) continue;
        ++all;
        on += is_book;
      }
      EXPECT_GE(static_cast<double>(on), 0.9 * static_cast<double>(book)) << f.sequence();
      EXPECT_LE(static_cast<double>(all), 1.8 * static_cast<double>(book)) << f.sequence();
    }
  }
  EXPECT_EQ(st[0].status, TrackStatus::kFound);
  for (int i = 1; i <= 4; ++i) EXPECT_NE(st[static_cast<std::size_t>(i)].status, TrackStatus::kLost) << i;
  for (int i = 6; i <= 9; ++i) EXPECT_EQ(st[static_cast<std::size_t>(i)].status, TrackStatus::kLost) << i;
  const std::size_t back = st[10].status == TrackStatus::kLost ? 11 : 10;
  EXPECT_EQ(st[back].status, TrackStatus::kFound) << st[back].note;
  for (int i = 12; i <= 15; ++i) EXPECT_NE(st[static_cast<std::size_t>(i)].status, TrackStatus::kLost) << i;
  int sift = 0;
  for (const auto& s : st) sift += s.sift_ran;
  EXPECT_LE(sift, 8) << "SIFT should run only around the cover";
}

TEST(Tracker, AnAbsentTargetIsReportedLostEveryFrameAndTheStreamGoesOn) {
  const auto& c = cover();
  const synth::Scene other = synth::generate_scene(39, synth::SceneKind::kMixed);
  const auto t = ut::studio_template(other.object(11), other.T_WD, 0.15, 0.6);
  TrackerConfig cfg;
  cfg.lost_retry_frames = 3;
  TargetTracker tracker(parse_target("template:other"), Template::from_image(t.rgb, t.mask, "other"), cfg);
  for (int i = 0; i < 7; ++i) {
    const Frame& f = c.frames[static_cast<std::size_t>(i)];
    const TargetState s = tracker.update(f, ut::segmentation_of(*f.labels()));
    EXPECT_EQ(s.status, TrackStatus::kLost) << i;
    EXPECT_FALSE(s.ever_found);
    EXPECT_EQ(s.sift_ran, i % 3 == 0) << i;
    if (s.sift_ran) {
      EXPECT_EQ(s.note.rfind("not found: ", 0), 0u) << s.note;
    }
    EXPECT_TRUE(s.to_json()["bbox"].is_null());
  }
}

TEST(Tracker, ARegionTargetAbsentFromTheSegmentationSaysSo) {
  const auto& c = cover();
  TargetTracker tracker(parse_target("region:4000"));
  const TargetState s = tracker.update(c.frames[0], ut::segmentation_of(*c.frames[0].labels()));
  EXPECT_EQ(s.status, TrackStatus::kLost);
  EXPECT_NE(s.note.find("no region 4000 in this segmentation"), std::string::npos) << s.note;
}

TEST(Tracker, AMissingTemplateFailsAtConstructionNamingTheFile) {
  try {
    TargetTracker t(parse_target("template:no-such-template"), TrackerConfig{}, "/nonexistent");
    FAIL() << "no error";
  } catch (const TemplateError& e) {
    EXPECT_EQ(e.path(), "/nonexistent/no-such-template.png");
  }
}

TEST(Tracker, StateJsonCarriesStatusConfidenceRegionsBoxAndCost) {
  const auto& c = cover();
  TargetTracker tracker(parse_target("template:synth-29-9"), book_template());
  const TargetState s = tracker.update(c.frames[0], ut::segmentation_of(*c.frames[0].labels()));
  const auto j = s.to_json();
  EXPECT_EQ(j["status"], "found");
  EXPECT_EQ(j["method"], "sift");
  EXPECT_EQ(j["regions"], nlohmann::json::array({kBook}));
  EXPECT_EQ(j["bbox"].size(), 4u);
  EXPECT_EQ(j["sift"], true);
  EXPECT_GE(j["inliers"].get<int>(), 8);
  EXPECT_GT(j["ms"].get<double>(), 0.0);
  EXPECT_EQ(j["frame"], 0);
}

}  // namespace
