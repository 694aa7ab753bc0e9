#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>
#include <stdexcept>
#include <utility>

#include "scenes.hpp"
#include "unstack/support/inference.hpp"
#include "unstack/support/order.hpp"

namespace unstack::support {
namespace {

using testing::fig3;
using testing::NamedScene;
using ::testing::UnorderedElementsAreArray;

/// Wraps a classifier and records every (a, b) it is asked.
class RecordingClassifier final : public PairClassifier {
 public:
  explicit RecordingClassifier(PairClassifier& inner) : inner_(inner) {}
  PairResult classify(RegionId a, RegionId b) override {
    calls.emplace_back(a, b);
    return inner_.classify(a, b);
  }
  std::vector<std::pair<RegionId, RegionId>> calls;

 private:
  PairClassifier& inner_;
};

/// Says that every region supports every other one: the worst cyclic input.
class EverythingSupports final : public PairClassifier {
 public:
  PairResult classify(RegionId, RegionId) override { return {SupportType::kBelow, 0.5}; }
};

// Hierarchical inference finds every Fig. 3 relation, with the call count worked out by hand:
// O: 9; O1, O4, O7, O8 (parent O): 8 each; O2, O5, O6 (parent + grandparent): 7 each;
// O3 (parents O1, O2, grandparent O): 6; O9 (parents O7, O8, grandparent O): 6. Total 74.
TEST(SupportHierarchicalInference, FindsFig3RelationsWith74Calls) {
  const NamedScene s = fig3();
  TableClassifier table(s.size(), s.relations());
  const InferenceResult r = infer_hierarchical(table, s.size(), s.id("O"));
  EXPECT_EQ(r.classifier_calls, 74u);
  EXPECT_EQ(r.target, s.id("O"));
  EXPECT_THAT(r.relations, UnorderedElementsAreArray(s.relations()));
}

// The reference asks all n(n-1) ordered pairs and finds the same relations.
TEST(SupportAllPairsInference, AsksEveryOrderedPair) {
  const NamedScene s = fig3();
  TableClassifier table(s.size(), s.relations());
  RecordingClassifier rec(table);
  const InferenceResult r = infer_all_pairs(rec, s.size(), s.id("O"));
  EXPECT_EQ(r.classifier_calls, 90u);
  EXPECT_EQ(rec.calls.size(), 90u);
  for (const auto& [a, b] : rec.calls) EXPECT_NE(a, b);
  EXPECT_THAT(r.relations, UnorderedElementsAreArray(s.relations()));
}

// The target is asked first, as the candidate supporter of every other region in index order.
TEST(SupportHierarchicalInference, PairsTheTargetAsSupporterFirst) {
  const NamedScene s = fig3();
  TableClassifier table(s.size(), s.relations());
  RecordingClassifier rec(table);
  (void)infer_hierarchical(rec, s.size(), s.id("O"));
  ASSERT_GE(rec.calls.size(), 9u);
  for (RegionId r = 1; r <= 9; ++r) {
    EXPECT_EQ(rec.calls[r - 1], std::pair(r, s.id("O"))) << "call " << r - 1;
  }
}

// A dequeued object is never paired with itself, its parents or its grandparents.
TEST(SupportHierarchicalInference, SkipsParentsAndGrandparents) {
  const NamedScene s = fig3();
  TableClassifier table(s.size(), s.relations());
  RecordingClassifier rec(table);
  (void)infer_hierarchical(rec, s.size(), s.id("O"));
  std::vector<RegionId> asked_about_o3;
  for (const auto& [a, b] : rec.calls) {
    if (b == s.id("O3")) asked_about_o3.push_back(a);
  }
  EXPECT_EQ(s.names(asked_about_o3), (testing::Names{"O4", "O5", "O6", "O7", "O8", "O9"}));
}

// Objects not resting on the target cost nothing beyond the pairs with the tree: 20 objects,
// two stacked on the target: 19 + 18 + 17 calls instead of 380.
TEST(SupportHierarchicalInference, SavesCallsInClutter) {
  std::vector<std::string> names{"O", "A", "B"};
  for (int i = 0; i < 17; ++i) {
    std::string name = "X";
    name += std::to_string(i);  // not "X" + ...: GCC 12 reports a false -Wrestrict there
    names.push_back(name);
  }
  NamedScene s(names);
  s.add("O", "A").add("A", "B").add("X0", "X1").add("X1", "O");
  TableClassifier table(s.size(), s.relations());
  const InferenceResult h = infer_hierarchical(table, s.size(), s.id("O"));
  const InferenceResult all = infer_all_pairs(table, s.size(), s.id("O"));
  EXPECT_EQ(h.classifier_calls, 54u);
  EXPECT_EQ(all.classifier_calls, 380u);
  EXPECT_EQ(h.relations.size(), 2u);
  EXPECT_EQ(all.relations.size(), 4u);
}

// A classifier claiming support everywhere is maximally cyclic; inference still stops (each region
// is dequeued once): 5 + 4 + 3 + 2 + 1 + 0 calls for 6 regions. The skipped pairs are exactly the
// back edges, so what it finds is a chain; all pairs finds the cycles and the planner reports them.
TEST(SupportHierarchicalInference, TerminatesOnCompleteCyclicSupport) {
  EverythingSupports classifier;
  const InferenceResult h = infer_hierarchical(classifier, 6, 0);
  EXPECT_EQ(h.classifier_calls, 15u);
  EXPECT_EQ(plan_support_order(6, 0, h.relations).order, (std::vector<RegionId>{5, 4, 3, 2, 1, 0}));
  const InferenceResult all = infer_all_pairs(classifier, 6, 0);
  EXPECT_EQ(all.classifier_calls, 30u);
  EXPECT_THROW((void)plan_support_order(6, 0, all.relations), SupportCycleError);
}

// Excluding parents and grandparents hides a two-object loop from hierarchical inference (the
// paper's reason for the rule); all pairs sees it and the planner reports it.
TEST(SupportHierarchicalInference, ExclusionHidesMutualSupport) {
  NamedScene s({"O", "A", "B"});
  s.add("O", "A").add("A", "B").add("B", "A", SupportType::kSide);
  TableClassifier table(s.size(), s.relations());
  const InferenceResult h = infer_hierarchical(table, s.size(), s.id("O"));
  EXPECT_EQ(h.relations.size(), 2u);
  EXPECT_NO_THROW((void)plan_support_order(s.size(), s.id("O"), h.relations));
  const InferenceResult all = infer_all_pairs(table, s.size(), s.id("O"));
  EXPECT_EQ(all.relations.size(), 3u);
  EXPECT_THROW((void)plan_support_order(s.size(), s.id("O"), all.relations), SupportCycleError);
}

// A cycle longer than three levels is found by hierarchical inference itself.
TEST(SupportHierarchicalInference, FindsLongCycles) {
  NamedScene s({"O", "A", "B", "C", "D"});
  s.add("O", "A").add("A", "B").add("B", "C").add("C", "D").add("D", "A");
  TableClassifier table(s.size(), s.relations());
  const InferenceResult h = infer_hierarchical(table, s.size(), s.id("O"));
  EXPECT_EQ(h.relations.size(), 5u);
  try {
    (void)plan_support_order(s.size(), s.id("O"), h.relations);
    FAIL() << "expected a SupportCycleError";
  } catch (const SupportCycleError& e) {
    EXPECT_EQ(s.names(e.cycle()), (testing::Names{"A", "B", "C", "D", "A"}));
    EXPECT_STREQ(e.what(), "support cycle among regions 1 -> 2 -> 3 -> 4 -> 1");
  }
}

// A scene of the target alone asks nothing.
TEST(SupportHierarchicalInference, LoneTargetNeedsNoCalls) {
  TableClassifier table(1, {});
  const InferenceResult r = infer_hierarchical(table, 1, 0);
  EXPECT_EQ(r.classifier_calls, 0u);
  EXPECT_TRUE(r.relations.empty());
}

// A target outside the scene is a caller bug.
TEST(SupportHierarchicalInference, RejectsTargetOutsideTheScene) {
  TableClassifier table(3, {});
  EXPECT_THROW((void)infer_hierarchical(table, 3, 3), std::invalid_argument);
  EXPECT_THROW((void)infer_all_pairs(table, 3, 7), std::invalid_argument);
}

}  // namespace
}  // namespace unstack::support
