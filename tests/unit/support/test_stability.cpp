// The centre of mass check (stability.hpp) on hand-built geometry.
#include <gtest/gtest.h>

#include <cmath>

#include "unstack/support/order.hpp"
#include "unstack/support/stability.hpp"

namespace unstack::support {
namespace {

using V2 = Eigen::Vector2d;

/// The four corners of an axis-aligned rectangle [x0, x1] x [y0, y1].
std::vector<V2> rect(double x0, double y0, double x1, double y1) {
  return {V2(x0, y0), V2(x1, y0), V2(x1, y1), V2(x0, y1)};
}

BodyGeometry body(double x, double y, double z, bool fixed = false) {
  return BodyGeometry{Eigen::Vector3d(x, y, z), true, fixed};
}

// Hull of a square with interior and duplicate points: the four corners, counter-clockwise.
TEST(SupportStability, HullOfASquareIsItsCorners) {
  std::vector<V2> pts = rect(0, 0, 1, 1);
  pts.emplace_back(0.5, 0.5);
  pts.emplace_back(0.5, 0.0);  // collinear on an edge
  pts.emplace_back(1, 1);      // duplicate
  const auto hull = convex_hull(pts);
  ASSERT_EQ(hull.size(), 4u);
  double area2 = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const V2& a = hull[i];
    const V2& b = hull[(i + 1) % hull.size()];
    area2 += a.x() * b.y() - a.y() * b.x();
  }
  EXPECT_DOUBLE_EQ(area2, 2.0);  // counter-clockwise, area 1
  EXPECT_DOUBLE_EQ(hull_margin(hull, V2(0.5, 0.5)), 0.5);
  EXPECT_NEAR(hull_margin(hull, V2(0.9, 0.5)), 0.1, 1e-12);
  EXPECT_NEAR(hull_margin(hull, V2(2.0, 0.5)), -1.0, 1e-12);
  // A segment has no inside.
  const std::vector<V2> seg{V2(0, 0), V2(1, 0)};
  EXPECT_NEAR(hull_margin(seg, V2(0.5, 0.2)), -0.2, 1e-12);
  EXPECT_TRUE(std::isinf(hull_margin({}, V2(0, 0))));
}

// A book (2) bridging two boxes (0 and 1) 20 cm apart, its centre of mass over the gap: it stands
// on both, falls when either goes, even though one supporter remains (the topological check would
// pass it).
TEST(SupportStability, BridgeFallsWhenOneSupporterGoes) {
  SupportGeometry g;
  g.bodies = {body(0.0, 0, 0.05), body(0.25, 0, 0.05), body(0.125, 0, 0.11)};
  g.contacts.push_back({0, 2, rect(0.00, -0.05, 0.05, 0.05)});
  g.contacts.push_back({1, 2, rect(0.20, -0.05, 0.25, 0.05)});
  RestVerdict both = check_rest(g, 2, {true, true, true});
  EXPECT_TRUE(both.supported);
  EXPECT_TRUE(both.geometric);
  EXPECT_NEAR(both.margin, 0.05, 1e-12);
  RestVerdict one = check_rest(g, 2, {false, true, true});
  EXPECT_FALSE(one.supported);
  EXPECT_NEAR(one.margin, -0.075, 1e-12);
  EXPECT_EQ(one.reason, "centre of mass 75.0 mm outside its support polygon");
  EXPECT_FALSE(check_rest(g, 2, {false, false, true}).supported);
  EXPECT_EQ(check_rest(g, 2, {false, false, true}).reason, "nothing left under it");
  // The margin option: 5 cm inside is not enough when 6 cm are asked for.
  EXPECT_FALSE(check_rest(g, 2, {true, true, true}, 0.06).supported);
}

// A book (1) standing on the table (0, fixed) and leaning against a box (2): its bottom edge on the
// table and its top edge on the box hold its tilted centre of mass between them.
TEST(SupportStability, LeaningBookNeedsItsSideSupporter) {
  SupportGeometry g;
  g.bodies = {body(0, 0, 0.7, true), body(0.03, 0, 0.85), body(0.10, 0, 0.8)};
  g.contacts.push_back({0, 1, {V2(0.0, -0.08), V2(0.0, 0.08), V2(0.01, -0.08), V2(0.01, 0.08)}});
  g.contacts.push_back({2, 1, {V2(0.07, -0.08), V2(0.07, 0.08)}});
  EXPECT_TRUE(check_rest(g, 1, {true, true, true}).supported);
  const RestVerdict alone = check_rest(g, 1, {true, true, false});
  EXPECT_FALSE(alone.supported);
  EXPECT_NEAR(alone.margin, -0.02, 1e-12);
  // The table is fixed: it needs nothing under it.
  EXPECT_TRUE(check_rest(g, 0, {true, false, false}).supported);
}

// Without geometry the check is topological: one remaining supporter is enough.
TEST(SupportStability, UnknownGeometryFallsBackToTopology) {
  const std::vector<SupportRelation> rel{{0, 2, SupportType::kBelow, 1.0},
                                         {1, 2, SupportType::kBelow, 1.0},
                                         {0, 1, SupportType::kNone, 1.0}};
  const SupportGeometry g = SupportGeometry::from_relations(3, rel);
  ASSERT_EQ(g.contacts.size(), 2u);  // the kNone relation is no contact
  const RestVerdict v = check_rest(g, 2, {false, true, true});
  EXPECT_TRUE(v.supported);
  EXPECT_FALSE(v.geometric);
  EXPECT_TRUE(std::isnan(v.margin));
  EXPECT_FALSE(check_rest(g, 2, {false, false, true}).supported);
  EXPECT_THROW((void)check_rest(g, 3, {true, true, true}), std::invalid_argument);
  EXPECT_THROW((void)check_rest(g, 0, {true, true}), std::invalid_argument);
}

// Through the planner: X (3) bridges A (1) and C (2), both on the target T (0). The planner's own
// order (X first) is stable; an order removing A while X is still there is caught by the centre of
// mass model, not by the topological one.
TEST(SupportStability, ReplayCatchesABridgeRemovedFromUnder) {
  const std::vector<SupportRelation> rel{{0, 1, SupportType::kBelow, 1.0},
                                         {0, 2, SupportType::kBelow, 1.0},
                                         {1, 3, SupportType::kBelow, 1.0},
                                         {2, 3, SupportType::kBelow, 1.0}};
  SupportGeometry g;
  g.bodies = {body(0.1, 0, 0.7), body(0, 0, 0.8), body(0.2, 0, 0.8), body(0.1, 0, 0.86)};
  g.contacts.push_back({0, 1, rect(-0.03, -0.03, 0.03, 0.03)});
  g.contacts.push_back({0, 2, rect(0.17, -0.03, 0.23, 0.03)});
  g.contacts.push_back({1, 3, rect(-0.03, -0.05, 0.03, 0.05)});
  g.contacts.push_back({2, 3, rect(0.17, -0.05, 0.23, 0.05)});
  const CentreOfMassStability com(g, {true, true, true, true});
  const SupportPlan plan = plan_support_order(4, 0, rel, com);
  EXPECT_EQ(plan.order, (std::vector<RegionId>{3, 2, 1, 0}));
  EXPECT_TRUE(plan.stable());
  const std::vector<RegionId> bad{1, 3, 2, 0};
  const auto topo = check_removal_order(plan.tree, bad, TopologicalStability{});
  EXPECT_TRUE(topo[0].empty());
  const auto geo = check_removal_order(plan.tree, bad, com);
  EXPECT_EQ(geo[0], (std::vector<RegionId>{3}));
}

// A supporter outside the tree (B, 2: not above the target) is never removed by the plan, so it
// keeps holding a book (1) that bridges the target (0) and B.
TEST(SupportStability, SupportersOutsideTheTreeStay) {
  SupportGeometry g;
  g.bodies = {body(0, 0, 0.75), body(0.125, 0, 0.81), body(0.25, 0, 0.75)};
  g.contacts.push_back({0, 1, rect(0.00, -0.05, 0.05, 0.05)});
  g.contacts.push_back({2, 1, rect(0.20, -0.05, 0.25, 0.05)});
  const CentreOfMassStability com(g, {true, true, false});
  EXPECT_TRUE(com.is_supported(1, std::vector<RegionId>{0}));
  const CentreOfMassStability all_removable(g, {true, true, true});
  EXPECT_FALSE(all_removable.is_supported(1, std::vector<RegionId>{0}));
  EXPECT_THROW(CentreOfMassStability(g, {true}), std::invalid_argument);
}

}  // namespace
}  // namespace unstack::support
