// Support scenes from synthetic frames: ground-truth regions, classes, and the features of the
// recorded relations on rendered (noisy) Kinect data.
#include <gtest/gtest.h>

#include "unstack/support/features.hpp"
#include "unstack/support/synth_scene.hpp"

namespace unstack::support {
namespace {

// Recorded "below" relations between two well-visible objects: most have a vertical gap within
// 3 cm and overlapping footprints (the rest: the supported object's bottom hidden behind
// something in front, or a supporter's top hidden under what rests on it). The scene is
// gravity-aligned from the accelerometer.
TEST(SupportSynthScene, RecordedBelowRelationsHaveContactGeometry) {
  std::size_t checked = 0, gap_ok = 0, overlap_ok = 0;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const SynthSupportSample s = synth_support_sample(seed, synth::SceneKind::kStack);
    EXPECT_EQ(s.regions.gravity_source, "accelerometer");
    const std::size_t n = s.regions.size();
    ASSERT_GE(n, 3U);
    ASSERT_EQ(s.truth.size(), n * n);
    for (RegionId a = 0; a < n; ++a) {
      const auto& ra = s.regions.region(a);
      EXPECT_EQ(ra.structure, structure_of(s.scene.object(ra.label).structure));
      EXPECT_EQ(s.truth[a * n + a], SupportType::kNone);
      for (RegionId b = 0; b < n; ++b) {
        if (a == b || s.truth[a * n + b] != SupportType::kBelow) continue;
        const auto& rb = s.regions.region(b);
        if (ra.valid_pixels < 300 || rb.valid_pixels < 300) continue;  // barely visible
        if (ra.structure != StructureClass::kGraspable) continue;      // the table on the floor
        const PairFeatures f = pair_features(s.regions, a, b);
        ++checked;
        if (std::abs(feature(f, PairFeature::kVerticalGap)) < 0.03) ++gap_ok;
        if (feature(f, PairFeature::kFootprintShare) > 0.05) ++overlap_ok;
      }
    }
  }
  EXPECT_GE(checked, 20U);
  EXPECT_GE(static_cast<double>(gap_ok), 0.85 * static_cast<double>(checked));
  EXPECT_GE(static_cast<double>(overlap_ok), 0.85 * static_cast<double>(checked));
}

TEST(SupportSynthScene, SameSeedSameScene) {
  const auto a = synth_support_sample(7, synth::SceneKind::kContain);
  const auto b = synth_support_sample(7, synth::SceneKind::kContain);
  ASSERT_EQ(a.regions.size(), b.regions.size());
  EXPECT_EQ(a.truth, b.truth);
  for (RegionId i = 0; i < a.regions.size(); ++i) {
    EXPECT_EQ(a.regions.region(i).points, b.regions.region(i).points);
  }
  bool contain = false;
  for (const auto t : a.truth) contain = contain || t == SupportType::kContain;
  EXPECT_TRUE(contain);
}

}  // namespace
}  // namespace unstack::support
