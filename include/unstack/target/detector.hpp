// Target detection by template, as the paper does it: SIFT keypoints of the template matched to
// the RGB frame (Lowe's ratio test), outliers removed by RANSAC (a homography, or an affine model
// for small templates and few matches), and every segmented region under the inlier matches or
// mostly inside the projected template outline merged into the target.
//
// Pixels are on the RGB grid, x right, y down. OpenCV stays out of this header (the feature data
// lives behind a pointer).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "unstack/core/error.hpp"
#include "unstack/core/image.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::target {

struct DetectorConfig {
  double ratio = 0.8;                 ///< Lowe's ratio test on the two nearest descriptors
  /// cv::SIFT contrast threshold (OpenCV's default 0.04; lower finds more keypoints on small,
  /// low-contrast objects) and octave layers, for template and frame alike.
  double sift_contrast = 0.02;
  int sift_layers = 3;
  double ransac_px = 4.0;             ///< RANSAC reprojection threshold, pixels
  int min_template_features = 12;     ///< fewer keypoints: the template cannot be detected
  int min_inliers = 8;                ///< fewer RANSAC inliers: not found
  double min_inlier_ratio = 0.2;      ///< inliers / ratio-test matches below this: not found
  int small_template_px = 64;         ///< templates whose shorter side is below: affine model
  int affine_below_matches = 12;      ///< fewer ratio-test matches: affine model
  /// A region joins the target with at least this many inliers on it ...
  int min_region_inliers = 2;
  /// ... or when this share of its pixels lies inside the projected outline.
  double min_region_inside = 0.5;
  /// Largest scale change (sqrt of the area ratio) of a plausible model, either way.
  double max_scale = 8.0;
};

/// A template image that cannot be used: missing, unreadable, or too few features. Exit code 3.
class TemplateError : public InputError {
 public:
  using InputError::InputError;
};

/// SIFT features of one template image (computed once).
class Template {
 public:
  /// Loads an image file (PNG, JPEG, PPM; an alpha channel masks the object). Throws
  /// TemplateError naming the file when it is missing or unreadable, or has fewer than
  /// config.min_template_features keypoints (the message suggests a region or pixel target).
  static Template load(const std::string& path, const DetectorConfig& config = {});
  /// From pixels in memory; `mask` (same size, nonzero = object) may be empty. `name` is used in
  /// messages. Throws TemplateError as load().
  static Template from_image(const RgbImage& rgb, const Image<std::uint8_t>& mask,
                             const std::string& name, const DetectorConfig& config = {});

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] int width() const noexcept { return width_; }
  [[nodiscard]] int height() const noexcept { return height_; }
  [[nodiscard]] std::size_t keypoints() const noexcept;
  /// The object's outline in template pixels: the convex hull of the mask (alpha), or the image
  /// rectangle when there is none.
  [[nodiscard]] const std::vector<std::array<float, 2>>& outline() const noexcept { return outline_; }

  struct Features;  // OpenCV keypoints and descriptors (detector.cpp)
  [[nodiscard]] const Features& features() const noexcept { return *features_; }

 private:
  std::string name_;
  int width_ = 0, height_ = 0;
  std::shared_ptr<const Features> features_;
  std::vector<std::array<float, 2>> outline_;
};

/// One detection of a template in a frame.
struct Detection {
  bool found = false;
  std::string model;          ///< "homography", "affine" or "" (no model)
  int template_keypoints = 0;
  int frame_keypoints = 0;
  int matches = 0;            ///< ratio-test matches
  int inliers = 0;            ///< RANSAC inliers
  double inlier_ratio = 0.0;  ///< inliers / matches
  /// The template's outline (Template::outline) projected into the frame (found only).
  std::vector<std::array<double, 2>> outline;
  std::vector<std::array<float, 2>> inlier_points;  ///< frame pixels of the inlier matches
  std::vector<std::uint16_t> regions;  ///< merged target regions, sorted (found only)
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  ///< bbox of the merged regions (else of the outline)
  std::string why;  ///< why not found ("3 inliers < 8", ...), empty when found
};

/// Detects `templ` in `rgb` and merges the regions of `seg` under it (seg may have empty labels:
/// then no regions and the bbox is the outline's). Plane regions are never merged. Const and
/// stateless: safe to share.
class Detector {
 public:
  explicit Detector(DetectorConfig config = {});
  [[nodiscard]] Detection detect(const Template& templ, const RgbImage& rgb,
                                 const Segmentation& seg) const;
  [[nodiscard]] const DetectorConfig& config() const noexcept { return config_; }

 private:
  DetectorConfig config_;
};

}  // namespace unstack::target
