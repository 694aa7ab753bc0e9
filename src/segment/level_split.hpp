// Step 12 of the segmenter (docs/SEGMENTATION.md): an object region that is two objects, one
// standing on the other with their fronts flush, is cut at the height where both its colour and
// its outline change. Private to the segment library.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::segment_detail {

/// For every object region (is_object[label]) 3 cm to 3 m tall: heights along -gravity (the
/// camera's -y without it) in 5 mm bins; its vertical-face pixels (a normal within 20 degrees of
/// horizontal); the cut height where the 64-bin RGB histograms of the vertical-face pixels below
/// and above differ most (Bhattacharyya distance, each side at least 15 % of them). The region is
/// cut there when that distance is at least SegmenterConfig::level_split_colour, the region's
/// outline changes its horizontal extent there (the 5th or 95th percentile of the vertical-face
/// points along the region's main horizontal axis moves by more than level_split_extent metres
/// between the 1.5 cm bands below and above the cut), and at most level_split_occluded of its
/// boundary pixels border an object region nearer to the camera by 2 cm (an occluder changes the
/// visible outline too). The pixels with depth above the cut get a new label, is_object.size() at
/// the time (is_object grows by one entry, 1, per new label); pixels without depth stay. Returns
/// the number of new labels (0 when level_split_colour is 0 or N is null; no label above 65535 is
/// made).
std::size_t level_split(const SegmenterConfig& c, std::vector<std::uint16_t>& labels,
                        std::vector<std::uint8_t>& is_object, const Point3f* P, const Point3f* N,
                        const RgbImage& rgb, int w, int h,
                        const std::optional<Eigen::Vector3d>& gravity);

}  // namespace unstack::segment_detail
