// Step 11 of the segmenter (docs/SEGMENTATION.md): gaps without depth inside a region join it
// when they continue its colour. Private to the segment library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::segment_detail {

/// Gives each run of unlabelled pixels without depth (P invalid) along a row or a column that
/// lies between two pixels of one region, is at most SegmenterConfig::colour_fill_gap long and
/// continues the colour of its ends to that region (SegmenterConfig::colour_fill_gap). Pixels
/// with depth are never touched. Returns the number of pixels claimed (0 when colour_fill_gap
/// is 0 or rgb is empty).
std::size_t colour_fill(const SegmenterConfig& c, std::vector<std::uint16_t>& labels,
                        const Point3f* P, const RgbImage& rgb, int w, int h);

}  // namespace unstack::segment_detail
