#include <gtest/gtest.h>

#include <set>
#include <stdexcept>

#include "scenes.hpp"
#include "unstack/support/inference.hpp"
#include "unstack/support/order.hpp"

namespace unstack::support {
namespace {

using testing::fig3;
using testing::NamedScene;
using testing::Names;

SupportPlan plan(const NamedScene& s, const std::string& target) {
  return plan_support_order(s.size(), s.id(target), s.relations());
}

Names order_of(const NamedScene& s, const std::string& target) {
  return s.names(plan(s, target).order);
}

std::vector<Names> step_field(const NamedScene& s, const SupportPlan& p,
                              std::vector<RegionId> PlanStep::*field) {
  std::vector<Names> out;
  for (const PlanStep& step : p.steps) out.push_back(s.names(step.*field));
  return out;
}

// The paper's Fig. 3 order, exactly.
TEST(SupportOrder, ReproducesFig3) {
  EXPECT_EQ(order_of(fig3(), "O"), (Names{"O3", "O9", "O2", "O8", "O7", "O4", "O1", "O"}));
}

// The Fig. 3 tree: breadth-first node order, longest-path levels, O3 keeps only its edge to O2,
// O9 keeps both its supporters, O5 and O6 are carried by O4.
TEST(SupportOrder, BuildsFig3Tree) {
  const NamedScene s = fig3();
  const SupportPlan p = plan(s, "O");
  Names bfs;
  std::vector<std::size_t> levels;
  for (const TreeNode& n : p.tree.nodes) {
    bfs.push_back(s.names({n.id})[0]);
    levels.push_back(n.level);
  }
  EXPECT_EQ(bfs, (Names{"O", "O1", "O4", "O7", "O8", "O2", "O5", "O6", "O9", "O3"}));
  EXPECT_EQ(levels, (std::vector<std::size_t>{0, 1, 1, 1, 1, 2, 2, 2, 2, 3}));
  ASSERT_EQ(p.tree.pruned.size(), 1u);
  EXPECT_EQ(p.tree.pruned[0].supporter, s.id("O1"));
  EXPECT_EQ(p.tree.pruned[0].supported, s.id("O3"));
  EXPECT_EQ(p.tree.edges.size(), 10u);
  EXPECT_EQ(s.names(p.tree.find(s.id("O3"))->parents), (Names{"O2"}));
  EXPECT_EQ(s.names(p.tree.find(s.id("O1"))->children), (Names{"O2"}));
  EXPECT_EQ(s.names(p.tree.find(s.id("O9"))->parents), (Names{"O7", "O8"}));
  EXPECT_EQ(s.names(p.tree.find(s.id("O5"))->containers), (Names{"O4"}));
  EXPECT_TRUE(p.tree.find(s.id("O6"))->carried());
  EXPECT_FALSE(p.tree.find(s.id("O4"))->carried());
  EXPECT_EQ(p.tree.root, s.id("O"));
}

// What each Fig. 3 step carries and frees; O4 is free from the start (only its content is on it).
TEST(SupportOrder, Fig3StepsCarryAndFree) {
  const NamedScene s = fig3();
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.initially_free), (Names{"O3", "O4", "O9"}));
  EXPECT_EQ(step_field(s, p, &PlanStep::frees),
            (std::vector<Names>{{"O2"}, {"O7", "O8"}, {"O1"}, {}, {}, {}, {"O"}, {}}));
  EXPECT_EQ(step_field(s, p, &PlanStep::carries),
            (std::vector<Names>{{}, {}, {}, {}, {}, {"O5", "O6"}, {}, {}}));
  EXPECT_TRUE(p.stable());
  for (std::size_t i = 0; i < p.steps.size(); ++i) EXPECT_EQ(p.steps[i].removed, p.order[i]);
}

// Hierarchical and all-pairs inference lead to the same Fig. 3 plan.
TEST(SupportOrder, SameFig3PlanFromBothInferenceSchemes) {
  const NamedScene s = fig3();
  TableClassifier table(s.size(), s.relations());
  const auto h = infer_hierarchical(table, s.size(), s.id("O"));
  const auto all = infer_all_pairs(table, s.size(), s.id("O"));
  EXPECT_EQ(plan_support_order(s.size(), s.id("O"), h.relations).order,
            plan_support_order(s.size(), s.id("O"), all.relations).order);
}

// An object supported from two levels keeps only the edge to the deeper parent.
TEST(SupportOrder, MultiLevelParentsKeepTheDeepestEdge) {
  NamedScene s({"O", "A", "B"});
  s.add("O", "A").add("O", "B").add("A", "B");
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.order), (Names{"B", "A", "O"}));
  EXPECT_EQ(s.names(p.tree.find(s.id("B"))->parents), (Names{"A"}));
  EXPECT_EQ(p.tree.find(s.id("B"))->level, 2u);
  ASSERT_EQ(p.tree.pruned.size(), 1u);
  EXPECT_EQ(p.tree.pruned[0].supporter, s.id("O"));
}

// With parents on three levels, only the deepest level's edges survive.
TEST(SupportOrder, MultiLevelParentsOverThreeLevels) {
  NamedScene s({"O", "A", "B", "C"});
  s.add("O", "A").add("A", "B").add("B", "C").add("O", "C").add("A", "C");
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.order), (Names{"C", "B", "A", "O"}));
  EXPECT_EQ(s.names(p.tree.find(s.id("C"))->parents), (Names{"B"}));
  EXPECT_EQ(p.tree.pruned.size(), 2u);
  // Pruned edges still hold C up: A is freed only once both B and C are gone.
  EXPECT_EQ(step_field(s, p, &PlanStep::frees), (std::vector<Names>{{"B"}, {"A"}, {"O"}, {}}));
}

// An object on two supporters of the same level keeps both; removing it frees both.
TEST(SupportOrder, MultiParentOnOneLevelKeepsBothEdges) {
  NamedScene s({"O", "A", "B", "C"});
  s.add("O", "A").add("O", "B").add("A", "C").add("B", "C");
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.order), (Names{"C", "B", "A", "O"}));
  EXPECT_EQ(s.names(p.tree.find(s.id("C"))->parents), (Names{"A", "B"}));
  EXPECT_EQ(s.names(p.steps[0].frees), (Names{"A", "B"}));
}

// Contained objects are not removed; nested content leaves with the outer container.
TEST(SupportOrder, NestedContentIsCarriedByTheOuterContainer) {
  NamedScene s({"O", "Box", "Cup", "Spoon"});
  s.add("O", "Box").add("Box", "Cup", SupportType::kContain);
  s.add("Cup", "Spoon", SupportType::kContain);
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.order), (Names{"Box", "O"}));
  EXPECT_EQ(s.names(p.steps[0].carries), (Names{"Cup", "Spoon"}));
  EXPECT_EQ(s.names(p.steps[0].frees), (Names{"O"}));
  EXPECT_EQ(s.names(p.initially_free), (Names{"Box"}));
}

// Something resting on a container's content (not contained itself) is removed first.
TEST(SupportOrder, ObjectOnContentIsRemovedBeforeTheContainer) {
  NamedScene s({"O", "Box", "C", "D"});
  s.add("O", "Box").add("Box", "C", SupportType::kContain).add("C", "D");
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.order), (Names{"D", "Box", "O"}));
  EXPECT_EQ(s.names(p.initially_free), (Names{"D"}));
  EXPECT_EQ(step_field(s, p, &PlanStep::frees), (std::vector<Names>{{"Box"}, {"O"}, {}}));
  EXPECT_EQ(step_field(s, p, &PlanStep::carries), (std::vector<Names>{{}, {"C"}, {}}));
}

// A containment edge pruned by the multi-level rule does not make an object carried.
TEST(SupportOrder, PrunedContainmentDoesNotCarry) {
  NamedScene s({"O", "Box", "Plate", "Apple"});
  s.add("O", "Box").add("Box", "Plate", SupportType::kContain);
  s.add("Box", "Apple", SupportType::kContain).add("Plate", "Apple");
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.order), (Names{"Apple", "Box", "O"}));
  EXPECT_EQ(s.names(p.steps[1].carries), (Names{"Plate"}));
}

// Side support orders like support from below: the leaning object goes first.
TEST(SupportOrder, SideSupportedObjectGoesFirst) {
  NamedScene s({"O", "A", "B"});
  s.add("O", "A").add("A", "B", SupportType::kSide);
  EXPECT_EQ(order_of(s, "O"), (Names{"B", "A", "O"}));
}

// Ties follow the input order of the objects, not their names: children in index order, reversed.
TEST(SupportOrder, TiesFollowInputOrder) {
  NamedScene s({"O", "Z", "A", "M"});
  s.add("O", "A").add("O", "M").add("O", "Z");
  EXPECT_EQ(order_of(s, "O"), (Names{"M", "A", "Z", "O"}));
  NamedScene t({"O", "A", "M", "Z"});
  t.add("O", "Z").add("O", "A").add("O", "M");
  EXPECT_EQ(order_of(t, "O"), (Names{"Z", "M", "A", "O"}));
}

// A target with nothing on it: the plan is the target alone.
TEST(SupportOrder, BareTargetIsPickedAlone) {
  NamedScene s({"T", "O", "A"});
  s.add("T", "O").add("T", "A");
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.order), (Names{"O"}));
  ASSERT_EQ(p.steps.size(), 1u);
  EXPECT_TRUE(p.steps[0].frees.empty());
  EXPECT_EQ(p.tree.nodes.size(), 1u);
  EXPECT_EQ(s.names(p.initially_free), (Names{"O"}));
}

// What holds the target up, and what is unrelated to it, stays out of the plan.
TEST(SupportOrder, IgnoresRelationsNotAboveTheTarget) {
  NamedScene s({"Table", "O", "A", "X", "Y"});
  s.add("Table", "O").add("Table", "X").add("O", "A").add("X", "Y");
  s.add("Y", "X", SupportType::kSide);  // a cycle away from the target does not matter here
  const SupportPlan p = plan(s, "O");
  EXPECT_EQ(s.names(p.order), (Names{"A", "O"}));
  EXPECT_EQ(p.tree.find(s.id("Table")), nullptr);
  EXPECT_EQ(p.tree.find(s.id("X")), nullptr);
}

// Relations of type none are no support.
TEST(SupportOrder, IgnoresNoneRelations) {
  NamedScene s({"O", "A", "B"});
  s.add("O", "A").add("O", "B", SupportType::kNone, 0.9);
  EXPECT_EQ(order_of(s, "O"), (Names{"A", "O"}));
}

// Something above the target that also holds the target up is a cycle through the target.
TEST(SupportOrder, ReportsCycleThroughTheTarget) {
  NamedScene s({"O", "A", "B"});
  s.add("O", "A").add("A", "B").add("B", "O", SupportType::kSide);
  try {
    (void)plan(s, "O");
    FAIL() << "expected a SupportCycleError";
  } catch (const SupportCycleError& e) {
    EXPECT_EQ(s.names(e.cycle()), (Names{"O", "A", "B", "O"}));
  }
}

// find_support_cycle searches the whole scene, deterministically from the lowest id.
TEST(SupportFindCycle, FindsCyclesAnywhere) {
  NamedScene s({"Table", "O", "A", "X", "Y"});
  s.add("Table", "O").add("O", "A").add("Y", "X").add("X", "Y");
  const auto cycle = find_support_cycle(s.size(), s.relations());
  ASSERT_TRUE(cycle.has_value());
  EXPECT_EQ(s.names(*cycle), (Names{"X", "Y", "X"}));
  EXPECT_EQ(find_support_cycle(fig3().size(), fig3().relations()), std::nullopt);
}

// Contract violations are reported, not silently planned around.
TEST(SupportOrder, RejectsInvalidArguments) {
  const std::vector<SupportRelation> fine{{0, 1, SupportType::kBelow, 1.0}};
  EXPECT_THROW((void)plan_support_order(2, 2, fine), std::invalid_argument);
  const std::vector<SupportRelation> outside{{0, 5, SupportType::kBelow, 1.0}};
  EXPECT_THROW((void)plan_support_order(2, 0, outside), std::invalid_argument);
  const std::vector<SupportRelation> self{{1, 1, SupportType::kBelow, 1.0}};
  EXPECT_THROW((void)plan_support_order(2, 0, self), std::invalid_argument);
  const std::vector<SupportRelation> twice{{0, 1, SupportType::kBelow, 1.0},
                                           {0, 1, SupportType::kSide, 0.5}};
  EXPECT_THROW((void)plan_support_order(2, 0, twice), std::invalid_argument);
}

// The topological check flags objects whose every supporter is gone.
TEST(SupportCheckRemovalOrder, FlagsObjectsLeftWithoutSupport) {
  const NamedScene s = fig3();
  const SupportPlan p = plan(s, "O");
  const std::vector<RegionId> bad{s.id("O1"), s.id("O2"), s.id("O3")};
  const auto result = check_removal_order(p.tree, bad, TopologicalStability{});
  ASSERT_EQ(result.size(), 3u);
  EXPECT_EQ(s.names(result[0]), (Names{"O2"}));
  EXPECT_EQ(s.names(result[1]), (Names{"O3"}));
  EXPECT_EQ(s.names(result[2]), (Names{}));
  for (const auto& unsupported : check_removal_order(p.tree, p.order, TopologicalStability{})) {
    EXPECT_TRUE(unsupported.empty());
  }
}

// An order must name each object of the tree at most once, and not after it left in a container.
TEST(SupportCheckRemovalOrder, RejectsInvalidOrders) {
  const NamedScene s = fig3();
  const SupportPlan p = plan(s, "O");
  const TopologicalStability topo;
  EXPECT_THROW((void)check_removal_order(p.tree, std::vector<RegionId>{42}, topo),
               std::invalid_argument);
  EXPECT_THROW(
      (void)check_removal_order(p.tree, std::vector<RegionId>{s.id("O3"), s.id("O3")}, topo),
      std::invalid_argument);
  EXPECT_THROW(
      (void)check_removal_order(p.tree, std::vector<RegionId>{s.id("O4"), s.id("O5")}, topo),
      std::invalid_argument);
  // Taking content out by hand before lifting its container is allowed.
  EXPECT_NO_THROW(
      (void)check_removal_order(p.tree, std::vector<RegionId>{s.id("O5"), s.id("O4")}, topo));
}

/// Stands in for a geometric model that judges one object unstable while it remains.
class DistrustOne final : public StabilityModel {
 public:
  explicit DistrustOne(RegionId id) : id_(id) {}
  bool is_supported(RegionId object, std::span<const RegionId>) const override {
    return object != id_;
  }

 private:
  RegionId id_;
};

// The planner consults the stability model after every step and reports what it rejects.
TEST(SupportOrder, ReportsWhatTheStabilityModelRejects) {
  const NamedScene s = fig3();
  const SupportPlan p =
      plan_support_order(s.size(), s.id("O"), s.relations(), DistrustOne(s.id("O2")));
  EXPECT_FALSE(p.stable());
  EXPECT_EQ(step_field(s, p, &PlanStep::unsupported),
            (std::vector<Names>{{"O2"}, {"O2"}, {}, {}, {}, {}, {}, {}}));
}

/// Records the supporters the planner hands to the model.
class RecordingStability final : public StabilityModel {
 public:
  bool is_supported(RegionId object, std::span<const RegionId> remaining) const override {
    seen.emplace(object, std::vector<RegionId>(remaining.begin(), remaining.end()));
    return true;
  }
  mutable std::set<std::pair<RegionId, std::vector<RegionId>>> seen;
};

// The model sees every remaining supporter, pruned edges included (C rests on A and B; A -> C is
// pruned).
TEST(SupportOrder, StabilityModelSeesAllRemainingSupporters) {
  NamedScene s({"O", "A", "B", "C"});
  s.add("O", "A").add("A", "B").add("A", "C").add("B", "C");
  RecordingStability rec;
  (void)plan_support_order(s.size(), s.id("O"), s.relations(), rec);
  // Removing C first: B remains, on A.
  EXPECT_TRUE(rec.seen.count({s.id("B"), {s.id("A")}}));
  // Check an order that removes B first: C is left on A only.
  const SupportPlan p = plan(s, "O");
  (void)check_removal_order(p.tree, std::vector<RegionId>{s.id("B")}, rec);
  EXPECT_TRUE(rec.seen.count({s.id("C"), {s.id("A")}}));
  EXPECT_FALSE(rec.seen.count({s.id("C"), {s.id("A"), s.id("B")}}));
}

}  // namespace
}  // namespace unstack::support
