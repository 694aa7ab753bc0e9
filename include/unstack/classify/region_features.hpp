// Per-region features for the structure classifier (docs/CLASSIFY.md lists every one).
//
// The paper's features (SIFT, normal histograms, 2D and 3D box sizes, colour histograms, relative
// depth) plus heights above the lowest visible surface and the region's normals against gravity.
// Geometry is in a gravity-aligned frame: "up" is minus the gravity direction of the depth stage
// (camera frame C), or minus the camera's y axis when gravity is unknown. Heights are metres above
// the lowest visible surface of the frame (its 1st percentile along up), which is the floor when
// the floor is in view. OpenCV stays out of this header.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::classify {

inline constexpr std::size_t kRegionFeatureCount = 56;
using RegionFeatures = std::array<float, kRegionFeatureCount>;

/// Short names of the features, in order (for the model file and the docs).
[[nodiscard]] const std::array<std::string_view, kRegionFeatureCount>& region_feature_names();

/// The frame-wide part of the feature computation (colour conversion, SIFT, the lowest visible
/// surface, depth quantiles), done once so that several labellings of one frame (ground-truth
/// regions, segmented regions) share it. Keeps references to `depth` and `rgb`: they must outlive
/// the extractor. SIFT (OpenCV features2d, default parameters) runs on the half-resolution grey
/// image; keypoints are sorted, so the features do not depend on OpenCV's threading.
class RegionFeatureExtractor {
 public:
  /// `rgb` may be empty (colour and SIFT features are then 0); otherwise it must have the size of
  /// the depth stage's cloud, else std::invalid_argument.
  RegionFeatureExtractor(const DepthStageResult& depth, const RgbImage& rgb);
  ~RegionFeatureExtractor();
  RegionFeatureExtractor(const RegionFeatureExtractor&) = delete;
  RegionFeatureExtractor& operator=(const RegionFeatureExtractor&) = delete;

  /// The features of every region in `regions` (parallel output), from the pixels of `labels`
  /// (same size as the cloud, else std::invalid_argument) that carry the region's id.
  [[nodiscard]] std::vector<RegionFeatures> features(const LabelImage& labels,
                                                     std::span<const Region> regions) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// RegionFeatureExtractor(depth, rgb).features(labels, regions).
[[nodiscard]] std::vector<RegionFeatures> region_features(const LabelImage& labels,
                                                          std::span<const Region> regions,
                                                          const DepthStageResult& depth,
                                                          const RgbImage& rgb);

}  // namespace unstack::classify
