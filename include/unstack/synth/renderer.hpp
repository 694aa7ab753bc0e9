// A Kinect v1 model: renders a Scene as the sensor's raw 11-bit disparity on the IR (depth) camera
// grid, RGB on the colour camera grid and instance labels on the RGB grid.
//
// Model (docs/SYNTH.md): the IR camera uses calibration.depth, the RGB camera calibration.rgb at
// p_C = R_CD p_D + t_CD. The IR projector sits `projector_baseline` beside the IR camera on the
// RGB camera's side (along the direction of the RGB camera's centre in D); a surface point the
// projector cannot see gets no depth (shadow). Depth z (metres, along the IR optical axis) gets
// axial Gaussian noise sigma_z = 0.0012 + 0.0019 (z - 0.4)^2, spatially correlated over about
// 4 pixels (the sensor's correlation window) but exactly N(0, sigma_z^2) at every pixel, and is
// quantised to the nearest raw value of the DisparityModel (as DisparityModel::to_raw). Returns are
// dropped at grazing angles, on dark (low IR reflectivity) and shiny surfaces, and at depth
// discontinuities. All randomness is a hash of (noise seed, pixel), so a frame is a pure function
// of (scene, calibration, options, seed).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "unstack/core/calibration.hpp"
#include "unstack/core/frame.hpp"
#include "unstack/core/image.hpp"
#include "unstack/synth/scene.hpp"

namespace unstack::synth {

struct RenderOptions {
  bool depth_noise = true;  ///< axial noise (quantisation is always applied)
  bool shadows = true;      ///< projector shadows
  bool dropouts = true;     ///< grazing, dark, shiny and edge dropouts
  bool rgb_noise = true;
  double projector_baseline = 0.075;  ///< metres between IR camera and projector
  /// Unit direction towards the light, world frame (for Lambert shading of the RGB image).
  Eigen::Vector3d light_W = Eigen::Vector3d(0.3, -0.5, 1.0).normalized();
};

struct RenderedFrame {
  DisparityImage raw;       ///< depth grid, 11-bit raw disparity, 2047 = no reading
  RgbImage rgb;             ///< RGB grid
  LabelImage labels;        ///< RGB grid, object id of the visible surface, 0 = nothing
  DepthImage ideal_depth;   ///< depth grid, metres, noise-free and without any dropout
  LabelImage depth_labels;  ///< depth grid, object id of the visible surface
};

/// Axial noise model (Nguyen et al. 2012) in metres for a depth z in metres.
[[nodiscard]] inline double axial_sigma(double z) noexcept {
  return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
}

class KinectRenderer {
 public:
  explicit KinectRenderer(const Calibration& calibration, RenderOptions options = {});

  /// Renders the present objects of `scene` from its camera pose T_WD. Thread-safe (const, no
  /// state); allocation per call only for the output images.
  [[nodiscard]] RenderedFrame render(const Scene& scene, std::uint64_t noise_seed) const;

  [[nodiscard]] const Calibration& calibration() const noexcept { return calib_; }
  /// The projector centre in the depth camera frame D, metres.
  [[nodiscard]] const Eigen::Vector3f& projector_D() const noexcept { return projector_D_; }

 private:
  Calibration calib_;
  RenderOptions opts_;
  Eigen::Vector3f projector_D_;
  std::vector<Eigen::Vector3f> depth_rays_;  ///< K_D^-1 (u, v, 1): z = 1, so t is depth
  std::vector<Eigen::Vector3f> depth_dirs_;  ///< depth_rays_ normalised
  std::vector<Eigen::Vector3f> rgb_rays_;    ///< R_CD^T K_C^-1 (u, v, 1), in D
};

/// The accelerometer reading of a Kinect at rest at pose T_WD (world z up): 819 counts per g
/// along the gravity direction in D, as geometry/depth.hpp gravity_from_accel reads it back.
[[nodiscard]] AccelSample accel_for(const Eigen::Isometry3d& T_WD, double host_time);

}  // namespace unstack::synth
