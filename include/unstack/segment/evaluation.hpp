// Scoring a segmentation against ground-truth instance labels (the OSD convention).
//
// OSD labels: 0 invalid, 1-9 table, 10k..10k+9 parts of object k (k >= 2); object id = label / 10.
// For each ground-truth object G the best region R is the one with the highest IoU
// |R n G| / |R u G| (pixels, all labels of the prediction count, 0 = no region).
//  - over-segmented: a region other than the best covers >= 20 % of G's pixels;
//  - under-segmented: the best region covers >= 20 % of another ground-truth object's pixels.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "unstack/core/image.hpp"

namespace unstack {

struct ObjectScore {
  std::uint16_t object = 0;  ///< label / 10
  std::size_t pixels = 0;
  double best_iou = 0;
  bool over = false;
  bool under = false;
  std::uint16_t best_region = 0;          ///< 0 when no region overlaps the object
  std::vector<std::uint16_t> under_with;  ///< the other objects >= 20 % inside best_region
};

struct ScoreSummary {
  std::size_t objects = 0;
  double mean_iou = 0;
  double iou50 = 0;  ///< share of objects with best IoU >= 0.5
  double iou80 = 0;
  double over = 0;  ///< share of objects over-segmented
  double under = 0;
};

/// Scores `prediction` against OSD-style `truth` (same size, else std::invalid_argument).
[[nodiscard]] std::vector<ObjectScore> score_osd_objects(const LabelImage& truth,
                                                         const LabelImage& prediction);
[[nodiscard]] ScoreSummary summarise(const std::vector<ObjectScore>& scores);

/// The OSD learn-set category of a scene number: "boxes" (0-16), "stacked" (17-24), "occluded"
/// (25-32), "cylinders" (33-44), "other" beyond.
[[nodiscard]] std::string osd_learn_category(int scene);

}  // namespace unstack
