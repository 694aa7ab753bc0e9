#include "unstack/geometry/depth.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace unstack {

DisparityConverter::DisparityConverter(const DisparityModel& model) {
  for (int raw = 0; raw < 2048; ++raw) lut_[static_cast<std::size_t>(raw)] = model.to_metres(raw);
}

DepthImage DisparityConverter::convert(const DisparityImage& raw) const {
  std::vector<float> out(raw.size());
  const std::uint16_t* in = raw.data();
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = lut_[in[i] & 2047u];
  // Values above 2047 (the top five bits set) are not 11-bit readings: invalid.
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (in[i] > 2047u) out[i] = 0.0f;
  }
  return {raw.width(), raw.height(), std::move(out)};
}

DepthRegistrar::DepthRegistrar(const Calibration& calibration) : calib_(calibration) {
  const auto& k = calib_.depth;
  const Eigen::Matrix3f R = calib_.R_CD.cast<float>();
  rays_.resize(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height));
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3f ray(static_cast<float>((u - k.cx) / k.fx),
                                static_cast<float>((v - k.cy) / k.fy), 1.0f);
      rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) +
            static_cast<std::size_t>(u)] = R * ray;
    }
  }
}

DepthImage DepthRegistrar::register_depth(const DepthImage& depth) const {
  const auto& kd = calib_.depth;
  const auto& kc = calib_.rgb;
  if (depth.width() != kd.width || depth.height() != kd.height) {
    throw std::invalid_argument("register_depth: depth image is " + std::to_string(depth.width()) +
                                "x" + std::to_string(depth.height()) + ", calibration expects " +
                                std::to_string(kd.width) + "x" + std::to_string(kd.height));
  }
  std::vector<float> out(static_cast<std::size_t>(kc.width) * static_cast<std::size_t>(kc.height),
                         std::numeric_limits<float>::infinity());
  const float fx = static_cast<float>(kc.fx), fy = static_cast<float>(kc.fy);
  const float cx = static_cast<float>(kc.cx), cy = static_cast<float>(kc.cy);
  const Eigen::Vector3f t = calib_.t_CD.cast<float>();
  const float* d = depth.data();
  const int w = kc.width, h = kc.height;
  for (std::size_t i = 0; i < rays_.size(); ++i) {
    const float z = d[i];
    if (!(z > 0.0f)) continue;
    const Eigen::Vector3f p = z * rays_[i] + t;
    if (p.z() <= 0.0f) continue;
    const float inv = 1.0f / p.z();
    // Round to the nearest pixel centre: pixel (u, v) covers [u - 0.5, u + 0.5).
    const int u = static_cast<int>(std::floor(fx * p.x() * inv + cx + 0.5f));
    const int v = static_cast<int>(std::floor(fy * p.y() * inv + cy + 0.5f));
    if (u < 0 || v < 0 || u >= w || v >= h) continue;
    float& slot = out[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) +
                      static_cast<std::size_t>(u)];
    if (p.z() < slot) slot = p.z();
  }
  for (float& z : out) {
    if (z == std::numeric_limits<float>::infinity()) z = 0.0f;
  }
  return {w, h, std::move(out)};
}

Cloud depth_to_cloud(const DepthImage& depth, const Intrinsics& k) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Point3f> pts(depth.size(), Point3f{nan, nan, nan});
  const float ifx = static_cast<float>(1.0 / k.fx), ify = static_cast<float>(1.0 / k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  for (int v = 0; v < depth.height(); ++v) {
    const float* row = depth.row(v);
    const float ry = (static_cast<float>(v) - cy) * ify;
    for (int u = 0; u < depth.width(); ++u) {
      const float z = row[u];
      if (!(z > 0.0f)) continue;
      pts[static_cast<std::size_t>(v) * static_cast<std::size_t>(depth.width()) +
          static_cast<std::size_t>(u)] = {(static_cast<float>(u) - cx) * ifx * z, ry * z, z};
    }
  }
  return {depth.width(), depth.height(), std::move(pts)};
}

std::optional<DepthImage> registered_depth(const Frame& frame, const Calibration& calibration) {
  if (frame.metric_depth()) {
    if (frame.metric_depth_grid() == Grid::kRgbCamera) return frame.metric_depth();
    return DepthRegistrar(calibration).register_depth(*frame.metric_depth());
  }
  if (frame.raw_disparity()) {
    const DepthImage metric = DisparityConverter(calibration.disparity).convert(*frame.raw_disparity());
    return DepthRegistrar(calibration).register_depth(metric);
  }
  return std::nullopt;
}

std::optional<Eigen::Vector3d> gravity_from_accel(const AccelSample& a) {
  constexpr double kCountsPerG = 819.0;
  const Eigen::Vector3d v(a.x, a.y, a.z);
  const double g = v.norm() / kCountsPerG;
  if (!(g > 0.5 && g < 1.5)) return std::nullopt;
  return v.normalized();
}

double valid_share(const DepthImage& depth) {
  if (depth.empty()) return 0.0;
  std::size_t n = 0;
  for (float z : depth.pixels()) n += z > 0.0f ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(depth.size());
}

double valid_share(const DisparityImage& raw, const DisparityModel& model) {
  if (raw.empty()) return 0.0;
  const DisparityConverter conv(model);
  std::size_t n = 0;
  for (std::uint16_t r : raw.pixels()) n += (r <= 2047u && conv.metres(r) > 0.0f) ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(raw.size());
}

}  // namespace unstack
