// Helpers shared by detector.cpp and tracker.cpp (not public).
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::target::detail {

/// Grey image of the whole frame / of one rectangle of it.
cv::Mat grey_of(const RgbImage& rgb);
cv::Mat grey_roi(const RgbImage& rgb, const cv::Rect& r);

/// Object regions with at least max(min_inliers, 10 % of the points) of `points` on them, or with
/// at least `min_inside` of their pixels inside polygon `poly`. Sorted by id.
std::vector<std::uint16_t> merge_regions(const Segmentation& seg,
                                         const std::vector<std::array<float, 2>>& points,
                                         const std::vector<cv::Point>& poly, int min_inliers,
                                         double min_inside);

/// Union of the regions' 2D boxes {x0, y0, x1, y1}; {0, 0, -1, -1} when none.
std::array<int, 4> regions_bbox(const Segmentation& seg, const std::vector<std::uint16_t>& ids);

}  // namespace unstack::target::detail
