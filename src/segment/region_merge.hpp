// Step 10 of the segmenter (docs/SEGMENTATION.md): the measures of adjacent object regions that
// the learned region merge (unstack/segment/region_model.hpp) reads. Private to the segment
// library.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/segment/region_model.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::segment_detail {

struct RegionPair {
  std::uint16_t a = 0, b = 0;  ///< labels, a < b
  RegionFeatures features{};
};

/// The q-quantile of v (0 when empty; reorders v): element floor(q (size - 1)) of v sorted.
[[nodiscard]] double quantile(std::vector<float>& v, double q);

/// Every pair of object regions (is_object[label]) adjacent along at least 5 pixel pairs (4-
/// neighbourhood), with its measures in region_feature_names()' order. P and N are the organised
/// points and normals (N may be null: no normal measures), rgb may be empty; heights are taken
/// against `gravity`, or along the camera's -y without it.
[[nodiscard]] std::vector<RegionPair> region_pairs(
    const SegmenterConfig& c, const std::vector<std::uint16_t>& labels,
    const std::vector<std::uint8_t>& is_object, const Point3f* P, const Point3f* N,
    const RgbImage& rgb, const std::optional<Eigen::Vector3d>& gravity, int w, int h);

}  // namespace unstack::segment_detail
