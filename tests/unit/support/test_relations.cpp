#include <gtest/gtest.h>

#include <stdexcept>

#include "unstack/support/relations.hpp"

namespace unstack::support {
namespace {

// Every type round-trips through its documented name.
TEST(SupportType, RoundTripsThroughItsName) {
  EXPECT_EQ(to_string(SupportType::kBelow), "below");
  EXPECT_EQ(to_string(SupportType::kSide), "side");
  EXPECT_EQ(to_string(SupportType::kContain), "contain");
  EXPECT_EQ(to_string(SupportType::kNone), "none");
  for (const SupportType t :
       {SupportType::kBelow, SupportType::kSide, SupportType::kContain, SupportType::kNone}) {
    EXPECT_EQ(support_type_from_string(to_string(t)), t);
  }
}

// Parsing is exact: other spellings are rejected, not guessed.
TEST(SupportType, RejectsUnknownNames) {
  EXPECT_EQ(support_type_from_string("above"), std::nullopt);
  EXPECT_EQ(support_type_from_string("Below"), std::nullopt);
  EXPECT_EQ(support_type_from_string(""), std::nullopt);
  EXPECT_EQ(support_type_from_string("contains"), std::nullopt);
}

// classify(a, b) answers whether b supports a, never the reverse.
TEST(SupportTableClassifier, AnswersWhetherTheSecondSupportsTheFirst) {
  const std::vector<SupportRelation> rels{{0, 1, SupportType::kBelow, 0.8},
                                          {1, 2, SupportType::kContain, 0.6}};
  TableClassifier table(3, rels);
  EXPECT_EQ(table.classify(1, 0), (PairResult{SupportType::kBelow, 0.8}));
  EXPECT_EQ(table.classify(0, 1), (PairResult{SupportType::kNone, 1.0}));
  EXPECT_EQ(table.classify(2, 1), (PairResult{SupportType::kContain, 0.6}));
  EXPECT_EQ(table.classify(2, 0), (PairResult{SupportType::kNone, 1.0}));
}

// Out-of-range ids, self-support and duplicate pairs are caller bugs.
TEST(SupportTableClassifier, RejectsInvalidRelations) {
  const std::vector<SupportRelation> out_of_range{{0, 3, SupportType::kBelow, 1.0}};
  EXPECT_THROW(TableClassifier(3, out_of_range), std::invalid_argument);
  const std::vector<SupportRelation> self{{1, 1, SupportType::kBelow, 1.0}};
  EXPECT_THROW(TableClassifier(3, self), std::invalid_argument);
  const std::vector<SupportRelation> twice{{0, 1, SupportType::kBelow, 1.0},
                                           {0, 1, SupportType::kSide, 1.0}};
  EXPECT_THROW(TableClassifier(3, twice), std::invalid_argument);
}

}  // namespace
}  // namespace unstack::support
