// plan_frame() and the physical check on hand-built scenes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "unstack/plan/frame_plan.hpp"

namespace unstack::plan {
namespace {

using support::BodyGeometry;
using support::ContactPatch;
using support::SupportGeometry;
using support::SupportRelation;
using support::SupportType;
using support::TableClassifier;
using V2 = Eigen::Vector2d;
using Labels = std::vector<std::uint16_t>;

std::vector<V2> rect(double x0, double y0, double x1, double y1) {
  return {V2(x0, y0), V2(x1, y0), V2(x1, y1), V2(x0, y1)};
}

BodyGeometry body(double x, double y, double z, bool fixed = false) {
  return BodyGeometry{Eigen::Vector3d(x, y, z), true, fixed};
}

// Fig. 3 of the paper with label ids 10..19 (O = 10, O1 = 11, ...): the paper's order in label ids,
// the calls of hierarchical inference, and the JSON in label ids.
TEST(PlanFrame, Fig3InLabelIds) {
  const Labels labels{10, 11, 12, 13, 14, 15, 16, 17, 18, 19};
  const std::vector<SupportRelation> rel{
      {0, 1, SupportType::kBelow, 0.9},   {0, 4, SupportType::kBelow, 1.0},
      {0, 7, SupportType::kBelow, 1.0},   {0, 8, SupportType::kBelow, 1.0},
      {1, 2, SupportType::kBelow, 1.0},   {1, 3, SupportType::kBelow, 1.0},
      {2, 3, SupportType::kBelow, 1.0},   {4, 5, SupportType::kContain, 1.0},
      {4, 6, SupportType::kContain, 1.0}, {7, 9, SupportType::kBelow, 1.0},
      {8, 9, SupportType::kSide, 1.0}};
  TableClassifier table(labels.size(), rel);
  const FramePlan p = plan_frame(labels, 10, table);
  EXPECT_EQ(p.order, (Labels{13, 19, 12, 18, 17, 14, 11, 10}));
  EXPECT_EQ(p.classifier_calls, 74u);
  EXPECT_EQ(p.all_pairs_calls, 90u);
  EXPECT_EQ(p.queries.size(), 74u);
  EXPECT_FALSE(p.reordered);
  EXPECT_TRUE(p.stable);
  EXPECT_TRUE(p.physically_checked);
  EXPECT_FALSE(p.geometric_check);
  EXPECT_EQ(p.steps[5].carries, (Labels{15, 16}));
  const nlohmann::ordered_json j = to_json(p);
  EXPECT_EQ(j["format"], "unstack-plan/1");
  EXPECT_EQ(j["order"], j["paper_order"]);
  EXPECT_EQ(j["order"].get<Labels>(), (Labels{13, 19, 12, 18, 17, 14, 11, 10}));
  EXPECT_EQ(j["tree"]["root"], 10);
  EXPECT_EQ(j["support_matrix"].size(), 74u);
  // The first call is "does the target (10) support 11?", answered below with 0.9.
  EXPECT_EQ(j["support_matrix"][0]["supporter"], 10);
  EXPECT_EQ(j["support_matrix"][0]["supported"], 11);
  EXPECT_EQ(j["support_matrix"][0]["type"], "below");
  EXPECT_DOUBLE_EQ(j["support_matrix"][0]["probability"].get<double>(), 0.9);
  EXPECT_EQ(j["physical_check"], "topological");
  EXPECT_EQ(j["steps"][0]["frees"].get<Labels>(), (Labels{12}));
  // All pairs: n(n-1) calls, same order.
  TableClassifier table2(labels.size(), rel);
  const FramePlan all = plan_frame(labels, 10, table2, PlanOptions{Inference::kAllPairs});
  EXPECT_EQ(all.classifier_calls, 90u);
  EXPECT_EQ(all.order, p.order);
}

// Bad input: each a clear answer.
TEST(PlanFrame, EmptySceneUnknownTargetAndNothingOnTheTarget) {
  TableClassifier none(3, {});
  try {
    (void)plan_frame(Labels{}, 1, none);
    FAIL() << "no error";
  } catch (const PlanError& e) {
    EXPECT_EQ(e.kind(), PlanError::Kind::kEmptyScene);
    EXPECT_STREQ(e.what(), "the scene is empty: no regions to plan over");
  }
  try {
    (void)plan_frame(Labels{4, 5, 6}, 9, none);
    FAIL() << "no error";
  } catch (const PlanError& e) {
    EXPECT_EQ(e.kind(), PlanError::Kind::kUnknownTarget);
    EXPECT_STREQ(e.what(), "target 9 is not one of the 3 regions of the scene");
    EXPECT_EQ(e.exit_code(), ExitCode::kInput);
  }
  const FramePlan p = plan_frame(Labels{4, 5, 6}, 5, none);
  EXPECT_EQ(p.order, (Labels{5}));
  EXPECT_EQ(p.classifier_calls, 2u);
  EXPECT_TRUE(p.stable);
  EXPECT_THROW((void)plan_frame(Labels{4, 4}, 4, none), std::invalid_argument);
}

// The classifier misses that a book B (3) leans on box X (2), which stands on the target T (1);
// the table (4) is fixed. The paper's order X, T would drop B when X goes: the physical check
// moves B before X.
TEST(PlanFrame, PhysicalCheckMovesALeanerBeforeItsSupporter) {
  const Labels labels{1, 2, 3, 4};
  const std::vector<SupportRelation> rel{{0, 1, SupportType::kBelow, 1.0}};
  SupportGeometry g;
  g.bodies = {body(0.0, 0, 0.76), body(0.0, 0, 0.85), body(0.10, 0, 0.80), body(0, 0, 0.35, true)};
  g.contacts.push_back({3, 0, rect(-0.1, -0.1, 0.1, 0.1)});     // T on the table
  g.contacts.push_back({0, 1, rect(-0.04, -0.04, 0.04, 0.04)});  // X on T
  g.contacts.push_back({3, 2, {V2(0.14, -0.08), V2(0.14, 0.08), V2(0.13, -0.08), V2(0.13, 0.08)}});
  g.contacts.push_back({1, 2, {V2(0.04, -0.04), V2(0.04, 0.04)}});  // B's top edge on X
  TableClassifier table(labels.size(), rel);
  const FramePlan p = plan_frame(labels, 1, table, {}, &g);
  EXPECT_EQ(p.support.order, (std::vector<RegionId>{1, 0}));  // the paper: X, T
  EXPECT_EQ(p.order, (Labels{3, 2, 1}));
  EXPECT_TRUE(p.reordered);
  EXPECT_TRUE(p.stable);
  EXPECT_TRUE(p.geometric_check);
  EXPECT_EQ(p.steps[0].note, "removed before 2, whose removal would leave it unsupported");
  EXPECT_TRUE(p.steps[1].note.empty());
  // Without the check: the paper's order.
  TableClassifier table2(labels.size(), rel);
  PlanOptions off;
  off.physical_check = false;
  EXPECT_EQ(plan_frame(labels, 1, table2, off, &g).order, (Labels{2, 1}));
}

// The classifier says T (1) supports X (2), but the geometry has T resting on X: no order can
// remove X without dropping the target. The planner keeps the step and says why.
TEST(PlanFrame, PhysicalCheckSaysWhyItCannot) {
  const Labels labels{1, 2, 3};
  const std::vector<SupportRelation> rel{{0, 1, SupportType::kBelow, 1.0}};
  SupportGeometry g;
  g.bodies = {body(0, 0, 0.9), body(0, 0, 0.8), body(0, 0, 0.35, true)};
  g.contacts.push_back({2, 1, rect(-0.1, -0.1, 0.1, 0.1)});
  g.contacts.push_back({1, 0, rect(-0.05, -0.05, 0.05, 0.05)});
  TableClassifier table(labels.size(), rel);
  const FramePlan p = plan_frame(labels, 1, table, {}, &g);
  EXPECT_EQ(p.order, (Labels{2, 1}));
  EXPECT_FALSE(p.stable);
  EXPECT_EQ(p.steps[0].unsupported, (Labels{1}));
  EXPECT_EQ(p.steps[0].note,
            "leaves something unsupported: removing 2 would leave the target 1 unsupported");
  ASSERT_EQ(p.notes.size(), 1u);
  EXPECT_EQ(to_json(p)["stable"], false);
}

// Something the classifier never related rests on the target (a bridge over T and a box W outside
// the tree): picking T would drop it, so it goes first.
TEST(PlanFrame, PhysicalCheckClearsTheTargetOfMissedObjects) {
  const Labels labels{1, 2, 3, 4};  // T, bridge B, box W, table
  SupportGeometry g;
  g.bodies = {body(0, 0, 0.76), body(0.125, 0, 0.82), body(0.25, 0, 0.76), body(0, 0, 0.35, true)};
  g.contacts.push_back({3, 0, rect(-0.05, -0.05, 0.05, 0.05)});
  g.contacts.push_back({3, 2, rect(0.2, -0.05, 0.3, 0.05)});
  g.contacts.push_back({0, 1, rect(0.0, -0.05, 0.05, 0.05)});
  g.contacts.push_back({2, 1, rect(0.2, -0.05, 0.25, 0.05)});
  TableClassifier none(labels.size(), {});
  const FramePlan p = plan_frame(labels, 1, none, {}, &g);
  EXPECT_EQ(p.support.order, (std::vector<RegionId>{0}));
  EXPECT_EQ(p.order, (Labels{2, 1}));
  EXPECT_TRUE(p.reordered);
  EXPECT_TRUE(p.stable);
  EXPECT_EQ(p.steps[1].frees, (Labels{}));
}

// A cycle of four through the target (hierarchical inference only hides loops of up to three) is
// broken at its least probable edge, and the plan says so.
TEST(PlanFrame, CyclesAreBrokenAtTheLeastProbableEdge) {
  const Labels labels{1, 2, 3, 4};
  const std::vector<SupportRelation> rel{{0, 1, SupportType::kBelow, 0.9},
                                         {1, 2, SupportType::kBelow, 0.8},
                                         {2, 3, SupportType::kBelow, 0.7},
                                         {3, 0, SupportType::kBelow, 0.3}};
  TableClassifier table(labels.size(), rel);
  const FramePlan p = plan_frame(labels, 1, table);
  ASSERT_EQ(p.dropped.size(), 1u);
  EXPECT_EQ(p.dropped[0].supporter, 4);
  EXPECT_EQ(p.dropped[0].supported, 1);
  EXPECT_EQ(p.order, (Labels{4, 3, 2, 1}));
  ASSERT_EQ(p.notes.size(), 1u);
  EXPECT_NE(p.notes[0].find("dropped 4 -> 1 (p = 0.3"), std::string::npos) << p.notes[0];
  TableClassifier table2(labels.size(), rel);
  PlanOptions strict;
  strict.break_cycles = false;
  EXPECT_THROW((void)plan_frame(labels, 1, table2, strict), support::SupportCycleError);
}

}  // namespace
}  // namespace unstack::plan
