// The depth stage: hole filling and edge-preserving smoothing of registered depth guided by RGB,
// organised normals, and the gravity direction.
//
// Input and output depth are metres on the RGB grid, 0 = no reading. Points, normals and gravity
// are in the RGB camera frame C (x right, y down, z forward). Normals are unit vectors facing the
// camera (n . p < 0), NaN where there is no reliable normal. OpenCV and PCL stay out of this
// header.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "unstack/core/calibration.hpp"
#include "unstack/core/frame.hpp"
#include "unstack/core/image.hpp"
#include "unstack/geometry/depth.hpp"

namespace unstack {

/// Unit normals, NaN where unknown (same layout as Cloud).
using NormalImage = Image<Point3f>;
/// 1 where the value was filled (no reading in the input), 0 elsewhere.
using MaskImage = Image<std::uint8_t>;

/// The filter used by normalised convolution to fill holes and smooth (docs/SEGMENTATION.md has
/// the measurements that chose the default).
enum class DepthFilter : std::uint8_t {
  kNone,                ///< no filling, no smoothing
  kBox,                 ///< unguided box filter (baseline)
  kJointBilateral,      ///< ximgproc::jointBilateralFilter guided by RGB
  kGuided,              ///< ximgproc::guidedFilter guided by RGB
  kFastGlobalSmoother,  ///< ximgproc::fastGlobalSmootherFilter guided by RGB
  kDomainTransform,     ///< own domain-transform recursive filter guided by RGB (real-time)
};

[[nodiscard]] std::string to_string(DepthFilter filter);
/// Parses "none", "box", "joint-bilateral", "guided", "fgs", "domain-transform"; throws std::invalid_argument.
[[nodiscard]] DepthFilter parse_depth_filter(const std::string& name);

struct DepthStageConfig {
  DepthFilter filter = DepthFilter::kDomainTransform;
  int radius = 2;  ///< filter window radius, pixels
  /// Holes the guided window cannot reach (support below min_support) are filled from an
  /// unguided box over this radius, under the same spread test (over this window).
  int fill_radius = 8;
  double sigma_colour = 12.0;  ///< RGB range sigma (0..255 units) for the OpenCV guided filters
  /// Domain transform: spatial sigma (pixels), range sigma (L1 RGB difference, 0..765 units) and
  /// number of horizontal + vertical iterations.
  double dt_sigma_space = 2.0;
  double dt_sigma_colour = 30.0;
  int dt_iterations = 2;
  /// A hole is filled only when the valid depths around it (window radius) span less than
  /// spread_abs + spread_rel * z^2 metres: a hole between two surfaces at different depths (an
  /// object boundary, an IR shadow) stays a hole.
  double spread_abs = 0.02;
  double spread_rel = 0.02;
  /// Minimum share of filter weight on valid pixels to fill: above one half, so a hole is filled
  /// only when surrounded, never by extrapolating past the edge of the valid data.
  double min_support = 0.55;
  /// Holes neither rule fills (a wider window holds another surface, or too few measured
  /// pixels) are filled when each quadrant of the (2 speckle_radius + 1)^2 window around them
  /// holds a measured pixel and those depths pass the spread test: the scattered dropouts of an
  /// IR-dark surface. 0 disables; at most 7 (the constructor throws ConfigError otherwise).
  int speckle_radius = 2;
  /// Passes of the speckle rule (session 19). A further pass applies the same test to the
  /// depths the pass before left, measured and filled, at the holes that pass filled a pixel
  /// near and whose window holds fewer than speckle_sparse of its pixels measured: an IR-dark
  /// surface that returns a fifth to a third of its pixels fills in as its quadrants do, while
  /// the holes of a dense surface (dark print, a cluster of dropouts) stay as one pass leaves
  /// them. Never past the edge of the data: a hole beyond it has an empty quadrant in every
  /// pass. 1 to 8 (the constructor throws ConfigError otherwise); 1: one pass, as until
  /// session 19.
  int speckle_passes = 2;
  /// The further passes' density limit: the share of the (2 speckle_radius + 1)^2 window
  /// measured in the raw depth below which a hole is sparse surface. (0, 1]; 1: every hole near
  /// a new fill (no gate).
  double speckle_sparse = 0.3;
  /// A valid pixel is replaced by the smoothed value only when they differ by less than
  /// smooth_sigmas * sigma_z(z) (Kinect axial noise model): edges keep their raw depth.
  double smooth_sigmas = 3.0;
  int normal_radius = 3;  ///< half-width of the difference stencil for normals, pixels
  bool compute_normals = true;
  bool estimate_gravity = true;
};

/// A plane n . p + offset = 0 in the RGB camera frame, n unit and facing the camera.
struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double offset = 0;        ///< metres
  std::size_t inliers = 0;  ///< sampled points (every 4th pixel in x and y) within tolerance
};

struct DepthStageResult {
  DepthImage depth;     ///< filled and smoothed, metres, RGB grid, 0 = none
  MaskImage filled;     ///< pixels filled by this stage
  Cloud cloud;          ///< organised points of `depth`, RGB camera frame, NaN = none
  NormalImage normals;  ///< empty when compute_normals is false
  /// Unit gravity direction in the RGB camera frame, when known.
  std::optional<Eigen::Vector3d> gravity;
  std::string gravity_source;  ///< "accelerometer", "dominant-plane" or "" (unknown)
  /// The dominant plane (dominant_plane()) when normals were computed and one was found.
  std::optional<PlaneFit> plane;
};

/// Kinect v1 axial noise (Nguyen et al. 2012): sigma_z = 0.0012 + 0.0019 (z - 0.4)^2, metres.
[[nodiscard]] inline double kinect_sigma_z(double z) {
  return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
}

/// The stage object. process() is const and keeps no state, so one instance may serve several
/// threads.
class DepthStage {
 public:
  DepthStage(const Calibration& calibration, DepthStageConfig config = {});

  /// Registered depth of `frame` filtered, with normals and gravity. Throws InputError when the
  /// frame has no depth. Without RGB the guided filters fall back to the box filter.
  [[nodiscard]] DepthStageResult process(const Frame& frame) const;
  /// The same on depth already on the RGB grid; `rgb` may be empty; `accel` optional.
  [[nodiscard]] DepthStageResult process(const DepthImage& depth_on_rgb_grid, const RgbImage& rgb,
                                         const std::optional<AccelSample>& accel = {}) const;
  /// The depth stage on a crop: `depth`/`rgb` hold the pixels [x0, x0 + width) x [y0, y0 +
  /// height) of the full RGB grid (the intrinsics are shifted accordingly). Filter, cloud and
  /// normals only: no gravity, no dominant plane (the caller of a crop knows them).
  [[nodiscard]] DepthStageResult process_crop(const DepthImage& depth_crop, const RgbImage& rgb_crop,
                                              int x0, int y0) const;
  /// Hole filling and smoothing only (no normals, no gravity).
  [[nodiscard]] DepthImage filter(const DepthImage& depth_on_rgb_grid, const RgbImage& rgb,
                                  MaskImage* filled = nullptr) const;

  [[nodiscard]] const DepthStageConfig& config() const noexcept { return config_; }
  [[nodiscard]] const Calibration& calibration() const noexcept { return calib_; }

 private:
  Calibration calib_;
  DepthStageConfig config_;
};

/// Organised normals from an organised cloud by central differences over +-radius pixels, falling
/// back to one-sided differences at depth discontinuities (jump > 4 sigma_z + 1 cm).
[[nodiscard]] NormalImage compute_normals(const Cloud& cloud, int radius);

/// The dominant plane: the largest set of points sharing one normal (within 15 degrees) and one
/// offset (within 1.5 cm + 3 sigma_z), found by a fixed-seed sample of candidate pixels and refined
/// by least squares. Planes facing up in the image (normal y < -0.3) are preferred. Nothing when no
/// plane covers at least 5 % of the sampled valid points.
[[nodiscard]] std::optional<PlaneFit> dominant_plane(const Cloud& cloud,
                                                     const NormalImage& normals);

/// Gravity (unit, RGB camera frame) as the opposite of the dominant plane's normal.
[[nodiscard]] std::optional<Eigen::Vector3d> gravity_from_dominant_plane(
    const Cloud& cloud, const NormalImage& normals);

}  // namespace unstack
