// support::Scene: gravity frame, heights, footprints, adjacency, polygon helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_scene_fixtures.hpp"
#include "unstack/support/scene.hpp"

namespace unstack::support {
namespace {

using testing::ToyWorld;
// One pixel row of a vertical face seen by the toy camera spans about 8.7 mm: the lowest visible
// point of an object is up to that far above its true bottom.
constexpr double kPixel = 0.0095;

// Polygons: hull, area, intersection, distances on unit squares.
TEST(SupportPolygons, HullAreaIntersectionDistance) {
  const Polygon2 sq = poly::convex_hull({{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.5, 0}});
  ASSERT_EQ(sq.size(), 4U);
  EXPECT_DOUBLE_EQ(poly::area(sq), 1.0);
  const Polygon2 moved = poly::convex_hull({{0.5, 0.5}, {1.5, 0.5}, {1.5, 1.5}, {0.5, 1.5}});
  EXPECT_NEAR(poly::area(poly::intersect(sq, moved)), 0.25, 1e-12);
  const Polygon2 far = poly::convex_hull({{3, 0}, {4, 0}, {4, 1}, {3, 1}});
  EXPECT_TRUE(poly::intersect(sq, far).empty());
  EXPECT_NEAR(poly::distance(sq, far), 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(poly::distance(sq, moved), 0.0);
  EXPECT_NEAR(poly::signed_distance(sq, {0.5, 0.25}), 0.25, 1e-12);
  EXPECT_NEAR(poly::signed_distance(sq, {2.0, 0.5}), -1.0, 1e-12);
  EXPECT_EQ(poly::signed_distance(Polygon2{}, {0, 0}), -std::numeric_limits<double>::infinity());
  // A segment is degenerate: no area, distances still defined.
  const Polygon2 seg = poly::convex_hull({{0, 2}, {1, 2}});
  EXPECT_EQ(seg.size(), 2U);
  EXPECT_DOUBLE_EQ(poly::area(seg), 0.0);
  EXPECT_NEAR(poly::distance(sq, seg), 1.0, 1e-12);
}

// The table top is the ground (z = 0); a 10 cm box on it has bottom 0 and top 0.1 in G, and G's
// z is the world's up whatever the camera's tilt.
TEST(SupportScene, GravityFrameAndHeights) {
  ToyWorld w;
  w.box(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.1});
  const Scene s = w.scene();
  ASSERT_EQ(s.size(), 2U);
  EXPECT_EQ(s.gravity_source, "test");
  ASSERT_TRUE(s.ground.region.has_value());
  EXPECT_EQ(*s.ground.region, 0U);
  EXPECT_EQ(s.regions[0].label, 1);
  EXPECT_TRUE(s.regions[0].is_plane());
  const SceneRegion& box = s.regions[1];
  EXPECT_EQ(box.label, 2);
  EXPECT_NEAR(box.bottom, 0.0, kPixel);
  EXPECT_NEAR(box.top, 0.1, 1e-4);
  EXPECT_NEAR(box.box_max.z(), 0.1, 1e-4);
  EXPECT_NEAR(s.regions[0].top, 0.0, 1e-4);
  // Camera at 1 m above the table.
  EXPECT_NEAR(s.ground.camera_height, 1.0, 1e-3);
  // Footprint: the visible top face covers the box's 20 x 20 cm.
  EXPECT_NEAR(box.footprint_area, 0.04, 0.003);
  EXPECT_NEAR(poly::area(box.top_footprint), 0.04, 0.003);
  EXPECT_LE(box.points.size(), s.config.max_points);
  EXPECT_EQ(box.points.size(), box.normals.size());
  EXPECT_GT(box.up_share, 0.5);  // mostly the top face
  EXPECT_GT(box.side_share, 0.0);
  EXPECT_NEAR(box.radius, std::sqrt(0.1 * 0.1 * 2 + 0.05 * 0.05), 0.05);
  EXPECT_EQ(s.index_of_label(2), std::optional<RegionId>(1));
  EXPECT_EQ(s.index_of_label(7), std::nullopt);
  EXPECT_EQ(s.labels(), (std::vector<std::uint16_t>{1, 2}));
}

// Without a gravity vector the largest upward plane region gives it.
TEST(SupportScene, GravityFromThePlaneRegionWhenNoneIsGiven) {
  ToyWorld w;
  w.box(2, {-0.1, -0.1, 0}, {0.1, 0.1, 0.1});
  const auto view = w.render();
  std::vector<RegionSpec> specs{{1, RegionKind::kPlane, StructureClass::kFurniture},
                                {2, RegionKind::kObject, StructureClass::kGraspable}};
  const Scene s = build_scene(view.labels, view.cloud, view.normals, std::nullopt, "", specs);
  EXPECT_EQ(s.gravity_source, "plane-region");
  EXPECT_NEAR(s.ground.up_C.dot(-view.gravity_C), 1.0, 1e-6);
  EXPECT_NEAR(s.regions[1].top, 0.1, 1e-3);
  // No planes at all: the camera is assumed level.
  specs[0].kind = RegionKind::kObject;
  const Scene t = build_scene(view.labels, view.cloud, view.normals, std::nullopt, "", specs);
  EXPECT_EQ(t.gravity_source, "assumed");
  EXPECT_FALSE(t.ground.region.has_value());
}

// Image adjacency on a hand-made 8 x 6 label image: A (2) is a 3 x 2 block directly above B (3),
// one unlabelled row between them (within the contact radius).
TEST(SupportScene, BoundaryAndContactCounts) {
  const int W = 8, H = 6;
  std::vector<std::uint16_t> lab(W * H, 0);
  std::vector<Point3f> pts(W * H);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      std::uint16_t l = 0;
      float z = 1.0F;
      if (y <= 1 && x >= 2 && x <= 4) l = 2;
      if (y >= 3 && x >= 1 && x <= 6) {
        l = 3;
        z = 1.25F;
      }
      lab[static_cast<std::size_t>(y * W + x)] = l;
      pts[static_cast<std::size_t>(y * W + x)] =
          Point3f{0.01F * static_cast<float>(x), 0.01F * static_cast<float>(y), z};
    }
  }
  const std::vector<RegionSpec> specs{{2, RegionKind::kObject, StructureClass::kUnknown},
                                      {3, RegionKind::kObject, StructureClass::kUnknown}};
  const Scene s = build_scene(LabelImage(W, H, lab), Cloud(W, H, pts), NormalImage{},
                              Eigen::Vector3d(0, 1, 0), "test", specs);
  // Every pixel of the 3 x 2 block is on its boundary; its bottom row (3 pixels) sees B two rows
  // down across the unlabelled row.
  EXPECT_EQ(s.regions[0].boundary.size(), 6U);
  EXPECT_EQ(s.contact_count(0, 1), 3U);
  EXPECT_EQ(s.contact_count(1, 0), 3U);
  EXPECT_EQ(s.depth_gap_count[0 * 2 + 1], 3U);
  EXPECT_NEAR(s.depth_gap_sum[0 * 2 + 1] / 3.0, 0.25, 1e-6);
  EXPECT_NEAR(s.depth_gap_sum[1 * 2 + 0] / 3.0, -0.25, 1e-6);
  EXPECT_EQ(s.regions[1].pixels, 18U);
  EXPECT_EQ(s.regions[1].x0, 1);
  EXPECT_EQ(s.regions[1].y1, 5);
  // With a contact radius of 1 the gap row separates them.
  SceneConfig tight;
  tight.contact_radius = 1;
  const Scene t = build_scene(LabelImage(W, H, lab), Cloud(W, H, pts), NormalImage{},
                              Eigen::Vector3d(0, 1, 0), "test", specs, tight);
  EXPECT_EQ(t.contact_count(0, 1), 0U);
}

// Two scenes side by side: labels 100 k + label, everything of scene k shifted by k * spacing,
// pair tables block-diagonal; a subset keeps its regions' pair entries.
TEST(SupportScene, ComposeSideBySideAndSubset) {
  const int W = 8, H = 6;
  std::vector<std::uint16_t> lab(W * H, 0);
  std::vector<Point3f> pts(W * H);
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      lab[static_cast<std::size_t>(y * W + x)] = y <= 1 ? 2 : (y >= 3 ? 3 : 0);
      pts[static_cast<std::size_t>(y * W + x)] =
          Point3f{0.01F * static_cast<float>(x), 0.01F * static_cast<float>(y), 1.0F};
    }
  }
  const std::vector<RegionSpec> specs{{2, RegionKind::kObject, StructureClass::kUnknown},
                                      {3, RegionKind::kObject, StructureClass::kUnknown}};
  const Scene s = build_scene(LabelImage(W, H, lab), Cloud(W, H, pts), NormalImage{},
                              Eigen::Vector3d(0, 1, 0), "test", specs);
  ASSERT_GT(s.contact_count(0, 1), 0U);
  const std::vector<const Scene*> parts{&s, &s};
  const Scene c = compose_side_by_side(parts, 3.0);
  ASSERT_EQ(c.size(), 4U);
  EXPECT_EQ(c.labels(), (std::vector<std::uint16_t>{2, 3, 102, 103}));
  EXPECT_NEAR(c.region(2).centroid.x() - s.region(0).centroid.x(), 3.0, 1e-9);
  EXPECT_NEAR(c.region(2).box_min.x() - s.region(0).box_min.x(), 3.0, 1e-9);
  EXPECT_NEAR(c.region(3).points.front().x() - s.region(1).points.front().x(), 3.0, 1e-5);
  EXPECT_EQ(c.contact_count(0, 1), s.contact_count(0, 1));
  EXPECT_EQ(c.contact_count(2, 3), s.contact_count(0, 1));
  EXPECT_EQ(c.contact_count(0, 3), 0U);  // no contact across scenes
  EXPECT_EQ(c.contact_count(3, 0), 0U);
  const std::vector<RegionId> keep{1, 2};
  const Scene t = subset(c, keep);
  EXPECT_EQ(t.labels(), (std::vector<std::uint16_t>{3, 102}));
  EXPECT_EQ(t.contact_count(0, 1), 0U);
  const std::vector<RegionId> same{2, 3};
  const Scene u = subset(c, same);
  EXPECT_EQ(u.contact_count(0, 1), s.contact_count(0, 1));
  EXPECT_EQ(u.depth_gap_count[1], s.depth_gap_count[1]);
  EXPECT_EQ(compose_side_by_side({}, 3.0).size(), 0U);
}

TEST(SupportScene, RejectsMismatchedImagesAndRepeatedLabels) {
  const LabelImage labels = LabelImage::filled(4, 4, 1);
  const Cloud cloud = Cloud::filled(4, 3, Point3f{0, 0, 1});
  const std::vector<RegionSpec> one{{1, RegionKind::kObject, StructureClass::kUnknown}};
  EXPECT_THROW((void)build_scene(labels, cloud, NormalImage{}, std::nullopt, "", one),
               std::invalid_argument);
  const std::vector<RegionSpec> twice{one[0], one[0]};
  EXPECT_THROW((void)build_scene(labels, Cloud::filled(4, 4, Point3f{0, 0, 1}), NormalImage{},
                                 std::nullopt, "", twice),
               std::invalid_argument);
}

}  // namespace
}  // namespace unstack::support
