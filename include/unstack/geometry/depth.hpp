// Kinect depth geometry: raw disparity to metres, registration into the RGB camera, organised
// point clouds, and gravity from the accelerometer.
//
// Depth images are metres with 0 = no reading. Point clouds are organised (one point per pixel),
// in the RGB camera frame C (x right, y down, z forward, metres), NaN where there is no reading.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "unstack/core/calibration.hpp"
#include "unstack/core/frame.hpp"
#include "unstack/core/image.hpp"

namespace unstack {

struct Point3f {
  float x = 0, y = 0, z = 0;
  friend bool operator==(const Point3f&, const Point3f&) = default;
  [[nodiscard]] bool valid() const noexcept { return z == z; }  // NaN test without <cmath>
};
using Cloud = Image<Point3f>;

/// Raw 11-bit disparity to metres through a 2048-entry table; invalid values become 0.
class DisparityConverter {
 public:
  explicit DisparityConverter(const DisparityModel& model);
  [[nodiscard]] DepthImage convert(const DisparityImage& raw) const;
  [[nodiscard]] float metres(std::uint16_t raw) const noexcept { return lut_[raw & 2047u]; }

 private:
  std::array<float, 2048> lut_{};
};

/// Projects depth from the depth camera grid into the RGB camera grid (z-buffer: the nearer point
/// wins). Each depth pixel lands on exactly one RGB pixel; RGB pixels that receive none stay 0, so
/// holes stay holes and nothing is smeared across edges. The per-pixel rays are precomputed once:
/// reuse one instance across frames. register_depth is const and keeps no state, so one instance
/// may be shared between threads.
class DepthRegistrar {
 public:
  explicit DepthRegistrar(const Calibration& calibration);
  [[nodiscard]] DepthImage register_depth(const DepthImage& depth_on_depth_grid) const;
  /// The same for raw disparity, converted on the fly (no intermediate metric image).
  [[nodiscard]] DepthImage register_disparity(const DisparityImage& raw_on_depth_grid,
                                              const DisparityConverter& converter) const;

 private:
  void check_size(int width, int height) const;
  Calibration calib_;
  std::vector<Eigen::Vector3f> rays_;  ///< R_CD * K_D^-1 * (u, v, 1) per depth pixel
};

/// Back-projects depth on the RGB grid into an organised cloud in the RGB camera frame.
[[nodiscard]] Cloud depth_to_cloud(const DepthImage& depth_on_rgb_grid, const Intrinsics& rgb);

/// Metric depth on the RGB grid for a frame, from whatever depth it carries (raw disparity is
/// converted and registered; metric depth on the depth grid is registered; on the RGB grid it is
/// returned as is). Empty optional when the frame has no depth. A convenience that builds the
/// tables on each call: a stage that runs per frame holds a DepthRegistrar instead.
[[nodiscard]] std::optional<DepthImage> registered_depth(const Frame& frame,
                                                         const Calibration& calibration);

/// Unit gravity direction in the depth camera frame from an accelerometer reading, or nothing when
/// the reading is not plausibly at rest (magnitude outside 0.5 g .. 1.5 g). The Kinect's
/// accelerometer reads the reaction to gravity along the camera axes: a level Kinect reads about
/// (0, +819, 0), and gravity then points along +y, the image's downward axis.
[[nodiscard]] std::optional<Eigen::Vector3d> gravity_from_accel(const AccelSample& accel);

/// Share of pixels with a valid reading (0..1).
[[nodiscard]] double valid_share(const DepthImage& depth);
[[nodiscard]] double valid_share(const DisparityImage& raw, const DisparityModel& model);

}  // namespace unstack
