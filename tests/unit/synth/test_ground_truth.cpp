// Ground-truth support plans: the paper's Fig. 3 case built by hand, and the removal checks.
#include <gtest/gtest.h>

#include "unstack/synth/ground_truth.hpp"

namespace {

using namespace unstack::synth;

// The paper's Fig. 3 as DESIGN.md reads it. Ids: O = 1, O1..O9 = 2..10.
std::vector<SupportLink> fig3_links() {
  constexpr int O = 1;
  auto o = [](int k) { return k + 1; };
  const auto B = SupportType::kBelow;
  return {{o(1), O, B},
          {o(4), O, B},
          {o(7), O, B},
          {o(8), O, B},
          {o(2), o(1), B},
          {o(3), o(1), B},
          {o(3), o(2), B},
          {o(5), o(4), SupportType::kContain},
          {o(6), o(4), SupportType::kContain},
          {o(9), o(7), B},
          {o(9), o(8), B}};
}

// The paper's order for Fig. 3: O3, O9, O2, O8, O7, O4, O1, O.
TEST(GroundTruth, Fig3OrderMatchesThePaper) {
  const SupportPlan p = support_plan(fig3_links(), 1);
  EXPECT_EQ(p.removal_order, (std::vector<int>{4, 10, 3, 9, 8, 5, 2, 1}));
  EXPECT_EQ(p.level_order, (std::vector<int>{1, 2, 5, 8, 9, 3, 6, 7, 10, 4}));
  // O3 keeps only its edge to O2 (support on several levels).
  EXPECT_EQ(support_class(fig3_links(), 4, 2), SupportType::kBelow);
  for (const auto& e : p.tree) {
    if (e.child == 4) {
      EXPECT_EQ(e.parent, 3);
    }
  }
  EXPECT_EQ(p.dependents, (std::vector<int>{2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(p.levels, (std::vector<int>{1, 2, 3, 1, 2, 2, 1, 1, 2}));
  EXPECT_EQ(check_removal_order(fig3_links(), 1, p.removal_order), "");
}

// Removing a supporter before what rests on it is refused with the reason.
TEST(GroundTruth, InfeasibleOrderIsReported) {
  EXPECT_EQ(check_removal_order(fig3_links(), 1, {2, 3, 4, 5, 8, 9, 10, 1}),
            "removing 2 while 3 still rests on 2");
  EXPECT_EQ(check_removal_order(fig3_links(), 1, {4, 10, 3, 9, 8, 5, 2}),
            "the order does not end with the target");
  EXPECT_EQ(check_removal_order(fig3_links(), 1, {4, 10, 3, 9, 8, 2, 1}),
            "removing 1 while 5 still rests on 1");
}

TEST(GroundTruth, PlanOfAnObjectWithNothingOnItIsItself) {
  const SupportPlan p = support_plan(fig3_links(), 4);
  EXPECT_TRUE(p.dependents.empty());
  EXPECT_EQ(p.removal_order, (std::vector<int>{4}));
}

TEST(GroundTruth, ContainerPlanLiftsItsContents) {
  const SupportPlan p = support_plan(fig3_links(), 5);
  EXPECT_EQ(p.dependents, (std::vector<int>{6, 7}));
  EXPECT_EQ(p.removal_order, (std::vector<int>{5}));
  EXPECT_EQ(check_removal_order(fig3_links(), 5, p.removal_order), "");
}

TEST(GroundTruth, SimulatedRemovalTakesHighestFreeObjectFirst) {
  // Heights by id (index 0 unused): the simulation needs them, the plan does not.
  const std::vector<double> top = {0, 0.05, 0.1, 0.3, 0.4, 0.12, 0.11, 0.11, 0.14, 0.16, 0.35};
  const auto order = simulate_removal(fig3_links(), 1, top);
  EXPECT_EQ(order, (std::vector<int>{4, 10, 3, 9, 8, 5, 2, 1}));
  EXPECT_EQ(check_removal_order(fig3_links(), 1, order), "");
}

TEST(GroundTruth, CycleInLinksThrows) {
  const std::vector<SupportLink> links = {
      {2, 1, SupportType::kBelow}, {3, 2, SupportType::kBelow}, {2, 3, SupportType::kBelow}};
  EXPECT_THROW((void)support_plan(links, 1), std::logic_error);
}

}  // namespace
