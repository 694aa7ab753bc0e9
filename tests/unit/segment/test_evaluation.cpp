// The OSD scoring: best IoU, over- and under-segmentation on hand-made label images.
#include <gtest/gtest.h>

#include "unstack/segment/evaluation.hpp"

namespace unstack {
namespace {

LabelImage row_image(std::vector<std::uint16_t> v) {
  const int w = static_cast<int>(v.size());
  return LabelImage(w, 1, std::move(v));
}

// Object 2 = 4 pixels, object 3 = 4 pixels; the prediction splits 2 and merges part of 3 into it.
TEST(Evaluation, ScoresBestIouOverAndUnder) {
  const LabelImage truth = row_image({1, 20, 20, 21, 20, 30, 30, 30, 30, 0});
  const LabelImage pred = row_image({0, 5, 5, 6, 6, 6, 7, 7, 7, 7});
  const auto s = score_osd_objects(truth, pred);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].object, 2);
  EXPECT_EQ(s[0].pixels, 4u);
  // Region 5 covers 2 of 4, no extra: IoU 0.5; region 6 covers 2 of 4 plus one of object 3: 0.4.
  EXPECT_DOUBLE_EQ(s[0].best_iou, 0.5);
  EXPECT_TRUE(s[0].over);
  EXPECT_FALSE(s[0].under);
  EXPECT_EQ(s[0].best_region, 5);
  EXPECT_TRUE(s[0].under_with.empty());
  // Object 3: region 7 has 3 of its 4 pixels and 1 outside: IoU 3/5.
  EXPECT_EQ(s[1].object, 3);
  EXPECT_DOUBLE_EQ(s[1].best_iou, 0.6);
  EXPECT_TRUE(s[1].over);  // region 6 holds 1 of 4 pixels = 25 %
  const ScoreSummary sum = summarise(s);
  EXPECT_DOUBLE_EQ(sum.mean_iou, 0.55);
  EXPECT_DOUBLE_EQ(sum.iou50, 1.0);
  EXPECT_DOUBLE_EQ(sum.iou80, 0.0);
}

// A region spanning two objects makes the best match under-segmented.
TEST(Evaluation, UnderSegmentationWhenTheBestRegionSpansTwoObjects) {
  const LabelImage truth = row_image({20, 20, 20, 30, 30});
  const LabelImage pred = row_image({4, 4, 4, 4, 4});
  const auto s = score_osd_objects(truth, pred);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_TRUE(s[0].under);
  EXPECT_TRUE(s[1].under);
  EXPECT_DOUBLE_EQ(s[0].best_iou, 0.6);
  EXPECT_EQ(s[0].best_region, 4);
  EXPECT_EQ(s[0].under_with, std::vector<std::uint16_t>{3});
  EXPECT_EQ(s[1].under_with, std::vector<std::uint16_t>{2});
}

// An object no region overlaps has no best region and cannot be under-segmented.
TEST(Evaluation, AnUnlabelledObjectHasNoBestRegion) {
  const LabelImage truth = row_image({20, 20, 30, 30});
  const LabelImage pred = row_image({0, 0, 4, 4});
  const auto s = score_osd_objects(truth, pred);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].best_region, 0);
  EXPECT_DOUBLE_EQ(s[0].best_iou, 0.0);
  EXPECT_FALSE(s[0].under);
  EXPECT_EQ(s[1].best_region, 4);
}

TEST(Evaluation, CategoriesOfTheLearnSet) {
  EXPECT_EQ(osd_learn_category(0), "boxes");
  EXPECT_EQ(osd_learn_category(16), "boxes");
  EXPECT_EQ(osd_learn_category(17), "stacked");
  EXPECT_EQ(osd_learn_category(32), "occluded");
  EXPECT_EQ(osd_learn_category(44), "cylinders");
  EXPECT_EQ(osd_learn_category(45), "other");
}

TEST(Evaluation, RejectsImagesOfDifferentSize) {
  EXPECT_THROW((void)score_osd_objects(row_image({1, 2}), row_image({1})), std::invalid_argument);
}

}  // namespace
}  // namespace unstack
