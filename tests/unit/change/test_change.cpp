#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "unstack/change/change_detector.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::change {
namespace {

constexpr int kW = 640, kH = 480;

// A table at z0 with a box (nearer, at zb) over [x0, x1) x [y0, y1).
DepthImage scene(float z0, int x0, int y0, int x1, int y1, float zb, int shift = 0) {
  std::vector<float> d(static_cast<std::size_t>(kW) * kH, z0);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0 + shift; x < x1 + shift; ++x) {
      if (x >= 0 && x < kW) d[static_cast<std::size_t>(y) * kW + x] = zb;
    }
  }
  return DepthImage(kW, kH, std::move(d));
}

DepthImage with_noise(const DepthImage& img, std::uint32_t seed, double sigma_scale = 1.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<float> d(img.data(), img.data() + img.size());
  for (float& z : d) {
    if (z > 0) z = static_cast<float>(z + n(rng) * sigma_scale * kinect_sigma_z(z));
  }
  return DepthImage(kW, kH, std::move(d));
}

TEST(Change, IdenticalImagesHaveNoChange) {
  const DepthImage a = scene(1.2f, 200, 200, 260, 260, 1.1f);
  const ChangeMap m = compare_depth(a, a);
  EXPECT_FALSE(m.any());
  EXPECT_EQ(m.changed_pixels, 0u);
  ASSERT_EQ(m.mask.width(), kW);
  for (std::size_t i = 0; i < m.mask.size(); ++i) ASSERT_EQ(m.mask.data()[i], 0);
}

TEST(Change, AnAddedBoxIsOneNearerBlobWhereItIs) {
  const DepthImage before = scene(1.2f, 0, 0, 0, 0, 1.2f);
  const DepthImage after = scene(1.2f, 300, 100, 360, 180, 1.05f);
  const ChangeMap m = compare_depth(after, before);
  ASSERT_EQ(m.blobs.size(), 1u);
  const ChangeBlob& b = m.blobs[0];
  EXPECT_NEAR(b.x0, 300, 4);
  EXPECT_NEAR(b.x1, 359, 4);
  EXPECT_NEAR(b.y0, 100, 4);
  EXPECT_NEAR(b.y1, 179, 4);
  EXPECT_GT(b.nearer_share, 0.99);
  EXPECT_NEAR(static_cast<double>(b.pixels), 60.0 * 80.0, 60.0 * 80.0 * 0.15);
  // The mask covers the box and its margin, not far beyond.
  EXPECT_EQ(m.mask.at(330, 140), 1);
  EXPECT_EQ(m.mask.at(330, 300), 0);
  // The other way round, the box went away: farther.
  const ChangeMap r = compare_depth(before, after);
  ASSERT_EQ(r.blobs.size(), 1u);
  EXPECT_LT(r.blobs[0].nearer_share, 0.01);
}

TEST(Change, SensorNoiseAndOnePixelShakeAreNoChange) {
  const DepthImage a = scene(2.5f, 200, 200, 300, 300, 2.2f);
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const DepthImage b = with_noise(scene(2.5f, 200, 200, 300, 300, 2.2f, seed % 2 ? 1 : -1), seed);
    const ChangeMap m = compare_depth(b, with_noise(a, seed + 100));
    EXPECT_FALSE(m.any()) << "seed " << seed << ": " << m.changed_pixels << " px";
  }
}

TEST(Change, SmallChangeBelowTheBlobAreaIsIgnored) {
  const DepthImage before = scene(1.0f, 0, 0, 0, 0, 1.0f);
  const DepthImage after = scene(1.0f, 100, 100, 108, 108, 0.9f);  // 64 px < 150
  EXPECT_FALSE(compare_depth(after, before).any());
}

TEST(Change, MissingReadingsNeverCountAsChange) {
  const DepthImage before = scene(1.0f, 0, 0, 0, 0, 1.0f);
  const DepthImage after = scene(1.0f, 100, 100, 300, 300, 0.0f);  // a large hole
  EXPECT_FALSE(compare_depth(after, before).any());
  EXPECT_FALSE(compare_depth(before, after).any());
}

TEST(Change, ThresholdGrowsWithDistance) {
  const ChangeConfig c;
  EXPECT_LT(change_threshold(0.8, c), change_threshold(1.5, c));
  EXPECT_LT(change_threshold(1.5, c), change_threshold(3.0, c));
  EXPECT_GT(change_threshold(1.0, c), 3 * kinect_sigma_z(1.0));
}

TEST(Change, SizeMismatchThrows) {
  EXPECT_THROW((void)compare_depth(DepthImage::filled(4, 4, 1.f), DepthImage::filled(5, 4, 1.f)),
               std::invalid_argument);
}

TEST(SceneMonitor, ReplansOnceWhenAChangeSettlesAndNeverWhileMoving) {
  SceneMonitor mon;
  int replans = 0, frame = 0;
  auto feed = [&](const DepthImage& d) {
    const MonitorVerdict v = mon.update(with_noise(d, static_cast<std::uint32_t>(frame++)));
    replans += v.replan ? 1 : 0;
    return v;
  };
  const DepthImage empty = scene(1.3f, 0, 0, 0, 0, 1.3f);
  EXPECT_EQ(feed(empty).state, SceneState::kFirst);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(feed(empty).state, SceneState::kStatic);
  // A hand sweeps across for 20 frames, 8 px per frame: changing, never settled.
  for (int i = 0; i < 20; ++i) {
    const MonitorVerdict v = feed(scene(1.3f, 100 + 8 * i, 100, 160 + 8 * i, 160, 1.0f));
    EXPECT_EQ(v.state, SceneState::kChanging) << "hand frame " << i;
    EXPECT_FALSE(v.replan);
  }
  // It leaves; the scene is the plan's again.
  for (int i = 0; i < 10; ++i) EXPECT_EQ(feed(empty).state, i == 0 ? SceneState::kChanging : SceneState::kStatic) << i;
  EXPECT_EQ(replans, 1);
  // A box is put down and stays: changing until it settled, then exactly one re-plan.
  const DepthImage boxed = scene(1.3f, 400, 300, 470, 380, 1.2f);
  int settled_at = -1;
  for (int i = 0; i < 12; ++i) {
    const MonitorVerdict v = feed(boxed);
    if (v.replan) {
      EXPECT_EQ(settled_at, -1) << "two re-plans for one change";
      settled_at = i;
      EXPECT_EQ(v.state, SceneState::kSettled);
      ASSERT_FALSE(v.vs_reference.blobs.empty());
      EXPECT_NEAR(v.vs_reference.blobs[0].x0, 400, 4);
    }
  }
  EXPECT_EQ(settled_at, mon.config().settle_frames);
  EXPECT_EQ(replans, 2);
  EXPECT_EQ(feed(boxed).state, SceneState::kStatic);
}

TEST(SceneMonitor, FramesWithoutDepthKeepThePlan) {
  SceneMonitor mon;
  const DepthImage a = scene(1.3f, 0, 0, 0, 0, 1.3f);
  EXPECT_TRUE(mon.update(a).replan);
  const MonitorVerdict v = mon.update(DepthImage{});
  EXPECT_FALSE(v.replan);
  EXPECT_EQ(v.state, SceneState::kChanging);
  EXPECT_FALSE(mon.update(a).replan);
}

// The synthetic sequence (docs/SYNTH.md): a removal at n/4, an addition at n/2 (while the hand is
// in view: it settles when the hand is gone), a move at 3n/4, a hand from n/3 for n/4 frames, camera shake every frame. Exactly
// three re-plans after the first, each within a few frames of its event (or of the hand leaving).
TEST(SceneMonitor, SyntheticSequenceGivesExactlyThreeReplans) {
  for (std::uint64_t seed : {3ull, 19ull}) {
    synth::SynthRecording rec({seed, synth::SceneKind::kSequence, 120});
    const Calibration calib = rec.info().calibration;
    DisparityConverter conv(calib.disparity);
    DepthRegistrar reg(calib);
    SceneMonitor mon;
    std::vector<int> replan_frames;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      const Frame f = rec.frame(i);
      ASSERT_TRUE(f.raw_disparity().has_value());
      const MonitorVerdict v = mon.update(reg.register_depth(conv.convert(*f.raw_disparity())));
      if (v.replan) replan_frames.push_back(static_cast<int>(i));
    }
    const auto& seq = rec.sequence();
    int leave = -1;
    std::vector<int> expected{0}, latest{0};
    for (const auto& e : seq.events) {
      if (e.type == synth::SequenceEvent::Type::kHandLeave) leave = e.frame;
    }
    for (const auto& e : seq.events) {
      if (e.type == synth::SequenceEvent::Type::kRemove || e.type == synth::SequenceEvent::Type::kMove) {
        expected.push_back(e.frame);
        latest.push_back(e.frame);
      } else if (e.type == synth::SequenceEvent::Type::kAdd) {
        // Added while the hand is in view: settles once the hand is out of view, at the latest
        // when it leaves the scene.
        expected.push_back(e.frame);
        latest.push_back(std::max(e.frame, leave));
      }
    }
    std::sort(expected.begin(), expected.end());
    std::sort(latest.begin(), latest.end());
    ASSERT_EQ(replan_frames.size(), expected.size()) << "seed " << seed;
    for (std::size_t k = 1; k < expected.size(); ++k) {
      EXPECT_GE(replan_frames[k], expected[k]) << "seed " << seed << " replan " << k;
      EXPECT_LE(replan_frames[k], latest[k] + mon.config().settle_frames + 3)
          << "seed " << seed << " replan " << k;
    }
  }
}

}  // namespace
}  // namespace unstack::change
