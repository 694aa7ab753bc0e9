// Step 11 of the segmenter (docs/SEGMENTATION.md), off by default: pixels without depth join the
// region whose colour they continue. Private to the segment library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::segment_detail {

/// Gives unlabelled pixels without depth (P invalid) to a neighbouring region: breadth-first
/// growth from every region's border at once, at most SegmenterConfig::colour_fill_distance
/// steps, each claimed pixel compared with the colour of the region's pixel two steps inside
/// from where its growth started (colour_fill_chroma, colour_fill_level); a region keeps its
/// claims only when they are at least colour_fill_share of its own pixels. Pixels with depth are
/// never touched. Returns the number of pixels given (0 when colour_fill_distance is 0 or rgb is
/// empty or of another size).
std::size_t colour_fill(const SegmenterConfig& c, std::vector<std::uint16_t>& labels,
                        const Point3f* P, const RgbImage& rgb, int w, int h);

}  // namespace unstack::segment_detail
