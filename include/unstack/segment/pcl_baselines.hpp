// PCL's own segmentation pipelines, run on the same frames as the Segmenter for comparison.
// PCL stays inside src/segment/pcl_baselines.cpp: this header only speaks unstack types.
//
// Both return labels on the RGB grid (0 = none) for an organised cloud in the camera frame.
#pragma once

#include "unstack/core/image.hpp"
#include "unstack/geometry/depth.hpp"

namespace unstack {

/// PCL's organized_segmentation_demo pipeline: IntegralImageNormalEstimation (COVARIANCE_MATRIX),
/// OrganizedMultiPlaneSegmentation::segmentAndRefine (min 10000 inliers, 3 degrees, 2 cm), then
/// OrganizedConnectedComponentSegmentation with a EuclideanClusterComparator (1 cm) over the
/// non-plane points; clusters of at least min_cluster points. Planes get labels too.
[[nodiscard]] LabelImage pcl_planes_connected_components(const Cloud& cloud, const RgbImage& rgb,
                                                         std::size_t min_cluster = 500);

/// PCL's supervoxel + LCCP example pipeline (voxel 0.0075 m, seed 0.03 m, colour 0, spatial 1,
/// normal 4; LCCP concavity tolerance 10 degrees, smoothness 0.1, sanity criterion, extended
/// convexity, min segment 0), with fresh PCL objects per call (they cannot be reused).
[[nodiscard]] LabelImage pcl_supervoxel_lccp(const Cloud& cloud, const RgbImage& rgb);

}  // namespace unstack
