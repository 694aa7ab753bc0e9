// Pair features on hand-built geometry with known values (test_scene_fixtures.hpp): a box on a
// box, a box beside a box, a ball in a tray, two boxes apart. Heights are exact (the table top is
// the ground, z = 0); footprints and distances come from a point subsample, so they are checked
// to within the sample spacing.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "test_scene_fixtures.hpp"
#include "unstack/support/features.hpp"

namespace unstack::support {
namespace {

using testing::ToyWorld;
// One pixel row of a vertical face seen by the toy camera spans about 8.7 mm: the lowest visible
// point of an object is up to that far above its true bottom.
constexpr double kPixel = 0.0095;
using F = PairFeature;

float get(const PairFeatures& f, F k) { return feature(f, k); }

TEST(SupportFeatures, NamesAreUniqueAndComplete) {
  const auto& names = pair_feature_names();
  std::set<std::string_view> seen(names.begin(), names.end());
  EXPECT_EQ(seen.size(), kPairFeatureCount);
  for (const auto n : names) EXPECT_FALSE(n.empty());
  EXPECT_EQ(names[static_cast<std::size_t>(F::kVerticalGap)], "vertical_gap");
  EXPECT_EQ(names[static_cast<std::size_t>(F::kBIsPlane)], "b_is_plane");
}

// A 10 x 10 x 6 cm box (3) centred on a 20 x 20 x 10 cm box (2) on the table (1).
class BoxOnBox : public ::testing::Test {
 protected:
  void SetUp() override {
    ToyWorld w;
    w.box(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.1}).box(3, {-0.05, -0.05, 0.1}, {0.05, 0.05, 0.16});
    s = w.scene();
    ASSERT_EQ(s.size(), 3U);
  }
  Scene s;
  static constexpr RegionId kTable = 0, kLower = 1, kUpper = 2;
};

TEST_F(BoxOnBox, UpperOnLower) {
  const PairFeatures f = pair_features(s, kUpper, kLower);
  EXPECT_NEAR(get(f, F::kVerticalGap), 0.0, kPixel);
  EXPECT_NEAR(get(f, F::kHorizontalSupportShare), 1.0, 0.02);
  EXPECT_NEAR(get(f, F::kFootprintShare), 1.0, 0.02);
  EXPECT_EQ(get(f, F::kBordering), 1.0F);
  EXPECT_NEAR(get(f, F::kHeightA), 0.1, kPixel);
  EXPECT_NEAR(get(f, F::kHeightB), 0.0, kPixel);
  EXPECT_GT(get(f, F::kCentroidDistVertical), 0.05);  // the upper box's centroid is higher
  EXPECT_LT(get(f, F::kCentroidDistHorizontal), 0.04);
  EXPECT_NEAR(get(f, F::kMinDistance), 0.0, 0.01);
  // The lower top face borders it left, right and below in the image; above it, the table.
  EXPECT_GT(get(f, F::kBoundaryRatio), 0.6);
  EXPECT_LT(get(f, F::kBoundaryRatio), 0.95);
  EXPECT_GT(s.contact_count(kUpper, kTable), 0U);
  EXPECT_LT(get(f, F::kContainment), 0.3);    // only its bottom edge is in the lower box's hull
  EXPECT_GT(get(f, F::kComOverBTop), 0.04);   // its centre is 5+ cm inside the lower top face
  EXPECT_LT(get(f, F::kContactHeight), 0.2);  // it touches with its bottom
  EXPECT_GE(get(f, F::kContactHeight), 0.0);
  EXPECT_NEAR(get(f, F::kVerticalOverlap), 0.0, 0.05);
  EXPECT_FLOAT_EQ(get(f, F::kHorizontalGap), 0.0F);
  EXPECT_EQ(get(f, F::kBIsPlane), 0.0F);
  EXPECT_LT(get(f, F::kLogSizeRatio2d), 0.0F);  // smaller in the image
  EXPECT_GT(get(f, F::kUpShareB), 0.4);
}

TEST_F(BoxOnBox, ReversedPairIsNotSymmetric) {
  const PairFeatures f = pair_features(s, kLower, kUpper);
  EXPECT_NEAR(get(f, F::kVerticalGap), -0.16, kPixel);          // lower bottom 0 - upper top 0.16
  EXPECT_NEAR(get(f, F::kHorizontalSupportShare), 0.25, 0.05);  // 10x10 over 20x20
  EXPECT_NEAR(get(f, F::kHeightA), 0.0, kPixel);
  EXPECT_NEAR(get(f, F::kHeightB), 0.1, kPixel);
  EXPECT_GT(get(f, F::kContactHeight), 0.8);  // the lower box touches it with its top
  EXPECT_EQ(get(f, F::kLogSizeRatio2d), -get(pair_features(s, kUpper, kLower), F::kLogSizeRatio2d));
}

TEST_F(BoxOnBox, TableUnderTheLowerBox) {
  const PairFeatures f = pair_features(s, kLower, kTable);
  EXPECT_NEAR(get(f, F::kVerticalGap), 0.0, kPixel);
  EXPECT_NEAR(get(f, F::kHorizontalSupportShare), 1.0, 1e-6);
  EXPECT_EQ(get(f, F::kBIsPlane), 1.0F);
  EXPECT_NEAR(get(f, F::kHeightA), 0.0, kPixel);
  // The upper box is 10 cm above the table: not in contact.
  const PairFeatures g = pair_features(s, kUpper, kTable);
  EXPECT_NEAR(get(g, F::kVerticalGap), 0.1, kPixel);
  EXPECT_GT(get(g, F::kMinDistance), 0.09);
  EXPECT_EQ(get(g, F::kContactHeight), -1.0F);
}

// Two 10 cm cubes side by side, touching along x = 0.
TEST(SupportFeatures, BoxBesideBox) {
  ToyWorld w;
  w.box(2, {-0.1, -0.05, 0}, {0, 0.05, 0.1}).box(3, {0, -0.05, 0}, {0.1, 0.05, 0.1});
  const Scene s = w.scene();
  ASSERT_EQ(s.size(), 3U);
  const PairFeatures f = pair_features(s, 2, 1);
  EXPECT_NEAR(get(f, F::kVerticalGap), -0.1, kPixel);
  EXPECT_NEAR(get(f, F::kHorizontalSupportShare), 0.0, 0.02);
  EXPECT_NEAR(get(f, F::kMinDistance), 0.0, 0.012);
  EXPECT_NEAR(get(f, F::kHorizontalGap), 0.0, 0.01);
  EXPECT_NEAR(get(f, F::kVerticalOverlap), 1.0, 0.05);
  EXPECT_NEAR(get(f, F::kCentroidDistVertical), 0.0, 0.01);
  EXPECT_NEAR(get(f, F::kCentroidDistHorizontal), 0.1, 0.02);
  EXPECT_EQ(get(f, F::kBordering), 1.0F);
  // The contact runs over the whole height, down to the bottom.
  EXPECT_LT(get(f, F::kContactHeight), 0.15);
  // Same image depth across the shared edge (the two front faces are one plane).
  EXPECT_LT(get(f, F::kDepthBoundary), 0.01);
  EXPECT_LT(get(f, F::kContainment), 0.2);
  EXPECT_LT(get(f, F::kComOverBTop), 0.0);  // its centre is not over the other's top
  // Azimuth: B is to the left of A (x smaller), perpendicular to the view: |sin| ~ 1.
  EXPECT_NEAR(std::abs(get(f, F::kAzimuthSin)), 1.0, 0.05);
  EXPECT_NEAR(get(f, F::kAzimuthCos), 0.0, 0.3);
}

// Two 10 cm cubes 20 cm apart.
TEST(SupportFeatures, TwoApart) {
  ToyWorld w;
  w.box(2, {-0.2, -0.05, 0}, {-0.1, 0.05, 0.1}).box(3, {0.1, -0.05, 0}, {0.2, 0.05, 0.1});
  const Scene s = w.scene();
  ASSERT_EQ(s.size(), 3U);
  const PairFeatures f = pair_features(s, 2, 1);
  EXPECT_NEAR(get(f, F::kMinDistance), 0.2, 0.015);
  EXPECT_NEAR(get(f, F::kHorizontalGap), 0.2, 0.015);
  EXPECT_NEAR(get(f, F::kCentroidDistHorizontal), 0.3, 0.02);
  EXPECT_EQ(get(f, F::kBordering), 0.0F);
  EXPECT_EQ(get(f, F::kBoundaryRatio), 0.0F);
  EXPECT_EQ(get(f, F::kDepthBoundary), kNoBoundaryDepth);
  EXPECT_EQ(get(f, F::kDepthBoundarySigned), 0.0F);
  EXPECT_EQ(get(f, F::kContainment), 0.0F);
  EXPECT_EQ(get(f, F::kContactHeight), -1.0F);
  EXPECT_EQ(get(f, F::kHorizontalSupportShare), 0.0F);
  EXPECT_NEAR(get(f, F::kProximity), 0.3 / (s.regions[1].radius + s.regions[2].radius), 0.05);
  EXPECT_GT(get(f, F::kProximity), 1.0);
}

// A ball (r 4 cm) in a 20 x 20 x 8 cm tray, resting on its floor (1 cm thick).
TEST(SupportFeatures, BallInTray) {
  ToyWorld w;
  w.tray(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.08}, 0.01).sphere(3, {0, 0, 0.05}, 0.04);
  const Scene s = w.scene();
  ASSERT_EQ(s.size(), 3U);
  const PairFeatures f = pair_features(s, 2, 1);
  EXPECT_GT(get(f, F::kContainment), 0.7);
  // The lowest visible point of the ball (its bottom hides behind the walls) is below the rim.
  EXPECT_LT(get(f, F::kVerticalGap), -0.03);
  EXPECT_LT(get(f, F::kHeightA), 0.05);
  EXPECT_NEAR(get(f, F::kFootprintShare), 1.0, 0.02);
  // The reverse: the tray is not inside the ball.
  const PairFeatures r = pair_features(s, 1, 2);
  EXPECT_LT(get(r, F::kContainment), 0.1);
}

// Relative stability: a leaning slab (its centroid beyond its base) against a stable box.
TEST(SupportFeatures, RelativeStabilityOfAnOverhangingRegion) {
  // A plank overhanging its thin foot (one region) beside a box, seen from the side at table
  // height so the bases are visible (from above, a box's base hides under it: the criterion is
  // only as good as the view, docs/FEATURES.md).
  ToyWorld w;
  w.box(2, {-0.05, -0.05, 0}, {0.05, 0.05, 0.1})
      .box(3, {0.06, -0.01, 0}, {0.07, 0.01, 0.05})
      .box(3, {0.06, -0.05, 0.05}, {0.3, 0.05, 0.07});
  const Scene s = w.scene(w.render({0.05, -1.0, 0.04}, {0.05, 0, 0.04}));
  ASSERT_EQ(s.size(), 3U);
  EXPECT_TRUE(is_stable(s.regions[1]));
  EXPECT_FALSE(is_stable(s.regions[2]));
  EXPECT_TRUE(is_stable(s.regions[0]));  // a plane
  EXPECT_EQ(get(pair_features(s, 2, 1), F::kRelativeStability), 1.0F);
  EXPECT_EQ(get(pair_features(s, 1, 2), F::kRelativeStability), -1.0F);
  EXPECT_EQ(get(pair_features(s, 1, 0), F::kRelativeStability), 0.0F);
}

TEST(SupportFeatures, EveryFeatureIsFiniteAndBadPairsThrow) {
  ToyWorld w;
  w.box(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.1}).box(3, {0.3, 0.2, 0}, {0.35, 0.25, 0.3});
  const Scene s = w.scene();
  for (RegionId a = 0; a < s.size(); ++a) {
    for (RegionId b = 0; b < s.size(); ++b) {
      if (a == b) continue;
      const PairFeatures f = pair_features(s, a, b);
      for (std::size_t k = 0; k < kPairFeatureCount; ++k) {
        EXPECT_TRUE(std::isfinite(f[k])) << pair_feature_names()[k] << " " << a << "," << b;
      }
    }
  }
  EXPECT_THROW((void)pair_features(s, 1, 1), std::invalid_argument);
  EXPECT_THROW((void)pair_features(s, 0, 9), std::out_of_range);
}

}  // namespace
}  // namespace unstack::support
