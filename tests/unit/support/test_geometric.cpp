// The geometric support model on hand-built geometry (test_scene_fixtures.hpp).
#include <gtest/gtest.h>

#include <numeric>

#include "test_scene_fixtures.hpp"
#include "unstack/support/geometric.hpp"

namespace unstack::support {
namespace {

using testing::ToyWorld;

void expect_distribution(const SupportDistribution& p) {
  EXPECT_NEAR(std::accumulate(p.begin(), p.end(), 0.0), 1.0, 1e-9);
  for (const double v : p) {
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 1.0);
  }
}

TEST(SupportGeometric, BoxOnBoxIsBelowAndNothingElse) {
  ToyWorld w;
  w.box(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.1}).box(3, {-0.05, -0.05, 0.1}, {0.05, 0.05, 0.16});
  const Scene s = w.scene();
  GeometricSupportModel m(s);
  EXPECT_EQ(m.classify(2, 1).type, SupportType::kBelow);  // upper on lower
  EXPECT_GT(m.classify(2, 1).probability, 0.8);
  EXPECT_EQ(m.classify(1, 0).type, SupportType::kBelow);  // lower on table
  EXPECT_EQ(m.classify(1, 2).type, SupportType::kNone);   // not the reverse
  EXPECT_EQ(m.classify(2, 0).type, SupportType::kNone);   // not directly on the table
  EXPECT_EQ(m.classify(0, 1).type, SupportType::kNone);   // the table rests on nothing here
  for (RegionId a = 0; a < s.size(); ++a) {
    for (RegionId b = 0; b < s.size(); ++b) {
      if (a != b) expect_distribution(m.distribution(a, b));
    }
  }
  EXPECT_TRUE(m.rests_on(2, 1));
  EXPECT_FALSE(m.rests_on(2, 0));
}

TEST(SupportGeometric, TouchingAndApartBoxesDoNotSupportEachOther) {
  for (const double gap : {0.0, 0.2}) {
    ToyWorld w;
    w.box(2, {-0.1 - gap, -0.05, 0}, {-gap, 0.05, 0.1}).box(3, {0, -0.05, 0}, {0.1, 0.05, 0.12});
    const Scene s = w.scene();
    GeometricSupportModel m(s);
    EXPECT_EQ(m.classify(1, 2).type, SupportType::kNone) << "gap " << gap;
    EXPECT_EQ(m.classify(2, 1).type, SupportType::kNone) << "gap " << gap;
    EXPECT_EQ(m.classify(1, 0).type, SupportType::kBelow) << "gap " << gap;
    EXPECT_EQ(m.classify(2, 0).type, SupportType::kBelow) << "gap " << gap;
  }
}

TEST(SupportGeometric, BallInTrayIsContained) {
  ToyWorld w;
  w.tray(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.08}, 0.01).sphere(3, {0, 0, 0.05}, 0.04);
  const Scene s = w.scene();
  GeometricSupportModel m(s);
  EXPECT_EQ(m.classify(2, 1).type, SupportType::kContain);
  EXPECT_EQ(m.classify(1, 2).type, SupportType::kNone);
  EXPECT_EQ(m.classify(1, 0).type, SupportType::kBelow);
}

// A slab leaning on a 20 cm box: built as a staircase of 2 cm steps (one label) from its foot on
// the table at x = -0.08 to its top edge against the box's face x = 0, its normals those of the
// slab it approximates (tilted 18 degrees from vertical).
TEST(SupportGeometric, LeaningSlabIsSupportedFromTheSide) {
  ToyWorld w;
  w.box(2, {0, -0.06, 0}, {0.1, 0.06, 0.2});
  for (int i = 0; i < 9; ++i) {
    const double x_hi = -0.06 + 0.06 * i / 8.0;
    w.box(3, {x_hi - 0.02, -0.05, 0.02 * i}, {x_hi, 0.05, 0.02 * (i + 1)});
  }
  // Seen from the side of the lean so the foot and the top edge are both visible.
  auto view = w.render({-0.6, -0.8, 0.6}, {0, 0, 0.08});
  const Eigen::Vector3d face_W = Eigen::Vector3d(-0.18, 0, 0.06).normalized();
  const Eigen::Vector3d face_C = view.R_WC.transpose() * face_W;
  auto normals = view.normals.copy_pixels();
  for (std::size_t i = 0; i < normals.size(); ++i) {
    if (view.labels.data()[i] == 3) {
      normals[i] = Point3f{static_cast<float>(face_C.x()), static_cast<float>(face_C.y()),
                           static_cast<float>(face_C.z())};
    }
  }
  view.normals = NormalImage(view.labels.width(), view.labels.height(), std::move(normals));
  const Scene s = w.scene(view);
  ASSERT_EQ(s.size(), 3U);
  GeometricSupportModel m(s);
  EXPECT_EQ(m.classify(2, 1).type, SupportType::kSide);
  EXPECT_EQ(m.classify(1, 2).type, SupportType::kNone);   // the box does not lean on the slab
  EXPECT_EQ(m.classify(2, 0).type, SupportType::kBelow);  // it stands on the table
  EXPECT_EQ(m.classify(1, 0).type, SupportType::kBelow);
  EXPECT_NEAR(m.tilt_deg(2), 18.4, 0.5);
  EXPECT_NEAR(m.tilt_deg(1), 0.0, 1e-6);  // the box's faces are upright
  // Upright (the staircase's own normals): no lean, no side support.
  const Scene plain = w.scene(w.render({-0.6, -0.8, 0.6}, {0, 0, 0.08}));
  GeometricSupportModel upright(plain);
  EXPECT_EQ(upright.classify(2, 1).type, SupportType::kNone);
}

TEST(SupportGeometric, RejectsBadPairs) {
  ToyWorld w;
  w.box(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.1});
  const Scene s = w.scene();
  GeometricSupportModel m(s);
  EXPECT_THROW((void)m.distribution(1, 1), std::invalid_argument);
  EXPECT_THROW((void)m.distribution(0, 5), std::out_of_range);
}

}  // namespace
}  // namespace unstack::support
